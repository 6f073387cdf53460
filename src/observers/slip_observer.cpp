// SlipObserver: per-period slips of bulk disks against their neighbours (include/vibrodem/observers/slip_observer.hpp).
#include "vibrodem/observers/slip_observer.hpp"

#include <algorithm>
#include <cmath>


namespace vibrodem {

SlipObserver::SlipObserver(const SlipParams& params, std::size_t expected_periods) : params_(params) {
  series_.reserve(expected_periods);
}

void SlipObserver::take_reference(const Snapshot& s, std::int64_t cycle) {
  const std::size_t n = s.size();
  surface_ = free_surface_height(s, mean_diameter(s), column_scratch_);
  const double cut = surface_ - params_.surface_depth;
  search_.build(s, params_.cutoff);
  x0_.assign(s.x.begin(), s.x.end());
  z0_.assign(s.z.begin(), s.z.end());
  bulk_.clear();
  list_.clear();
  start_.assign(1, 0);
  const auto& st = search_.start();
  const auto& nb = search_.list();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(s.z[i] < cut)) continue;
    bulk_.push_back(static_cast<std::int32_t>(i));
    list_.insert(list_.end(), nb.begin() + st[i], nb.begin() + st[i + 1]);
    start_.push_back(static_cast<std::int32_t>(list_.size()));
  }
  have_reference_ = true;
  reference_cycle_ = cycle;
}

void SlipObserver::sample(const Snapshot& s, int phase, std::int64_t cycle) {
  if (phase != 0) return;
  const std::size_t n = s.size();
  if (have_reference_ && cycle == reference_cycle_ + 1 && n == x0_.size() && !bulk_.empty()) {
    slipped_.assign(n, 0);
    const double t2 = params_.threshold * params_.threshold;
    std::int64_t slipped = 0;
    for (std::size_t b = 0; b < bulk_.size(); ++b) {
      const auto i = static_cast<std::size_t>(bulk_[b]);
      int moved = 0;
      for (std::int32_t e = start_[b]; e < start_[b + 1]; ++e) {
        const auto j = static_cast<std::size_t>(list_[static_cast<std::size_t>(e)]);
        const double dx = (s.x[i] - s.x[j]) - (x0_[i] - x0_[j]);
        const double dz = (s.z[i] - s.z[j]) - (z0_[i] - z0_[j]);
        if (dx * dx + dz * dz > t2) ++moved;
      }
      if (moved >= params_.min_neighbors) {
        slipped_[i] = 1;
        ++slipped;
      }
    }
    last_bulk_ = static_cast<std::int64_t>(bulk_.size());
    last_slipped_count_ = slipped;
    series_.push_back(static_cast<double>(slipped) / static_cast<double>(bulk_.size()));
    bulk_sum_ += static_cast<double>(bulk_.size());
    slips_total_ += slipped;
    disk_periods_ += static_cast<std::int64_t>(bulk_.size());
    pending_ = true;
    pending_step_ = s.step;
    pending_time_ = s.time;
  }
  take_reference(s, cycle);
}

void SlipObserver::take_rows(std::vector<ObservableSample>& out) {
  if (pending_) {
    out.push_back({name_p_, pending_step_, pending_time_, series_.back()});
    out.push_back({name_slipped_, pending_step_, pending_time_, static_cast<double>(last_slipped_count_)});
    out.push_back({name_bulk_, pending_step_, pending_time_, static_cast<double>(last_bulk_)});
  }
  pending_ = false;
}

double SlipObserver::p_s() const noexcept {
  if (series_.empty()) return 0.0;
  double sum = 0.0;
  for (double p : series_) sum += p;
  return sum / static_cast<double>(series_.size());
}

double SlipObserver::p_s_stderr() const noexcept {
  const std::size_t m = series_.size();
  if (m < 2) return 0.0;
  const double mean = p_s();
  double var = 0.0;
  for (double p : series_) var += (p - mean) * (p - mean);
  var /= static_cast<double>(m - 1);
  return std::sqrt(var / static_cast<double>(m));
}

double SlipObserver::mean_bulk() const noexcept {
  return series_.empty() ? 0.0 : bulk_sum_ / static_cast<double>(series_.size());
}

}  // namespace vibrodem
