// One attempt at a sweep point (src/driver/sweep_files.hpp): the command (fresh or resumed from
// the point's checkpoint), the child process, running.json while it runs, and its records.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>

#include "sweep_files.hpp"

namespace vibrodem::driver {

namespace {

// The children a stop signal is passed on to. A fixed table of sig_atomic_t, because the
// handler may only touch such objects; --jobs is at most 1024.
constexpr int kMaxChildren = 1100;
volatile std::sig_atomic_t g_children[kMaxChildren] = {};
volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_stop(int sig) {
  if (g_stop == 0) g_stop = sig;
  const int saved = errno;
  for (int i = 0; i < kMaxChildren; ++i)
    if (g_children[i] > 0) kill(static_cast<pid_t>(g_children[i]), sig);
  errno = saved;
}

void register_child(pid_t pid) {
  for (int i = 0; i < kMaxChildren; ++i)
    if (g_children[i] == 0) {
      g_children[i] = pid;
      return;
    }
}

void unregister_child(pid_t pid) {
  for (int i = 0; i < kMaxChildren; ++i)
    if (g_children[i] == pid) g_children[i] = 0;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool same_overrides(const Sweep& sweep, const SweepPoint& p, const fs::path& dir) {
  const Json stored = parse_json_file(dir / "point.json");
  const Json want = sweep_point_record(sweep, p);
  return stored.is_object() && stored.value("base", "") == want["base"] &&
         stored.value("overrides", Json()) == want["overrides"];
}

void append_log(const fs::path& log, const std::string& line) {
  std::ofstream(log, std::ios::app) << "=== vibrodem sweep " << utc_now() << ": " << line << "\n";
}

// The options a point's run and resume share: --threads (none for threads <= 0: the automatic
// count), the summary in DIR and --quiet.
void append_child_options(std::vector<std::string>& args, const fs::path& dir, int threads) {
  if (threads > 0) args.insert(args.end(), {"--threads", std::to_string(threads)});
  args.insert(args.end(), {"--summary", (dir / "summary.json.tmp").string(), "--quiet"});
}

}  // namespace

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "";
  return buf;
}

long running_elsewhere(const fs::path& dir) {
  const Json running = parse_json_file(dir / "running.json");
  if (!running.is_object() || !running.contains("pid") || !running["pid"].is_number_integer())
    return 0;
  const long pid = running["pid"].get<long>();
  if (pid <= 0 || running.value("host", std::string()) != host_name()) return 0;
  if (kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM) return 0;
  // A live pid may be a reused one: only a process whose command line names this point's
  // folder (its --summary DIR/summary.json.tmp) counts.
  std::ifstream in("/proc/" + std::to_string(pid) + "/cmdline", std::ios::binary);
  std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (char& c : cmdline)
    if (c == '\0') c = ' ';
  return cmdline.find((dir / "summary.json.tmp").string()) != std::string::npos ? pid : 0;
}

std::vector<std::string> point_run_command(const Sweep& sweep, const SweepPoint& p,
                                           const fs::path& dir, const std::string& exe,
                                           int threads) {
  std::vector<std::string> args = {exe, "run", sweep.base};
  for (const std::string& o : p.overrides) args.insert(args.end(), {"--set", o});
  if (sweep.frames)
    args.insert(args.end(), {"--output", (dir / "trajectory.h5").string()});
  else
    args.insert(args.end(), {"--set", "output.file=''"});
  if (sweep.checkpoint_periods > 0) {
    char every[40];
    std::snprintf(every, sizeof every, "%.17g", sweep.checkpoint_periods);
    std::string k = every;
    if (k.find_first_of(".e") == std::string::npos) k += ".0";
    args.insert(args.end(),
                {"--set", "checkpoint.file=" + quote_toml((dir / "checkpoint.h5").string()),
                 "--set", "checkpoint.every_periods=" + k});
  }
  append_child_options(args, dir, threads);
  return args;
}

PointAttempt prepare_point(const Sweep& sweep, const SweepPoint& p, const fs::path& dir,
                           const std::string& exe, int threads, const Json& extra, bool fresh) {
  fs::create_directories(dir);
  const fs::path checkpoint = dir / "checkpoint.h5";
  std::error_code ec;
  PointAttempt a;
  a.resumed = !fresh && sweep.checkpoint_periods > 0 && fs::is_regular_file(checkpoint, ec) &&
              same_overrides(sweep, p, dir);
  if (!a.resumed) {  // a checkpoint of other overrides (or an older attempt) must not be resumed
                     // later
    fs::remove(checkpoint, ec);
    fs::remove(dir / "checkpoint.h5.tmp", ec);
  }
  for (const char* stale :
       {"summary.json", "summary.json.tmp", "summary.failed.json", "error.txt", "status.json"})
    fs::remove(dir / stale, ec);
  if (a.resumed) {
    a.args = {exe, "resume", checkpoint.string()};
    append_child_options(a.args, dir, threads);
  } else
    a.args = point_run_command(sweep, p, dir, exe, threads);
  Json record = sweep_point_record(sweep, p);
  record["command"] = a.args;
  record["resumed"] = a.resumed;
  for (const auto& [k, v] : extra.items()) record[k] = v;
  write_atomically(dir / "point.json", record.dump(2) + "\n");
  return a;
}

pid_t start_point(const PointAttempt& attempt, const fs::path& dir) {
  std::vector<char*> argv;
  argv.reserve(attempt.args.size() + 1);
  for (const std::string& a : attempt.args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const std::string log_path = (dir / "log.txt").string();
  append_log(dir / "log.txt", attempt.resumed ? "resumed from checkpoint.h5" : "started");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot fork: ") + std::strerror(errno));
  if (pid == 0) {  // child: only async-signal-safe calls until exec
    setpgid(0, 0);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execv(argv[0], argv.data());
    const char msg[] = "vibrodem sweep: exec failed\n";
    if (write(STDERR_FILENO, msg, sizeof msg - 1) < 0) _exit(127);
    _exit(127);
  }
  setpgid(pid, pid);  // also here: whichever of the two runs first
  register_child(pid);
  // A signal that came between fork and register_child was not passed on: pass it now.
  if (g_stop != 0) kill(pid, static_cast<int>(g_stop));
  Json running;
  running["pid"] = pid;
  running["host"] = host_name();
  running["start_time"] = utc_now();
  running["start_unix"] = static_cast<long long>(std::time(nullptr));
  running["resumed"] = attempt.resumed;
  write_atomically(dir / "running.json", running.dump(2) + "\n");
  return pid;
}

PointEnd finish_point(const SweepPoint& p, const fs::path& dir, const PointAttempt& attempt,
                      pid_t pid, int status, double elapsed, const Json& extra, std::string& why) {
  unregister_child(pid);
  std::error_code ec;
  fs::remove(dir / "running.json", ec);
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (attempt.resumed && code == 2) {  // resume refused the checkpoint: start the point over
    why = "the checkpoint was refused (" + tail(dir / "log.txt", 1) + "); starting over";
    append_log(dir / "log.txt", why);
    fs::remove(dir / "checkpoint.h5", ec);
    fs::remove(dir / "summary.json.tmp", ec);
    return PointEnd::restart;
  }
  const Json summary = parse_json_file(dir / "summary.json.tmp");
  const bool ok = code == 0 && summary.is_object() && summary.value("completed", false) == true;
  // 130/143: the run was stopped by SIGINT/SIGTERM, or killed by it before its handler was up.
  const bool interrupted = !ok && (code == 128 + SIGINT || code == 128 + SIGTERM);
  Json st;
  st["status"] = ok ? "ok" : interrupted ? "interrupted" : "failed";
  st["exit_code"] = code;
  st["elapsed_seconds"] = elapsed;
  st["resumed"] = attempt.resumed;
  for (const auto& [k, v] : extra.items()) st[k] = v;
  PointEnd end = ok ? PointEnd::ok : interrupted ? PointEnd::interrupted : PointEnd::failed;
  if (ok) {
    fs::rename(dir / "summary.json.tmp", dir / "summary.json");
    why.clear();
  } else {
    if (fs::exists(dir / "summary.json.tmp", ec))
      fs::rename(dir / "summary.json.tmp", dir / "summary.failed.json", ec);
    if (interrupted) {
      why = std::string("stopped by ") + (code == 128 + SIGINT ? "SIGINT" : "SIGTERM") +
            (fs::exists(dir / "checkpoint.h5", ec) ? "; a rerun continues it from checkpoint.h5"
                                                   : "");
      st["interrupted"] = code == 128 + SIGINT ? "SIGINT" : "SIGTERM";
      st["error"] = why;
    } else {
      why = WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                : "exit code " + std::to_string(code);
      if (code == 0) why += " but the summary does not say \"completed\": true";
      const std::string log_tail = tail(dir / "log.txt", 20);
      st["error"] = why + (log_tail.empty() ? "" : ": " + tail(dir / "log.txt", 1));
      std::ofstream err(dir / "error.txt");
      err << p.name << ": " << why << "\n--- last lines of log.txt ---\n" << log_tail << "\n";
      why = st["error"].get<std::string>();
    }
  }
  write_atomically(dir / "status.json", st.dump(2) + "\n");
  return end;
}

void forward_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int stop_signal() { return static_cast<int>(g_stop); }

}  // namespace vibrodem::driver
