// TracerObserver: convection (s_c) and bouncing bed (s_b) from the heights of the tracer disks.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

// Tracers are the disks flagged kTracer in the first snapshot sampled (chosen at init).
//   Convection (docs/model.md): at phase 0 of each cycle j, s_j^2 = (1/N_t) sum_i (z_j^i - <z_j>)^2;
//     s_c^2 = mean of s_j^2 over the cycles; convecting when s_c > sigma.
//   Bouncing bed: h_j(k) = <z^i>_tracers - z_bottom at phase k of cycle j;
//     s(k) = mean of h_j(k) over complete cycles (all N_k phases sampled);
//     s_b^2 = (1/N_k) sum_k (s(k) - <s>)^2; bouncing when s_b > sigma / 30.
// sigma is the mean disk diameter.
class TracerObserver {
 public:
  explicit TracerObserver(int phases_per_period);

  void sample(const Snapshot& s, int phase, std::int64_t cycle);
  // Appends the samples taken since the last call: tracers/variance (s_j^2, phase 0)
  // and tracers/height_above_plate (h_j(k), every sample).
  void take_rows(std::vector<ObservableSample>& out);

  std::size_t tracer_count() const noexcept { return tracers_.size(); }
  std::int64_t variance_cycles() const noexcept { return variance_count_; }
  std::int64_t complete_cycles() const noexcept { return complete_cycles_; }
  bool has_convection() const noexcept { return variance_count_ > 0 && !tracers_.empty(); }
  bool has_bouncing() const noexcept { return complete_cycles_ > 0 && !tracers_.empty(); }
  double s_c() const noexcept;
  // s_j^2 of the last phase-0 sample (0 before the first).
  double last_variance() const noexcept { return pending_variance_value_; }
  double s_b() const noexcept;
  double sigma() const noexcept { return sigma_; }
  bool convecting() const noexcept { return has_convection() && s_c() > sigma_; }
  bool bouncing() const noexcept { return has_bouncing() && s_b() > sigma_ / 30.0; }
  // s(k), k = 0 .. N_k - 1 (empty before the first complete cycle).
  std::vector<double> profile() const;
  // Checkpoint: every accumulator under keys prefix + "..." (src/observers/observer_state.cpp).
  void save_state(StateRecord& r, const std::string& prefix) const;
  void load_state(const StateRecord& r, const std::string& prefix);

 private:
  int phases_;
  bool initialized_ = false;
  double sigma_ = 1.0;
  std::vector<std::int32_t> tracers_;
  double variance_sum_ = 0.0;
  std::int64_t variance_count_ = 0;
  std::vector<double> cycle_height_, height_sum_;
  std::vector<std::uint8_t> seen_;
  int seen_count_ = 0;
  std::int64_t current_cycle_ = -1;
  std::int64_t complete_cycles_ = 0;
  // Pending series values.
  bool pending_variance_ = false, pending_height_ = false;
  std::int64_t pending_step_ = 0;
  double pending_time_ = 0.0, pending_variance_value_ = 0.0, pending_height_value_ = 0.0;
  std::string name_variance_ = "tracers/variance", name_height_ = "tracers/height_above_plate";
};

}  // namespace vibrodem
