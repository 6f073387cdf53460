// `mpirun -np K vibrodem sweep SWEEP.toml`: the sweep's points spread over MPI ranks (built with
// VIBRODEM_MPI).
//
// Rank 0 hands out points, largest expected cost first; each other rank asks for a point,
// runs it as a child process with --threads-per-job OpenMP threads by the single-host
// sweep's own point code (src/driver/sweep_point.cpp: `vibrodem run`, or `vibrodem resume`
// from the point's checkpoint when an earlier attempt left one), and asks for the next.
// Points write the same files as `vibrodem sweep` (point.json, running.json while running,
// summary.json, status.json, error.txt, log.txt, checkpoint.h5), so rank 0 finally writes
// the same tables with the sweep's own writer (write_sweep_table). A failing point is
// recorded and the others go on; a rerun skips finished points and continues unfinished ones
// from their checkpoints.
#include <cstdio>
#include <cstdlib>

#include "long_run_commands.hpp"

#ifdef VIBRODEM_MPI
#include <fcntl.h>
#include <mpi.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../driver/sweep_files.hpp"
#include "vibrodem/driver/cost_model.hpp"
#include "vibrodem/driver/progress.hpp"
#include "vibrodem/driver/run.hpp"
#include "vibrodem/driver/sweep.hpp"
#endif

namespace vibrodem::cli {

bool mpi_launched() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    const char* v = std::getenv(var);
    if (v && std::atoi(v) > 1) return true;
  }
  return false;
}

#ifndef VIBRODEM_MPI

int run_mpi_sweep(const std::string&, const std::string&, int, bool) {
  std::fprintf(
      stderr,
      "vibrodem: error: this vibrodem was built without MPI (configure with -DVIBRODEM_MPI=ON); "
      "run `vibrodem sweep` without mpirun to use the cores of one node\n");
  return 2;
}

#else

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr int kTagReady = 1;   // worker -> rank 0: {index done or -1, PointEnd}
constexpr int kTagAssign = 2;  // rank 0 -> worker: index to run, or -1: no more

// The sweep's own files are replaced as the single-host sweep does (never over a device,
// FIFO or folder; a write error names the file and cause).
using driver::write_atomically;
using driver::PointEnd;

constexpr int kTagDone = 3;  // worker -> rank 0: {index done or -1, PointEnd}, then the worker leaves

// One point, start to finish, by the single-host sweep's rules (src/driver/sweep_point.cpp):
// continued from its checkpoint when it left one, started over when resume refuses it; the
// files it leaves are those of `vibrodem sweep`. The stop signals are passed on to its child.
PointEnd run_point(const Sweep& sweep, const SweepPoint& p, int threads, int rank, double predicted,
                   std::string& why) {
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const fs::path dir = fs::path(sweep.output) / p.name;
  Json extra = {{"mpi_rank", rank}};
  if (predicted > 0) extra["predicted_seconds"] = predicted;
  bool fresh = false;
  for (;;) {
    const driver::PointAttempt attempt = driver::prepare_point(sweep, p, dir, exe, threads, extra, fresh);
    const double start = wall_clock();
    const pid_t pid = driver::start_point(attempt, dir);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
      if (errno != EINTR) {
        status = 127 << 8;  // as an exit code 127
        break;
      }
    const PointEnd end = driver::finish_point(p, dir, attempt, pid, status, wall_clock() - start, extra, why);
    if (end != PointEnd::restart) return end;
    std::fprintf(stderr, "vibrodem sweep: %s: %s\n", p.name.c_str(), why.c_str());
    if (driver::stop_signal() != 0) return PointEnd::interrupted;
    fresh = true;
  }
}

// The cost model's seconds for every point (results.csv's predicted_seconds), as run on a node
// of this one's cores with up to `workers` points side by side; empty when no model loads.
std::vector<double> point_predictions(const Sweep& sweep, int threads, int workers) {
  try {
    const int side = std::max(1, std::min(workers, driver::core_count() / threads));
    return predict_sweep(sweep, find_cost_model("", sweep.base), side, threads).seconds;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem sweep: no predicted times (%s)\n", e.what());
    return {};
  }
}

double prediction(const std::vector<double>& seconds, std::size_t index) {
  return index < seconds.size() ? seconds[index] : 0.0;
}

const char* end_text(int end) {
  switch (static_cast<PointEnd>(end)) {
    case PointEnd::ok: return "ok";
    case PointEnd::interrupted: return "interrupted";
    default: return "FAILED";
  }
}

