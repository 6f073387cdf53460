// ObserverSet: the measurements a scene switches on, sampled by the run driver at fixed drive phases.
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <optional>

#include "vibrodem/observers/local_order.hpp"
#include "vibrodem/observers/observable_rows.hpp"
#include "vibrodem/observers/period_series.hpp"
#include "vibrodem/observers/phase_schedule.hpp"
#include "vibrodem/observers/slip_observer.hpp"
#include "vibrodem/observers/temperature_observer.hpp"
#include "vibrodem/observers/tracer_observer.hpp"
#include "vibrodem/observers/wall_force_observer.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem {

struct StateRecord;  // io/checkpoint.hpp

// Use from a time loop:
//   ObserverSet obs(scene, dt, total_steps);
//   while (obs.active() && obs.next_sample_step() <= step) {   // after every advance
//     sim.fill_snapshot(snap);
//     obs.sample(snap, obs.next_phase(), obs.next_cycle());
//     writer.write_observables(obs.take_rows());           // or drop them
//   }
//   ... writer.write_observables(obs.finish_rows()); obs.summary(json);
// With every measurement off, active() is false and next_sample_step() is the
// largest int64: the loop never stops for the observers.
class ObserverSet {
 public:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

  // total_steps (when > 0) sizes the per-period buffers up front.
  ObserverSet(const Scene& scene, double dt, std::int64_t total_steps = 0);

  // Some measurement is on and the drive has a period to sample.
  bool active() const noexcept { return active_; }
  // True when a measurement is on but the drive has no period (drive.omega = 0).
  bool unschedulable() const noexcept { return requested_ && !schedule_.valid(); }
  std::int64_t next_sample_step() const noexcept;
  int next_phase() const noexcept { return next_phase_; }
  std::int64_t next_cycle() const noexcept { return next_cycle_; }
  const PhaseSchedule& schedule() const noexcept { return schedule_; }

  // Feeds every enabled observer; afterwards the schedule points at the sample
  // after (phase, cycle). Snapshots must come in schedule order.
  void sample(const Snapshot& s, int phase, std::int64_t cycle);
  // measure.wall_forces: at a sample, before sample(), the wall-force sums of the steps since
  // the previous one (Simulation::take_wall_forces) at (step, time).
  bool wall_forces() const noexcept { return walls_.has_value(); }
  void sample_walls(const WallForceTake& t, std::int64_t step, double time);
  // The series values of the samples taken since the last call (H5mdWriter::write_observables
  // stores them); a caller without an output need not call it.
  ObservableRows take_rows();
  // At the end of the run: what take_rows() still holds, the bouncing profile s(k) and the
  // summary scalars (nothing when !active()).
  ObservableRows finish_rows();
  // j["observables"] = { s_c, s_b, convecting, bouncing, T_g_star, p_s, p_s_stderr,
  // slip_periods, slips_total, disk_periods, hexagonal_fraction, ... }; values of
  // measurements that are off or have no sample yet are null. And j["series"], one entry
  // per measured period (PeriodSeries; empty arrays when nothing is measured).
  void summary(nlohmann::ordered_json& j) const;
  const PeriodSeries& series() const noexcept { return series_; }

  std::int64_t samples() const noexcept { return samples_; }
  const TracerObserver* tracers() const noexcept { return tracers_ ? &*tracers_ : nullptr; }
  const TemperatureObserver* temperature() const noexcept { return temperature_ ? &*temperature_ : nullptr; }
  const SlipObserver* slip() const noexcept { return slip_ ? &*slip_ : nullptr; }
  const OrderObserver* order() const noexcept { return order_ ? &*order_ : nullptr; }
  const WallForceObserver* walls() const noexcept { return walls_ ? &*walls_ : nullptr; }

  // Checkpoint: the schedule position and every enabled observer's accumulators
  // (src/observers/observer_state.cpp). load_state needs a set built from the same scene.
  void save_state(StateRecord& r) const;
  void load_state(const StateRecord& r);

 private:
  PhaseSchedule schedule_;
  bool requested_ = false, active_ = false;
  int next_phase_ = 0;
  std::int64_t next_cycle_ = 0;
  std::int64_t samples_ = 0, last_step_ = 0;
  double last_time_ = 0.0;
  std::optional<TracerObserver> tracers_;
  std::optional<TemperatureObserver> temperature_;
  std::optional<SlipObserver> slip_;
  std::optional<OrderObserver> order_;
  std::optional<WallForceObserver> walls_;
  PeriodSeries series_;
};

}  // namespace vibrodem
