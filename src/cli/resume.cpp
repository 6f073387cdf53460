// `vibrodem resume CHECKPOINT` (continue a run bitwise) and `vibrodem features` (what this build can do).
#include <cmath>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "long_run_commands.hpp"
#include "write_error_exit.hpp"
#include "vibrodem/io/checkpoint.hpp"
#include "vibrodem/io/output_path.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem::cli {

int report_run(const RunResult& r, const RunOptions& options) {
  if (!options.quiet) {
    // The speed is this segment's: its own steps over its own wall time.
    std::fprintf(stderr, "vibrodem: %zu disks, %lld steps (to step %lld, t = %.4g), %d thread%s, %.3g s, %.1f ns per particle-step\n",
                 r.particles, static_cast<long long>(r.segment_steps), static_cast<long long>(r.steps),
                 r.simulated_time, r.threads,
                 r.threads == 1 ? "" : "s", r.wall_seconds,
                 r.particle_steps_per_second > 0 ? 1e9 / r.particle_steps_per_second : 0.0);
    if (r.automatic_threads && r.segment_steps > 0)
      std::fprintf(
          stderr,
          "vibrodem: thread count automatic: %.0f %% of the steps on 1 thread, the rest on %d "
          "(%lld switch%s)\n",
          100.0 * static_cast<double>(r.steps_on_one_thread) / static_cast<double>(r.segment_steps),
          r.threads, static_cast<long long>(r.thread_switches), r.thread_switches == 1 ? "" : "es");
    if (!r.output.empty())
      std::fprintf(stderr, "vibrodem: %lld frames %s %s\n", static_cast<long long>(r.frames),
                   r.appended ? "in (continued)" : "written to", r.output.c_str());
    if (!options.summary.empty())
      std::fprintf(stderr, "vibrodem: summary written to %s\n", options.summary.c_str());
    if (r.checkpoints > 0)
      std::fprintf(stderr, "vibrodem: %lld checkpoint%s written to %s (%.3g s)\n",
                   static_cast<long long>(r.checkpoints), r.checkpoints == 1 ? "" : "s",
                   r.checkpoint.c_str(), r.checkpoint_seconds);
  }
  if (!r.error.empty()) {
    std::fprintf(stderr, "vibrodem: error: the run went numerically wrong and was stopped: %s\n",
                 r.error.c_str());
    return 3;
  }
  // Issue 13: an output that could not be written is one clear error (exit 1), not a success.
  if (!r.write_error.empty() || !r.checkpoint_error.empty()) {
    if (!r.write_error.empty())
      std::fprintf(stderr, "vibrodem: error: the run stopped at step %lld: %s\n", static_cast<long long>(r.steps),
                   r.write_error.c_str());
    if (!r.checkpoint_error.empty())
      std::fprintf(stderr, "vibrodem: error: the last checkpoint was not written: %s\n", r.checkpoint_error.c_str());
    if (r.checkpoints > 0)
      std::fprintf(stderr, "vibrodem: the trajectory keeps its frames up to the last complete one; checkpoint %s "
                   "holds the last one written (continue with: vibrodem resume %s)\n", r.checkpoint.c_str(),
                   r.checkpoint.c_str());
    else
      std::fprintf(stderr, "vibrodem: the trajectory keeps its frames up to the last complete one; no checkpoint "
                   "was written\n");
    exit_after_write_error(1);
  }
  if (r.signal != 0) {
    const char* name = r.signal == SIGINT ? "SIGINT" : r.signal == SIGTERM ? "SIGTERM" : "a signal";
    if (r.checkpoint.empty() || r.checkpoints == 0)
      std::fprintf(stderr, "vibrodem: stopped by %s at step %lld; no checkpoint (set checkpoint.file to be able to resume)\n",
                   name, static_cast<long long>(r.steps));
    else
      std::fprintf(stderr, "vibrodem: stopped by %s at step %lld; checkpoint %s; continue with: vibrodem resume %s\n",
                   name, static_cast<long long>(r.steps), r.checkpoint.c_str(), r.checkpoint.c_str());
    return 128 + r.signal;
  }
  return 0;
}

