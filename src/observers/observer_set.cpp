// ObserverSet: schedule, dispatch and summary of the enabled measurements (include/vibrodem/observers/observer_set.hpp).
#include "vibrodem/observers/observer_set.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace vibrodem {

ObserverSet::ObserverSet(const Scene& scene, double dt, std::int64_t total_steps) {
  const Scene::Measure& m = scene.measure;
  requested_ = m.tracers || m.temperature || m.slip || m.order || m.wall_forces;
  schedule_ = PhaseSchedule(scene.drive.omega, scene.drive.phase, dt, m.phases_per_period,
                            m.transient_periods);
  active_ = requested_ && schedule_.valid();
  if (!active_) return;
  std::size_t periods = 0;
  if (total_steps > 0) {
    const double per = schedule_.period() / dt;
    periods = static_cast<std::size_t>(std::max(0.0, std::ceil(static_cast<double>(total_steps) / per))) + 1;
  }
  if (m.tracers) tracers_.emplace(m.phases_per_period);
  if (m.temperature) temperature_.emplace(scene.gravity);
  if (m.slip) {
    SlipParams p;
    p.surface_depth = m.surface_depth;
    p.threshold = m.slip_threshold;
    p.min_neighbors = m.slip_min_neighbors;
    p.cutoff = m.neighbor_cutoff;
    slip_.emplace(p, periods);
  }
  if (m.order) order_.emplace(m.neighbor_cutoff, m.hex_threshold, m.square_threshold);
  if (m.wall_forces) walls_.emplace();
}

void ObserverSet::sample_walls(const WallForceTake& t, std::int64_t step, double time) {
  if (walls_) walls_->sample(t.sum, t.steps, step, time);
}

std::int64_t ObserverSet::next_sample_step() const noexcept {
  return active_ ? schedule_.step_of(next_cycle_, next_phase_) : kNever;
}

void ObserverSet::sample(const Snapshot& s, int phase, std::int64_t cycle) {
  // The per-period series reads what each observer has just computed (a few additions per
  // sample): whether it took a value is told by its counter moving.
  series_.begin(cycle, schedule_.time_of(cycle, 0));
  if (tracers_) {
    const std::int64_t before = tracers_->variance_cycles();
    tracers_->sample(s, phase, cycle);
    if (tracers_->variance_cycles() > before) series_.set_s_c(cycle, tracers_->last_variance());
  }
  if (temperature_) {
    const std::int64_t before = temperature_->samples();
    temperature_->sample(s, phase, cycle);
    if (temperature_->samples() > before) series_.add_temperature(cycle, temperature_->last_t_g_star());
  }
  if (slip_) {
    // A slip period closes at phase 0 of the cycle after the one it started in.
    const std::int64_t before = slip_->periods();
    slip_->sample(s, phase, cycle);
    if (slip_->periods() > before) series_.set_p_s(cycle - 1, slip_->series().back());
  }
  if (order_) {
    const std::int64_t before = order_->samples();
    order_->sample(s, phase, cycle);
    if (order_->samples() > before) series_.add_hexagonal(cycle, order_->last().hexagonal_fraction);
  }
  ++samples_;
  last_step_ = s.step;
  last_time_ = s.time;
  next_phase_ = phase + 1;
  next_cycle_ = cycle;
  if (next_phase_ >= schedule_.phases()) {
    next_phase_ = 0;
    ++next_cycle_;
  }
}

ObservableRows ObserverSet::take_rows() {
  ObservableRows rows;
  if (tracers_) tracers_->take_rows(rows.samples);
  if (temperature_) temperature_->take_rows(rows.samples);
  if (slip_) slip_->take_rows(rows.samples);
  if (order_) order_->take_rows(rows.samples);
  if (walls_) walls_->take_rows(rows.vectors);
  return rows;
}

ObservableRows ObserverSet::finish_rows() {
  if (!active_) return {};
  ObservableRows rows = take_rows();
  const auto put = [&rows](const char* name, double value) { rows.summary.push_back({name, value}); };
  if (tracers_) {
    if (tracers_->has_bouncing())
      rows.vectors.push_back({"tracers/profile", last_step_, last_time_, tracers_->profile()});
    if (tracers_->has_convection()) {
      put("s_c", tracers_->s_c());
      put("convecting", tracers_->convecting() ? 1.0 : 0.0);
    }
    if (tracers_->has_bouncing()) {
      put("s_b", tracers_->s_b());
      put("bouncing", tracers_->bouncing() ? 1.0 : 0.0);
    }
  }
  if (temperature_ && temperature_->samples() > 0) {
    put("T_g", temperature_->t_g());
    put("T_g_star", temperature_->t_g_star());
  }
  if (slip_ && slip_->periods() > 0) {
    put("p_s", slip_->p_s());
    put("p_s_stderr", slip_->p_s_stderr());
    put("slip_periods", static_cast<double>(slip_->periods()));
    put("slips_total", static_cast<double>(slip_->slips_total()));
    put("disk_periods", static_cast<double>(slip_->disk_periods()));
    put("bulk_disks", slip_->mean_bulk());
  }
  if (order_ && order_->samples() > 0) {
    put("hexagonal_fraction", order_->hexagonal_fraction());
    put("square_fraction", order_->square_fraction());
    put("disordered_fraction", order_->disordered_fraction());
  }
  if (walls_ && walls_->measured_steps() > 0) {
    for (int w = 0; w < 4; ++w) {
      const auto mean = walls_->mean(static_cast<Wall>(w));
      const std::string name = std::string("wall_force_") + WallForceObserver::kNames[w];
      rows.summary.push_back({name + "_normal", mean[0]});
      rows.summary.push_back({name + "_tangential", mean[1]});
    }
  }
  return rows;
}

