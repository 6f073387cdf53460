// The sweep's cost model (include/vibrodem/driver/cost_model.hpp).
#include "vibrodem/driver/cost_model.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sweep_files.hpp"
#include "vibrodem/driver/sweep.hpp"
#include "vibrodem_cost_model_data.hpp"  // generated: kCompiledCostModel (CMakeLists.txt)

namespace vibrodem {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const char* regime_name(CostRegime r) {
  switch (r) {
    case CostRegime::kResting:
      return "resting";
    case CostRegime::kBouncing:
      return "bouncing";
    case CostRegime::kConvecting:
      return "convecting";
  }
  return "?";
}

CostRegime CostModel::regime(double gamma) const {
  if (gamma >= convecting_from) return CostRegime::kConvecting;
  if (gamma >= bouncing_from) return CostRegime::kBouncing;
  return CostRegime::kResting;
}

CostModel CostModel::parse(const std::string& json_text, const std::string& source) {
  CostModel m;
  m.source = source;
  try {
    const Json j = Json::parse(json_text);
    if (j.contains("machine")) {
      const Json& mc = j["machine"];
      m.machine =
          mc.value("cpu", std::string()) + ", " + std::to_string(mc.value("cores", 0)) + " cores";
      m.load = mc.value("load_average_before", std::string()) + " / " +
               mc.value("load_average_after", std::string());
    }
    m.date = j.value("date", std::string());
    if (j.contains("regimes")) {
      m.bouncing_from = j["regimes"].value("bouncing_from_gamma", m.bouncing_from);
      m.convecting_from = j["regimes"].value("convecting_from_gamma", m.convecting_from);
    }
    for (const Json& e : j.at("ns_per_particle_step")) {
      Entry x;
      x.random = e.at("init").get<std::string>() == "random";
      x.n = e.at("N").get<int>();
      x.gamma = e.at("gamma").get<double>();
      x.ns = e.at("ns_per_particle_step").get<double>();
      if (x.n <= 0 || !(x.ns > 0))
        throw CostModelError(source + ": a table entry with N or ns <= 0");
      m.table.push_back(x);
    }
    if (j.contains("pour_seconds"))
      for (const Json& e : j["pour_seconds"])
        m.pour_seconds.emplace_back(e.at("N").get<int>(), e.at("seconds").get<double>());
    std::sort(m.pour_seconds.begin(), m.pour_seconds.end());
    m.reference_dt = j.at("reference").at("dt").get<double>();
    m.startup_seconds = j.value("startup_seconds", 0.0);
    if (j.contains("side_by_side")) m.side_by_side_factor = j["side_by_side"].value("factor", 1.0);
    if (j.contains("threads")) m.two_thread_speedup = j["threads"].value("speedup", 1.0);
    m.observers_off_factor = j.value("observers_off_factor", 1.0);
    // A calibration on a busy machine can measure anything; the model keeps what cannot be
    // otherwise: observers only add work, a second thread never makes a run slower than one
    // thread would be (thread_speedup), running side by side never speeds a job up (contention).
    m.observers_off_factor = std::min(1.0, m.observers_off_factor);
    m.note = j.value("note", std::string());
  } catch (const Json::exception& e) {
    throw CostModelError(source +
                         ": not a cost model (tools/calibrate_cost.sh writes one): " + e.what());
  }
  if (std::none_of(m.table.begin(), m.table.end(), [](const Entry& e) { return !e.random; }))
    throw CostModelError(source + ": the cost model has no crystal entries");
  return m;
}

namespace {

// Linear interpolation of y in log x through sorted (x, y); flat beyond the ends.
double interpolate_log(const std::vector<std::pair<double, double>>& xy, double x) {
  if (xy.empty()) return 0.0;
  if (x <= xy.front().first) return xy.front().second;
  if (x >= xy.back().first) return xy.back().second;
  const auto hi = std::lower_bound(xy.begin(), xy.end(), std::make_pair(x, -1e300));
  const auto lo = hi - 1;
  const double t = std::log(x / lo->first) / std::log(hi->first / lo->first);
  return lo->second + t * (hi->second - lo->second);
}

// Crystal ns per particle-step at (N, Gamma): in N along each measured Gamma, then in Gamma
// between the measured Gammas of the same regime (the cost changes in steps at the regime
// boundaries, so values are not carried across them); nearest measured Gamma beyond them.
double crystal_ns(const CostModel& m, int n, double gamma) {
  std::map<double, std::vector<std::pair<double, double>>> by_gamma;
  for (const auto& e : m.table)
    if (!e.random) by_gamma[e.gamma].emplace_back(e.n, e.ns);
  std::vector<std::pair<double, double>> along;  // gamma -> ns at n
  const CostRegime want = m.regime(gamma);
  for (auto& [g, xy] : by_gamma)
    if (m.regime(g) == want) {
      std::sort(xy.begin(), xy.end());
      along.emplace_back(g, interpolate_log(xy, n));
    }
  if (along.empty()) {  // no probe in this regime: the nearest Gamma measured
    double best = 0.0, dist = 1e300;
    for (const auto& [g, xy] : by_gamma)
      if (std::abs(g - gamma) < dist) dist = std::abs(g - gamma), best = g;
    auto xy = by_gamma[best];
    std::sort(xy.begin(), xy.end());
    return interpolate_log(xy, n);
  }
  if (gamma <= along.front().first) return along.front().second;
  if (gamma >= along.back().first) return along.back().second;
  for (std::size_t i = 1; i < along.size(); ++i)
    if (gamma <= along[i].first) {
      const double t = (gamma - along[i - 1].first) / (along[i].first - along[i - 1].first);
      return along[i - 1].second + t * (along[i].second - along[i - 1].second);
    }
  return along.back().second;
}

// A random bed's time loop against a crystal's of the same N and Gamma: the geometric mean
// of the measured ratios in the regime (all regimes' when none was measured there).
double random_factor(const CostModel& m, CostRegime r) {
  double sum = 0.0, sum_all = 0.0;
  int count = 0, count_all = 0;
  for (const auto& e : m.table)
    if (e.random) {
      const double lr = std::log(e.ns / crystal_ns(m, e.n, e.gamma));
      sum_all += lr, ++count_all;
      if (m.regime(e.gamma) == r) sum += lr, ++count;
    }
  if (count > 0) return std::exp(sum / count);
  return count_all > 0 ? std::exp(sum_all / count_all) : 1.0;
}

// Seconds of the random pour of n disks at the reference dt: log-log interpolation, and the
// power law of the last two sizes beyond them (the pour grows faster than N).
double pour_seconds(const CostModel& m, int n) {
  const auto& p = m.pour_seconds;
  if (p.empty()) return 0.0;
  if (p.size() == 1) return p[0].second * n / p[0].first;
  std::size_t i = 1;
  while (i + 1 < p.size() && n > p[i].first) ++i;
  const double x0 = p[i - 1].first, x1 = p[i].first;
  const double y0 = std::max(p[i - 1].second, 1e-6), y1 = std::max(p[i].second, 1e-6);
  double exponent = std::log(y1 / y0) / std::log(x1 / x0);
  exponent = std::clamp(exponent, 1.0, 3.0);  // noise in two short pours: keep the law sane
  if (n <= x0) return y0 * static_cast<double>(n) / x0;
  return y0 * std::pow(n / x0, exponent);
}

double thread_speedup(const CostModel& m, int threads) {
  return std::max(1.0, 1.0 + (threads - 1) * (m.two_thread_speedup - 1.0));
}

double contention(const CostModel& m, const CostQuery& q) {
  double f = q.side_by_side > 1 ? std::max(1.0, m.side_by_side_factor) : 1.0;
  const int demand = std::max(1, q.side_by_side) * std::max(1, q.threads);
  if (q.cores > 0 && demand > q.cores) f *= static_cast<double>(demand) / q.cores;
  return f;
}

}  // namespace

double predicted_ns_per_particle_step(const CostModel& m, const CostQuery& q) {
  double ns = crystal_ns(m, std::max(1, q.particles), q.gamma);
  if (q.random) ns *= random_factor(m, m.regime(q.gamma));
  if (!q.observers) ns *= m.observers_off_factor;
  return ns * contention(m, q) / thread_speedup(m, q.threads);
}

double predicted_seconds(const CostModel& m, const CostQuery& q) {
  const double loop =
      predicted_ns_per_particle_step(m, q) * 1e-9 * q.particles * static_cast<double>(q.steps);
  double pour = 0.0;
  if (q.random) {
    pour = pour_seconds(m, q.particles) * contention(m, q) / thread_speedup(m, q.threads);
    if (q.dt > 0 && m.reference_dt > 0) pour *= m.reference_dt / q.dt;
  }
  return m.startup_seconds + pour + loop;
}

CostModel compiled_cost_model() {
  return CostModel::parse(kCompiledCostModel, std::string("compiled-in (") +
                                                  kCompiledCostModelSource + " at build time)");
}

CostModel find_cost_model(const std::string& file, const std::string& sweep_base) {
  auto read = [](const fs::path& p) { return CostModel::parse(driver::read_text(p), p.string()); };
  std::error_code ec;
  if (!file.empty()) {
    if (!fs::is_regular_file(file, ec)) throw CostModelError(file + ": no such cost model file");
    return read(file);
  }
  if (!sweep_base.empty()) {
    const fs::path next = fs::path(sweep_base).parent_path() / "cost_model.json";
    if (fs::is_regular_file(next, ec)) return read(next);
  }
  std::vector<fs::path> roots;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  for (fs::path p = exe.parent_path(); !p.empty() && p != p.root_path(); p = p.parent_path())
    roots.push_back(p);
  for (fs::path p = fs::current_path(ec); !p.empty() && p != p.root_path(); p = p.parent_path())
    roots.push_back(p);
  for (const fs::path& r : roots)
    if (fs::is_regular_file(r / "perf_configs/cost_model.json", ec) &&
        fs::is_regular_file(r / "tools/calibrate_cost.sh", ec))
      return read(r / "perf_configs/cost_model.json");
  return compiled_cost_model();
}

double list_schedule_makespan(const std::vector<double>& durations, int workers,
                              std::vector<double> busy_until) {
  busy_until.resize(static_cast<std::size_t>(std::max(1, workers)), 0.0);
  for (double d : durations) {
    auto free_first = std::min_element(busy_until.begin(), busy_until.end());
    *free_first += d;
  }
  return *std::max_element(busy_until.begin(), busy_until.end());
}

CostQuery cost_query(const Sweep& sweep, const SweepPoint& point, int threads, int side_by_side,
                     int cores) {
  CostQuery q;
  q.particles = point.particles;
  q.random = point.init == "random";
  q.gamma = point.derived.gamma;
  q.steps = point.derived.total_steps;
  q.dt = point.derived.dt;
  q.threads = threads;
  q.side_by_side = side_by_side;
  q.cores = cores;
  try {  // the observers are not on SweepPoint: from the point's scene (already validated once)
    const Scene s = load_scene(sweep.base, point.overrides);
    q.observers = s.measure.tracers || s.measure.temperature || s.measure.slip || s.measure.order;
  } catch (const std::exception&) {
    q.observers = true;
  }
  return q;
}

SweepPrediction predict_sweep(const Sweep& sweep, const CostModel& model, int jobs, int threads,
                              bool skip_finished, int cores) {
  SweepPrediction r;
  r.jobs = std::max(1, jobs);
  r.threads = std::max(1, threads);
  if (cores <= 0) cores = driver::core_count();
  r.seconds.assign(sweep.points.size(), 0.0);
  for (std::size_t i = 0; i < sweep.points.size(); ++i)
    if (!skip_finished || !sweep_point_finished(sweep, sweep.points[i])) r.order.push_back(i);
  // The sweep's run order: largest particles x steps first, grid order among equals.
  std::stable_sort(r.order.begin(), r.order.end(), [&](std::size_t a, std::size_t b) {
    return sweep.points[a].cost > sweep.points[b].cost;
  });
  const int side = std::min<int>(r.jobs, std::max<std::size_t>(1, r.order.size()));
  std::vector<double> durations;
  for (std::size_t i : r.order) {
    r.seconds[i] =
        predicted_seconds(model, cost_query(sweep, sweep.points[i], r.threads, side, cores));
    durations.push_back(r.seconds[i]);
    r.total_seconds += r.seconds[i];
  }
  r.makespan_seconds = list_schedule_makespan(durations, r.jobs);
  return r;
}

std::string format_duration(double s) {
  char buf[64];
  if (!(s >= 0)) s = 0;
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  } else if (s < 3600) {
    const long t = std::lround(s);
    std::snprintf(buf, sizeof buf, "%ld min %ld s", t / 60, t % 60);
  } else {
    const long t = std::lround(s / 60);
    std::snprintf(buf, sizeof buf, "%ld h %ld min", t / 60, t % 60);
  }
  return buf;
}

}  // namespace vibrodem
