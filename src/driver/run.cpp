// Run driver: the time loop of a run or a resumed run, with frame output, observers, checkpoints,
// progress and the summary JSON.
#include "vibrodem/driver/run.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "frame_plan.hpp"
#include "stop_signals.hpp"
#include "vibrodem/driver/progress.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/io/h5md_writer.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/observers/observer_set.hpp"
#include "vibrodem/safety.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

using driver::FramePlan;
using driver::StopSignals;

// Particle-steps per second of `steps` steps of `particles` disks in `seconds` (0 without time).
double particle_rate(std::int64_t steps, std::size_t particles, double seconds) {
  return seconds > 0 ? steps * static_cast<double>(particles) / seconds : 0.0;
}

// Issue 13: a kinetic energy that overflowed is a numerical failure, not a result.
void check_finite_energy(const Simulation& sim) {
  const double e = sim.kinetic_energy();
  if (std::isfinite(e)) return;
  char msg[160];
  std::snprintf(msg, sizeof msg, "step %lld, t = %.6g: the kinetic energy is %g (not finite)",
                static_cast<long long>(sim.step_count()), sim.time(), e);
  throw SimulationError(msg);
}

// The scene's initial state; a random pour's settling reports on stderr (at most every 2 s,
// unless quiet) where it stands.
std::vector<DiskSpec> initial_disks(const Scene& scene, const RunOptions& options) {
  double last = wall_clock();
  const SettleCallback report = [&](const SettleProgress& p) {
    const double now = wall_clock();
    if (options.quiet || now - last < 2.0) return;
    last = now;
    std::fprintf(stderr,
                 "settling the pour: stage %d of 2, t = %.3g, largest speed %.3g (until < %.3g)\n",
                 p.stage + 1, p.time, p.max_speed, scene.particles.settle_speed);
  };
  return make_initial_disks(scene, options.threads, report);
}

// One segment of a run (from t = 0, or from a checkpoint): the engine, its outputs and the
// counters of the time loop.
class RunLoop {
 public:
  RunLoop(const Scene& scene, const RunOptions& options, const Checkpoint* from,
          const std::string& from_path);
  RunResult run();

 private:
  void check_output_paths() const;
  void plan_outputs();
  void open_output();
  void observe(bool snapshot_current);
  void save_checkpoint();
  void write_checkpoint_file();
  void step_loop(const StopSignals& signals);
  void stop_on_error(const SimulationError& e);
  void finish_output();
  void fill_result();
  nlohmann::ordered_json summary() const;

  const Scene& scene_;
  const RunOptions& options_;
  const Checkpoint* from_;  // nullptr: a run from t = 0
  const std::string& from_path_;
  RunResult result_;
  double t_setup_ = 0.0;
  std::unique_ptr<Simulation> sim_;
  const Derived* d_ = nullptr;
  std::int64_t total_ = 0;
  std::optional<FramePlan> frame_plan_;
  std::int64_t next_frame_ = 0, last_frame_step_ = 0;
  std::string checkpoint_path_;
  std::int64_t checkpoint_every_ = 0, next_checkpoint_ = 0;
  std::unique_ptr<H5mdWriter> writer_;
  Snapshot snap_;
  // The state after the last chunk of steps that passed every check: on a SimulationError
  // it becomes the file's final frame, marked by /observables/stopped_on_error.
  std::optional<EnergyGuard> guard_;
  Snapshot last_good_;
  std::optional<ObserverSet> observers_;
  std::optional<Progress> progress_;
  double setup_seconds_ = 0.0, t0_ = 0.0, wall_before_ = 0.0;
  std::int64_t segments_ = 1;
  std::int64_t start_step_ = 0;  // the speed figures count this segment's steps only
  // The step of the last checkpoint written (the state after every output due at that step).
  std::int64_t checkpoint_step_ = -1;
};

