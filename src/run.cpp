// Run driver: time loop with frame output, progress reporting and the summary JSON.
#include "vibrodem/run.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "vibrodem/io/h5md_writer.hpp"
#include "vibrodem/observers/observer_set.hpp"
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
  if (d.period > 0 && scene.output.frames_per_period > 0)
    return std::max<std::int64_t>(
        1, std::llround(d.steps_per_period / scene.output.frames_per_period));
  return std::max<std::int64_t>(1, d.total_steps / 10);
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  RunResult result;
  result.output = options.output.empty() ? scene.output.file : options.output;
  const double t_setup = wall_clock();
  Simulation sim(scene, options.threads);
  const Derived& d = sim.derived();
  const std::int64_t total = d.total_steps;
  const std::int64_t every = frame_interval(scene, d);

  std::unique_ptr<H5mdWriter> writer;
  Snapshot snap;
  if (!result.output.empty()) {
    writer = std::make_unique<H5mdWriter>(result.output, scene, sim.particles().size());
    sim.fill_snapshot(snap);
    writer->write_frame(snap);
  }
  // Measurements at fixed drive phases; with all of them off the loop never stops for them.
  ObserverSet observers(scene, d.dt, total);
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
  try {
    if (observing) observe(false);
    while (sim.step_count() < total) {
      const std::int64_t next_frame = (sim.step_count() / every + 1) * every;
      std::int64_t target = std::min(total, next_frame);
      if (observing) target = std::min(target, observers.next_sample_step());
      while (sim.step_count() < target) {
        const std::int64_t chunk = std::min<std::int64_t>(target - sim.step_count(), 4096);
        sim.advance(chunk);
        progress.update(sim.step_count());
      }
      bool snapshot_current = false;
      if (writer && (sim.step_count() % every == 0 || sim.step_count() == total)) {
        sim.fill_snapshot(snap);
        writer->write_frame(snap);
        snapshot_current = true;
      }
      if (observing) observe(snapshot_current);
    }
  } catch (const SimulationError& e) {
    result.error = e.what();
  }
  result.wall_seconds = wall_clock() - t0;
  progress.finish(sim.step_count());
  if (writer) observers.finish(writer.get());  // profile and summary scalars into the file

  result.steps = sim.step_count();
  result.simulated_time = sim.time();
  result.threads = sim.threads();
  result.particles = sim.particles().size();
  result.particle_steps_per_second =
      result.wall_seconds > 0 ? result.steps * static_cast<double>(result.particles) / result.wall_seconds
                              : 0.0;
  result.kinetic_energy = sim.kinetic_energy();
  result.frames = writer ? writer->frames_written() : 0;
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
  j["completed"] = result.error.empty();
  if (!result.error.empty()) j["error"] = result.error;
  observers.summary(j);
  result.summary_json = j.dump(2);
  if (!options.summary.empty()) {
    std::ofstream out(options.summary);
    out << result.summary_json << "\n";
    if (!out) throw std::runtime_error(options.summary + ": cannot write the summary");
  }
  return result;
}

}  // namespace vibrodem
