// Run driver: advances a Simulation over a scene's duration, writing frames, observables,
// checkpoints, progress and a summary (the vibrodem_driver library, not part of the core).
#pragma once

#include <cstdint>
#include <string>

#include "vibrodem/scene.hpp"

namespace vibrodem {

struct RunOptions {
  int threads = 0;          // 0: the engine chooses
  std::string output;       // H5MD path; "" = scene's output.file
  std::string summary;      // JSON path; "" = none
  bool quiet = false;       // no progress on stderr
  // Long runs (docs/long_runs.md).
  std::int64_t total_steps = 0;  // run up to this step; 0 = the scene's (resume: the checkpoint's) end
  std::string checkpoint;        // checkpoint file; "" = scene's checkpoint.file (resume: the file resumed)
  bool handle_signals = false;   // SIGINT/SIGTERM: checkpoint, stop cleanly, result.signal says which
};

struct RunResult {
  std::int64_t steps = 0;          // the run's step count (after resume: all segments)
  std::int64_t segment_steps = 0;  // steps taken by this call (= steps for a fresh run)
  double simulated_time = 0.0;
  double wall_seconds = 0.0;       // time stepping in this call
  double total_wall_seconds = 0.0; // all segments together
  int threads = 1;                 // the engine's threads (an automatic count's team)
  bool automatic_threads = false;  // the count chose itself, chunk by chunk (ThreadChoice)
  std::int64_t steps_on_one_thread = 0;  // of this segment's steps, those run on one thread
  std::int64_t thread_switches = 0;      // times the automatic count changed its choice
  std::size_t particles = 0;
  double particle_steps_per_second = 0.0;  // segment_steps * particles / wall_seconds
  double kinetic_energy = 0.0;
  std::int64_t frames = 0;
  std::int64_t neighbor_rebuilds = 0;
  std::size_t bytes = 0;
  std::string output;
  std::string error;        // non-empty when the run stopped on a SimulationError
  std::string summary_json; // the summary as written
  int signal = 0;           // SIGINT or SIGTERM when a signal stopped the run
  std::string checkpoint;   // checkpoint file ("" = none)
  std::int64_t checkpoints = 0;
  double checkpoint_seconds = 0.0;  // wall time spent writing checkpoints
  bool appended = false;    // resume continued the run's own H5MD file
  std::string write_error;       // a frame or series could not be written (disk full, I/O error)
  std::string checkpoint_error;  // the last checkpoint attempt failed ("" = it was written)
};

// Runs the scene to its end. A SimulationError stops the run: the output file keeps
// every frame written so far, the summary records the error, and result.error says it.
RunResult run_scene(const Scene& scene, const RunOptions& options);

// Continues the run saved in a checkpoint (io/checkpoint.hpp) up to options.total_steps (0:
// the end it was heading for), bitwise as if it had never stopped. Output: with
// options.output empty or equal to the run's own H5MD file, that file is continued (cut
// back to the checkpoint); otherwise a new file starting at the resume step. Throws
// CheckpointError for an unusable checkpoint, std::runtime_error for an unusable output.
RunResult resume_run(const std::string& checkpoint, const RunOptions& options);

}  // namespace vibrodem
