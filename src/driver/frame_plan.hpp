// FramePlan: the steps at which a run writes trajectory frames (output.every, every_periods, phases).
#pragma once

#include <cstdint>
#include <vector>

#include "vibrodem/observers/phase_schedule.hpp"
#include "vibrodem/scene.hpp"

namespace vibrodem::driver {

// Steps at which frames are written: every `every` steps, or with output.phases at those
// drive phases (the observers' phase grid, from t = 0) of every stride-th period.
class FramePlan {
 public:
  FramePlan(const Scene& scene, const Derived& d);
  // The first frame step after `step`.
  std::int64_t next_after(std::int64_t step) const;

 private:
  std::int64_t every_ = 1, stride_ = 1;
  std::vector<int> phases_;
  PhaseSchedule schedule_;
  double steps_per_period_ = 1.0;
};

}  // namespace vibrodem::driver
