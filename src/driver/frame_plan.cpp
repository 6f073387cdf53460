// FramePlan: frame steps of a run (src/driver/frame_plan.hpp).
#include "frame_plan.hpp"

#include <algorithm>
#include <cmath>

namespace vibrodem::driver {
namespace {

std::int64_t frame_interval(const Scene& scene, const Derived& d) {
  if (scene.output.every > 0) return scene.output.every;
  if (d.period > 0 && scene.output.every_periods > 0)
    return std::max<std::int64_t>(1, std::llround(scene.output.every_periods * d.steps_per_period));
  if (d.period > 0 && scene.output.frames_per_period > 0)
    return std::max<std::int64_t>(
        1, std::llround(d.steps_per_period / scene.output.frames_per_period));
  return std::max<std::int64_t>(1, d.total_steps / 10);
}

}  // namespace

FramePlan::FramePlan(const Scene& scene, const Derived& d) : every_(frame_interval(scene, d)) {
  if (scene.output.phases.empty()) return;
  phases_ = scene.output.phases;
  std::sort(phases_.begin(), phases_.end());
  phases_.erase(std::unique(phases_.begin(), phases_.end()), phases_.end());
  schedule_ = PhaseSchedule(scene.drive.omega, scene.drive.phase, d.dt,
                            scene.measure.phases_per_period, 0.0);
  stride_ = std::max<std::int64_t>(1, std::llround(scene.output.every_periods));
  steps_per_period_ = std::max(1.0, d.steps_per_period);
}

std::int64_t FramePlan::next_after(std::int64_t step) const {
  if (phases_.empty()) return (step / every_ + 1) * every_;
  const double from = static_cast<double>(step - schedule_.step_of(0, 0)) / steps_per_period_;
  std::int64_t cycle = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(from)) - 1);
  cycle -= cycle % stride_;
  for (;; cycle += stride_)
    for (int k : phases_)
      if (schedule_.step_of(cycle, k) > step) return schedule_.step_of(cycle, k);
}

}  // namespace vibrodem::driver
