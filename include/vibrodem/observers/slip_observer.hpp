// SlipObserver: probability that a bulk disk slips against its neighbours in one drive period.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/observers/neighbor_search.hpp"
#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

struct SlipParams {
  double surface_depth = 10.0;  // bulk: centre more than this below the free surface [sigma]
  double threshold = 0.2;       // relative displacement that counts [sigma]
  int min_neighbors = 2;        // slipped against at least this many neighbours
  double cutoff = 1.2;          // neighbours: centres closer than this [sigma]
};

// At phase 0 of cycle j (t0) the observer measures the free surface z_s
// (free_surface_height, columns of one mean diameter), takes the bulk B = {i : z_i <
// z_s - surface_depth} and records for each i in B its neighbours N_i (centres within
// cutoff, any disk). At phase 0 of cycle j + 1 (t1), i has slipped when
//   #{ j in N_i : |(r_i - r_j)(t1) - (r_i - r_j)(t0)| > threshold } >= min_neighbors,
// and p_s(j) = slipped / |B|. Then t1 becomes the next t0. A period whose bulk is
// empty, or whose end is not the next cycle's phase 0, is not counted.
class SlipObserver {
 public:
  explicit SlipObserver(const SlipParams& params, std::size_t expected_periods = 0);

  void sample(const Snapshot& s, int phase, std::int64_t cycle);
  // slip/p_s, slip/slipped, slip/bulk_disks of the periods completed since the last call.
  void take_rows(std::vector<ObservableSample>& out);

  std::int64_t periods() const noexcept { return static_cast<std::int64_t>(series_.size()); }
  double p_s() const noexcept;         // mean over periods
  double p_s_stderr() const noexcept;  // sample standard deviation / sqrt(periods); 0 below 2 periods
  double mean_bulk() const noexcept;   // mean |B| over the counted periods
  // Summed over the counted periods: slipped bulk disks and bulk disks (the pooled
  // p_s = slips_total / disk_periods).
  std::int64_t slips_total() const noexcept { return slips_total_; }
  std::int64_t disk_periods() const noexcept { return disk_periods_; }
  const std::vector<double>& series() const noexcept { return series_; }
  // Of the last completed period: the bulk at its start, and which disks (by id) slipped.
  std::int64_t last_bulk() const noexcept { return last_bulk_; }
  const std::vector<std::uint8_t>& last_slipped() const noexcept { return slipped_; }
  // Free-surface height and bulk count of the reference (the last phase-0 sample).
  double reference_surface() const noexcept { return surface_; }
  std::size_t reference_bulk() const noexcept { return bulk_.size(); }
  // Checkpoint: every accumulator under keys prefix + "..." (src/observers/observer_state.cpp).
  void save_state(StateRecord& r, const std::string& prefix) const;
  void load_state(const StateRecord& r, const std::string& prefix);

 private:
  void take_reference(const Snapshot& s, std::int64_t cycle);

  SlipParams params_;
  NeighborSearch search_;
  std::vector<double> column_scratch_;
  bool have_reference_ = false;
  std::int64_t reference_cycle_ = 0;
  double surface_ = 0.0;
  std::vector<double> x0_, z0_;
  std::vector<std::int32_t> bulk_, start_, list_;  // bulk disks and their neighbours at t0
  std::vector<std::uint8_t> slipped_;
  std::vector<double> series_;
  double bulk_sum_ = 0.0;
  std::int64_t slips_total_ = 0, disk_periods_ = 0;
  std::int64_t last_bulk_ = 0, last_slipped_count_ = 0;
  bool pending_ = false;
  std::int64_t pending_step_ = 0;
  double pending_time_ = 0.0;
  std::string name_p_ = "slip/p_s", name_slipped_ = "slip/slipped", name_bulk_ = "slip/bulk_disks";
};

}  // namespace vibrodem
