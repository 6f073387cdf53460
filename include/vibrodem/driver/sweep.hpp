// Sweep: a grid of scene overrides over one base scene, run point by point as separate processes.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "vibrodem/scene.hpp"

namespace vibrodem {

// Raised for a bad sweep file or a grid point whose scene is invalid; the message names
// the file, line and key (or the point and the scene's own message).
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One grid point: its stable name (built from its grid values) and the overrides that make it.
struct SweepPoint {
  std::size_t index = 0;  // position in the grid's Cartesian order (first key slowest)
  std::string name;       // e.g. "gamma1.5_count400_init-crystal-a"; also its directory
  std::string group;      // the name without its seed part: the physical point (aggregate.csv)
  std::vector<std::pair<std::string, std::string>> values;  // grid key -> value as TOML text
  std::vector<std::string> overrides;  // "key=value": [set] first, then the grid values
  Derived derived;                     // of the validated scene
  std::string init;                    // particles.init of the validated scene
  int particles = 0;                   // particles.count of the validated scene
  double cost = 0.0;                   // particles x total steps: the run order's key
};

// A parsed and validated sweep file:
//   base = "scene.toml"      relative to the sweep file
//   output = "dir"           relative to the sweep file (the command line may replace it)
//   frames = false           write each point's H5MD trajectory (point/trajectory.h5)
//   seeds = N                shorthand for the grid key particles.seed = [1, ..., N], the last
//                            (fastest) grid key; refused together with a gridded particles.seed
//   checkpoint_periods = K   each point checkpoints every K periods (point/checkpoint.h5), so an
//                            interrupted sweep continues its running points (0: no checkpoints)
//   [set]                    fixed overrides, dotted scene keys -> value
//   [grid]                   dotted scene keys -> lists of values; the Cartesian product
struct Sweep {
  std::string source;  // the sweep file
  std::string base;    // absolute path of the base scene
  std::string output;  // absolute output directory
  bool frames = false;
  double checkpoint_periods = 5.0;  // 0: off
  std::vector<std::pair<std::string, std::string>> set;
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  std::vector<SweepPoint> points;  // grid order
};

// Parses the sweep file and validates every point's scene (load_scene with its overrides).
// output_override, when not empty, replaces the file's output (relative to the working directory).
Sweep load_sweep(const std::string& path, const std::string& output_override = "");

struct SweepOptions {
  std::string executable;  // the vibrodem binary run for each point (default /proc/self/exe)
  int jobs = 0;            // points run at once (0: cores / threads_per_job)
  int threads_per_job = 1;
  bool dry_run = false;    // print the plan, run nothing
  bool quiet = false;      // no per-point lines
  std::string cost_model;  // the cost model file ("": found, driver/cost_model.hpp find_cost_model)
  int cores = 0;           // --dry-run: also predict the sweep on this many cores (MPI, 1 thread per rank)
};

struct SweepReport {
  std::size_t points = 0, ran = 0, skipped = 0, failed = 0;
  std::size_t interrupted = 0;  // stopped by SIGINT/SIGTERM (they continue from a checkpoint)
  int signal = 0;               // the signal that stopped the sweep, 0 if none
  double wall_seconds = 0.0;
  std::string table;  // path of results.csv ("" on a dry run)
};

// Runs every unfinished point (largest expected cost first), then writes results.csv,
// aggregate.csv, series.csv and points.json in the output directory. A point that left a
// checkpoint (checkpoint_periods > 0) is continued from it. On SIGINT/SIGTERM no further point
// starts, the running ones are passed the signal (they checkpoint and stop), and the tables are
// written for what is done (report.signal says which). A point is finished when point/summary.json exists
// with "completed": true and point/point.json matches its overrides. A failed point is
// recorded (point/error.txt and the table) and does not stop the others.
SweepReport run_sweep(const Sweep& sweep, const SweepOptions& options);

// The pieces run_sweep is made of, for other schedulers (the MPI sweep, src/cli/mpi_sweep.cpp):
// whether a point is finished (as above), and results.csv from the point directories
// (sets report.table and report.failed).
// The point's identity as recorded in its point.json (name, index, base, values, overrides).
nlohmann::ordered_json sweep_point_record(const Sweep& sweep, const SweepPoint& point);
bool sweep_point_finished(const Sweep& sweep, const SweepPoint& point);
void write_sweep_table(const Sweep& sweep, SweepReport& report);

}  // namespace vibrodem
