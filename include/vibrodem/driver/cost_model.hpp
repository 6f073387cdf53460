// The sweep's cost model: predicted seconds of a point (`vibrodem run` as a child process) and of
// a whole sweep on J jobs, from a calibration table measured by tools/calibrate_cost.sh
// (perf_configs/cost_model.json; docs/study.md, "Cost model").
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vibrodem {

struct Sweep;
struct SweepPoint;

class CostModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How the bed moves at a Gamma, as far as the cost is concerned: resting on the plate (few
// contact changes, long-lived contacts), bouncing (the bed leaves the plate once a period),
// convecting (the bed is fluidised).
enum class CostRegime { kResting, kBouncing, kConvecting };
const char* regime_name(CostRegime r);

struct CostModel {
  std::string source;   // the file it was read from, or "compiled-in (FILE at build time)"
  std::string machine;  // the calibration's machine ("cpu, N cores")
  std::string date;     // of the calibration
  std::string load;     // load average during the calibration ("before / after")
  std::string note;     // the calibration's warning (a loaded machine), or ""
  double bouncing_from = 1.1, convecting_from = 3.0;  // Gamma boundaries of the regimes

  // Time-loop speed at the reference dt on 1 thread, 1 job: one entry per measured probe.
  struct Entry {
    bool random = false;  // initial state: random pour (else a crystal)
    int n = 0;
    double gamma = 0.0;
    double ns = 0.0;  // ns per particle-step
  };
  std::vector<Entry> table;
  std::vector<std::pair<int, double>>
      pour_seconds;  // N -> seconds of the random pour at reference_dt
  double reference_dt = 0.0;
  double startup_seconds = 0.0;      // process start, scene set-up and summary beyond the time loop
  double side_by_side_factor = 1.0;  // each job's slowdown when 2 or more run at once
  double two_thread_speedup = 1.0;   // one job on 2 threads against 1
  double observers_off_factor = 1.0;  // time loop without observers / with all of them

  CostRegime regime(double gamma) const;
  // Reads the calibration file's JSON (tools/calibrate_cost.sh); throws CostModelError.
  static CostModel parse(const std::string& json_text, const std::string& source);
};

// One point's run as the model sees it.
struct CostQuery {
  int particles = 0;
  bool random = false;  // particles.init = "random" (the pour runs first)
  double gamma = 0.0;
  std::int64_t steps = 0;
  double dt = 0.0;       // the run's step (the pour's cost scales with reference_dt / dt)
  int threads = 1;       // OpenMP threads of the run
  int side_by_side = 1;  // runs going on at once on the machine
  int cores = 0;         // cores of the machine (0: not checked); more threads than cores slow down
  bool observers = true;  // any of measure.{tracers,temperature,slip,order}
};

// Time-loop ns per particle-step of the query (threads and side-by-side jobs included).
double predicted_ns_per_particle_step(const CostModel& model, const CostQuery& q);
// Seconds of the whole child process: start-up + pour + time loop.
double predicted_seconds(const CostModel& model, const CostQuery& q);

// The model compiled into the binary (perf_configs/cost_model.json when it was built).
CostModel compiled_cost_model();
// The model a sweep uses: `file` when given (an unreadable one throws CostModelError), else
// cost_model.json next to the sweep's base scene, else perf_configs/cost_model.json of the
// source tree (above the binary or the working directory), else the compiled-in one.
CostModel find_cost_model(const std::string& file, const std::string& sweep_base);

// Makespan of list scheduling: the durations in the given order, each to the worker that is
// free first (as the sweep and the MPI sweep hand out their points). busy_until: workers'
// initial loads (running points' remaining seconds); missing ones start free.
double list_schedule_makespan(const std::vector<double>& durations, int workers,
                              std::vector<double> busy_until = {});

// The query of a sweep point run with `threads` threads next to side_by_side-1 others.
CostQuery cost_query(const Sweep& sweep, const SweepPoint& point, int threads, int side_by_side,
                     int cores);

struct SweepPrediction {
  std::vector<double> seconds;  // per point, grid order (0 for finished points when skipped)
  std::vector<std::size_t>
      order;                   // indices of the predicted points in run order (largest cost first)
  double total_seconds = 0.0;  // sum over the predicted points (one job's CPU time)
  double makespan_seconds = 0.0;  // wall time on `jobs` workers by list scheduling
  int jobs = 1, threads = 1;
};
// Predicts every point (skip_finished: only those not yet finished) run `jobs` at a time with
// `threads` threads each on a machine of `cores` cores (0: this one's).
SweepPrediction predict_sweep(const Sweep& sweep, const CostModel& model, int jobs, int threads = 1,
                              bool skip_finished = false, int cores = 0);

// "1 h 22 min", "3 min 5 s", "12.3 s".
std::string format_duration(double seconds);

}  // namespace vibrodem
