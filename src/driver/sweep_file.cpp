// Sweep files: parse a grid of scene overrides, name its points and validate each point's scene.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <toml++/toml.h>

#include "../toml_support.hpp"
#include "sweep_files.hpp"
#include "vibrodem/scene_names.hpp"

namespace vibrodem {

using driver::Json;
namespace fs = std::filesystem;

namespace {

constexpr const char* kSeedKey = "particles.seed";

std::string line_of(const std::string& file, const toml::node& node) {
  const auto& at = node.source().begin;
  return file + ":" + std::to_string(at.line);
}

// The shortest decimal text that reads back as the same double, always TOML float syntax.
std::string float_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  if (v == std::trunc(v) && std::fabs(v) < 1e15) {  // 40.0, not 4e+01
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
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
  if (const auto* v = node.as_string()) return {driver::quote_toml(v->get()), v->get()};
  throw SweepError(line_of(file, node) + ": " + key +
                   ": a value must be a number, a boolean or a string");
}

// Two grid values that set the scene to the same thing (1 and 1.0 alike).
bool same_value(const toml::node& a, const toml::node& b) {
  if ((a.is_integer() || a.is_floating_point()) && (b.is_integer() || b.is_floating_point()))
    return a.value<double>() == b.value<double>();
  if (a.is_string() && b.is_string()) return a.as_string()->get() == b.as_string()->get();
  if (a.is_boolean() && b.is_boolean()) return a.as_boolean()->get() == b.as_boolean()->get();
  return false;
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

// The top-level keys of a sweep file: base (must exist), output, frames, description.
void read_sweep_keys(const toml::table& root, const std::string& path, const std::string& output_override,
                     Sweep& sweep) {
  const fs::path here = fs::absolute(fs::path(path)).parent_path();
  static const std::set<std::string> kAllowed = {"base",  "output",           "frames", "description",
                                                 "seeds", "checkpoint_periods", "set",    "grid"};
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (!kAllowed.count(key))
      throw SweepError(line_of(path, node) + ": unknown key '" + key +
                       "' (a sweep file has base, output, frames, description, seeds, checkpoint_periods, "
                       "[set] and [grid])");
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
  if (const toml::node* node = root.get("checkpoint_periods")) {
    const std::optional<double> k = node->value<double>();
    if (!k || !(*k >= 0.0) || !std::isfinite(*k))
      throw SweepError(line_of(path, *node) + ": checkpoint_periods: expected a number >= 0 (0: no checkpoints)");
    sweep.checkpoint_periods = *k;
  }
}


// [set] and [grid] as override texts; line_of_key records where each key stands.
struct SweepTables {
  std::map<std::string, std::string> line_of_key;
  std::vector<std::vector<ValueText>> grid_values;
};

SweepTables read_set_and_grid(const toml::table& root, const std::string& path, Sweep& sweep) {
  SweepTables t;
  std::map<std::string, std::string>& line_of_key = t.line_of_key;
  if (const toml::node* node = root.get("set")) {
    if (!node->is_table()) throw SweepError(line_of(path, *node) + ": set: expected a table [set]");
    std::vector<std::pair<std::string, const toml::node*>> flat;
    flatten(*node->as_table(), "", flat);
    for (const auto& [key, value] : flat) {
      sweep.set.emplace_back(key, value_text(path, "set." + key, *value).toml);
      line_of_key[key] = line_of(path, *value);
    }
  }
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
        // The same value twice is the same run twice (and two points of one name): a typo.
        for (std::size_t i = 0; i + 1 < texts.size(); ++i)
          if (same_value(*list->get(i), v))
            throw SweepError(line_of(path, v) + ": grid." + key + ": value " + texts.back().toml +
                             " listed twice");
      }
      sweep.grid.emplace_back(key, tomls);
      t.grid_values.push_back(std::move(texts));
      line_of_key[key] = where;
    }
  }
  return t;
}

