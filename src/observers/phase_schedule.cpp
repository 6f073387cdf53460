// PhaseSchedule: sample instants at fixed phases of the drive (include/vibrodem/observers/phase_schedule.hpp).
#include "vibrodem/observers/phase_schedule.hpp"

#include <algorithm>
#include <cmath>

namespace vibrodem {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}

PhaseSchedule::PhaseSchedule(double omega, double phase, double dt, int phases_per_period,
                             double transient_periods)
    : valid_(omega > 0.0 && dt > 0.0 && phases_per_period > 0 && std::isfinite(phase)),
      phases_(std::max(1, phases_per_period)),
      dt_(dt) {
  if (!valid_) return;
  period_ = kTwoPi / omega;
  double lead = std::fmod(-phase, kTwoPi);  // omega t_ref = (-phi) mod 2 pi, in [0, 2 pi)
  if (lead < 0.0) lead += kTwoPi;
  if (lead >= kTwoPi) lead = 0.0;
  const double t_ref = lead / omega;
  // First cycle at or after the transient; the tolerance keeps t = transient itself.
  const double first =
      std::ceil((transient_periods * period_ - t_ref) / period_ - 1e-9);
  t_first_ = t_ref + std::max(0.0, first) * period_;
}

double PhaseSchedule::time_of(std::int64_t cycle, int phase) const noexcept {
  return t_first_ +
         (static_cast<double>(cycle) + static_cast<double>(phase) / phases_) * period_;
}

std::int64_t PhaseSchedule::step_of(std::int64_t cycle, int phase) const noexcept {
  return std::llround(time_of(cycle, phase) / dt_);
}

}  // namespace vibrodem
