// TemperatureObserver: kinetic energy of the velocity fluctuations per disk (include/vibrodem/observers/temperature_observer.hpp).
#include "vibrodem/observers/temperature_observer.hpp"

#include "vibrodem/observers/neighbor_search.hpp"

namespace vibrodem {

TemperatureObserver::TemperatureObserver(double gravity) : g_(gravity > 0.0 ? gravity : 1.0) {}

double TemperatureObserver::instantaneous(const Snapshot& s) noexcept {
  const std::size_t n = s.size();
  if (n == 0) return 0.0;
  double m = 0.0, px = 0.0, pz = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    m += s.mass[i];
    px += s.mass[i] * s.vx[i];
    pz += s.mass[i] * s.vz[i];
  }
  const double ux = px / m, uz = pz / m;
  double e = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = s.vx[i] - ux, dz = s.vz[i] - uz;
    e += 0.5 * s.mass[i] * (dx * dx + dz * dz);
  }
  return e / static_cast<double>(n);
}

void TemperatureObserver::sample(const Snapshot& s, int, std::int64_t) {
  if (s.size() == 0) return;
  if (!initialized_) {
    initialized_ = true;
    double m = 0.0;
    for (double mi : s.mass) m += mi;
    m /= static_cast<double>(s.size());
    scale_ = m * g_ * mean_diameter(s);
  }
  const double t = instantaneous(s);
  sum_ += t;
  ++count_;
  pending_ = true;
  pending_step_ = s.step;
  pending_time_ = s.time;
  pending_value_ = t / scale_;
}

void TemperatureObserver::take_rows(std::vector<ObservableSample>& out) {
  if (pending_) out.push_back({name_, pending_step_, pending_time_, pending_value_});
  pending_ = false;
}

}  // namespace vibrodem