RunLoop::RunLoop(const Scene& scene, const RunOptions& options, const Checkpoint* from,
                 const std::string& from_path)
    : scene_(scene), options_(options), from_(from), from_path_(from_path) {
  result_.output =
      options.output.empty() ? (from ? from->run.output : scene.output.file) : options.output;
  checkpoint_path_ =
      !options.checkpoint.empty() ? options.checkpoint : (from ? from_path : scene.checkpoint.file);
  check_output_paths();
  t_setup_ = wall_clock();
  // On resume the disks come from the checkpoint (no initial state is built) and the
  // engine is built in the box of the checkpoint's time (the plate may be below its t = 0
  // height there); load_state then puts every saved bit back. Otherwise the initial state
  // is built first: a random pour settles here, with progress lines.
  sim_ =
      from ? std::make_unique<Simulation>(scene, disks_of(from->engine), options.threads,
                                          static_cast<double>(from->engine.step) * derive(scene).dt)
           : std::make_unique<Simulation>(scene, initial_disks(scene, options), options.threads);
  if (from) sim_->load_state(from->engine);
  start_step_ = sim_->step_count();
  plan_outputs();
  open_output();
  guard_.emplace(*sim_, scene.safety.max_energy_growth);
  sim_->fill_snapshot(last_good_);
  // Measurements at fixed drive phases; with all of them off the loop never stops for them.
  observers_.emplace(scene, d_->dt, total_);
  if (from) observers_->load_state(from->observers);
  progress_.emplace(total_, options.quiet);
  setup_seconds_ = wall_clock() - t_setup_;
  t0_ = wall_clock();
  wall_before_ = from ? from->run.wall_seconds : 0.0;
  segments_ = from ? from->run.segments + 1 : 1;
  checkpoint_step_ = from ? sim_->step_count() : -1;
}

// Issue 13: every output path is checked before anything runs (io/output_path.hpp).
void RunLoop::check_output_paths() const {
  io::check_output_path(result_.output, options_.output.empty() ? "output.file" : "--output");
  io::check_output_path(checkpoint_path_, !options_.checkpoint.empty() ? "--checkpoint"
                                          : from_                      ? "checkpoint"
                                                                       : "checkpoint.file");
  io::check_output_path(options_.summary, "--summary");
}

// The run's end, its frame steps and its checkpoint steps.
void RunLoop::plan_outputs() {
  d_ = &sim_->derived();
  total_ = options_.total_steps > 0 ? options_.total_steps
                                    : (from_ ? from_->run.total_steps : d_->total_steps);
  frame_plan_.emplace(scene_, *d_);
  next_frame_ = from_ ? from_->run.next_frame_step : frame_plan_->next_after(0);
  last_frame_step_ = from_ ? from_->run.last_frame_step : 0;
  checkpoint_every_ = scene_.checkpoint.every_periods > 0 && d_->period > 0
                          ? std::max<std::int64_t>(1, std::llround(scene_.checkpoint.every_periods *
                                                                   d_->steps_per_period))
                          : 0;
  next_checkpoint_ = checkpoint_every_ > 0
                         ? (sim_->step_count() / checkpoint_every_ + 1) * checkpoint_every_
                         : ObserverSet::kNever;
}

void RunLoop::open_output() {
  if (result_.output.empty()) return;
  std::error_code ec;
  if (from_ && result_.output == from_->run.output && std::filesystem::exists(result_.output, ec)) {
    // The same run's file: continue it, cut back to what the checkpoint had seen.
    std::vector<std::pair<std::string, std::int64_t>> rows;
    for (const auto& s : from_->run.observable_rows) rows.emplace_back(s.name, s.rows);
    writer_ =
        std::make_unique<H5mdWriter>(result_.output, H5mdWriter::Append{}, scene_,
                                     sim_->particles().size(), from_->run.frames_written, rows);
    result_.appended = true;
  } else {
    // A new file; on resume it starts with the state at the resume step.
    H5mdOptions h5opt;
    h5opt.compression_level = scene_.output.compression;
    writer_ = std::make_unique<H5mdWriter>(result_.output, scene_, sim_->particles().size(), h5opt);
    sim_->fill_snapshot(snap_);
    writer_->write_frame(snap_);
    last_frame_step_ = sim_->step_count();
  }
}

// Takes every sample due at the current step (several when phases round to one step).
void RunLoop::observe(bool snapshot_current) {
  ObserverSet& observers = *observers_;
  while (observers.next_sample_step() <= sim_->step_count()) {
    if (!snapshot_current) sim_->fill_snapshot(snap_);
    snapshot_current = true;
    if (observers.wall_forces())
      observers.sample_walls(sim_->take_wall_forces(), sim_->step_count(), sim_->time());
    observers.sample(snap_, observers.next_phase(), observers.next_cycle());
    if (writer_) writer_->write_observables(observers.take_rows());
  }
}

// A checkpoint of the state after every output due at the current step; a failure is a
// warning (the previous checkpoint is intact; the run goes on; an error at the end if the
// last one failed).
void RunLoop::save_checkpoint() {
  if (checkpoint_path_.empty()) return;
  const double t = wall_clock();
  try {
    write_checkpoint_file();
    checkpoint_step_ = sim_->step_count();
    ++result_.checkpoints;
    result_.checkpoint_error.clear();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: warning: checkpoint not written: %s\n", e.what());
    result_.checkpoint_error = e.what();
  }
  result_.checkpoint_seconds += wall_clock() - t;
}

