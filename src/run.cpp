// Run driver: time loop with frame output, progress reporting and the summary JSON.
#include "vibrodem/run.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/io/h5md_writer.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/observers/observer_set.hpp"
#include "vibrodem/safety.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {

double wall_clock() noexcept {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

Progress::Progress(std::int64_t total, bool quiet)
    : total_(std::max<std::int64_t>(total, 1)), quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {
  start_ = last_ = wall_clock();
}

void Progress::update(std::int64_t done) {
  if (quiet_) return;
  const double now = wall_clock();
  const double fraction = static_cast<double>(done) / static_cast<double>(total_);
  const double elapsed = now - start_;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
  if (tty_) {
    if (now - last_ < 0.25) return;
    last_ = now;
    const int width = 30, filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %.3g steps/s  ETA %.0f s ", filled,
                 "##############################", width - filled, "", 100.0 * fraction, rate, eta);
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (decile == last_decile_ || now - last_ < 10.0) return;
    last_decile_ = decile;
    last_ = now;
    std::fprintf(stderr, "vibrodem: %5.1f%% (%lld of %lld steps, %.3g steps/s, ETA %.0f s)\n",
                 100.0 * fraction, static_cast<long long>(done), static_cast<long long>(total_),
                 rate, eta);
  }
}

void Progress::finish(std::int64_t done) {
  if (quiet_) return;
  if (tty_) std::fprintf(stderr, "\r%*s\r", 80, "");
  std::fprintf(stderr, "vibrodem: %lld steps in %.2f s\n", static_cast<long long>(done),
               wall_clock() - start_);
}

namespace {

std::int64_t frame_interval(const Scene& scene, const Derived& d) {
  if (scene.output.every > 0) return scene.output.every;
  if (d.period > 0 && scene.output.every_periods > 0)
    return std::max<std::int64_t>(1, std::llround(scene.output.every_periods * d.steps_per_period));
  if (d.period > 0 && scene.output.frames_per_period > 0)
    return std::max<std::int64_t>(
        1, std::llround(d.steps_per_period / scene.output.frames_per_period));
  return std::max<std::int64_t>(1, d.total_steps / 10);
}

// ---- Long runs: frame plan, signals, checkpoints (docs/long_runs.md) ----

// Steps at which frames are written: every `every` steps, or with output.phases at those
// drive phases (the observers' phase grid, from t = 0) of every stride-th period.
class FramePlan {
 public:
  FramePlan(const Scene& scene, const Derived& d) : every_(frame_interval(scene, d)) {
    if (scene.output.phases.empty()) return;
    phases_ = scene.output.phases;
    std::sort(phases_.begin(), phases_.end());
    phases_.erase(std::unique(phases_.begin(), phases_.end()), phases_.end());
    schedule_ = PhaseSchedule(scene.drive.omega, scene.drive.phase, d.dt,
                              scene.measure.phases_per_period, 0.0);
    stride_ = std::max<std::int64_t>(1, std::llround(scene.output.every_periods));
    steps_per_period_ = std::max(1.0, d.steps_per_period);
  }
  // The first frame step after `step`.
  std::int64_t next_after(std::int64_t step) const {
    if (phases_.empty()) return (step / every_ + 1) * every_;
    const double from = static_cast<double>(step - schedule_.step_of(0, 0)) / steps_per_period_;
    std::int64_t cycle = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(from)) - 1);
    cycle -= cycle % stride_;
    for (;; cycle += stride_)
      for (int k : phases_)
        if (schedule_.step_of(cycle, k) > step) return schedule_.step_of(cycle, k);
  }

 private:
  std::int64_t every_ = 1, stride_ = 1;
  std::vector<int> phases_;
  PhaseSchedule schedule_;
  double steps_per_period_ = 1.0;
};

volatile std::sig_atomic_t g_stop_signal = 0;
// The first signal asks the loop to stop between chunks; a second one (the loop is stuck,
// or the user insists) gets the default action at once.
extern "C" void on_stop_signal(int sig) {
  if (g_stop_signal != 0) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
  g_stop_signal = sig;
}

