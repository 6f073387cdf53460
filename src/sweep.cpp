// Sweep: parse a grid of scene overrides, validate every point, run them as child processes, tabulate.
#include "vibrodem/sweep.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "vibrodem/io/output_path.hpp"
#include "vibrodem/run.hpp"

namespace vibrodem {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// The observables the run's summary carries (SPEC.md "Measurements"); listed first in the
// table, in this order, even when no point has them (empty columns).
const char* const kObservables[] = {"s_c",    "s_b",          "convecting",   "bouncing",
                                    "T_g_star", "p_s",        "p_s_stderr",   "slip_periods",
                                    "hexagonal_fraction"};
constexpr double kNsPerParticleStep = 50.0;  // planning estimate for --dry-run

std::string line_of(const std::string& file, const toml::node& node) {
  const auto& at = node.source().begin;
  return file + ":" + std::to_string(at.line);
}

// The shortest decimal text that reads back as the same double, always TOML float syntax.
std::string float_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string quote_toml(const std::string& s) {
  if (s.find_first_of("'\n\r") == std::string::npos) return "'" + s + "'";
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') { out += "\\n"; continue; }
    if (c == '\r') { out += "\\r"; continue; }
    out += c;
  }
  return out + "\"";
}

// A grid or [set] value as override text (TOML) and as a fragment of a point's name.
struct ValueText {
  std::string toml, name;
};

ValueText value_text(const std::string& file, const std::string& key, const toml::node& node) {
  if (const auto* v = node.as_integer()) {
    const std::string s = std::to_string(v->get());
    return {s, s};
  }
  if (const auto* v = node.as_floating_point()) {
    const std::string s = float_text(v->get());
    return {s, s};
  }
  if (const auto* v = node.as_boolean()) {
    const std::string s = v->get() ? "true" : "false";
    return {s, s};
  }
  if (const auto* v = node.as_string()) return {quote_toml(v->get()), v->get()};
  throw SweepError(line_of(file, node) + ": " + key +
                   ": a value must be a number, a boolean or a string");
}

std::string sanitize(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-') ? c : '-';
  return out.empty() ? "empty" : out;
}

// Flattens nested tables into dotted keys, so `"drive.gamma" = ...` and `drive.gamma = ...`
// (a nested table in TOML) mean the same.
void flatten(const toml::table& table, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* t = node.as_table())
      flatten(*t, key, out);
    else
      out.emplace_back(key, &node);
  }
  // toml++ keeps keys sorted; the file's order is the one a reader expects (first key slowest).
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.second->source().begin;
    const auto& pb = b.second->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Issue 13: never renamed over a device, FIFO or folder; a write error names the file and cause.
void write_atomically(const fs::path& path, const std::string& text) {
  io::write_text_atomically(path.string(), text);
}

// The sweep's output folder: created with its parents; refused (SweepError, exit 2) when a
// part of it is not a folder or it cannot be written.
void create_sweep_folder(const fs::path& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw SweepError(out.string() + ": cannot create the sweep folder: " + ec.message());
  if (!fs::is_directory(out)) throw SweepError(out.string() + ": the sweep output is not a folder");
  try {
    io::check_output_path((out / "points.json").string(), "sweep output");
  } catch (const io::OutputPathError& e) {
    throw SweepError(e.what());
  }
}

// The last `lines` lines of a text file (at most 4 kB).
std::string tail(const fs::path& path, int lines) {
  std::string text = read_text(path);
  if (text.size() > 4096) text = text.substr(text.size() - 4096);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  std::size_t pos = text.size();
  for (int i = 0; i < lines && pos != std::string::npos && pos > 0; ++i) pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos || pos == 0 ? text : text.substr(pos + 1);
}

int core_count() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
}

Json parse_json_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Json();
  try {
    return Json::parse(read_text(path));
  } catch (const Json::exception&) {
    return Json();
  }
}


bool finished(const Sweep& sweep, const SweepPoint& p, const fs::path& dir) {
  const Json summary = parse_json_file(dir / "summary.json");
  if (!summary.is_object() || summary.value("completed", false) != true) return false;
  const Json stored = parse_json_file(dir / "point.json");
  const Json want = sweep_point_record(sweep, p);
  return stored.is_object() && stored.value("base", "") == want["base"] &&
         stored.value("overrides", Json()) == want["overrides"];
}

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

}  // namespace

