// TracerObserver: tracer-height variance and per-phase lift of the bed (include/vibrodem/observers/tracer_observer.hpp).
#include "vibrodem/observers/tracer_observer.hpp"

#include <algorithm>
#include <cmath>

#include "vibrodem/observers/neighbor_search.hpp"
#include "vibrodem/particles.hpp"

namespace vibrodem {

TracerObserver::TracerObserver(int phases_per_period)
    : phases_(std::max(1, phases_per_period)),
      cycle_height_(static_cast<std::size_t>(phases_), 0.0),
      height_sum_(static_cast<std::size_t>(phases_), 0.0),
      seen_(static_cast<std::size_t>(phases_), 0) {}

void TracerObserver::sample(const Snapshot& s, int phase, std::int64_t cycle) {
  if (!initialized_) {
    initialized_ = true;
    sigma_ = mean_diameter(s);
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.flags[i] & kTracer) tracers_.push_back(static_cast<std::int32_t>(i));
  }
  if (tracers_.empty() || phase < 0 || phase >= phases_) return;
  const double nt = static_cast<double>(tracers_.size());
  double mean = 0.0;
  for (std::int32_t i : tracers_) mean += s.z[static_cast<std::size_t>(i)];
  mean /= nt;
  pending_step_ = s.step;
  pending_time_ = s.time;

  if (phase == 0) {
    double var = 0.0;
    for (std::int32_t i : tracers_) {
      const double d = s.z[static_cast<std::size_t>(i)] - mean;
      var += d * d;
    }
    var /= nt;
    variance_sum_ += var;
    ++variance_count_;
    pending_variance_ = true;
    pending_variance_value_ = var;
  }

  // A cycle counts for s(k) once each of its N_k phases has been seen.
  if (cycle != current_cycle_) {
    current_cycle_ = cycle;
    std::fill(seen_.begin(), seen_.end(), std::uint8_t{0});
    seen_count_ = 0;
  }
  const double lift = mean - s.z_bottom;
  const auto k = static_cast<std::size_t>(phase);
  cycle_height_[k] = lift;
  if (!seen_[k]) {
    seen_[k] = 1;
    if (++seen_count_ == phases_) {
      for (std::size_t q = 0; q < height_sum_.size(); ++q) height_sum_[q] += cycle_height_[q];
      ++complete_cycles_;
    }
  }
  pending_height_ = true;
  pending_height_value_ = lift;
}

void TracerObserver::take_rows(std::vector<ObservableSample>& out) {
  if (pending_variance_) out.push_back({name_variance_, pending_step_, pending_time_, pending_variance_value_});
  if (pending_height_) out.push_back({name_height_, pending_step_, pending_time_, pending_height_value_});
  pending_variance_ = pending_height_ = false;
}

double TracerObserver::s_c() const noexcept {
  return variance_count_ > 0 ? std::sqrt(variance_sum_ / static_cast<double>(variance_count_)) : 0.0;
}

double TracerObserver::s_b() const noexcept {
  if (complete_cycles_ == 0) return 0.0;
  const double c = static_cast<double>(complete_cycles_);
  double mean = 0.0;
  for (double h : height_sum_) mean += h / c;
  mean /= phases_;
  double var = 0.0;
  for (double h : height_sum_) {
    const double d = h / c - mean;
    var += d * d;
  }
  return std::sqrt(var / phases_);
}

std::vector<double> TracerObserver::profile() const {
  std::vector<double> out;
  if (complete_cycles_ == 0) return out;
  for (double h : height_sum_) out.push_back(h / static_cast<double>(complete_cycles_));
  return out;
}

}  // namespace vibrodem