void RunLoop::write_checkpoint_file() {
  Checkpoint c;
  c.scene_text = scene_.text;
  c.scene_source = scene_.source;
  for (const auto& [key, value] : scene_.overrides) c.overrides.push_back(key + "=" + value);
  sim_->save_state(c.engine);
  observers_->save_state(c.observers);
  c.run.total_steps = total_;
  c.run.next_frame_step = next_frame_;
  c.run.last_frame_step = last_frame_step_;
  c.run.output = result_.output;
  if (writer_) {
    writer_->flush();
    c.run.frames_written = writer_->frames_written();
    for (const auto& [name, rows] : writer_->observable_rows())
      c.run.observable_rows.push_back({name, rows});
  }
  c.run.wall_seconds = wall_before_ + (wall_clock() - t0_);
  c.run.segments = segments_;
  write_checkpoint(checkpoint_path_, c);
}

// Advances in chunks to the next frame, sample, checkpoint or the end, and writes what is due.
void RunLoop::step_loop(const StopSignals& signals) {
  Simulation& sim = *sim_;
  const bool observing = observers_->active();
  if (observing) observe(false);
  while (sim.step_count() < total_ && !signals.caught()) {
    std::int64_t target = std::min({total_, next_frame_, next_checkpoint_});
    if (observing) target = std::min(target, observers_->next_sample_step());
    while (sim.step_count() < target && !signals.caught()) {
      const std::int64_t chunk = std::min<std::int64_t>(target - sim.step_count(), 4096);
      sim.advance(chunk);
      guard_->check(sim);
      check_finite_energy(sim);  // issue 13: infinite kinetic energy is a numerical failure
      sim.fill_snapshot(last_good_);
      progress_->update(sim.step_count());
    }
    bool snapshot_current = false;
    if (sim.step_count() == next_frame_) {
      if (writer_) {
        sim.fill_snapshot(snap_);
        writer_->write_frame(snap_);
        last_frame_step_ = snap_.step;
        snapshot_current = true;
      }
      next_frame_ = frame_plan_->next_after(sim.step_count());
    }
    if (observing) observe(snapshot_current);
    if (sim.step_count() == next_checkpoint_) {
      save_checkpoint();
      next_checkpoint_ += checkpoint_every_;
    }
  }
  // At the end or on a signal; before the closing frame, so that a longer resumed run
  // continues exactly like one that was longer from the start.
  if (checkpoint_step_ != sim.step_count()) save_checkpoint();
  if (writer_ && sim.step_count() == total_ && last_frame_step_ != total_) {
    sim.fill_snapshot(snap_);
    writer_->write_frame(snap_);
    last_frame_step_ = total_;
  }
}

void RunLoop::stop_on_error(const SimulationError& e) {
  result_.error = e.what();
  if (!writer_) return;
  try {
    if (last_good_.step > last_frame_step_) writer_->write_frame(last_good_);
    writer_->write_observable("stopped_on_error", last_good_.step, last_good_.time, 1.0);
    writer_->flush();
  } catch (const std::runtime_error& w) {
    result_.write_error = w.what();
  }
}

// Profile and summary scalars into the file; a write error is recorded, not thrown.
void RunLoop::finish_output() {
  try {
    if (writer_ && observers_->active()) {
      writer_->write_observables(observers_->finish_rows());
      writer_->flush();
    }
  } catch (const std::runtime_error& e) {
    result_.write_error = e.what();
  }
}

void RunLoop::fill_result() {
  const Simulation& sim = *sim_;
  result_.steps = sim.step_count();
  result_.segment_steps = result_.steps - start_step_;
  result_.total_wall_seconds = wall_before_ + result_.wall_seconds;
  result_.simulated_time = sim.time();
  result_.threads = sim.threads();
  result_.automatic_threads = sim.thread_choice().adaptive();
  result_.steps_on_one_thread = sim.thread_choice().steps_on_one();
  result_.thread_switches = sim.thread_choice().switches();
  result_.particles = sim.particles().size();
  result_.particle_steps_per_second =
      particle_rate(result_.segment_steps, result_.particles, result_.wall_seconds);
  result_.kinetic_energy = sim.kinetic_energy();
  if (writer_) result_.frames = writer_->frames_written();
  result_.neighbor_rebuilds = sim.rebuilds();
  result_.bytes = sim.bytes();
}

