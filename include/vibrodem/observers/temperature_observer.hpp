// TemperatureObserver: granular temperature T_g of the bed at every phase sample, time-averaged.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

// T_g = (1/N) sum_i (1/2) m_i |v_i - v_cm|^2 with the mass-weighted centre-of-mass
// velocity v_cm = sum_i m_i v_i / sum_i m_i (docs/model.md: (m/N) <sum_i 1/2 |v_i - v_cm|^2>,
// which it equals for equal masses); translational only. The time average runs over
// every phase sample. T_g* = <T_g> / (m g sigma) with m the mean disk mass and sigma
// the mean diameter; with gravity 0, g = 1 is used (reference_gravity() says which).
class TemperatureObserver {
 public:
  explicit TemperatureObserver(double gravity);

  void sample(const Snapshot& s, int phase, std::int64_t cycle);
  // temperature/T_g_star of the samples since the last call.
  void take_rows(std::vector<ObservableSample>& out);

  std::int64_t samples() const noexcept { return count_; }
  double reference_gravity() const noexcept { return g_; }
  double t_g() const noexcept { return count_ > 0 ? sum_ / static_cast<double>(count_) : 0.0; }
  double t_g_star() const noexcept { return t_g() / scale_; }
  // T / (m g sigma) of the last sample (0 before the first).
  double last_t_g_star() const noexcept { return pending_value_; }
  // T_g of one snapshot.
  static double instantaneous(const Snapshot& s) noexcept;
  // Checkpoint: every accumulator under keys prefix + "..." (src/observers/observer_state.cpp).
  void save_state(StateRecord& r, const std::string& prefix) const;
  void load_state(const StateRecord& r, const std::string& prefix);

 private:
  double g_ = 1.0, scale_ = 1.0;
  bool initialized_ = false;
  double sum_ = 0.0;
  std::int64_t count_ = 0;
  bool pending_ = false;
  std::int64_t pending_step_ = 0;
  double pending_time_ = 0.0, pending_value_ = 0.0;
  std::string name_ = "temperature/T_g_star";
};

}  // namespace vibrodem
