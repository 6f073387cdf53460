// `mpirun -np K vibrodem sweep SWEEP.toml`: the sweep's points spread over MPI ranks (built with
// VIBRODEM_MPI).
//
// Rank 0 hands out points, largest expected cost first; each other rank asks for a point,
// runs it as a child process (`vibrodem run`, or `vibrodem resume` from the point's
// checkpoint when an earlier attempt left one) with --threads-per-job OpenMP threads, and
// asks for the next. Points write the same files as `vibrodem sweep` (point.json,
// summary.json, status.json, error.txt, log.txt), plus checkpoint.h5, so rank 0 finally
// writes the one results.csv with the sweep's own table writer (write_sweep_table). A
// failing point is recorded and the others go on; a rerun skips finished points and resumes
// unfinished ones from their checkpoints.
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

constexpr int kTagReady = 1;   // worker -> rank 0: {index done or -1, ok}
constexpr int kTagAssign = 2;  // rank 0 -> worker: index to run, or -1: no more

// The sweep's own files are replaced as the single-host sweep does (never over a device,
// FIFO or folder; a write error names the file and cause).
using driver::write_atomically;

Json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return Json();
  std::stringstream s;
  s << in.rdbuf();
  try {
    return Json::parse(s.str());
  } catch (const Json::exception&) {
    return Json();
  }
}

std::string last_line(const fs::path& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

// A worker passes SIGINT/SIGTERM (a batch system's time limit) on to the point it runs, which
// then writes its checkpoint and stops; the worker leaves once that point has.
volatile std::sig_atomic_t g_child = 0, g_stop = 0;
extern "C" void forward_signal(int sig) {
  g_stop = sig;
  if (g_child > 0) kill(static_cast<pid_t>(g_child), sig);
}

// Runs args with stdout and stderr appended to log; returns the exit status (128 + signal).
int run_child(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t pid = fork();
  if (pid < 0) return 127;
  if (pid == 0) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  g_child = pid;
  if (g_stop) kill(pid, static_cast<int>(g_stop));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      g_child = 0;
      return 127;
    }
  g_child = 0;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// One point, start to finish; the files it leaves are those of `vibrodem sweep`.
bool run_point(const Sweep& sweep, const SweepPoint& p, int threads, int rank, std::string& why) {
  const std::string exe = fs::read_symlink("/proc/self/exe").string();
  const fs::path dir = fs::path(sweep.output) / p.name;
  fs::create_directories(dir);
  for (const char* stale : {"summary.json", "summary.json.tmp", "summary.failed.json", "error.txt"})
    fs::remove(dir / stale);
  const fs::path checkpoint = dir / "checkpoint.h5";
  const std::vector<std::string> tail = {"--threads", std::to_string(threads), "--summary",
                                         (dir / "summary.json.tmp").string(), "--quiet"};
  std::vector<std::string> fresh = {exe, "run", sweep.base};
  for (const std::string& o : p.overrides) fresh.insert(fresh.end(), {"--set", o});
  if (sweep.frames)
    fresh.insert(fresh.end(), {"--output", (dir / "trajectory.h5").string()});
  else
    fresh.insert(fresh.end(), {"--set", "output.file=''"});
  fresh.insert(fresh.end(), {"--set", "checkpoint.file='" + checkpoint.string() + "'"});
  fresh.insert(fresh.end(), tail.begin(), tail.end());
  std::vector<std::string> resume = {exe, "resume", checkpoint.string()};
  resume.insert(resume.end(), tail.begin(), tail.end());

  Json record = sweep_point_record(sweep, p);
  record["command"] = fresh;
  record["mpi_rank"] = rank;
  write_atomically(dir / "point.json", record.dump(2) + "\n");

  const double start = wall_clock();
  int code = -1;
  bool resumed = false;
  if (fs::exists(checkpoint)) {
    code = run_child(resume, dir / "log.txt");
    resumed = true;
    if (code == 2) {  // the checkpoint is unusable: start over
      fs::remove(checkpoint);
      resumed = false;
      code = -1;
    }
  }
  if (code < 0) code = run_child(fresh, dir / "log.txt");
  const Json summary = read_json(dir / "summary.json.tmp");
  const bool ok = code == 0 && summary.is_object() && summary.value("completed", false) == true;
  Json st;
  st["status"] = ok ? "ok" : "failed";
  st["exit_code"] = code;
  st["elapsed_seconds"] = wall_clock() - start;
  st["mpi_rank"] = rank;
  st["resumed"] = resumed;
  std::error_code ec;
  if (ok) {
    fs::rename(dir / "summary.json.tmp", dir / "summary.json");
  } else {
    if (fs::exists(dir / "summary.json.tmp", ec))
      fs::rename(dir / "summary.json.tmp", dir / "summary.failed.json", ec);
    why = (code > 128 ? "killed by signal " + std::to_string(code - 128)
                      : "exit code " + std::to_string(code));
    const std::string line = last_line(dir / "log.txt");
    st["error"] = why + (line.empty() ? "" : ": " + line);
    why = st["error"].get<std::string>();
    std::ofstream(dir / "error.txt") << p.name << ": " << why << "\n";
  }
  write_atomically(dir / "status.json", st.dump(2) + "\n");
  return ok;
}

// Rank 0 of several: hands out the pending points, largest cost first, one to each worker
// that asks, and says "no more" (-1) once they are all out.
void hand_out(const Sweep& sweep, std::deque<const SweepPoint*>& pending, int size, bool quiet) {
  const std::size_t total_to_run = pending.size();
  std::size_t done = 0;
  int active = size - 1;
  while (active > 0) {
    int msg[2];
    MPI_Status from;
    MPI_Recv(msg, 2, MPI_INT, MPI_ANY_SOURCE, kTagReady, MPI_COMM_WORLD, &from);
    if (msg[0] >= 0) ++done;
    if (msg[0] >= 0 && !quiet)
      std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %-40s %s (rank %d)\n", done, total_to_run,
                   sweep.points[static_cast<std::size_t>(msg[0])].name.c_str(),
                   msg[1] ? "ok" : "FAILED", from.MPI_SOURCE);
    int next = -1;
    if (!pending.empty()) {
      next = static_cast<int>(pending.front()->index);
      pending.pop_front();
    } else {
      --active;
    }
    MPI_Send(&next, 1, MPI_INT, from.MPI_SOURCE, kTagAssign, MPI_COMM_WORLD);
  }
}

