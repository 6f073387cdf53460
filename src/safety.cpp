// EnergyGuard: the energy bound of a driven dissipative bed and the check against it.
#include "vibrodem/safety.hpp"

#include <cmath>
#include <sstream>

namespace vibrodem {

EnergyGuard::EnergyGuard(const Simulation& sim, double growth) : growth_(growth) {
  const Scene& s = sim.scene();
  const Derived& d = sim.derived();
  const Particles& p = sim.particles();
  for (std::size_t k = 0; k < p.size(); ++k) total_mass_ += p.mass[k];
  const double a = std::fabs(d.amplitude), g = s.gravity;
  z_floor_ = -0.5 * s.box.height - a;
  const double drop = s.box.height + 2.0 * a;
  const double v_max = 2.0 * a * s.drive.omega + std::sqrt(2.0 * g * drop);
  source_ = total_mass_ * (g * drop + 0.5 * v_max * v_max);
  if (active()) e0_ = energy(sim);
}

double EnergyGuard::energy(const Simulation& sim) const {
  // potential_energy() measures gravity from z = 0; move the origin to the lowest plate.
  return sim.kinetic_energy() + sim.potential_energy() - sim.scene().gravity * total_mass_ * z_floor_;
}

void EnergyGuard::check(const Simulation& sim) const {
  if (!active()) return;
  const double e = energy(sim);
  if (e <= bound()) return;  // a NaN energy fails here too
  const Particles& p = sim.particles();
  std::size_t fastest = 0;
  double worst = -1.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double v2 = p.vx[k] * p.vx[k] + p.vz[k] * p.vz[k];
    if (!(v2 <= worst)) {
      worst = v2;
      fastest = k;
    }
  }
  std::ostringstream msg;
  msg.precision(9);
  msg << "step " << sim.step_count() << " (t = " << sim.time() << "): total energy " << e
      << " exceeds safety.max_energy_growth = " << growth_ << " x (initial " << e0_
      << " + what gravity and the drive can supply " << source_ << ") = " << bound()
      << "; fastest disk " << (p.size() ? p.id[fastest] : -1) << " (|v| = " << std::sqrt(worst) << ")";
  throw SimulationError(msg.str());
}

}  // namespace vibrodem
