// `vibrodem sweep --status DIR` (include/vibrodem/driver/sweep_status.hpp).
#include "vibrodem/driver/sweep_status.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <ctime>

#include "sweep_files.hpp"
#include "vibrodem/driver/cost_model.hpp"
#include "vibrodem/driver/sweep.hpp"

namespace vibrodem {

using driver::host_name;
using driver::Json;
using driver::parse_json_file;
namespace fs = std::filesystem;

namespace {

enum class State { kDone, kRunning, kFailed, kLeft };

struct PointStatus {
  std::string name;
  State state = State::kLeft;
  double predicted = 0.0;  // 0: the point's scene could not be loaded
  double actual = -1.0;    // finished points: the process's seconds (status.json)
  double running_for = -1.0;
  std::string note;
};

// Seconds since the epoch of running.json's "start": a number, or ISO 8601 UTC text.
double start_seconds(const Json& start) {
  if (start.is_number()) return start.get<double>();
  if (!start.is_string()) return -1.0;
  std::tm tm{};
  const std::string s = start.get<std::string>();
  if (!strptime(s.c_str(), "%Y-%m-%dT%H:%M:%S", &tm)) return -1.0;
  return static_cast<double>(timegm(&tm));
}

// Is the process of running.json alive on this host? kill(pid, 0): no signal, only the check.
bool alive(const Json& running, std::string& note) {
  if (!running.is_object() || !running.contains("pid") || !running["pid"].is_number_integer())
    return false;
  const long pid = running["pid"].get<long>();
  const std::string host = running.value("host", std::string());
  if (!host.empty() && host != host_name()) {
    note = "running.json from host " + host + " (pid " + std::to_string(pid) + " not checked)";
    return true;  // cannot be checked from here: believed
  }
  const bool up = pid > 0 && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM);
  if (!up) note = "stale running.json: pid " + std::to_string(pid) + " is not running";
  return up;
}

const char* state_name(State s) {
  switch (s) {
    case State::kDone:
      return "done";
    case State::kRunning:
      return "running";
    case State::kFailed:
      return "failed";
    case State::kLeft:
      return "left";
  }
  return "?";
}

}  // namespace

