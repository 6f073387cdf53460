// Files of a sweep's output directory: whole-file reads and atomic writes, JSON that may be
// missing or torn, the finished test of a point, and the host's core count.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vibrodem/driver/sweep.hpp"

namespace vibrodem::driver {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string read_text(const fs::path& path);
// Writes path + ".tmp", then renames it over path (io::write_text_atomically). Issue 13:
// never renamed over a device, FIFO or folder; a write error names the file and cause.
void write_atomically(const fs::path& path, const std::string& text);
// The sweep's output folder: created with its parents; refused (SweepError, exit 2) when a
// part of it is not a folder or it cannot be written.
void create_sweep_folder(const fs::path& out);
// The last `lines` lines of a text file (at most 4 kB).
std::string tail(const fs::path& path, int lines);
// The file's JSON, or null when it is missing or does not parse.
Json parse_json_file(const fs::path& path);
// A point in directory dir is finished: summary.json says "completed": true and point.json
// records the same base and overrides.
bool finished(const Sweep& sweep, const SweepPoint& p, const fs::path& dir);
// A string as a TOML value (a literal string when it can be one), for --set overrides.
std::string quote_toml(const std::string& s);
// CPUs this process may run on.
int core_count();
// This host's name (running.json records it).
std::string host_name();
// The pid of a process on this host that is still running the point of folder dir (its
// running.json names a live process whose command line is that point's run: a child left
// behind by a sweep that was killed with SIGKILL), else 0.
long running_elsewhere(const fs::path& dir);

}  // namespace vibrodem::driver

// One attempt at a point, shared by `vibrodem sweep` (src/driver/sweep.cpp) and the MPI sweep
// (src/cli/mpi_sweep.cpp): the command, the child process, its records.
namespace vibrodem::driver {

struct PointAttempt {
  std::vector<std::string> args;  // argv of the child (args[0] is the executable)
  bool resumed = false;           // continues DIR/checkpoint.h5 (`vibrodem resume`)
};

// `vibrodem run BASE --set ...` of a point from the start: its overrides, the frames or none,
// the sweep's checkpoint keys (checkpoint_periods > 0), --threads (none for threads <= 0: the
// automatic count), --summary DIR/summary.json.tmp.
std::vector<std::string> point_run_command(const Sweep& sweep, const SweepPoint& p, const fs::path& dir,
                                           const std::string& exe, int threads);

// Gets DIR ready for an attempt and says what to run: a resume when checkpoints are on and
// DIR/checkpoint.h5 was left by a run of the same overrides (point.json), else a fresh run
// (a checkpoint of other overrides is deleted). Stale summaries and error.txt are removed and
// point.json is written (with `extra` merged in). `fresh` forces a fresh run.
PointAttempt prepare_point(const Sweep& sweep, const SweepPoint& p, const fs::path& dir, const std::string& exe,
                           int threads, const Json& extra, bool fresh = false);

// Starts args as a child in its own process group (a terminal's Ctrl-C reaches it once, through
// the sweep, which forwards it), stdout and stderr appended to log. Registers the pid with the
// stop-signal forwarding and writes DIR/running.json (pid, host, start time).
pid_t start_point(const PointAttempt& attempt, const fs::path& dir);

enum class PointEnd { ok, failed, interrupted, restart };

// The child `pid` of an attempt has ended with waitpid status `status`: removes DIR/running.json and
// unregisters the pid; restart when a resume was refused (exit 2: the checkpoint is deleted,
// run it fresh); else writes status.json (ok / failed / interrupted), renames the summary
// (summary.json when completed, summary.failed.json otherwise) and, on failure, error.txt.
// `why` gets the error text of a failed or interrupted point.
PointEnd finish_point(const SweepPoint& p, const fs::path& dir, const PointAttempt& attempt, pid_t pid,
                      int status, double elapsed, const Json& extra, std::string& why);

// SIGINT/SIGTERM handlers for a process that runs points: the signal is recorded and passed on
// to every started child (which checkpoints and exits 130/143). Installed once; stop_signal()
// is the first signal received, 0 if none.
void forward_stop_signals();
int stop_signal();

}  // namespace vibrodem::driver