// `seeds = N`: the grid key particles.seed = [1, ..., N], appended as the last (fastest) key.
void add_seeds_shorthand(const toml::table& root, const std::string& path, Sweep& sweep, SweepTables& t) {
  const toml::node* node = root.get("seeds");
  if (!node) return;
  const auto* n = node->as_integer();
  if (!n || n->get() < 1 || n->get() > 1000000)
    throw SweepError(line_of(path, *node) + ": seeds: expected an integer >= 1 (the seeds 1, ..., N)");
  const std::string where = line_of(path, *node);
  if (t.line_of_key.count(kSeedKey))
    throw SweepError(where + ": seeds: particles.seed is also given (" + t.line_of_key[kSeedKey] +
                     "); use one of them");
  std::vector<ValueText> texts;
  std::vector<std::string> tomls;
  for (std::int64_t k = 1; k <= n->get(); ++k) {
    texts.push_back({std::to_string(k), std::to_string(k)});
    tomls.push_back(texts.back().toml);
  }
  sweep.grid.emplace_back(kSeedKey, tomls);
  t.grid_values.push_back(std::move(texts));
  t.line_of_key[kSeedKey] = where;
}

// Each key alone against the base scene, so an unknown key is reported at its line.
void check_keys_on_base(const Sweep& sweep, std::map<std::string, std::string>& line_of_key) {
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
}

// Short names: the key's last part unless two grid keys share it.
std::vector<std::string> grid_labels(const Sweep& sweep) {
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
  return labels;
}

// Point `index` of the grid (first key slowest): its values, overrides and name (unique in `names`).
SweepPoint grid_point(const Sweep& sweep, std::size_t index, const std::vector<std::vector<ValueText>>& grid_values,
                      const std::vector<std::string>& labels, std::set<std::string>& names) {
  SweepPoint p;
  p.index = index;
  for (const auto& [k, v] : sweep.set) p.overrides.push_back(k + "=" + v);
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
    const std::string part = labels[g] + (text ? "-" : "") + sanitize(v.name);
    p.name += (p.name.empty() ? "" : "_") + part;
    if (key != kSeedKey) p.group += (p.group.empty() ? "" : "_") + part;
  }
  if (p.name.empty()) p.name = "base";
  if (p.group.empty()) p.group = "base";
  if (names.count(p.name)) p.name += "-i" + std::to_string(index);
  names.insert(p.name);
  return p;
}

// Loads the point's scene; fills what the plan and the table need, or throws SweepError.
void validate_point(const std::string& path, const Sweep& sweep, SweepPoint& p) {
  try {
    const Scene scene = load_scene(sweep.base, p.overrides);
    p.derived = derive(scene);
    p.init = init_name(scene.particles.init).scene;
    p.particles = scene.particles.count;
    p.cost = static_cast<double>(scene.particles.count) * static_cast<double>(p.derived.total_steps);
  } catch (const SceneError& e) {
    std::string given;
    for (const auto& [k, v] : p.values) given += (given.empty() ? "" : ", ") + k + "=" + v;
    throw SweepError(path + ": point " + p.name + " (" + given + ") is invalid: " + e.what());
  }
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
  const toml::table root = parse_toml<SweepError>(path, [&] { return toml::parse_file(path); });
  Sweep sweep;
  sweep.source = path;
  read_sweep_keys(root, path, output_override, sweep);
  SweepTables tables = read_set_and_grid(root, path, sweep);
  add_seeds_shorthand(root, path, sweep, tables);
  check_keys_on_base(sweep, tables.line_of_key);

  const std::vector<std::string> labels = grid_labels(sweep);
  std::size_t total = 1;
  for (const auto& g : tables.grid_values) total *= g.size();
  std::set<std::string> names;
  for (std::size_t index = 0; index < total; ++index) {
    SweepPoint p = grid_point(sweep, index, tables.grid_values, labels, names);
    validate_point(path, sweep, p);
    sweep.points.push_back(std::move(p));
  }
  return sweep;
}

}  // namespace vibrodem