// Rank 0 of several: hands out the pending points, largest cost first, one to each worker
// that asks, and says "no more" (-1) once they are all out or a stop signal came. It polls
// (MPI_Iprobe) instead of blocking in MPI_Recv so that it notices its own SIGINT/SIGTERM; a
// worker that was signalled reports its point with kTagDone and asks for nothing more.
void hand_out(const Sweep& sweep, std::deque<const SweepPoint*>& pending, int size, bool quiet) {
  const std::size_t total_to_run = pending.size();
  std::size_t done = 0;
  int active = size - 1;
  while (active > 0) {
    int flag = 0;
    MPI_Status from;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &from);
    if (!flag) {
      usleep(5000);
      continue;
    }
    int msg[2];
    MPI_Recv(msg, 2, MPI_INT, from.MPI_SOURCE, from.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (msg[0] >= 0) ++done;
    if (msg[0] >= 0 && !quiet)
      std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %-40s %s (rank %d)\n", done, total_to_run,
                   sweep.points[static_cast<std::size_t>(msg[0])].name.c_str(), end_text(msg[1]), from.MPI_SOURCE);
    if (from.MPI_TAG == kTagDone) {  // the worker leaves
      --active;
      continue;
    }
    int next = -1;
    if (!pending.empty() && driver::stop_signal() == 0) {
      next = static_cast<int>(pending.front()->index);
      pending.pop_front();
    } else {
      --active;
    }
    MPI_Send(&next, 1, MPI_INT, from.MPI_SOURCE, kTagAssign, MPI_COMM_WORLD);
  }
}

// Rank 0: the plan, the points (itself when alone, else through the workers), the table.
// Returns the exit status: 128 + the signal when stopped by one, else 4 when a point failed.
int coordinate(const Sweep& sweep, int threads, int size, bool quiet) {
  driver::create_sweep_folder(sweep.output);
  std::vector<const SweepPoint*> order;
  for (const SweepPoint& p : sweep.points) order.push_back(&p);
  std::stable_sort(order.begin(), order.end(),
                   [](const SweepPoint* a, const SweepPoint* b) { return a->cost > b->cost; });
  std::deque<const SweepPoint*> pending;
  std::size_t skipped = 0;
  for (const SweepPoint* p : order) {
    if (sweep_point_finished(sweep, *p))
      ++skipped;
    else
      pending.push_back(p);
  }
  {
    Json points = Json::array();
    for (const SweepPoint& p : sweep.points) points.push_back(sweep_point_record(sweep, p));
    write_atomically(fs::path(sweep.output) / "points.json", points.dump(2) + "\n");
  }
  if (!quiet)
    std::fprintf(stderr, "vibrodem sweep (MPI, %d ranks): %zu points, %zu finished, %zu to run\n",
                 size, sweep.points.size(), skipped, pending.size());
  const double start = wall_clock();
  driver::forward_stop_signals();
  std::size_t done = 0;
  if (size == 1) {  // no workers: run them here
    const std::vector<double> predicted = point_predictions(sweep, threads, 1);
    for (const SweepPoint* p : pending) {
      if (driver::stop_signal() != 0) break;
      std::string why;
      const PointEnd end = run_point(sweep, *p, threads, 0, prediction(predicted, p->index), why);
      if (!quiet)
        std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %s %s%s%s\n", ++done, pending.size(), p->name.c_str(),
                     end_text(static_cast<int>(end)), why.empty() ? "" : ": ", why.c_str());
    }
  } else {
    hand_out(sweep, pending, size, quiet);
  }
  SweepReport report;
  report.points = sweep.points.size();
  report.skipped = skipped;
  write_sweep_table(sweep, report);
  std::fprintf(stderr, "vibrodem sweep: %zu points, %zu failed, %zu interrupted; %.1f s on %d ranks; table %s\n",
               report.points, report.failed, report.interrupted, wall_clock() - start, size, report.table.c_str());
  if (driver::stop_signal() != 0) return 128 + driver::stop_signal();
  return report.failed > 0 ? 4 : 0;
}

// A worker rank: asks rank 0 for points and runs them until told there are no more. A
// SIGINT/SIGTERM goes on to the running point, which checkpoints and stops; the worker then
// reports it (kTagDone) and leaves, so rank 0 still writes the table.
void work(const Sweep& sweep, int threads, int rank, int workers) {
  driver::forward_stop_signals();
  const std::vector<double> predicted = point_predictions(sweep, threads, workers);
  int msg[2] = {-1, 0};
  for (;;) {
    if (driver::stop_signal() != 0) {
      MPI_Ssend(msg, 2, MPI_INT, 0, kTagDone, MPI_COMM_WORLD);
      std::fprintf(stderr, "vibrodem sweep: rank %d stopped by signal %d\n", rank, driver::stop_signal());
      return;
    }
    MPI_Send(msg, 2, MPI_INT, 0, kTagReady, MPI_COMM_WORLD);
    int index = -1;
    MPI_Recv(&index, 1, MPI_INT, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0) break;
    if (driver::stop_signal() != 0) {  // signalled while asking: the point is not started
      msg[0] = -1;
      continue;
    }
    std::string why;
    msg[0] = index;
    const auto i = static_cast<std::size_t>(index);
    msg[1] = static_cast<int>(
        run_point(sweep, sweep.points[i], threads, rank, prediction(predicted, i), why));
  }
}

}  // namespace

int run_mpi_sweep(const std::string& sweep_file, const std::string& output, int threads_per_job,
                  bool quiet) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int status = 0;
  try {
    const Sweep sweep = load_sweep(sweep_file, output);  // every rank: the same plan
    const int threads = std::max(1, threads_per_job);
    if (rank == 0)
      status = coordinate(sweep, threads, size, quiet);
    else
      work(sweep, threads, rank, size - 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error (rank %d): %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Finalize();
  return status;
}

#endif  // VIBRODEM_MPI

}  // namespace vibrodem::cli