nlohmann::ordered_json sweep_point_record(const Sweep& sweep, const SweepPoint& p) {
  Json j;
  j["name"] = p.name;
  j["index"] = p.index;
  j["base"] = sweep.base;
  Json values = Json::object();
  for (const auto& [k, v] : p.values) values[k] = v;
  j["values"] = values;
  j["overrides"] = p.overrides;
  return j;
}

Sweep load_sweep(const std::string& path, const std::string& output_override) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& at = e.source().begin;
    throw SweepError(path + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                     ": TOML syntax error: " + std::string(e.description()));
  }
  Sweep sweep;
  sweep.source = path;
  const fs::path here = fs::absolute(fs::path(path)).parent_path();
  static const std::set<std::string> kAllowed = {"base", "output", "frames", "description", "set", "grid"};
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (!kAllowed.count(key))
      throw SweepError(line_of(path, node) + ": unknown key '" + key +
                       "' (a sweep file has base, output, frames, description, [set] and [grid])");
  }
  auto string_key = [&](const char* key, bool required) -> std::string {
    const toml::node* node = root.get(key);
    if (!node) {
      if (required) throw SweepError(path + ": missing key '" + key + "'");
      return "";
    }
    if (!node->is_string()) throw SweepError(line_of(path, *node) + ": " + key + ": expected a string");
    return node->as_string()->get();
  };
  const std::string base = string_key("base", true);
  sweep.base = fs::weakly_canonical(here / base).string();
  if (!fs::is_regular_file(sweep.base))
    throw SweepError(line_of(path, *root.get("base")) + ": base = \"" + base + "\": no such scene file (" +
                     sweep.base + ")");
  const std::string output = string_key("output", output_override.empty());
  sweep.output = output_override.empty() ? fs::weakly_canonical(here / output).string()
                                         : fs::weakly_canonical(fs::absolute(output_override)).string();
  if (const toml::node* node = root.get("frames")) {
    if (!node->is_boolean()) throw SweepError(line_of(path, *node) + ": frames: expected true or false");
    sweep.frames = node->as_boolean()->get();
  }
  string_key("description", false);

  std::map<std::string, std::string> line_of_key;
  if (const toml::node* node = root.get("set")) {
    if (!node->is_table()) throw SweepError(line_of(path, *node) + ": set: expected a table [set]");
    std::vector<std::pair<std::string, const toml::node*>> flat;
    flatten(*node->as_table(), "", flat);
    for (const auto& [key, value] : flat) {
      sweep.set.emplace_back(key, value_text(path, "set." + key, *value).toml);
      line_of_key[key] = line_of(path, *value);
    }
  }
  std::vector<std::vector<ValueText>> grid_values;
  if (const toml::node* node = root.get("grid")) {
    if (!node->is_table()) throw SweepError(line_of(path, *node) + ": grid: expected a table [grid]");
    std::vector<std::pair<std::string, const toml::node*>> flat;
    flatten(*node->as_table(), "", flat);
    for (const auto& [key, value] : flat) {
      const std::string where = line_of(path, *value);
      if (line_of_key.count(key))
        throw SweepError(where + ": grid." + key + ": also given in [set] (" + line_of_key[key] + ")");
      const toml::array* list = value->as_array();
      if (!list || list->empty())
        throw SweepError(where + ": grid." + key + ": expected a non-empty list of values");
      std::vector<ValueText> texts;
      std::vector<std::string> tomls;
      for (const toml::node& v : *list) {
        texts.push_back(value_text(path, "grid." + key, v));
        tomls.push_back(texts.back().toml);
      }
      sweep.grid.emplace_back(key, tomls);
      grid_values.push_back(std::move(texts));
      line_of_key[key] = where;
    }
  }

  // Each key alone against the base scene, so an unknown key is reported at its line.
  auto check_key = [&](const std::string& key, const std::string& value) {
    try {
      load_scene(sweep.base, {key + "=" + value});
    } catch (const SceneError& e) {
      const std::string msg = e.what();
      if (msg.find("unknown key") != std::string::npos)
        throw SweepError(line_of_key[key] + ": " + key + ": " + msg);
    }
  };
  for (const auto& [key, value] : sweep.set) check_key(key, value);
  for (const auto& [key, values] : sweep.grid) check_key(key, values.front());

  // Short names: the key's last part unless two grid keys share it.
  std::vector<std::string> labels;
  for (const auto& [key, values] : sweep.grid) {
    std::string leaf = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
    int same = 0;
    for (const auto& other : sweep.grid) {
      const std::string& o = other.first;
      if (o.substr(o.rfind('.') == std::string::npos ? 0 : o.rfind('.') + 1) == leaf) ++same;
    }
    std::string label = same > 1 ? key : leaf;
    labels.push_back(sanitize(label));
  }

  std::size_t total = 1;
  for (const auto& g : grid_values) total *= g.size();
  std::set<std::string> names;
  std::vector<std::string> base_overrides;
  for (const auto& [k, v] : sweep.set) base_overrides.push_back(k + "=" + v);
  for (std::size_t index = 0; index < total; ++index) {
    SweepPoint p;
    p.index = index;
    p.overrides = base_overrides;
    std::size_t rest = index;
    std::vector<std::size_t> pick(grid_values.size());
    for (std::size_t g = grid_values.size(); g-- > 0;) {
      pick[g] = rest % grid_values[g].size();
      rest /= grid_values[g].size();
    }
    for (std::size_t g = 0; g < grid_values.size(); ++g) {
      const ValueText& v = grid_values[g][pick[g]];
      const std::string& key = sweep.grid[g].first;
      p.values.emplace_back(key, v.toml);
      p.overrides.push_back(key + "=" + v.toml);
      const bool text = v.toml.size() > 0 && (v.toml[0] == '\'' || v.toml[0] == '"');
      p.name += (p.name.empty() ? "" : "_") + labels[g] + (text ? "-" : "") + sanitize(v.name);
    }
    if (p.name.empty()) p.name = "base";
    if (names.count(p.name)) p.name += "-i" + std::to_string(index);
    names.insert(p.name);
    try {
      const Scene scene = load_scene(sweep.base, p.overrides);
      p.derived = derive(scene);
      p.init = scene.particles.init == InitKind::kCrystalA   ? "crystal-a"
               : scene.particles.init == InitKind::kCrystalB ? "crystal-b"
               : scene.particles.init == InitKind::kRandom   ? "random"
                                                             : "list";
      p.particles = scene.particles.count;
      p.cost = static_cast<double>(scene.particles.count) * static_cast<double>(p.derived.total_steps);
    } catch (const SceneError& e) {
      std::string given;
      for (const auto& [k, v] : p.values) given += (given.empty() ? "" : ", ") + k + "=" + v;
      throw SweepError(path + ": point " + p.name + " (" + given + ") is invalid: " + e.what());
    }
    sweep.points.push_back(std::move(p));
  }
  return sweep;
}