LongRunCommands::LongRunCommands(CLI::App& app) {
  resume_ = app.add_subcommand("resume", "Continue a run from its checkpoint, bitwise as if it never stopped");
  resume_->add_option("checkpoint", checkpoint_, "Checkpoint file (checkpoint.file of the run)")->required();
  auto* duration = resume_->add_option("--duration", duration_, "Run up to this total simulated time [t0]")
                       ->check(CLI::PositiveNumber);
  resume_->add_option("--periods", periods_, "Run up to this many drive periods in total")
      ->check(CLI::PositiveNumber)
      ->excludes(duration);
  resume_->add_option("--output", options_.output,
                      "H5MD file (default: continue the run's own file; another name starts a new file)");
  resume_->add_option("--summary", options_.summary, "Write a JSON summary of the run here");
  resume_->add_option("--threads", options_.threads, "OpenMP threads (need not match the first run's)")
      ->check(CLI::Range(1, 256));
  resume_->add_option("--checkpoint", options_.checkpoint,
                      "Write further checkpoints here (default: replace the one resumed from)");
  resume_->add_flag("--quiet", options_.quiet, "No progress on stderr");

  features_ = app.add_subcommand("features", "Print what this build supports as JSON (mpi, checkpoint version)");

  // `mpirun -np K vibrodem sweep ...` spreads the points over the ranks (src/cli/mpi_sweep.cpp).
  sweep_ = app.get_subcommand_ptr("sweep").get();
  if (sweep_)
    sweep_->add_flag("--mpi", mpi_flag_,
                     "Spread the points over MPI ranks (implied when started by mpirun with -np > 1)");
}

bool LongRunCommands::selected() const {
  return resume_->parsed() || features_->parsed() ||
         (sweep_ && sweep_->parsed() && !sweep_->get_option("--dry-run")->as<bool>() &&
          (mpi_flag_ || mpi_launched()));
}

int LongRunCommands::run() const {
  if (resume_->parsed()) return run_resume();
  if (features_->parsed()) return run_features();
  const auto text = [&](const char* name) {
    const CLI::Option* o = sweep_->get_option(name);
    return o->count() ? o->as<std::string>() : std::string();
  };
  const CLI::Option* tpj = sweep_->get_option("--threads-per-job");
  return run_mpi_sweep(text("sweep"), text("--output"), tpj->count() ? tpj->as<int>() : 1,
                       sweep_->get_option("--quiet")->as<bool>());
}

int LongRunCommands::run_resume() const {
  try {
    RunOptions options = options_;
    options.handle_signals = true;
    if (duration_ > 0 || periods_ > 0) {
      // The target step as derive() computes a scene's end, for the stored scene.
      const Checkpoint ck = read_checkpoint(checkpoint_);
      Scene scene = parse_scene(ck.scene_text, ck.scene_source, ck.overrides);
      if (duration_ > 0) {
        scene.time.duration = duration_;
      } else {
        scene.time.duration = 0.0;
        scene.time.periods = periods_;
      }
      options.total_steps = derive(scene).total_steps;
      if (options.total_steps < ck.engine.step) {
        std::fprintf(stderr, "vibrodem: error: %s: the checkpoint is at step %lld, beyond the requested end (step %lld)\n",
                     checkpoint_.c_str(), static_cast<long long>(ck.engine.step),
                     static_cast<long long>(options.total_steps));
        return 2;
      }
    }
    return leave(report_run(resume_run(checkpoint_, options), options));
  } catch (const CheckpointError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot resume: %s\n", e.what());
    // HDF5 1.10 cannot always shut down cleanly after meeting a corrupt object header (it
    // prints "infinite loop closing library"); nothing is left to write, so skip its exit hook.
    std::fflush(nullptr);
    std::_Exit(2);
  } catch (const SceneError& e) {
    std::fprintf(stderr, "vibrodem: error: cannot resume %s: %s\n", checkpoint_.c_str(), e.what());
    return 2;
  } catch (const io::OutputPathError& e) {  // issue 13: an unusable output path, found before the run
    std::fprintf(stderr, "vibrodem: error: cannot resume %s: %s\n", checkpoint_.c_str(), e.what());
    return 2;
  } catch (const SimulationError& e) {  // issue 13: numerics failing at setup: 3, not 1
    std::fprintf(stderr, "vibrodem: error: cannot resume %s: the state went numerically wrong: %s\n",
                 checkpoint_.c_str(), e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error: %s\n", e.what());
    exit_after_write_error(1);  // issue 13: HDF5 may crash at exit after a failed write
  }
}

int LongRunCommands::run_features() const {
  nlohmann::ordered_json j;
#ifdef VIBRODEM_MPI
  j["mpi"] = true;
#else
  j["mpi"] = false;
#endif
  j["checkpoint_version"] = kCheckpointVersion;
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace vibrodem::cli
