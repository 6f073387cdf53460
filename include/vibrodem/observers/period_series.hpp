// PeriodSeries: one row per measured drive period (p_s, s_c, T_g*, hexagonal fraction) for the
// run summary's "series" (docs/observers.md, "Output").
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <vector>

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

// Row j belongs to measured cycle j (period k = j + 1), from its phase 0 to the next cycle's.
// ObserverSet fills it from what its observers computed at each sample, so it costs a few
// additions per sample and nothing per step. A value nobody measured stays NaN and is
// written as null.
class PeriodSeries {
 public:
  // The row of measured cycle `cycle`, starting at `time` (created, with the rows of any
  // cycle before it not yet seen, when new); cycles come in increasing order.
  void begin(std::int64_t cycle, double time);
  void set_p_s(std::int64_t cycle, double p_s);             // the slip period from that cycle's phase 0
  void set_s_c(std::int64_t cycle, double variance);        // s_j^2 at phase 0
  void add_temperature(std::int64_t cycle, double t_g_star);
  void add_hexagonal(std::int64_t cycle, double fraction);

  std::size_t size() const noexcept { return time_.size(); }
  // {"period": [...], "time": [...], "p_s", "s_c", "T_g_star", "hexagonal_fraction"}.
  void to_json(nlohmann::ordered_json& out) const;
  // Checkpoint under "series.*" (src/observers/observer_state.cpp).
  void save_state(StateRecord& r) const;
  void load_state(const StateRecord& r);

 private:
  bool has(std::int64_t cycle) const noexcept { return cycle >= 0 && cycle < static_cast<std::int64_t>(size()); }

  std::vector<double> time_, p_s_, s_c_, t_sum_, hex_sum_;
  std::vector<std::int64_t> t_count_, hex_count_;
};

}  // namespace vibrodem