void ObserverSet::summary(nlohmann::ordered_json& j) const {
  nlohmann::ordered_json o;
  const nlohmann::ordered_json null;
  const auto value = [&](bool have, auto v) { return have ? nlohmann::ordered_json(v) : null; };
  const bool tr = tracers_ && tracers_->has_convection();
  const bool bo = tracers_ && tracers_->has_bouncing();
  o["s_c"] = value(tr, tr ? tracers_->s_c() : 0.0);
  o["s_b"] = value(bo, bo ? tracers_->s_b() : 0.0);
  o["convecting"] = value(tr, tr && tracers_->convecting());
  o["bouncing"] = value(bo, bo && tracers_->bouncing());
  const bool te = temperature_ && temperature_->samples() > 0;
  o["T_g_star"] = value(te, te ? temperature_->t_g_star() : 0.0);
  const bool sl = slip_ && slip_->periods() > 0;
  o["p_s"] = value(sl, sl ? slip_->p_s() : 0.0);
  o["p_s_stderr"] = value(sl && slip_->periods() > 1, sl ? slip_->p_s_stderr() : 0.0);
  o["slip_periods"] = value(bool(slip_), slip_ ? slip_->periods() : 0);
  o["slips_total"] = value(bool(slip_), slip_ ? slip_->slips_total() : 0);
  o["disk_periods"] = value(bool(slip_), slip_ ? slip_->disk_periods() : 0);
  const bool ord = order_ && order_->samples() > 0;
  o["hexagonal_fraction"] = value(ord, ord ? order_->hexagonal_fraction() : 0.0);
  // The mean [f_normal, f_tangential] of each wall over the steps after the first sample.
  const bool wa = walls_ && walls_->measured_steps() > 0;
  if (wa) {
    nlohmann::ordered_json walls;
    for (int w = 0; w < 4; ++w) {
      const auto mean = walls_->mean(static_cast<Wall>(w));
      walls[WallForceObserver::kNames[w]] = {mean[0], mean[1]};
    }
    o["wall_forces"] = std::move(walls);
  } else {
    o["wall_forces"] = null;
  }
  // Extras, present only for the measurements that are on.
  if (tracers_) {
    o["tracer_count"] = tracers_->tracer_count();
    o["cycles"] = tracers_->variance_cycles();
    o["complete_cycles"] = tracers_->complete_cycles();
    o["sigma"] = tracers_->sigma();
    o["s_b_profile"] = bo ? nlohmann::ordered_json(tracers_->profile()) : null;
  }
  if (temperature_) {
    o["T_g"] = value(te, te ? temperature_->t_g() : 0.0);
    o["temperature_samples"] = temperature_->samples();
    o["temperature_gravity"] = temperature_->reference_gravity();
  }
  if (slip_) {
    o["bulk_disks"] = value(sl, sl ? slip_->mean_bulk() : 0.0);
    o["p_s_series"] = slip_->series();
  }
  if (order_) {
    o["square_fraction"] = value(ord, ord ? order_->square_fraction() : 0.0);
    o["disordered_fraction"] = value(ord, ord ? order_->disordered_fraction() : 0.0);
    o["order_samples"] = order_->samples();
  }
  if (walls_) {
    o["wall_force_samples"] = walls_->samples();
    o["wall_force_steps"] = walls_->measured_steps();
  }
  if (requested_) {
    o["phases_per_period"] = schedule_.phases();
    o["samples"] = samples_;
    if (schedule_.valid()) o["first_sample_time"] = schedule_.time_of(0, 0);
  }
  if (unschedulable()) o["error"] = "measure needs drive.omega > 0: no drive period to sample";
  j["observables"] = std::move(o);
  nlohmann::ordered_json series;
  series_.to_json(series);
  j["series"] = std::move(series);
}

}  // namespace vibrodem
