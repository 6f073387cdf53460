// The sweep's results.csv: one row per point from its summary.json and status.json.
#include <algorithm>
#include <cstdio>
#include <sstream>

#include "sweep_files.hpp"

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
                                    "hexagonal_fraction"};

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

}  // namespace

bool sweep_point_finished(const Sweep& sweep, const SweepPoint& point) {
  return finished(sweep, point, fs::path(sweep.output) / point.name);
}

void write_sweep_table(const Sweep& sweep, SweepReport& report) {
  const fs::path out(sweep.output);
  // The table: one row per point in grid order.
  std::vector<Json> summaries, statuses;
  std::vector<std::string> observables(std::begin(kObservables), std::end(kObservables));
  for (const SweepPoint& p : sweep.points) {
    const fs::path dir = out / p.name;
    Json s = parse_json_file(dir / "summary.json");
    if (!s.is_object()) s = parse_json_file(dir / "summary.failed.json");
    summaries.push_back(s);
    statuses.push_back(parse_json_file(dir / "status.json"));
    if (s.is_object() && s.contains("observables") && s["observables"].is_object())
      for (const auto& [k, v] : s["observables"].items())
        if (std::find(observables.begin(), observables.end(), k) == observables.end()) observables.push_back(k);
  }
  std::ostringstream csv;
  csv << "point";
  for (const auto& g : sweep.grid) csv << "," << csv_field(g.first);
  csv << ",status,exit_code,N,init,steps,wall_seconds,elapsed_seconds,ns_per_particle_step,Gamma,K_m,N_l";
  csv << ",predicted_seconds";  // the cost model's, written into status.json by the sweep
  for (const std::string& o : observables) csv << "," << csv_field(o);
  csv << ",error\n";
  std::size_t failed_rows = 0;
  for (std::size_t i = 0; i < sweep.points.size(); ++i) {
    const SweepPoint& p = sweep.points[i];
    const Json& s = summaries[i];
    const Json& st = statuses[i];
    const bool ok = fs::exists(out / p.name / "summary.json") && finished(sweep, p, out / p.name);
    if (!ok) ++failed_rows;
    auto field = [](const Json& j, const char* key) {
      return j.is_object() && j.contains(key) ? json_cell(j[key]) : std::string();
    };
    csv << csv_field(p.name);
    for (const auto& [k, v] : p.values) {
      std::string plain = v;
      if (plain.size() >= 2 && (plain[0] == '\'' || plain[0] == '"')) plain = plain.substr(1, plain.size() - 2);
      csv << "," << csv_field(plain);
    }
    // A point resumed from a checkpoint: steps counts all its segments, so the wall time and
    // speed are those of all segments too (older summaries have only the segment's).
    auto total = [&](const Json& j, const char* all, const char* segment) {
      return j.is_object() && j.contains(all) ? json_cell(j[all]) : field(j, segment);
    };
    csv << "," << (ok ? "ok" : "failed") << "," << field(st, "exit_code") << "," << p.particles
        << "," << p.init << "," << field(s, "steps") << ","
        << total(s, "total_wall_seconds", "wall_seconds") << "," << field(st, "elapsed_seconds") << ","
        << total(s, "total_ns_per_particle_step", "ns_per_particle_step") << "," << number(p.derived.gamma) << ","
        << number(p.derived.k_m) << "," << number(p.derived.n_layers);
    csv << "," << field(st, "predicted_seconds");
    const Json obs = s.is_object() && s.contains("observables") ? s["observables"] : Json();
    for (const std::string& o : observables) csv << "," << csv_field(field(obs, o.c_str()));
    csv << "," << csv_field(ok ? std::string() : field(st, "error")) << "\n";
  }
  report.table = (out / "results.csv").string();
  write_atomically(report.table, csv.str());
  report.failed = failed_rows;
}

}  // namespace vibrodem