SweepReport run_sweep(const Sweep& sweep, const SweepOptions& options) {
  SweepReport report;
  report.points = sweep.points.size();
  const double start = wall_clock();
  const int threads = std::max(1, options.threads_per_job);
  const int jobs = options.jobs > 0 ? options.jobs : std::max(1, core_count() / threads);
  const std::string exe = options.executable.empty() ? "/proc/self/exe" : options.executable;
  const fs::path out(sweep.output);

  std::vector<const SweepPoint*> order;
  for (const SweepPoint& p : sweep.points) order.push_back(&p);
  std::stable_sort(order.begin(), order.end(),
                   [](const SweepPoint* a, const SweepPoint* b) { return a->cost > b->cost; });

  auto command = [&](const SweepPoint& p, const fs::path& dir) {
    std::vector<std::string> args = {exe, "run", sweep.base};
    for (const std::string& o : p.overrides) {
      args.push_back("--set");
      args.push_back(o);
    }
    if (sweep.frames) {
      args.push_back("--output");
      args.push_back((dir / "trajectory.h5").string());
    } else {
      args.push_back("--set");
      args.push_back("output.file=''");
    }
    args.insert(args.end(), {"--threads", std::to_string(threads), "--summary",
                             (dir / "summary.json.tmp").string(), "--quiet"});
    return args;
  };

  std::deque<const SweepPoint*> pending;
  double pending_cost = 0;
  for (const SweepPoint* p : order) {
    if (finished(sweep, *p, out / p->name)) {
      ++report.skipped;
    } else {
      pending.push_back(p);
      pending_cost += p->cost;
    }
  }

  if (options.dry_run) {
    std::printf("sweep %s: %zu points (%zu finished, %zu to run), %d job%s x %d thread%s\n",
                sweep.source.c_str(), report.points, report.skipped, pending.size(), jobs,
                jobs == 1 ? "" : "s", threads, threads == 1 ? "" : "s");
    std::printf("base %s\noutput %s\n", sweep.base.c_str(), sweep.output.c_str());
    std::printf("expected cost: %.3g particle-steps, about %.0f s on %d cores at %.0f ns per particle-step "
                "(random pours and observers not counted)\n",
                pending_cost, pending_cost * kNsPerParticleStep * 1e-9 / jobs, jobs, kNsPerParticleStep);
    std::printf("%-40s %10s %8s %8s %12s  %s\n", "point", "Gamma", "K_m", "N_l", "steps", "state");
    for (const SweepPoint* p : order) {
      const bool done = std::find(pending.begin(), pending.end(), p) == pending.end();
      std::printf("%-40s %10.4g %8.4g %8.4g %12lld  %s\n", p->name.c_str(), p->derived.gamma,
                  p->derived.k_m, p->derived.n_layers, static_cast<long long>(p->derived.total_steps),
                  done ? "finished" : "to run");
    }
    if (!pending.empty()) {
      std::printf("first command:");
      for (const std::string& a : command(*pending.front(), out / pending.front()->name))
        std::printf(" %s", a.c_str());
      std::printf("\n");
    }
    return report;
  }

  create_sweep_folder(out);  // issue 13: checked up front (exit 2), not an exception mid-sweep
  {
    Json points = Json::array();
    for (const SweepPoint& p : sweep.points) points.push_back(sweep_point_record(sweep, p));
    write_atomically(out / "points.json", points.dump(2) + "\n");
  }
  if (!options.quiet)
    std::fprintf(stderr, "vibrodem sweep: %zu points, %zu already finished, %zu to run, %d at a time\n",
                 report.points, report.skipped, pending.size(), jobs);

  std::map<pid_t, Running> running;
  std::size_t done_count = 0;
  while (!pending.empty() || !running.empty()) {
    while (!pending.empty() && static_cast<int>(running.size()) < jobs) {
      const SweepPoint* p = pending.front();
      pending.pop_front();
      const fs::path dir = out / p->name;
      fs::create_directories(dir);
      for (const char* stale : {"summary.json", "summary.json.tmp", "summary.failed.json", "error.txt"})
        fs::remove(dir / stale);
      Json record = sweep_point_record(sweep, *p);
      record["command"] = command(*p, dir);
      write_atomically(dir / "point.json", record.dump(2) + "\n");
      const pid_t pid = launch(exe, command(*p, dir), dir / "log.txt");
      running[pid] = Running{p, dir, wall_clock()};
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Running r = it->second;
    running.erase(it);
    ++done_count;
    ++report.ran;
    const double elapsed = wall_clock() - r.start;
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const Json summary = parse_json_file(r.dir / "summary.json.tmp");
    const bool ok = code == 0 && summary.is_object() && summary.value("completed", false) == true;
    Json st;
    st["status"] = ok ? "ok" : "failed";
    st["exit_code"] = code;
    st["elapsed_seconds"] = elapsed;
    if (ok) {
      fs::rename(r.dir / "summary.json.tmp", r.dir / "summary.json");
    } else {
      ++report.failed;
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
    if (!options.quiet)
      std::fprintf(stderr, "vibrodem sweep: [%zu/%zu] %-40s %s (%.1f s)%s%s\n", done_count,
                   report.points - report.skipped, r.point->name.c_str(), ok ? "ok" : "FAILED", elapsed,
                   ok ? "" : ": ", ok ? "" : st["error"].get<std::string>().c_str());
  }

  write_sweep_table(sweep, report);
  report.wall_seconds = wall_clock() - start;
  return report;
}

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
    csv << "," << (ok ? "ok" : "failed") << "," << field(st, "exit_code") << "," << p.particles
        << "," << p.init << "," << field(s, "steps") << ","
        << field(s, "wall_seconds") << "," << field(st, "elapsed_seconds") << ","
        << field(s, "ns_per_particle_step") << "," << number(p.derived.gamma) << ","
        << number(p.derived.k_m) << "," << number(p.derived.n_layers);
    const Json obs = s.is_object() && s.contains("observables") ? s["observables"] : Json();
    for (const std::string& o : observables) csv << "," << csv_field(field(obs, o.c_str()));
    csv << "," << csv_field(ok ? std::string() : field(st, "error")) << "\n";
  }
  report.table = (out / "results.csv").string();
  write_atomically(report.table, csv.str());
  report.failed = failed_rows;
}

}  // namespace vibrodem
