// PeriodSeries: the per-period rows of the run summary (include/vibrodem/observers/period_series.hpp).
#include "vibrodem/observers/period_series.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "vibrodem/io/checkpoint.hpp"

namespace vibrodem {

namespace {
constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

nlohmann::ordered_json value_or_null(double v) {
  return std::isnan(v) ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(v);
}
}  // namespace

void PeriodSeries::begin(std::int64_t cycle, double time) {
  if (cycle < 0) return;
  while (static_cast<std::int64_t>(size()) <= cycle) {
    time_.push_back(time);
    p_s_.push_back(kNone);
    s_c_.push_back(kNone);
    t_sum_.push_back(0.0);
    hex_sum_.push_back(0.0);
    t_count_.push_back(0);
    hex_count_.push_back(0);
  }
}

void PeriodSeries::set_p_s(std::int64_t cycle, double p_s) {
  if (has(cycle)) p_s_[static_cast<std::size_t>(cycle)] = p_s;
}

void PeriodSeries::set_s_c(std::int64_t cycle, double variance) {
  if (has(cycle)) s_c_[static_cast<std::size_t>(cycle)] = std::sqrt(variance);
}

void PeriodSeries::add_temperature(std::int64_t cycle, double t_g_star) {
  if (!has(cycle)) return;
  t_sum_[static_cast<std::size_t>(cycle)] += t_g_star;
  ++t_count_[static_cast<std::size_t>(cycle)];
}

void PeriodSeries::add_hexagonal(std::int64_t cycle, double fraction) {
  if (!has(cycle)) return;
  hex_sum_[static_cast<std::size_t>(cycle)] += fraction;
  ++hex_count_[static_cast<std::size_t>(cycle)];
}

void PeriodSeries::to_json(nlohmann::ordered_json& out) const {
  nlohmann::ordered_json period = nlohmann::ordered_json::array(), time = period, p_s = period,
                         s_c = period, t = period, hex = period;
  for (std::size_t j = 0; j < size(); ++j) {
    period.push_back(static_cast<std::int64_t>(j) + 1);
    time.push_back(time_[j]);
    p_s.push_back(value_or_null(p_s_[j]));
    s_c.push_back(value_or_null(s_c_[j]));
    t.push_back(t_count_[j] > 0 ? value_or_null(t_sum_[j] / static_cast<double>(t_count_[j])) : nlohmann::ordered_json(nullptr));
    hex.push_back(hex_count_[j] > 0 ? value_or_null(hex_sum_[j] / static_cast<double>(hex_count_[j]))
                                    : nlohmann::ordered_json(nullptr));
  }
  out = nlohmann::ordered_json::object();
  out["period"] = std::move(period);
  out["time"] = std::move(time);
  out["p_s"] = std::move(p_s);
  out["s_c"] = std::move(s_c);
  out["T_g_star"] = std::move(t);
  out["hexagonal_fraction"] = std::move(hex);
}

void PeriodSeries::save_state(StateRecord& r) const {
  r.put_reals("series.time", time_);
  r.put_reals("series.p_s", p_s_);
  r.put_reals("series.s_c", s_c_);
  r.put_reals("series.t_sum", t_sum_);
  r.put_reals("series.hex_sum", hex_sum_);
  r.put_ints("series.t_count", t_count_);
  r.put_ints("series.hex_count", hex_count_);
}

void PeriodSeries::load_state(const StateRecord& r) {
  PeriodSeries s;
  s.time_ = r.real_array("series.time");
  s.p_s_ = r.real_array("series.p_s");
  s.s_c_ = r.real_array("series.s_c");
  s.t_sum_ = r.real_array("series.t_sum");
  s.hex_sum_ = r.real_array("series.hex_sum");
  s.t_count_ = r.int_array("series.t_count");
  s.hex_count_ = r.int_array("series.hex_count");
  const std::size_t n = s.time_.size();
  if (s.p_s_.size() != n || s.s_c_.size() != n || s.t_sum_.size() != n || s.hex_sum_.size() != n ||
      s.t_count_.size() != n || s.hex_count_.size() != n)
    throw CheckpointError("observers: the per-period series arrays differ in length (" + std::to_string(n) +
                          " periods in series.time)");
  *this = std::move(s);
}

}  // namespace vibrodem
