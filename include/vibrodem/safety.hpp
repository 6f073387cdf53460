// EnergyGuard: stops a run whose energy grows beyond anything its sources can supply (safety.max_energy_growth).
#pragma once

#include "vibrodem/simulation.hpp"

namespace vibrodem {

// E = kinetic (translational + rotational) + spring energy + gravity measured from the
// lowest position the plate reaches (z_min = -Lz/2 - A), so E >= 0. A dissipative bed
// can only gain energy from the drive and lose it to the dashpots, so
//   E <= E_0 + E_source,  E_source = M g (Lz + 2A) + M (2 A omega + sqrt(2 g (Lz + 2A)))^2 / 2
// bounds every physical run (M = total mass): no disk rises above the lid, none moves
// faster than the fastest plate stroke reflected plus a fall through the whole box.
// The guard throws SimulationError when E > growth * (E_0 + E_source). It is O(N + pairs)
// per check, meant for the output and sample points, not for every step.
class EnergyGuard {
 public:
  // growth = scene.safety.max_energy_growth; 0 turns the guard off.
  EnergyGuard(const Simulation& sim, double growth);
  bool active() const noexcept { return growth_ > 0.0; }
  double bound() const noexcept { return growth_ * (e0_ + source_); }
  double energy(const Simulation& sim) const;
  // Throws SimulationError naming step, time, the energy, the bound and the fastest disk.
  void check(const Simulation& sim) const;

 private:
  double growth_ = 0.0, e0_ = 0.0, source_ = 0.0, z_floor_ = 0.0, total_mass_ = 0.0;
};

}  // namespace vibrodem
