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
  double start;
};

pid_t launch(const std::string& exe, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot fork: ") + std::strerror(errno));
  if (pid == 0) {  // child: only async-signal-safe calls until exec
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execv(exe.c_str(), argv.data());
    const char msg[] = "vibrodem sweep: exec failed\n";
    if (write(STDERR_FILENO, msg, sizeof msg - 1) < 0) _exit(127);
    _exit(127);
  }
  return pid;
}

// One run of a sweep: the plan (largest cost first), the child processes, their records.
class SweepRunner {
 public:
  SweepRunner(const Sweep& sweep, const SweepOptions& options);
  SweepReport run();

 private:
  std::vector<std::string> command(const SweepPoint& p, const fs::path& dir) const;
  void print_plan() const;
  void launch_next();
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
  double actual_ok_ = 0.0, predicted_ok_ = 0.0;  // finished ok points of this session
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
  std::vector<std::string> args = {exe_, "run", sweep_.base};
  for (const std::string& o : p.overrides) {
    args.push_back("--set");
    args.push_back(o);
  }
  if (sweep_.frames) {
    args.push_back("--output");
    args.push_back((dir / "trajectory.h5").string());
  } else {
    args.push_back("--set");
    args.push_back("output.file=''");
  }
  args.insert(args.end(), {"--threads", std::to_string(threads_), "--summary",
                           (dir / "summary.json.tmp").string(), "--quiet"});
  return args;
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
    std::printf("%-40s %8.4g %8.4g %8.4g %12lld %6d %-10s %9.1fs  %s\n", p->name.c_str(), p->derived.gamma,
                p->derived.k_m, p->derived.n_layers, static_cast<long long>(p->derived.total_steps), p->particles,
                regime_name(model_.regime(p->derived.gamma)), predicted_.seconds[p->index],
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

// Starts the first pending point: a clean directory, its point.json, the child.
void SweepRunner::launch_next() {
  const SweepPoint* p = pending_.front();
  pending_.pop_front();
  const fs::path dir = out_ / p->name;
  fs::create_directories(dir);
  for (const char* stale : {"summary.json", "summary.json.tmp", "summary.failed.json", "error.txt"})
    fs::remove(dir / stale);
  Json record = sweep_point_record(sweep_, *p);
  record["command"] = command(*p, dir);
  write_atomically(dir / "point.json", record.dump(2) + "\n");
  const pid_t pid = launch(exe_, command(*p, dir), dir / "log.txt");
  running_[pid] = Running{p, dir, wall_clock()};
}

// A child has ended: its status.json, and summary.json (ok) or error.txt (failed).
void SweepRunner::collect(pid_t pid, int status) {
  const auto it = running_.find(pid);
  if (it == running_.end()) return;
  const Running r = it->second;
  running_.erase(it);
  ++done_count_;
  ++report_.ran;
  const double elapsed = wall_clock() - r.start;
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  const Json summary = parse_json_file(r.dir / "summary.json.tmp");
  const bool ok = code == 0 && summary.is_object() && summary.value("completed", false) == true;
  Json st;
  st["status"] = ok ? "ok" : "failed";
  st["exit_code"] = code;
  st["elapsed_seconds"] = elapsed;
  st["predicted_seconds"] = predicted_.seconds[r.point->index];
  if (ok) {
    fs::rename(r.dir / "summary.json.tmp", r.dir / "summary.json");
  } else {
    ++report_.failed;
    std::error_code ec;
    if (fs::exists(r.dir / "summary.json.tmp", ec))
      fs::rename(r.dir / "summary.json.tmp", r.dir / "summary.failed.json", ec);
    std::string why = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                          : "exit code " + std::to_string(code);
    if (code == 0) why += " but the summary does not say \"completed\": true";
    const std::string log_tail = tail(r.dir / "log.txt", 20);
    st["error"] = why + (log_tail.empty() ? "" : ": " + tail(r.dir / "log.txt", 1));
    std::ofstream err(r.dir / "error.txt");
    err << r.point->name << ": " << why << "\n--- last lines of log.txt ---\n" << log_tail << "\n";
  }
  write_atomically(r.dir / "status.json", st.dump(2) + "\n");
  if (ok) {
    actual_ok_ += elapsed;
    predicted_ok_ += predicted_.seconds[r.point->index];
  }
  if (!options_.quiet) {
    const std::size_t left = pending_.size() + running_.size();
    std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %s %s (%.1f s; predicted %.1f s)%s%s; %zu left%s%s\n",
                 done_count_, report_.points - report_.skipped, r.point->name.c_str(), ok ? "ok" : "FAILED",
                 elapsed, predicted_.seconds[r.point->index], ok ? "" : ": ",
                 ok ? "" : st["error"].get<std::string>().c_str(), left, left ? ", ETA " : "",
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
    Json points = Json::array();
    for (const SweepPoint& p : sweep_.points) points.push_back(sweep_point_record(sweep_, p));
    write_atomically(out_ / "points.json", points.dump(2) + "\n");
  }
  if (!options_.quiet)
    std::fprintf(stderr, "vibrodem sweep: %zu points, %zu already finished, %zu to run, %d at a time\n",
                 report_.points, report_.skipped, pending_.size(), jobs_);
  while (!pending_.empty() || !running_.empty()) {
    while (!pending_.empty() && static_cast<int>(running_.size()) < jobs_) launch_next();
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    collect(pid, status);
  }
  write_sweep_table(sweep_, report_);
  report_.wall_seconds = wall_clock() - start_;
  if (report_.ran > 0) write_timing();
  return report_;
}

}  // namespace

SweepReport run_sweep(const Sweep& sweep, const SweepOptions& options) {
  return SweepRunner(sweep, options).run();
}

}  // namespace vibrodem