nlohmann::ordered_json RunLoop::summary() const {
  const RunResult& r = result_;
  nlohmann::ordered_json j;
  j["scene"] = scene_.source;
  j["steps"] = r.steps;                  // the run's step count, all segments together
  j["segment_steps"] = r.segment_steps;  // this segment's (the speed figures count these)
  j["simulated_time"] = r.simulated_time;
  j["dt"] = d_->dt;
  j["wall_seconds"] = r.wall_seconds;
  j["setup_seconds"] = setup_seconds_;
  j["threads"] = r.threads;
  j["automatic_threads"] = r.automatic_threads;
  j["steps_on_one_thread"] = r.steps_on_one_thread;
  j["thread_switches"] = r.thread_switches;
  j["particles"] = r.particles;
  j["particle_steps_per_second"] = r.particle_steps_per_second;
  j["ns_per_particle_step"] =
      r.particle_steps_per_second > 0 ? 1e9 / r.particle_steps_per_second : 0.0;
  j["kinetic_energy"] = r.kinetic_energy;
  j["kinetic_energy_per_particle"] =
      r.particles ? r.kinetic_energy / static_cast<double>(r.particles) : 0.0;
  j["neighbor_rebuilds"] = r.neighbor_rebuilds;
  j["memory_bytes"] = r.bytes;
  j["frames"] = r.frames;
  j["output"] = r.output;
  j["gamma"] = d_->gamma;
  j["k_m"] = d_->k_m;
  // Issue 13: a run that did not reach its end (0 steps, a write error) is never "completed".
  j["completed"] =
      r.error.empty() && r.signal == 0 && r.write_error.empty() && total_ > 0 && r.steps == total_;
  if (!r.write_error.empty()) j["write_error"] = r.write_error;
  if (!r.checkpoint_error.empty()) j["checkpoint_error"] = r.checkpoint_error;
  if (!r.error.empty()) j["error"] = r.error;
  if (r.signal != 0)
    j["interrupted"] = r.signal == SIGINT ? "SIGINT" : r.signal == SIGTERM ? "SIGTERM" : "signal";
  if (!checkpoint_path_.empty()) {
    j["checkpoint"] = checkpoint_path_;
    j["checkpoints_written"] = r.checkpoints;
    j["checkpoint_seconds"] = r.checkpoint_seconds;
  }
  if (from_) {
    j["resumed_from"] = from_path_;
    j["resumed_at_step"] = from_->engine.step;
    j["output_appended"] = r.appended;
  }
  j["segments"] = segments_;
  // All segments together (the lost work between a segment's last checkpoint and its stop
  // is not counted: the checkpoint's wall time is the one carried on).
  j["total_wall_seconds"] = r.total_wall_seconds;
  const double total_rate = particle_rate(r.steps, r.particles, r.total_wall_seconds);
  j["total_particle_steps_per_second"] = total_rate;
  j["total_ns_per_particle_step"] = total_rate > 0 ? 1e9 / total_rate : 0.0;
  observers_->summary(j);
  return j;
}

RunResult RunLoop::run() {
  const StopSignals signals(options_.handle_signals);
  try {
    step_loop(signals);
  } catch (const SimulationError& e) {
    stop_on_error(e);
  } catch (const std::runtime_error& e) {
    // Issue 13: a frame or series that cannot be written (disk full, I/O error) stops the run;
    // the file keeps what it held at its last flush, the checkpoint its last complete state.
    result_.write_error = e.what();
  }
  if (!result_.write_error.empty()) {
    result_.frames = writer_ ? writer_->frames_written() : 0;
    writer_.reset();  // closes what it can, writes nothing more
  }
  result_.signal = signals.caught();
  result_.checkpoint = checkpoint_path_;
  result_.wall_seconds = wall_clock() - t0_;
  progress_->finish(sim_->step_count());
  finish_output();
  fill_result();
  result_.summary_json = summary().dump(2);
  if (!options_.summary.empty())
    io::write_text_atomically(options_.summary, result_.summary_json + "\n");
  return result_;
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  return RunLoop(scene, options, nullptr, "").run();
}

RunResult resume_run(const std::string& checkpoint_path, const RunOptions& options) {
  const Checkpoint ck = read_checkpoint(checkpoint_path);
  Scene scene;
  try {
    scene = parse_scene(ck.scene_text, ck.scene_source, ck.overrides);
  } catch (const SceneError& e) {
    throw CheckpointError(checkpoint_path +
                          ": the scene stored in the checkpoint no longer parses: " + e.what());
  }
  return RunLoop(scene, options, &ck, checkpoint_path).run();
}

}  // namespace vibrodem
