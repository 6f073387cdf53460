// WallForceObserver: rows and summary of the wall forces
// (include/vibrodem/observers/wall_force_observer.hpp).
#include "vibrodem/observers/wall_force_observer.hpp"

#include "vibrodem/io/checkpoint.hpp"

namespace vibrodem {

std::array<double, 2> WallForceObserver::components(Wall w, double fx, double fz) noexcept {
  switch (w) {
    case kLeft:
      return {fx, fz};
    case kRight:
      return {-fx, fz};
    case kBottom:
      return {fz, fx};
    case kLid:
      break;
  }
  return {-fz, fx};
}

void WallForceObserver::sample(const WallForceSums::Row& sum, std::int64_t steps, std::int64_t step,
                               double time) {
  if (steps <= 0) return;
  const double n = static_cast<double>(steps);
  for (int w = 0; w < 4; ++w) {
    const auto k = static_cast<std::size_t>(2 * w);
    const auto c = components(static_cast<Wall>(w), sum[k] / n, sum[k + 1] / n);
    last_[static_cast<std::size_t>(w)] = c;
    pending_.push_back({std::string("walls/") + kNames[w] + "/force", step, time, {c[0], c[1]}});
  }
  if (samples_ > 0) {
    for (std::size_t k = 0; k < sum.size(); ++k) measured_[k] += sum[k];
    measured_steps_ += steps;
  }
  ++samples_;
}

void WallForceObserver::take_rows(std::vector<ObservableVectorSample>& out) {
  for (auto& row : pending_) out.push_back(std::move(row));
  pending_.clear();
}

std::array<double, 2> WallForceObserver::mean(Wall w) const noexcept {
  if (measured_steps_ == 0) return {0.0, 0.0};
  const double n = static_cast<double>(measured_steps_);
  const auto k = static_cast<std::size_t>(2 * w);
  return components(w, measured_[k] / n, measured_[k + 1] / n);
}

void WallForceObserver::save_state(StateRecord& r, const std::string& p) const {
  r.put_reals(p + "measured", std::vector<double>(measured_.begin(), measured_.end()));
  r.put_int(p + "measured_steps", measured_steps_);
  r.put_int(p + "samples", samples_);
  std::vector<double> last;
  for (const auto& c : last_) last.insert(last.end(), c.begin(), c.end());
  r.put_reals(p + "last", last);
}

void WallForceObserver::load_state(const StateRecord& r, const std::string& p) {
  const auto& measured = r.real_array(p + "measured");
  const auto& last = r.real_array(p + "last");
  if (measured.size() != measured_.size() || last.size() != 8)
    throw CheckpointError("wall-force observer: saved arrays of the wrong length");
  for (std::size_t k = 0; k < measured_.size(); ++k) measured_[k] = measured[k];
  for (std::size_t w = 0; w < 4; ++w) last_[w] = {last[2 * w], last[2 * w + 1]};
  measured_steps_ = r.integer(p + "measured_steps");
  samples_ = r.integer(p + "samples");
  pending_.clear();
}

}  // namespace vibrodem
