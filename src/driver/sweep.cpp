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

constexpr double kNsPerParticleStep = 50.0;  // planning estimate for --dry-run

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
}

std::vector<std::string> SweepRunner::command(const SweepPoint& p, const fs::path& dir) const {
  return driver::point_run_command(sweep_, p, dir, exe_, threads_);
}

void SweepRunner::print_plan() const {
  std::printf("sweep %s: %zu points (%zu finished, %zu to run), %d job%s x %d thread%s\n",
              sweep_.source.c_str(), report_.points, report_.skipped, pending_.size(), jobs_,
              jobs_ == 1 ? "" : "s", threads_, threads_ == 1 ? "" : "s");
  std::printf("base %s\noutput %s\n", sweep_.base.c_str(), sweep_.output.c_str());
  std::printf("expected cost: %.3g particle-steps, about %.0f s on %d cores at %.0f ns per particle-step "
              "(random pours and observers not counted)\n",
              pending_cost_, pending_cost_ * kNsPerParticleStep * 1e-9 / jobs_, jobs_, kNsPerParticleStep);
  std::printf("%-40s %10s %8s %8s %12s  %s\n", "point", "Gamma", "K_m", "N_l", "steps", "state");
  for (const SweepPoint* p : order_) {
    const bool done = std::find(pending_.begin(), pending_.end(), p) == pending_.end();
    std::printf("%-40s %10.4g %8.4g %8.4g %12lld  %s\n", p->name.c_str(), p->derived.gamma,
                p->derived.k_m, p->derived.n_layers, static_cast<long long>(p->derived.total_steps),
                done ? "finished" : "to run");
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

void SweepRunner::launch(const SweepPoint* p, bool fresh) {
  const fs::path dir = out_ / p->name;
  driver::PointAttempt attempt = driver::prepare_point(sweep_, *p, dir, exe_, threads_, Json::object(), fresh);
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
  const driver::PointEnd end = driver::finish_point(*r.point, r.dir, r.attempt, pid, status, elapsed, Json::object(), why);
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
  if (!options_.quiet)
    std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %-40s %s (%.1f s)%s%s\n", done_count_,
                 report_.points - report_.skipped, r.point->name.c_str(),
                 ok ? "ok" : end == driver::PointEnd::interrupted ? "interrupted" : "FAILED", elapsed,
                 ok ? "" : ": ", why.c_str());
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
  return report_;
}

}  // namespace

SweepReport run_sweep(const Sweep& sweep, const SweepOptions& options) {
  return SweepRunner(sweep, options).run();
}

}  // namespace vibrodem
