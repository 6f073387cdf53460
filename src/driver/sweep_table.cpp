// The sweep's tables: results.csv (one row per point from its summary.json and status.json),
// aggregate.csv (the seeds of each physical point pooled) and series.csv (per-period series).
#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <sstream>

#include "sweep_files.hpp"
#include "vibrodem/driver/sweep_aggregate.hpp"

namespace vibrodem {

using driver::finished;
using driver::Json;
using driver::parse_json_file;
using driver::write_atomically;
namespace fs = std::filesystem;

namespace {

// The observables the run's summary carries (docs/model.md, measurements); listed first in the
// table, in this order, even when no point has them (empty columns).
const char* const kObservables[] = {"s_c",    "s_b",          "convecting",   "bouncing",
                                    "T_g_star", "p_s",        "p_s_stderr",   "slip_periods",
                                    "hexagonal_fraction", "slips_total", "disk_periods"};
constexpr const char* kSeedKey = "particles.seed";
// Summed in aggregate.csv (slip counts), not averaged.
const std::set<std::string> kSummed = {"slips_total", "disk_periods"};
// The per-period series of a run's summary, in series.csv's column order.
const char* const kSeries[] = {"time", "p_s", "s_c", "T_g_star", "hexagonal_fraction"};

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string json_cell(const Json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return number(v.get<double>());
  if (v.is_string()) return v.get<std::string>();
  return "";  // null, arrays, objects: not a table cell
}


std::string opt_number(const std::optional<double>& v) { return v ? number(*v) : std::string(); }

std::string unquoted(const std::string& toml) {
  if (toml.size() >= 2 && (toml[0] == '\'' || toml[0] == '"')) return toml.substr(1, toml.size() - 2);
  return toml;
}

std::optional<double> json_number(const Json& obj, const std::string& key) {
  if (!obj.is_object() || !obj.contains(key)) return std::nullopt;
  const Json& v = obj[key];
  if (v.is_number()) return v.get<double>();
  return std::nullopt;
}

// One point as the tables need it.
struct PointRow {
  const SweepPoint* point;
  Json summary, status;
  std::string state;  // ok, failed, interrupted or pending (never started)
};

// aggregate.csv: the points grouped by every grid value but the seed, in order of first appearance.
void write_aggregate(const Sweep& sweep, const std::vector<PointRow>& rows,
                     const std::vector<std::string>& observables) {
  std::vector<std::string> numbers, verdicts;
  for (const std::string& o : observables) {
    if (kSummed.count(o)) continue;
    bool is_bool = o == "convecting" || o == "bouncing", is_number = !is_bool && o != "p_s_series" && o != "s_b_profile";
    for (const PointRow& r : rows) {
      const Json& s = r.summary;
      if (!s.is_object() || !s.contains("observables") || !s["observables"].contains(o)) continue;
      const Json& v = s["observables"][o];
      if (v.is_boolean()) is_bool = true, is_number = false;
      if (v.is_array() || v.is_object() || v.is_string()) is_number = false;
    }
    if (is_bool)
      verdicts.push_back(o);
    else if (is_number)
      numbers.push_back(o);
  }
  numbers.insert(numbers.end(), {"wall_seconds", "ns_per_particle_step"});

  std::vector<std::string> groups;
  std::map<std::string, std::vector<const PointRow*>> members;
  for (const PointRow& r : rows) {
    if (!members.count(r.point->group)) groups.push_back(r.point->group);
    members[r.point->group].push_back(&r);
  }
  std::ostringstream csv;
  csv << "point";
  for (const auto& g : sweep.grid)
    if (g.first != kSeedKey) csv << "," << csv_field(g.first);
  csv << ",n_seeds,n_ok,seeds,N,init,Gamma,K_m,N_l";
  for (const std::string& x : numbers) csv << "," << csv_field(x + "_mean") << "," << csv_field(x + "_sem");
  for (const std::string& x : verdicts) csv << "," << csv_field(x + "_fraction");
  csv << ",slips_total,disk_periods,p_s_pooled,p_s_pooled_err,p_s_upper95\n";
  for (const std::string& group : groups) {
    const std::vector<const PointRow*>& m = members[group];
    std::vector<SeedResult> seeds;
    std::string seed_list;
    for (const PointRow* r : m) {
      SeedResult sr;
      sr.ok = r->state == "ok";
      const Json obs = r->summary.is_object() && r->summary.contains("observables") ? r->summary["observables"] : Json();
      for (const std::string& x : numbers)
        if (const auto v = json_number(obs, x)) sr.numbers[x] = *v;
      // The run's own time and speed, all segments of a resumed point (as in results.csv).
      for (const auto& [col, all, segment] :
           {std::tuple{"wall_seconds", "total_wall_seconds", "wall_seconds"},
            std::tuple{"ns_per_particle_step", "total_ns_per_particle_step", "ns_per_particle_step"}}) {
        auto v = json_number(r->summary, all);
        if (!v) v = json_number(r->summary, segment);
        if (v) sr.numbers[col] = *v;
      }
      for (const std::string& x : verdicts)
        if (obs.is_object() && obs.contains(x) && obs[x].is_boolean()) sr.verdicts[x] = obs[x].get<bool>();
      if (const auto c = slip_counts(json_number(obs, "slips_total"), json_number(obs, "disk_periods"),
                                     json_number(obs, "p_s"), json_number(obs, "bulk_disks"),
                                     json_number(obs, "slip_periods"))) {
        sr.slips_total = c->slips_total;
        sr.disk_periods = c->disk_periods;
      }
      seeds.push_back(std::move(sr));
      for (const auto& [k, v] : r->point->values)
        if (k == kSeedKey) seed_list += (seed_list.empty() ? "" : ";") + unquoted(v);
    }
    const SeedAggregate a = aggregate_seeds(seeds, numbers, verdicts);
    const SweepPoint& first = *m.front()->point;
    csv << csv_field(group);
    for (const auto& [k, v] : first.values)
      if (k != kSeedKey) csv << "," << csv_field(unquoted(v));
    csv << "," << a.n << "," << a.n_ok << "," << csv_field(seed_list) << "," << first.particles << ","
        << first.init << "," << number(first.derived.gamma) << "," << number(first.derived.k_m) << ","
        << number(first.derived.n_layers);
    for (const std::string& x : numbers) csv << "," << opt_number(a.mean.at(x)) << "," << opt_number(a.sem.at(x));
    for (const std::string& x : verdicts) csv << "," << opt_number(a.fraction.at(x));
    csv << "," << (a.slips_total ? std::to_string(*a.slips_total) : "") << ","
        << (a.disk_periods ? std::to_string(*a.disk_periods) : "") << "," << opt_number(a.p_pooled) << ","
        << opt_number(a.p_pooled_err) << "," << opt_number(a.p_upper95) << "\n";
  }
  write_atomically(fs::path(sweep.output) / "aggregate.csv", csv.str());
}

// series.csv: the "series" arrays of every finished point's summary, one row per period.
void write_series(const Sweep& sweep, const std::vector<PointRow>& rows) {
  std::ostringstream csv;
  csv << "point";
  for (const auto& g : sweep.grid) csv << "," << csv_field(g.first);
  csv << ",period";
  for (const char* c : kSeries) csv << "," << c;
  csv << "\n";
  for (const PointRow& r : rows) {
    if (r.state != "ok" || !r.summary.contains("series") || !r.summary["series"].is_object()) continue;
    const Json& series = r.summary["series"];
    const Json periods = series.value("period", Json::array());
    if (!periods.is_array()) continue;
    std::string prefix = csv_field(r.point->name);
    for (const auto& [k, v] : r.point->values) prefix += "," + csv_field(unquoted(v));
    for (std::size_t i = 0; i < periods.size(); ++i) {
      csv << prefix << "," << json_cell(periods[i]);
      for (const char* c : kSeries) {
        const Json col = series.value(c, Json());
        csv << "," << (col.is_array() && i < col.size() ? json_cell(col[i]) : std::string());
      }
      csv << "\n";
    }
  }
  write_atomically(fs::path(sweep.output) / "series.csv", csv.str());
}

}  // namespace

bool sweep_point_finished(const Sweep& sweep, const SweepPoint& point) {
  return finished(sweep, point, fs::path(sweep.output) / point.name);
}

void write_sweep_table(const Sweep& sweep, SweepReport& report) {
  const fs::path out(sweep.output);
  // The table: one row per point in grid order.
  std::vector<PointRow> rows;
  std::vector<std::string> observables(std::begin(kObservables), std::end(kObservables));
  for (const SweepPoint& p : sweep.points) {
    const fs::path dir = out / p.name;
    PointRow r{&p, parse_json_file(dir / "summary.json"), parse_json_file(dir / "status.json"), ""};
    const bool ok = r.summary.is_object() && finished(sweep, p, dir);
    if (!r.summary.is_object()) r.summary = parse_json_file(dir / "summary.failed.json");
    const std::string recorded = r.status.is_object() ? r.status.value("status", "") : "";
    r.state = ok ? "ok" : recorded == "interrupted" ? "interrupted" : recorded.empty() ? "pending" : "failed";
    const Json& s = r.summary;
    if (s.is_object() && s.contains("observables") && s["observables"].is_object())
      for (const auto& [k, v] : s["observables"].items())
        if (std::find(observables.begin(), observables.end(), k) == observables.end()) observables.push_back(k);
    rows.push_back(std::move(r));
  }
  std::ostringstream csv;
  csv << "point";
  for (const auto& g : sweep.grid) csv << "," << csv_field(g.first);
  csv << ",status,exit_code,N,init,steps,wall_seconds,elapsed_seconds,ns_per_particle_step,Gamma,K_m,N_l";
  csv << ",predicted_seconds";  // the cost model's, written into status.json by the sweep
  for (const std::string& o : observables) csv << "," << csv_field(o);
  csv << ",error\n";
  std::size_t failed_rows = 0, interrupted_rows = 0;
  for (const PointRow& r : rows) {
    const SweepPoint& p = *r.point;
    const Json& s = r.summary;
    const Json& st = r.status;
    if (r.state == "failed") ++failed_rows;
    if (r.state == "interrupted") ++interrupted_rows;
    auto field = [](const Json& j, const char* key) {
      return j.is_object() && j.contains(key) ? json_cell(j[key]) : std::string();
    };
    csv << csv_field(p.name);
    for (const auto& [k, v] : p.values) csv << "," << csv_field(unquoted(v));
    // A point resumed from a checkpoint: steps counts all its segments, so the wall time and
    // speed are those of all segments too (older summaries have only the segment's).
    auto total = [&](const Json& j, const char* all, const char* segment) {
      return j.is_object() && j.contains(all) ? json_cell(j[all]) : field(j, segment);
    };
    csv << "," << r.state << "," << field(st, "exit_code") << "," << p.particles << "," << p.init << ","
        << field(s, "steps") << "," << total(s, "total_wall_seconds", "wall_seconds") << ","
        << field(st, "elapsed_seconds") << "," << total(s, "total_ns_per_particle_step", "ns_per_particle_step")
        << "," << number(p.derived.gamma) << "," << number(p.derived.k_m) << "," << number(p.derived.n_layers);
    csv << "," << field(st, "predicted_seconds");
    const Json obs = s.is_object() && s.contains("observables") ? s["observables"] : Json();
    for (const std::string& o : observables) csv << "," << csv_field(field(obs, o.c_str()));
    csv << "," << csv_field(r.state == "ok" ? std::string() : field(st, "error")) << "\n";
  }
  report.table = (out / "results.csv").string();
  write_atomically(report.table, csv.str());
  write_aggregate(sweep, rows, observables);
  write_series(sweep, rows);
  report.failed = failed_rows;
  report.interrupted = interrupted_rows;
}

}  // namespace vibrodem
