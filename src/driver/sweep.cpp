// Sweep runner: every unfinished point as a child process (`vibrodem run`), a few at a time.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>

#include "sweep_files.hpp"
#include "vibrodem/driver/cost_model.hpp"
#include "vibrodem/driver/progress.hpp"

namespace vibrodem {

using driver::finished;
using driver::Json;
using driver::parse_json_file;
using driver::tail;
using driver::create_sweep_folder;
using driver::write_atomically;
namespace fs = std::filesystem;

namespace {

// A child process running one point.
struct Running {
  const SweepPoint* point;
  fs::path dir;
  driver::PointAttempt attempt;
  double start;
};

// One run of a sweep: the plan (largest cost first), the child processes, their records.
class SweepRunner {
 public:
  SweepRunner(const Sweep& sweep, const SweepOptions& options);
  SweepReport run();

 private:
  std::vector<std::string> command(const SweepPoint& p, const fs::path& dir) const;
  void print_plan() const;
  void launch_next();
  void launch(const SweepPoint* p, bool fresh);
  void collect(pid_t pid, int status);
  double eta() const;
  void write_timing() const;

  const Sweep& sweep_;
  const SweepOptions& options_;
  SweepReport report_;
  double start_;
  int threads_, jobs_;
  std::string exe_;
  fs::path out_;
  std::vector<const SweepPoint*> order_;
  std::deque<const SweepPoint*> pending_;
  double pending_cost_ = 0;
  std::map<pid_t, Running> running_;
  std::size_t done_count_ = 0;
  // The cost model's predictions (driver/cost_model.hpp) and this session's actual seconds.
  CostModel model_;
  SweepPrediction predicted_;            // every point, this session's jobs and threads
  double pending_makespan_ = 0.0;        // predicted wall time of the points to run
  double actual_ok_ = 0.0, predicted_ok_ = 0.0;  // points of this session run whole and ok
};

SweepRunner::SweepRunner(const Sweep& sweep, const SweepOptions& options)
    : sweep_(sweep), options_(options) {
  report_.points = sweep.points.size();
  start_ = wall_clock();
  threads_ = std::max(1, options.threads_per_job);
  jobs_ = options.jobs > 0 ? options.jobs : std::max(1, driver::core_count() / threads_);
  exe_ = options.executable.empty() ? "/proc/self/exe" : options.executable;
  out_ = fs::path(sweep.output);
  for (const SweepPoint& p : sweep.points) order_.push_back(&p);
  std::stable_sort(order_.begin(), order_.end(),
                   [](const SweepPoint* a, const SweepPoint* b) { return a->cost > b->cost; });
  for (const SweepPoint* p : order_) {
    if (finished(sweep, *p, out_ / p->name)) {
      ++report_.skipped;
    } else {
      pending_.push_back(p);
      pending_cost_ += p->cost;
    }
  }
  model_ = find_cost_model(options.cost_model, sweep.base);
  predicted_ = predict_sweep(sweep, model_, jobs_, threads_);
  std::vector<double> pending_seconds;
  for (const SweepPoint* p : pending_) pending_seconds.push_back(predicted_.seconds[p->index]);
  pending_makespan_ = list_schedule_makespan(pending_seconds, jobs_);
}

std::vector<std::string> SweepRunner::command(const SweepPoint& p, const fs::path& dir) const {
  return driver::point_run_command(sweep_, p, dir, exe_, threads_);
}

void SweepRunner::print_plan() const {
  std::printf("sweep %s: %zu points (%zu finished, %zu to run), %d job%s x %d thread%s\n",
              sweep_.source.c_str(), report_.points, report_.skipped, pending_.size(), jobs_,
              jobs_ == 1 ? "" : "s", threads_, threads_ == 1 ? "" : "s");
  std::printf("base %s\noutput %s\n", sweep_.base.c_str(), sweep_.output.c_str());
  std::printf("cost model %s (calibrated %s on %s, load average %s)\n", model_.source.c_str(),
              model_.date.c_str(), model_.machine.c_str(), model_.load.c_str());
  if (!model_.note.empty()) std::printf("cost model note: %s\n", model_.note.c_str());
  std::printf("%-40s %8s %8s %8s %12s %6s %-10s %10s  %s\n", "point", "Gamma", "K_m", "N_l", "steps", "N",
              "regime", "predicted", "state");
  for (const SweepPoint* p : order_) {
    const bool done = std::find(pending_.begin(), pending_.end(), p) == pending_.end();
    // Seconds with one decimal, or three significant digits for the tiny points of a test sweep.
    const double sec = predicted_.seconds[p->index];
    std::printf("%-40s %8.4g %8.4g %8.4g %12lld %6d %-10s %9.*fs  %s\n", p->name.c_str(), p->derived.gamma,
                p->derived.k_m, p->derived.n_layers, static_cast<long long>(p->derived.total_steps), p->particles,
                regime_name(model_.regime(p->derived.gamma)), sec >= 10 || sec <= 0 ? 1 : 3, sec,
                done ? "finished" : "to run");
  }
  double pending_total = 0.0;
  for (const SweepPoint* p : pending_) pending_total += predicted_.seconds[p->index];
  std::printf("predicted: %.0f s of runs (%s) to run; wall time %s on %d job%s x %d thread%s here "
              "(whole sweep: %s)\n",
              pending_total, format_duration(pending_total).c_str(), format_duration(pending_makespan_).c_str(),
              jobs_, jobs_ == 1 ? "" : "s", threads_, threads_ == 1 ? "" : "s",
              format_duration(predicted_.makespan_seconds).c_str());
  if (options_.cores > 0) {
    // The MPI sweep: rank 0 hands out points, options_.cores worker ranks of 1 thread each run
    // them side by side (mpirun -np cores+1).
    const SweepPrediction mpi = predict_sweep(sweep_, model_, options_.cores, 1, true, options_.cores);
    std::printf("predicted on %d cores (MPI, 1 thread per rank): %s (%.0f s of runs)\n", options_.cores,
                format_duration(mpi.makespan_seconds).c_str(), mpi.total_seconds);
  }
  if (!pending_.empty()) {
    std::printf("first command:");
    for (const std::string& a : command(*pending_.front(), out_ / pending_.front()->name))
      std::printf(" %s", a.c_str());
    std::printf("\n");
  }
}

// Starts the first pending point: its directory, point.json, the child (a resume when the
// point left a checkpoint).
void SweepRunner::launch_next() {
  const SweepPoint* p = pending_.front();
  pending_.pop_front();
  launch(p, false);
}

// The sweep's tail: a point started when no other is left to start, on one-thread jobs with
// more than one job, runs with the automatic thread count (no --threads) instead. While the
// other jobs still run it measures its team slower and keeps (or moves to) one thread; once
// they have ended, its cores are idle and it takes them where two threads pay (the count
// changes no bit of a run).
void SweepRunner::launch(const SweepPoint* p, bool fresh) {
  const fs::path dir = out_ / p->name;
  const int threads = threads_ == 1 && jobs_ > 1 && pending_.empty() ? 0 : threads_;
  driver::PointAttempt attempt =
      driver::prepare_point(sweep_, *p, dir, exe_, threads, Json::object(), fresh);
  if (attempt.resumed && !options_.quiet)
    std::fprintf(stderr, "vibrodem sweep: %s: continuing from its checkpoint\n", p->name.c_str());
  const pid_t pid = driver::start_point(attempt, dir);
  running_[pid] = Running{p, dir, std::move(attempt), wall_clock()};
}

// A child has ended: status.json, and summary.json (ok), error.txt (failed) or nothing more
// (interrupted: its checkpoint is the record). A refused checkpoint starts the point over.
void SweepRunner::collect(pid_t pid, int status) {
  const auto it = running_.find(pid);
  if (it == running_.end()) return;
  const Running r = it->second;
  running_.erase(it);
  const double elapsed = wall_clock() - r.start;
  std::string why;
  const driver::PointEnd end = driver::finish_point(*r.point, r.dir, r.attempt, pid, status, elapsed,
                                                   Json{{"predicted_seconds", predicted_.seconds[r.point->index]}}, why);
  if (end == driver::PointEnd::restart) {
    std::fprintf(stderr, "vibrodem sweep: %s: %s\n", r.point->name.c_str(), why.c_str());
    if (driver::stop_signal() == 0) launch(r.point, true);
    return;
  }
  ++done_count_;
  ++report_.ran;
  const bool ok = end == driver::PointEnd::ok;
  if (end == driver::PointEnd::failed) ++report_.failed;
  if (end == driver::PointEnd::interrupted) ++report_.interrupted;
  if (ok && !r.attempt.resumed) {  // a continued point's elapsed time is only its last part
    actual_ok_ += elapsed;
    predicted_ok_ += predicted_.seconds[r.point->index];
  }
  if (!options_.quiet) {
    const std::size_t left = pending_.size() + running_.size();
    std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %s %s (%.1f s; predicted %.1f s)%s%s; %zu left%s%s\n",
                 done_count_, report_.points - report_.skipped, r.point->name.c_str(),
                 ok ? "ok" : end == driver::PointEnd::interrupted ? "interrupted" : "FAILED", elapsed,
                 predicted_.seconds[r.point->index], ok ? "" : ": ", why.c_str(), left, left ? ", ETA " : "",
                 left ? format_duration(eta()).c_str() : "");
  }
}

// Seconds until the sweep is done: the cost model's predictions scaled by this session's
// actual / predicted so far, the running points' remainders first, then list scheduling.
double SweepRunner::eta() const {
  const double ratio = predicted_ok_ > 0 ? actual_ok_ / predicted_ok_ : 1.0;
  const double now = wall_clock();
  std::vector<double> busy;
  for (const auto& [pid, r] : running_)
    busy.push_back(std::max(0.0, ratio * predicted_.seconds[r.point->index] - (now - r.start)));
  std::vector<double> rest;
  for (const SweepPoint* p : pending_) rest.push_back(ratio * predicted_.seconds[p->index]);
  return list_schedule_makespan(rest, jobs_, busy);
}

// timing.json: the whole sweep's predicted wall time against the sessions' actual ones
// (a sweep resumed over several invocations adds its sessions).
void SweepRunner::write_timing() const {
  const fs::path file = out_ / "timing.json";
  const Json old = parse_json_file(file);
  Json sessions = old.is_object() && old.contains("sessions") && old["sessions"].is_array() ? old["sessions"]
                                                                                             : Json::array();
  Json session;
  session["ran"] = report_.ran;
  session["failed"] = report_.failed;
  session["jobs"] = jobs_;
  session["threads_per_job"] = threads_;
  session["predicted_seconds"] = pending_makespan_;
  session["actual_seconds"] = report_.wall_seconds;
  sessions.push_back(session);
  double actual = 0.0;
  for (const Json& s : sessions) actual += s.value("actual_seconds", 0.0);
  Json t;
  t["predicted_seconds"] = predicted_.makespan_seconds;
  t["actual_seconds"] = actual;
  t["ratio"] = predicted_.makespan_seconds > 0 ? actual / predicted_.makespan_seconds : 0.0;
  t["jobs"] = jobs_;
  t["threads_per_job"] = threads_;
  t["calibration"] = model_.source;
  t["calibration_date"] = model_.date;
  t["points"] = report_.points;
  t["sessions"] = sessions;
  write_atomically(file, t.dump(2) + "\n");
  if (!options_.quiet)
    std::fprintf(stderr,
                 "vibrodem sweep: predicted %s, actual %s this session (%zu run; ratio %.2f); whole sweep "
                 "predicted %s, actual %s over %zu session%s (timing.json)\n",
                 format_duration(pending_makespan_).c_str(), format_duration(report_.wall_seconds).c_str(),
                 report_.ran, pending_makespan_ > 0 ? report_.wall_seconds / pending_makespan_ : 0.0,
                 format_duration(predicted_.makespan_seconds).c_str(), format_duration(actual).c_str(),
                 sessions.size(), sessions.size() == 1 ? "" : "s");
}

SweepReport SweepRunner::run() {
  if (options_.dry_run) {
    print_plan();
    return report_;
  }
  create_sweep_folder(out_);  // issue 13: checked up front (exit 2), not an exception mid-sweep
  {
    // A point still run by a child of an earlier sweep (killed with SIGKILL, which cannot be
    // passed on) must not get a second process writing its folder.
    std::string busy;
    for (const SweepPoint* p : pending_)
      if (const long pid = driver::running_elsewhere(out_ / p->name))
        busy += "\n  " + (out_ / p->name).string() + ": pid " + std::to_string(pid);
    if (!busy.empty())
      throw SweepError(
          "points of this sweep are still being run by processes of an earlier sweep:" + busy +
          "\nwait for them, or stop them with SIGTERM (they checkpoint), then run the sweep again");
  }
  {
    Json points = Json::array();
    for (const SweepPoint& p : sweep_.points) points.push_back(sweep_point_record(sweep_, p));
    write_atomically(out_ / "points.json", points.dump(2) + "\n");
  }
  if (!options_.quiet)
    std::fprintf(stderr, "vibrodem sweep: %zu points, %zu already finished, %zu to run, %d at a time\n",
                 report_.points, report_.skipped, pending_.size(), jobs_);
  // SIGINT/SIGTERM: no new points; the running ones get the signal, checkpoint and stop; the
  // table is written for what is done and the sweep exits 128 + the signal.
  driver::forward_stop_signals();
  while ((!pending_.empty() && driver::stop_signal() == 0) || !running_.empty()) {
    while (!pending_.empty() && driver::stop_signal() == 0 && static_cast<int>(running_.size()) < jobs_)
      launch_next();
    if (running_.empty()) continue;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    collect(pid, status);
  }
  report_.signal = driver::stop_signal();
  if (report_.signal != 0 && !options_.quiet)
    std::fprintf(stderr, "vibrodem sweep: stopped by signal %d: %zu point%s not started; rerun the same command to "
                 "continue\n", report_.signal, pending_.size(), pending_.size() == 1 ? "" : "s");
  const std::size_t failed = report_.failed;
  write_sweep_table(sweep_, report_);
  report_.failed = std::max(failed, report_.failed);
  report_.wall_seconds = wall_clock() - start_;
  if (report_.ran > 0) write_timing();
  return report_;
}

}  // namespace

SweepReport run_sweep(const Sweep& sweep, const SweepOptions& options) {
  return SweepRunner(sweep, options).run();
}

}  // namespace vibrodem