// Rank 0: the plan, the points (itself when alone, else through the workers), the table.
// Returns the exit status: 4 when a point failed.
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
    for (const SweepPoint& p : sweep.points)
      points.push_back({{"name", p.name}, {"index", p.index}});
    write_atomically(fs::path(sweep.output) / "points.json", points.dump(2) + "\n");
  }
  if (!quiet)
    std::fprintf(stderr, "vibrodem sweep (MPI, %d ranks): %zu points, %zu finished, %zu to run\n",
                 size, sweep.points.size(), skipped, pending.size());
  const double start = wall_clock();
  std::size_t done = 0;
  if (size == 1) {  // no workers: run them here
    for (const SweepPoint* p : pending) {
      std::string why;
      const bool ok = run_point(sweep, *p, threads, 0, why);
      if (!quiet)
        std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %s %s\n", ++done, pending.size(),
                     p->name.c_str(), ok ? "ok" : why.c_str());
    }
  } else {
    hand_out(sweep, pending, size, quiet);
  }
  SweepReport report;
  report.points = sweep.points.size();
  report.skipped = skipped;
  write_sweep_table(sweep, report);
  std::fprintf(stderr, "vibrodem sweep: %zu points, %zu failed; %.1f s on %d ranks; table %s\n",
               report.points, report.failed, wall_clock() - start, size, report.table.c_str());
  return report.failed > 0 ? 4 : 0;
}

// A worker rank: asks rank 0 for points and runs them until told there are no more; a
// SIGINT/SIGTERM goes on to the running point, and the rank leaves once it has checkpointed.
void work(const Sweep& sweep, int threads, int rank) {
  struct sigaction sa {};
  sa.sa_handler = forward_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  int msg[2] = {-1, 0};
  for (;;) {
    MPI_Send(msg, 2, MPI_INT, 0, kTagReady, MPI_COMM_WORLD);
    int index = -1;
    MPI_Recv(&index, 1, MPI_INT, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0) break;
    std::string why;
    msg[0] = index;
    msg[1] =
        run_point(sweep, sweep.points[static_cast<std::size_t>(index)], threads, rank, why) ? 1 : 0;
    if (g_stop) {  // the job is being ended: the point has checkpointed; no MPI shutdown to wait
                   // for
      std::fprintf(stderr, "vibrodem sweep: rank %d stopped by signal %d after %s\n", rank,
                   static_cast<int>(g_stop),
                   sweep.points[static_cast<std::size_t>(index)].name.c_str());
      std::fflush(nullptr);
      std::_Exit(128 + static_cast<int>(g_stop));
    }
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
      work(sweep, threads, rank);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vibrodem: error (rank %d): %s\n", rank, e.what());
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Finalize();
  return status;
}

#endif  // VIBRODEM_MPI

}  // namespace vibrodem::cli