// SIGINT and SIGTERM set a flag for the time loop while in scope; the old handlers return after.
class StopSignals {
 public:
  explicit StopSignals(bool install) : installed_(install) {
    g_stop_signal = 0;
    if (!installed_) return;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    if (!installed_) return;
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  int caught() const noexcept { return static_cast<int>(g_stop_signal); }

 private:
  bool installed_;
  struct sigaction old_int_ {}, old_term_ {};
};

RunResult run_impl(const Scene& scene, const RunOptions& options, const Checkpoint* from,
                   const std::string& from_path);

// Issue 13: a kinetic energy that overflowed is a numerical failure, not a result.
void check_finite_energy(const Simulation& sim) {
  const double e = sim.kinetic_energy();
  if (std::isfinite(e)) return;
  char msg[160];
  std::snprintf(msg, sizeof msg, "step %lld, t = %.6g: the kinetic energy is %g (not finite)",
                static_cast<long long>(sim.step_count()), sim.time(), e);
  throw SimulationError(msg);
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  return run_impl(scene, options, nullptr, "");
}

RunResult resume_run(const std::string& checkpoint_path, const RunOptions& options) {
  const Checkpoint ck = read_checkpoint(checkpoint_path);
  Scene scene;
  try {
    scene = parse_scene(ck.scene_text, ck.scene_source, ck.overrides);
  } catch (const SceneError& e) {
    throw CheckpointError(checkpoint_path + ": the scene stored in the checkpoint no longer parses: " +
                          e.what());
  }
  return run_impl(scene, options, &ck, checkpoint_path);
}

namespace {

RunResult run_impl(const Scene& scene, const RunOptions& options, const Checkpoint* from,
                   const std::string& from_path) {
  RunResult result;
  result.output = options.output.empty() ? (from ? from->run.output : scene.output.file) : options.output;
  // Issue 13: every output path is checked before anything runs (io/output_path.hpp).
  io::check_output_path(result.output, options.output.empty() ? "output.file" : "--output");
  io::check_output_path(!options.checkpoint.empty() ? options.checkpoint : (from ? from_path : scene.checkpoint.file),
                        !options.checkpoint.empty() ? "--checkpoint" : from ? "checkpoint" : "checkpoint.file");
  io::check_output_path(options.summary, "--summary");
  const double t_setup = wall_clock();
  // On resume the disks come from the checkpoint (no initial state is built) and
  // load_state then overwrites every bit of the engine.
  std::unique_ptr<Simulation> sim_owner =
      from ? std::make_unique<Simulation>(scene, disks_of(from->engine), options.threads)
           : std::make_unique<Simulation>(scene, options.threads);
  Simulation& sim = *sim_owner;
  if (from) sim.load_state(from->engine);
  const Derived& d = sim.derived();
  const std::int64_t total =
      options.total_steps > 0 ? options.total_steps : (from ? from->run.total_steps : d.total_steps);
  const FramePlan frame_plan(scene, d);
  std::int64_t next_frame = from ? from->run.next_frame_step : frame_plan.next_after(0);
  std::int64_t last_frame_step = from ? from->run.last_frame_step : 0;
  const std::string checkpoint_path =
      !options.checkpoint.empty() ? options.checkpoint : (from ? from_path : scene.checkpoint.file);
  const std::int64_t checkpoint_every =
      scene.checkpoint.every_periods > 0 && d.period > 0
          ? std::max<std::int64_t>(1, std::llround(scene.checkpoint.every_periods * d.steps_per_period))
          : 0;
  std::int64_t next_checkpoint =
      checkpoint_every > 0 ? (sim.step_count() / checkpoint_every + 1) * checkpoint_every
                           : ObserverSet::kNever;

  std::unique_ptr<H5mdWriter> writer;
  Snapshot snap;
  if (!result.output.empty()) {
    std::error_code ec;
    if (from && result.output == from->run.output && std::filesystem::exists(result.output, ec)) {
      // The same run's file: continue it, cut back to what the checkpoint had seen.
      writer = std::make_unique<H5mdWriter>(result.output, H5mdWriter::Append{}, scene,
                                            sim.particles().size(), from->run.frames_written,
                                            [&] {
                                              std::vector<std::pair<std::string, std::int64_t>> rows;
                                              for (const auto& s : from->run.observable_rows)
                                                rows.emplace_back(s.name, s.rows);
                                              return rows;
                                            }());
      result.appended = true;
    } else {
      // A new file; on resume it starts with the state at the resume step.
      H5mdOptions h5opt;
      h5opt.compression_level = scene.output.compression;
      writer = std::make_unique<H5mdWriter>(result.output, scene, sim.particles().size(), h5opt);
      sim.fill_snapshot(snap);
      writer->write_frame(snap);
      last_frame_step = sim.step_count();
    }
  }
  // The state after the last chunk of steps that passed every check: on a SimulationError
  // it becomes the file's final frame, marked by /observables/stopped_on_error.
  const EnergyGuard guard(sim, scene.safety.max_energy_growth);
  Snapshot last_good;
  sim.fill_snapshot(last_good);
  // Measurements at fixed drive phases; with all of them off the loop never stops for them.
  ObserverSet observers(scene, d.dt, total);
  if (from) observers.load_state(from->observers);
  const bool observing = observers.active();
  // Takes every sample due at the current step (several when phases round to one step).
  const auto observe = [&](bool snapshot_current) {
    while (observers.next_sample_step() <= sim.step_count()) {
      if (!snapshot_current) sim.fill_snapshot(snap);
      snapshot_current = true;
      observers.sample(snap, observers.next_phase(), observers.next_cycle());
      observers.write_series(writer.get());
    }
  };
  Progress progress(total, options.quiet);
  const double setup_seconds = wall_clock() - t_setup;
  const double t0 = wall_clock();
  const double wall_before = from ? from->run.wall_seconds : 0.0;
  const std::int64_t segments = from ? from->run.segments + 1 : 1;
  // A checkpoint of the state after every output due at the current step.
  std::int64_t checkpoint_step = from ? sim.step_count() : -1;
  const auto save_checkpoint = [&] {
    if (checkpoint_path.empty()) return;
    const double t = wall_clock();
    try {
      Checkpoint c;
      c.scene_text = scene.text;
      c.scene_source = scene.source;
      for (const auto& [key, value] : scene.overrides) c.overrides.push_back(key + "=" + value);
      sim.save_state(c.engine);
      observers.save_state(c.observers);
      c.run.total_steps = total;
      c.run.next_frame_step = next_frame;
      c.run.last_frame_step = last_frame_step;
      c.run.output = result.output;
      if (writer) {
        writer->flush();
        c.run.frames_written = writer->frames_written();
        for (const auto& [name, rows] : writer->observable_rows()) c.run.observable_rows.push_back({name, rows});
      }
      c.run.wall_seconds = wall_before + (wall_clock() - t0);
      c.run.segments = segments;
      write_checkpoint(checkpoint_path, c);
      checkpoint_step = sim.step_count();
      ++result.checkpoints;
      result.checkpoint_error.clear();
    } catch (const std::exception& e) {
      // The previous checkpoint is intact; the run goes on (an error at the end if the last one failed).
      std::fprintf(stderr, "vibrodem: warning: checkpoint not written: %s\n", e.what());
      result.checkpoint_error = e.what();
    }
    result.checkpoint_seconds += wall_clock() - t;
  };
  const StopSignals signals(options.handle_signals);
  try {
    if (observing) observe(false);
    while (sim.step_count() < total && !signals.caught()) {
      std::int64_t target = std::min({total, next_frame, next_checkpoint});
      if (observing) target = std::min(target, observers.next_sample_step());
      while (sim.step_count() < target && !signals.caught()) {
        const std::int64_t chunk = std::min<std::int64_t>(target - sim.step_count(), 4096);
        sim.advance(chunk);
        guard.check(sim);
        check_finite_energy(sim);  // issue 13: infinite kinetic energy is a numerical failure
        sim.fill_snapshot(last_good);
        progress.update(sim.step_count());
      }
      bool snapshot_current = false;
      if (sim.step_count() == next_frame) {
        if (writer) {
          sim.fill_snapshot(snap);
          writer->write_frame(snap);
          last_frame_step = snap.step;
          snapshot_current = true;
        }
        next_frame = frame_plan.next_after(sim.step_count());
      }
      if (observing) observe(snapshot_current);
      if (sim.step_count() == next_checkpoint) {
        save_checkpoint();
        next_checkpoint += checkpoint_every;
      }
    }
    // At the end or on a signal; before the closing frame, so that a longer resumed run
    // continues exactly like one that was longer from the start.
    if (checkpoint_step != sim.step_count()) save_checkpoint();
    if (writer && sim.step_count() == total && last_frame_step != total) {
      sim.fill_snapshot(snap);
      writer->write_frame(snap);
      last_frame_step = total;
    }
  } catch (const SimulationError& e) {
    result.error = e.what();
    try {
      if (writer) {
        if (last_good.step > last_frame_step) writer->write_frame(last_good);
        writer->write_observable("stopped_on_error", last_good.step, last_good.time, 1.0);
        writer->flush();
      }
    } catch (const std::runtime_error& w) {
      result.write_error = w.what();
    }
  } catch (const std::runtime_error& e) {
    // Issue 13: a frame or series that cannot be written (disk full, I/O error) stops the run;
    // the file keeps what it held at its last flush, the checkpoint its last complete state.
    result.write_error = e.what();
  }
  if (!result.write_error.empty()) {
    result.frames = writer ? writer->frames_written() : 0;
    writer.reset();  // closes what it can, writes nothing more
  }
  result.signal = signals.caught();
  result.checkpoint = checkpoint_path;
  result.wall_seconds = wall_clock() - t0;
  progress.finish(sim.step_count());
  try {
    if (writer) observers.finish(writer.get());  // profile and summary scalars into the file
  } catch (const std::runtime_error& e) {
    result.write_error = e.what();
  }

  result.steps = sim.step_count();
  result.simulated_time = sim.time();
  result.threads = sim.threads();
  result.particles = sim.particles().size();
  result.particle_steps_per_second =
      result.wall_seconds > 0 ? result.steps * static_cast<double>(result.particles) / result.wall_seconds
                              : 0.0;
  result.kinetic_energy = sim.kinetic_energy();
  if (writer) result.frames = writer->frames_written();
  result.neighbor_rebuilds = sim.rebuilds();
  result.bytes = sim.bytes();

  nlohmann::ordered_json j;
  j["scene"] = scene.source;
  j["steps"] = result.steps;
  j["simulated_time"] = result.simulated_time;
  j["dt"] = d.dt;
  j["wall_seconds"] = result.wall_seconds;
  j["setup_seconds"] = setup_seconds;
  j["threads"] = result.threads;
  j["particles"] = result.particles;
  j["particle_steps_per_second"] = result.particle_steps_per_second;
  j["ns_per_particle_step"] =
      result.particle_steps_per_second > 0 ? 1e9 / result.particle_steps_per_second : 0.0;
  j["kinetic_energy"] = result.kinetic_energy;
  j["kinetic_energy_per_particle"] =
      result.particles ? result.kinetic_energy / static_cast<double>(result.particles) : 0.0;
  j["neighbor_rebuilds"] = result.neighbor_rebuilds;
  j["memory_bytes"] = result.bytes;
  j["frames"] = result.frames;
  j["output"] = result.output;
  j["gamma"] = d.gamma;
  j["k_m"] = d.k_m;
  // Issue 13: a run that did not reach its end (0 steps, a write error) is never "completed".
  j["completed"] = result.error.empty() && result.signal == 0 && result.write_error.empty() &&
                   total > 0 && result.steps == total;
  if (!result.write_error.empty()) j["write_error"] = result.write_error;
  if (!result.checkpoint_error.empty()) j["checkpoint_error"] = result.checkpoint_error;
  if (!result.error.empty()) j["error"] = result.error;
  if (result.signal != 0)
    j["interrupted"] = result.signal == SIGINT ? "SIGINT" : result.signal == SIGTERM ? "SIGTERM" : "signal";
  if (!checkpoint_path.empty()) {
    j["checkpoint"] = checkpoint_path;
    j["checkpoints_written"] = result.checkpoints;
    j["checkpoint_seconds"] = result.checkpoint_seconds;
  }
  if (from) {
    j["resumed_from"] = from_path;
    j["resumed_at_step"] = from->engine.step;
    j["output_appended"] = result.appended;
  }
  j["segments"] = segments;
  j["total_wall_seconds"] = wall_before + result.wall_seconds;
  observers.summary(j);
  result.summary_json = j.dump(2);
  if (!options.summary.empty()) io::write_text_atomically(options.summary, result.summary_json + "\n");
  return result;
}

}  // namespace

}  // namespace vibrodem
