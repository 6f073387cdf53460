// WallForceObserver: the force of each wall on the bed, averaged over the steps between samples.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/engine/engine.hpp"
#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/walls.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

// measure.wall_forces (docs/model.md "Wall forces", docs/observers.md). Each sample receives
// the engine's sums of the steps since the previous sample (Simulation::take_wall_forces) and
// writes, per wall, the row walls/<wall>/force = [f_normal, f_tangential]: the mean over those
// steps of the force the wall exerts on the bed, f_normal along the wall's inward normal
// (positive: the wall pushes the bed into the box) and f_tangential along +x for the plate
// and the lid, along +z for the side walls. A sample with no step since the previous one
// writes no row. The summary mean is over the steps after the first sample (the first row
// holds the steps from the start of the run, transient included).
class WallForceObserver {
 public:
  static constexpr const char* kNames[4] = {"left", "right", "bottom", "lid"};  // by Wall

  // [f_normal, f_tangential] of wall w from the total (fx, fz) it exerts.
  static std::array<double, 2> components(Wall w, double fx, double fz) noexcept;

  void sample(const WallForceSums::Row& sum, std::int64_t steps, std::int64_t step, double time);
  void take_rows(std::vector<ObservableVectorSample>& out);

  std::int64_t samples() const noexcept { return samples_; }
  // Steps in the summary mean (every sample's but the first's).
  std::int64_t measured_steps() const noexcept { return measured_steps_; }
  // The mean [f_normal, f_tangential] of wall w over measured_steps() (0 without any).
  std::array<double, 2> mean(Wall w) const noexcept;
  // The last row's [f_normal, f_tangential] of wall w.
  const std::array<double, 2>& last(Wall w) const noexcept {
    return last_[static_cast<std::size_t>(w)];
  }

  void save_state(StateRecord& r, const std::string& prefix) const;
  void load_state(const StateRecord& r, const std::string& prefix);

 private:
  WallForceSums::Row measured_{};  // (fx, fz) per wall summed over measured_steps_
  std::int64_t measured_steps_ = 0, samples_ = 0;
  std::array<std::array<double, 2>, 4> last_{};
  std::vector<ObservableVectorSample> pending_;
};

}  // namespace vibrodem