void print_sweep_status(const std::string& dir_text, const SweepStatusOptions& options) {
  const fs::path dir(dir_text);
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw SweepError(dir_text +
                     ": not a folder (expected a sweep output folder holding points.json)");
  const Json points = parse_json_file(dir / "points.json");
  if (!points.is_array())
    throw SweepError(dir_text + ": not a sweep output folder: " +
                     (fs::exists(dir / "points.json", ec)
                          ? "points.json does not parse as a list of points"
                          : "no points.json (vibrodem sweep writes it)"));
  const Json timing = parse_json_file(dir / "timing.json");
  std::string base;
  for (const Json& p : points)
    if (p.is_object() && p.contains("base")) base = p.value("base", std::string());
  const CostModel model = find_cost_model(options.cost_model, base);
  const int threads = timing.is_object() ? timing.value("threads_per_job", 1) : 1;
  const double now = static_cast<double>(std::time(nullptr));

  std::vector<PointStatus> status;
  for (const Json& p : points) {
    if (!p.is_object() || !p.contains("name"))
      throw SweepError(dir_text + "/points.json: an entry without a name");
    PointStatus s;
    s.name = p.value("name", std::string());
    const fs::path pd = dir / s.name;
    const Json summary = parse_json_file(pd / "summary.json");
    const Json st = parse_json_file(pd / "status.json");
    const Json running = parse_json_file(pd / "running.json");
    std::string note;
    if (summary.is_object() && summary.value("completed", false) == true) {
      s.state = State::kDone;
      // A point continued from a checkpoint timed only its last attempt: not a measure of
      // the model (left out of the ratio below).
      if (st.is_object() && st.contains("elapsed_seconds") && !st.value("resumed", false))
        s.actual = st.value("elapsed_seconds", -1.0);
    } else if (fs::exists(pd / "running.json", ec) && alive(running, note)) {
      s.state = State::kRunning;
      const double t0 = start_seconds(running.value("start", Json()));
      if (t0 > 0) s.running_for = std::max(0.0, now - t0);
    } else if (st.is_object() && st.value("status", std::string()) == "failed") {
      s.state = State::kFailed;
    }
    s.note = note;
    status.push_back(s);
  }
  std::size_t running_count = 0;
  for (const PointStatus& s : status) running_count += s.state == State::kRunning;
  const int jobs =
      std::max<int>(1, running_count > 0 ? static_cast<int>(running_count)
                                         : (timing.is_object() ? timing.value("jobs", 1) : 1));
  // Predictions as the sweep made them: each point next to jobs-1 others.
  for (std::size_t i = 0; i < status.size(); ++i) {
    const Json& p = points[i];
    try {
      std::vector<std::string> overrides;
      for (const Json& o : p.at("overrides")) overrides.push_back(o.get<std::string>());
      const Scene scene = load_scene(p.at("base").get<std::string>(), overrides);
      const Derived d = derive(scene);
      CostQuery q;
      q.particles = scene.particles.count;
      q.random = scene.particles.init == InitKind::kRandom;
      q.gamma = d.gamma;
      q.steps = d.total_steps;
      q.dt = d.dt;
      q.threads = threads;
      q.side_by_side = jobs;
      q.observers = scene.measure.tracers || scene.measure.temperature || scene.measure.slip ||
                    scene.measure.order;
      status[i].predicted = predicted_seconds(model, q);
    } catch (const std::exception& e) {
      if (status[i].note.empty()) status[i].note = std::string("no prediction: ") + e.what();
    }
  }
  // The model corrected by measured progress: finished points' actual / predicted.
  double actual_sum = 0.0, predicted_sum = 0.0;
  std::size_t counts[4] = {};
  for (const PointStatus& s : status) {
    ++counts[static_cast<int>(s.state)];
    if (s.state == State::kDone && s.actual >= 0 && s.predicted > 0) {
      actual_sum += s.actual;
      predicted_sum += s.predicted;
    }
  }
  const double ratio = predicted_sum > 0 ? actual_sum / predicted_sum : 1.0;
  std::vector<double> busy, rest;
  for (const PointStatus& s : status) {
    if (s.state == State::kRunning)
      busy.push_back(std::max(0.0, ratio * s.predicted - std::max(0.0, s.running_for)));
    else if (s.state == State::kLeft || s.state == State::kFailed)
      rest.push_back(ratio * s.predicted);
  }
  std::sort(rest.begin(), rest.end(), std::greater<>());  // the sweep runs the largest first
  const double eta = list_schedule_makespan(rest, jobs, busy);

  std::printf("sweep %s: %zu points: %zu done, %zu running, %zu failed, %zu left\n",
              dir_text.c_str(), status.size(), counts[0], counts[1], counts[2], counts[3]);
  std::printf("cost model %s (calibrated %s)\n", model.source.c_str(), model.date.c_str());
  if (predicted_sum > 0)
    std::printf("finished points: %.1f s actual, %.1f s predicted (ratio %.2f)\n", actual_sum,
                predicted_sum, ratio);
  if (counts[1] + counts[2] + counts[3] == 0)
    std::printf("all points done\n");
  else
    std::printf("ETA %s on %d job%s (failed points counted as to be run again)\n",
                format_duration(eta).c_str(), jobs, jobs == 1 ? "" : "s");
  if (timing.is_object())
    std::printf("timing.json: predicted %s, actual %s over %zu session(s)\n",
                format_duration(timing.value("predicted_seconds", 0.0)).c_str(),
                format_duration(timing.value("actual_seconds", 0.0)).c_str(),
                timing.contains("sessions") ? timing["sessions"].size() : std::size_t{0});
  for (const PointStatus& s : status)
    if (!s.note.empty() && !options.points) std::printf("%s: %s\n", s.name.c_str(), s.note.c_str());
  if (options.points) {
    std::printf("%-40s %-8s %10s %10s  %s\n", "point", "state", "predicted", "actual", "note");
    for (const PointStatus& s : status) {
      char actual[32] = "";
      if (s.actual >= 0)
        std::snprintf(actual, sizeof actual, "%.1fs", s.actual);
      else if (s.running_for >= 0)
        std::snprintf(actual, sizeof actual, "%.0fs so far", s.running_for);
      std::printf("%-40s %-8s %9.1fs %10s  %s\n", s.name.c_str(), state_name(s.state), s.predicted,
                  actual, s.note.c_str());
    }
  }
}

}  // namespace vibrodem
