// PhaseSchedule: the steps at which the bed is sampled, N_k fixed phases of the drive per cycle.
#pragma once

#include <cstdint>

namespace vibrodem {

// The drive is z_b(t) = -Lz/2 + A sin(omega t + phi). Phases are measured from
// the drive's own phase: phase k is the instant where omega t + phi = 2 pi k / N_k
// (mod 2 pi), so phase 0 is where the sine's argument is 0 mod 2 pi (plate at
// mid-stroke, moving up), whatever the start phase phi. The first such instant at
// t >= 0 is t_ref = ((-phi) mod 2 pi) / omega; measured cycle 0 is the first cycle
// whose phase 0 lies at or after the transient (transient_periods * 2 pi / omega),
// and phase k of measured cycle j is at t_first + (j + k / N_k) 2 pi / omega.
// A sample is taken at the step nearest its instant.
class PhaseSchedule {
 public:
  PhaseSchedule() = default;
  PhaseSchedule(double omega, double phase, double dt, int phases_per_period,
                double transient_periods);

  // False when the drive has no period (omega <= 0) or dt <= 0: nothing can be scheduled.
  bool valid() const noexcept { return valid_; }
  int phases() const noexcept { return phases_; }
  double period() const noexcept { return period_; }
  // Instant of phase k of measured cycle j, and the step nearest it.
  double time_of(std::int64_t cycle, int phase) const noexcept;
  std::int64_t step_of(std::int64_t cycle, int phase) const noexcept;

 private:
  bool valid_ = false;
  int phases_ = 1;
  double period_ = 0.0, dt_ = 0.0, t_first_ = 0.0;
};

}  // namespace vibrodem
