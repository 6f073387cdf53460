// Checkpoint state of the observers: every accumulator, so a resumed run measures exactly what an uninterrupted one does.
#include <cstdint>
#include <string>

#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/observers/observer_set.hpp"

namespace vibrodem {

namespace {

template <class T>
std::vector<T> ints_of(const StateRecord& r, const std::string& key) {
  std::vector<T> v;
  r.int_array(key, v);
  return v;
}

}  // namespace

void TracerObserver::save_state(StateRecord& r, const std::string& p) const {
  r.put_int(p + "phases", phases_);
  r.put_int(p + "initialized", initialized_);
  r.put(p + "sigma", sigma_);
  r.put_ints(p + "tracers", tracers_);
  r.put(p + "variance_sum", variance_sum_);
  r.put_int(p + "variance_count", variance_count_);
  r.put_reals(p + "cycle_height", cycle_height_);
  r.put_reals(p + "height_sum", height_sum_);
  r.put_ints(p + "seen", seen_);
  r.put_int(p + "seen_count", seen_count_);
  r.put_int(p + "current_cycle", current_cycle_);
  r.put_int(p + "complete_cycles", complete_cycles_);
  r.put_int(p + "pending_variance", pending_variance_);
  r.put_int(p + "pending_height", pending_height_);
  r.put_int(p + "pending_step", pending_step_);
  r.put(p + "pending_time", pending_time_);
  r.put(p + "pending_variance_value", pending_variance_value_);
  r.put(p + "pending_height_value", pending_height_value_);
}

void TracerObserver::load_state(const StateRecord& r, const std::string& p) {
  if (r.integer(p + "phases") != phases_)
    throw CheckpointError("tracer observer: saved with " + std::to_string(r.integer(p + "phases")) +
                          " phases per period, the scene has " + std::to_string(phases_));
  const auto cycle_height = r.real_array(p + "cycle_height");
  const auto height_sum = r.real_array(p + "height_sum");
  const auto seen = ints_of<std::uint8_t>(r, p + "seen");
  const auto n = static_cast<std::size_t>(phases_);
  if (cycle_height.size() != n || height_sum.size() != n || seen.size() != n)
    throw CheckpointError("tracer observer: per-phase arrays do not have " + std::to_string(n) + " entries");
  initialized_ = r.flag(p + "initialized");
  sigma_ = r.real(p + "sigma");
  tracers_ = ints_of<std::int32_t>(r, p + "tracers");
  variance_sum_ = r.real(p + "variance_sum");
  variance_count_ = r.integer(p + "variance_count");
  cycle_height_ = cycle_height;
  height_sum_ = height_sum;
  seen_ = seen;
  seen_count_ = static_cast<int>(r.integer(p + "seen_count"));
  current_cycle_ = r.integer(p + "current_cycle");
  complete_cycles_ = r.integer(p + "complete_cycles");
  pending_variance_ = r.flag(p + "pending_variance");
  pending_height_ = r.flag(p + "pending_height");
  pending_step_ = r.integer(p + "pending_step");
  pending_time_ = r.real(p + "pending_time");
  pending_variance_value_ = r.real(p + "pending_variance_value");
  pending_height_value_ = r.real(p + "pending_height_value");
}

void TemperatureObserver::save_state(StateRecord& r, const std::string& p) const {
  r.put(p + "scale", scale_);
  r.put_int(p + "initialized", initialized_);
  r.put(p + "sum", sum_);
  r.put_int(p + "count", count_);
  r.put_int(p + "pending", pending_);
  r.put_int(p + "pending_step", pending_step_);
  r.put(p + "pending_time", pending_time_);
  r.put(p + "pending_value", pending_value_);
}

void TemperatureObserver::load_state(const StateRecord& r, const std::string& p) {
  scale_ = r.real(p + "scale");
  initialized_ = r.flag(p + "initialized");
  sum_ = r.real(p + "sum");
  count_ = r.integer(p + "count");
  pending_ = r.flag(p + "pending");
  pending_step_ = r.integer(p + "pending_step");
  pending_time_ = r.real(p + "pending_time");
  pending_value_ = r.real(p + "pending_value");
}

void SlipObserver::save_state(StateRecord& r, const std::string& p) const {
  r.put_int(p + "have_reference", have_reference_);
  r.put_int(p + "reference_cycle", reference_cycle_);
  r.put(p + "surface", surface_);
  r.put_reals(p + "x0", x0_);
  r.put_reals(p + "z0", z0_);
  r.put_ints(p + "bulk", bulk_);
  r.put_ints(p + "start", start_);
  r.put_ints(p + "list", list_);
  r.put_ints(p + "slipped", slipped_);
  r.put_reals(p + "series", series_);
  r.put(p + "bulk_sum", bulk_sum_);
  r.put_int(p + "slips_total", slips_total_);
  r.put_int(p + "disk_periods", disk_periods_);
  r.put_int(p + "last_bulk", last_bulk_);
  r.put_int(p + "last_slipped_count", last_slipped_count_);
  r.put_int(p + "pending", pending_);
  r.put_int(p + "pending_step", pending_step_);
  r.put(p + "pending_time", pending_time_);
}

void SlipObserver::load_state(const StateRecord& r, const std::string& p) {
  auto bulk = ints_of<std::int32_t>(r, p + "bulk");
  auto start = ints_of<std::int32_t>(r, p + "start");
  auto list = ints_of<std::int32_t>(r, p + "list");
  auto x0 = r.real_array(p + "x0");
  auto z0 = r.real_array(p + "z0");
  // The rows must index what they claim to (a corrupt record must not read out of bounds).
  bool ok = x0.size() == z0.size() && (start.empty() ? bulk.empty() : start.size() == bulk.size() + 1);
  for (std::size_t b = 0; ok && b + 1 < start.size(); ++b)
    ok = start[b] >= 0 && start[b] <= start[b + 1] && static_cast<std::size_t>(start[b + 1]) <= list.size();
  for (std::int32_t i : bulk) ok = ok && i >= 0 && static_cast<std::size_t>(i) < x0.size();
  for (std::int32_t j : list) ok = ok && j >= 0 && static_cast<std::size_t>(j) < x0.size();
  if (!ok) throw CheckpointError("slip observer: inconsistent reference (bulk, neighbour rows, positions)");
  have_reference_ = r.flag(p + "have_reference");
  reference_cycle_ = r.integer(p + "reference_cycle");
  surface_ = r.real(p + "surface");
  x0_ = std::move(x0);
  z0_ = std::move(z0);
  bulk_ = std::move(bulk);
  start_ = std::move(start);
  list_ = std::move(list);
  slipped_ = ints_of<std::uint8_t>(r, p + "slipped");
  const auto& series = r.real_array(p + "series");
  series_.assign(series.begin(), series.end());
  bulk_sum_ = r.real(p + "bulk_sum");
  slips_total_ = r.integer(p + "slips_total");
  disk_periods_ = r.integer(p + "disk_periods");
  if (slips_total_ < 0 || disk_periods_ < slips_total_)
    throw CheckpointError("slip observer: slips_total outside 0 .. disk_periods");
  last_bulk_ = r.integer(p + "last_bulk");
  last_slipped_count_ = r.integer(p + "last_slipped_count");
  pending_ = r.flag(p + "pending");
  pending_step_ = r.integer(p + "pending_step");
  pending_time_ = r.real(p + "pending_time");
  if (pending_ && series_.empty()) throw CheckpointError("slip observer: pending sample without a series");
}

void OrderObserver::save_state(StateRecord& r, const std::string& p) const {
  r.put_reals(p + "psi6", order_.psi6);
  r.put_reals(p + "psi4", order_.psi4);
  r.put_ints(p + "neighbors", order_.neighbors);
  std::vector<std::int64_t> cls(order_.order_class.size());
  for (std::size_t i = 0; i < cls.size(); ++i) cls[i] = static_cast<std::int64_t>(order_.order_class[i]);
  r.put_ints(p + "class", cls);
  r.put(p + "last_hexagonal", order_.hexagonal_fraction);
  r.put(p + "last_square", order_.square_fraction);
  r.put(p + "last_disordered", order_.disordered_fraction);
  r.put(p + "hex_sum", hex_sum_);
  r.put(p + "square_sum", square_sum_);
  r.put(p + "disordered_sum", disordered_sum_);
  r.put_int(p + "count", count_);
  r.put_int(p + "pending", pending_);
  r.put_int(p + "pending_step", pending_step_);
  r.put(p + "pending_time", pending_time_);
}

void OrderObserver::load_state(const StateRecord& r, const std::string& p) {
  order_.psi6 = r.real_array(p + "psi6");
  order_.psi4 = r.real_array(p + "psi4");
  order_.neighbors = ints_of<std::int32_t>(r, p + "neighbors");
  const auto cls = r.int_array(p + "class");
  order_.order_class.resize(cls.size());
  for (std::size_t i = 0; i < cls.size(); ++i) order_.order_class[i] = static_cast<OrderClass>(cls[i]);
  order_.hexagonal_fraction = r.real(p + "last_hexagonal");
  order_.square_fraction = r.real(p + "last_square");
  order_.disordered_fraction = r.real(p + "last_disordered");
  hex_sum_ = r.real(p + "hex_sum");
  square_sum_ = r.real(p + "square_sum");
  disordered_sum_ = r.real(p + "disordered_sum");
  count_ = r.integer(p + "count");
  pending_ = r.flag(p + "pending");
  pending_step_ = r.integer(p + "pending_step");
  pending_time_ = r.real(p + "pending_time");
}

void ObserverSet::save_state(StateRecord& r) const {
  r.put_int("set.active", active_);
  r.put_int("set.next_phase", next_phase_);
  r.put_int("set.next_cycle", next_cycle_);
  r.put_int("set.samples", samples_);
  r.put_int("set.last_step", last_step_);
  r.put(("set.last_time"), last_time_);
  r.put_int("set.observers", (tracers_ ? 1 : 0) | (temperature_ ? 2 : 0) | (slip_ ? 4 : 0) |
                                 (order_ ? 8 : 0) | (walls_ ? 16 : 0));
  if (tracers_) tracers_->save_state(r, "tracers.");
  if (temperature_) temperature_->save_state(r, "temperature.");
  if (slip_) slip_->save_state(r, "slip.");
  if (order_) order_->save_state(r, "order.");
  if (walls_) walls_->save_state(r, "walls.");
  series_.save_state(r);
}

void ObserverSet::load_state(const StateRecord& r) {
  const std::int64_t mine = (tracers_ ? 1 : 0) | (temperature_ ? 2 : 0) | (slip_ ? 4 : 0) |
                            (order_ ? 8 : 0) | (walls_ ? 16 : 0);
  if (r.integer("set.active") != (active_ ? 1 : 0) || r.integer("set.observers") != mine)
    throw CheckpointError("observers: the checkpoint's measurements differ from the scene's");
  next_phase_ = static_cast<int>(r.integer("set.next_phase"));
  next_cycle_ = r.integer("set.next_cycle");
  samples_ = r.integer("set.samples");
  last_step_ = r.integer("set.last_step");
  last_time_ = r.real("set.last_time");
  if (next_phase_ < 0 || next_phase_ >= schedule_.phases() || next_cycle_ < 0)
    throw CheckpointError("observers: schedule position out of range");
  if (tracers_) tracers_->load_state(r, "tracers.");
  if (temperature_) temperature_->load_state(r, "temperature.");
  if (slip_) slip_->load_state(r, "slip.");
  if (order_) order_->load_state(r, "order.");
  if (walls_) walls_->load_state(r, "walls.");
  series_.load_state(r);
}

}  // namespace vibrodem
