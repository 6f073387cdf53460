// Run driver: advances a Simulation over a scene's duration, writing frames, progress and a summary.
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
};

struct RunResult {
  std::int64_t steps = 0;
  double simulated_time = 0.0;
  double wall_seconds = 0.0;
  int threads = 1;
  std::size_t particles = 0;
  double particle_steps_per_second = 0.0;
  double kinetic_energy = 0.0;
  std::int64_t frames = 0;
  std::int64_t neighbor_rebuilds = 0;
  std::size_t bytes = 0;
  std::string output;
  std::string error;        // non-empty when the run stopped on a SimulationError
  std::string summary_json; // the summary as written
};

// Runs the scene to its end. A SimulationError stops the run: the output file keeps
// every frame written so far, the summary records the error, and result.error says it.
RunResult run_scene(const Scene& scene, const RunOptions& options);

// Progress line on stderr: a bar with rate and ETA on a terminal, sparse plain lines otherwise.
class Progress {
 public:
  Progress(std::int64_t total, bool quiet);
  void update(std::int64_t done);
  void finish(std::int64_t done);

 private:
  std::int64_t total_;
  bool quiet_, tty_;
  double start_, last_;
  int last_decile_ = -1;
};

double wall_clock() noexcept;

}  // namespace vibrodem
