// Scene parsing (TOML + --set overrides), validation with file:line messages, and derived quantities.
#include "vibrodem/scene.hpp"

#include <toml++/toml.h>

#include "vibrodem/io/output_path.hpp"
#include "vibrodem/default_scene.hpp"  // generated from examples/default.toml
#include "vibrodem/limits.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <string_view>

namespace vibrodem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxCount = 10'000'000;
constexpr double kMaxRandomFraction = 0.80;
constexpr double kGeometryTolerance = 1e-9;

// ---------------------------------------------------------------------------
// The schema: every key a scene file may hold (disk fields under "particles.disk").

enum class KeyKind { kTable, kTableArray, kLeaf };

struct KeyInfo {
  const char* name;
  KeyKind kind;
};

constexpr KeyInfo kKeys[] = {
    {"gravity", KeyKind::kLeaf},
    {"box", KeyKind::kTable},
    {"box.width", KeyKind::kLeaf},
    {"box.height", KeyKind::kLeaf},
    {"drive", KeyKind::kTable},
    {"drive.gamma", KeyKind::kLeaf},
    {"drive.amplitude", KeyKind::kLeaf},
    {"drive.omega", KeyKind::kLeaf},
    {"drive.phase", KeyKind::kLeaf},
    {"drive.ramp_periods", KeyKind::kLeaf},
    {"drive.move_side_walls", KeyKind::kLeaf},
    {"contact", KeyKind::kTable},
    {"contact.k_n", KeyKind::kLeaf},
    {"contact.k_t", KeyKind::kLeaf},
    {"contact.gamma_n", KeyKind::kLeaf},
    {"contact.gamma_t", KeyKind::kLeaf},
    {"contact.mu", KeyKind::kLeaf},
    {"contact.clamp_normal", KeyKind::kLeaf},
    {"wall", KeyKind::kTable},
    {"wall.k_n", KeyKind::kLeaf},
    {"wall.k_t", KeyKind::kLeaf},
    {"wall.gamma_n", KeyKind::kLeaf},
    {"wall.gamma_t", KeyKind::kLeaf},
    {"wall.mu", KeyKind::kLeaf},
    {"wall.clamp_normal", KeyKind::kLeaf},
    {"particles", KeyKind::kTable},
    {"particles.count", KeyKind::kLeaf},
    {"particles.diameter", KeyKind::kLeaf},
    {"particles.density", KeyKind::kLeaf},
    {"particles.init", KeyKind::kLeaf},
    {"particles.seed", KeyKind::kLeaf},
    {"particles.pour_height", KeyKind::kLeaf},
    {"particles.settle_speed", KeyKind::kLeaf},
    {"particles.tracers", KeyKind::kLeaf},
    {"particles.disk", KeyKind::kTableArray},
    {"particles.disk.x", KeyKind::kLeaf},
    {"particles.disk.z", KeyKind::kLeaf},
    {"particles.disk.vx", KeyKind::kLeaf},
    {"particles.disk.vz", KeyKind::kLeaf},
    {"particles.disk.omega", KeyKind::kLeaf},
    {"particles.disk.diameter", KeyKind::kLeaf},
    {"particles.disk.tracer", KeyKind::kLeaf},
    {"time", KeyKind::kTable},
    {"time.duration", KeyKind::kLeaf},
    {"time.periods", KeyKind::kLeaf},
    {"time.steps_per_contact", KeyKind::kLeaf},
    {"time.dt", KeyKind::kLeaf},
    {"time.integrator", KeyKind::kLeaf},
    {"neighbor", KeyKind::kTable},
    {"neighbor.skin", KeyKind::kLeaf},
    {"neighbor.resort_every", KeyKind::kLeaf},
    {"output", KeyKind::kTable},
    {"output.file", KeyKind::kLeaf},
    {"output.every", KeyKind::kLeaf},
    {"output.frames_per_period", KeyKind::kLeaf},
    {"output.every_periods", KeyKind::kLeaf},
    {"output.phases", KeyKind::kLeaf},
    {"output.compression", KeyKind::kLeaf},
    {"checkpoint", KeyKind::kTable},
    {"checkpoint.file", KeyKind::kLeaf},
    {"checkpoint.every_periods", KeyKind::kLeaf},
    {"measure", KeyKind::kTable},
    {"measure.tracers", KeyKind::kLeaf},
    {"measure.temperature", KeyKind::kLeaf},
    {"measure.slip", KeyKind::kLeaf},
    {"measure.order", KeyKind::kLeaf},
    {"measure.phases_per_period", KeyKind::kLeaf},
    {"measure.transient_periods", KeyKind::kLeaf},
    {"measure.surface_depth", KeyKind::kLeaf},
    {"measure.slip_threshold", KeyKind::kLeaf},
    {"measure.slip_min_neighbors", KeyKind::kLeaf},
    {"measure.neighbor_cutoff", KeyKind::kLeaf},
    {"measure.hex_threshold", KeyKind::kLeaf},
    {"measure.square_threshold", KeyKind::kLeaf},
    {"safety", KeyKind::kTable},
    {"safety.max_overlap", KeyKind::kLeaf},
    {"safety.max_energy_growth", KeyKind::kLeaf},
};

const KeyInfo* find_key(std::string_view name) {
  for (const KeyInfo& k : kKeys)
    if (name == k.name) return &k;
  return nullptr;
}

// ---------------------------------------------------------------------------
// Text helpers.

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::pair<std::string_view, std::string_view> split_leaf(std::string_view path) {
  const std::size_t dot = path.rfind('.');
  if (dot == std::string_view::npos) return {std::string_view{}, path};
  return {path.substr(0, dot), path.substr(dot + 1)};
}

// "; did you mean a or b?" for the known names closest to `name`, or "".
std::string suggest(std::string_view name, const std::vector<std::string>& known) {
  const auto [parent, leaf] = split_leaf(name);
  const std::size_t limit = leaf.size() <= 3 ? 1 : leaf.size() <= 6 ? 2 : 3;
  std::size_t best = limit + 1;
  std::vector<std::string> picks;
  for (const std::string& k : known) {
    const auto [k_parent, k_leaf] = split_leaf(k);
    // A right name in the wrong table counts as one edit.
    const std::size_t moved = edit_distance(leaf, k_leaf) + (parent == k_parent ? 0 : 1);
    const std::size_t score = std::min(edit_distance(name, k), moved);
    if (score < best) {
      best = score;
      picks.clear();
    }
    if (score == best && picks.size() < 3) picks.push_back(k);
  }
  if (picks.empty()) return "";
  std::string out = "; did you mean ";
  for (std::size_t i = 0; i < picks.size(); ++i) out += (i ? " or " : "") + picks[i];
  return out + "?";
}

std::vector<std::string> key_names() {
  std::vector<std::string> names;
  for (const KeyInfo& k : kKeys) names.emplace_back(k.name);
  return names;
}

std::string node_text(const toml::node& node) {
  if (const auto* s = node.as_string()) return "\"" + s->get() + "\"";
  if (const auto* f = node.as_floating_point()) return fmt(f->get());
  if (node.is_table()) return "";
  std::ostringstream os;
  node.visit([&os](const auto& concrete) { os << concrete; });
  return os.str();
}

std::string trim(std::string_view s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return "";
  const std::size_t e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

[[noreturn]] void fail(const std::string& where, const std::string& rule) {
  throw SceneError(where + ": " + rule);
}

// ---------------------------------------------------------------------------
// Locator: turns a key into "FILE:LINE: KEY = VALUE" (or "--set KEY=VALUE").

using Overrides = std::vector<std::pair<std::string, std::string>>;

// The built-in defaults (examples/default.toml, compiled in), with their lines.
const toml::table& default_table() {
  static const toml::table defaults = toml::parse(kDefaultSceneText, std::string(kDefaultSceneSource));
  return defaults;
}

class Locator {
 public:
  // `defaulted`: the keys taken from the built-in defaults (merge_defaults).
  Locator(std::string source, const toml::table* root, const Overrides& overrides,
          std::vector<std::string> defaulted = {})
      : source_(std::move(source)), root_(root), overrides_(overrides), defaulted_(std::move(defaulted)) {}

  // The --set entry that wrote `key` (itself or a table holding it), or nullptr.
  const std::pair<std::string, std::string>* override_of(const std::string& key) const {
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it) {
      const std::string& k = it->first;
      if (key == k || (key.size() > k.size() && key.compare(0, k.size(), k) == 0 &&
                       (key[k.size()] == '.' || key[k.size()] == '[')))
        return &*it;
    }
    return nullptr;
  }

  const toml::node* node(const std::string& key) const {
    if (root_ && std::find(defaulted_.begin(), defaulted_.end(), key) != defaulted_.end())
      return default_table().at_path(key).node();  // named by its line in examples/default.toml
    return root_ ? root_->at_path(key).node() : nullptr;
  }

  // A key taken from the built-in defaults (examples/default.toml) does not count as written.
  bool written(const std::string& key) const {
    const toml::node* n = node(key);
    return override_of(key) || (n && !is_default(n));
  }
  static bool is_default(const toml::node* n) {
    return n && n->source().path && *n->source().path == kDefaultSceneSource;
  }

  // Where `key` was written: "--set K=V", "FILE:LINE" or just "FILE".
  std::string origin(const std::string& key) const {
    if (const auto* o = override_of(key)) return "--set " + o->first + "=" + o->second;
    return with_line(node(key));
  }

  // The message prefix for `key` holding `value` (a wall key that was not
  // written is blamed on the [contact] key it inherits from).
  std::string at(const std::string& key, const std::string& value) const {
    std::string k = key;
    if (!written(k) && k.compare(0, 5, "wall.") == 0 && written("contact." + k.substr(5)))
      k = "contact." + k.substr(5);
    return prefix(k, value, node(k));
  }

  // The message prefix for a node read from the table.
  std::string at_node(const std::string& key, const toml::node& n) const {
    return prefix(key, node_text(n), &n);
  }

  const std::string& source() const { return source_; }

 private:
  std::string with_line(const toml::node* n) const {
    const std::string& file = is_default(n) ? *n->source().path : source_;
    if (n && n->source().begin.line > 0)
      return file + ":" + std::to_string(n->source().begin.line);
    return file;
  }

  std::string prefix(const std::string& key, const std::string& value, const toml::node* n) const {
    const std::string pair = value.empty() ? key : key + " = " + value;
    if (const auto* o = override_of(key)) {
      const std::string set = "--set " + o->first + "=" + o->second;
      return o->first == key ? set : set + ": " + pair;
    }
    return with_line(n) + ": " + pair;
  }

  std::string source_;
  const toml::table* root_;
  const Overrides& overrides_;
  std::vector<std::string> defaulted_;
};

// ---------------------------------------------------------------------------
// Structure: unknown keys and tables that are not tables.

void check_keys(const toml::table& table, const std::string& path, const std::string& schema_path,
                const Locator& where, const std::vector<std::string>& known) {
  for (const auto& [k, node] : table) {
    const std::string name(k.str());
    const std::string p = path.empty() ? name : path + "." + name;
    const std::string s = schema_path.empty() ? name : schema_path + "." + name;
    const bool plain = name.find_first_of(".[]") == std::string::npos;
    const KeyInfo* info = plain ? find_key(s) : nullptr;
    if (!info) fail(where.at_node(p, node), "unknown key" + suggest(s, known));
    if (info->kind == KeyKind::kTable) {
      if (!node.is_table()) fail(where.at_node(p, node), "expected a table");
      check_keys(*node.as_table(), p, s, where, known);
    } else if (info->kind == KeyKind::kTableArray) {
      const toml::array* items = node.as_array();
      if (!items) fail(where.at_node(p, node), "expected an array of tables ([[" + s + "]])");
      for (std::size_t i = 0; i < items->size(); ++i) {
        const std::string item = p + "[" + std::to_string(i) + "]";
        const toml::node& element = *items->get(i);
        if (!element.is_table()) fail(where.at_node(item, element), "expected a table");
        check_keys(*element.as_table(), item, s, where, known);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Typed reads: each leaves `out` alone when the key is absent and returns whether it was there.

class Reader {
 public:
  Reader(const toml::table& root, const Locator& where) : root_(root), where_(where) {}

  const toml::node* find(const std::string& key) const { return root_.at_path(key).node(); }
  bool has(const std::string& key) const { return find(key) != nullptr; }
  const Locator& where() const { return where_; }

  bool read(const std::string& key, double& out) const {
    const toml::node* n = find(key);
    if (!n) return false;
    if (const auto* i = n->as_integer()) {
      out = static_cast<double>(i->get());
    } else if (const auto* f = n->as_floating_point()) {
      out = f->get();
    } else {
      fail(where_.at_node(key, *n), "expected a number");
    }
    return true;
  }

  bool read(const std::string& key, std::int64_t& out) const {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto* i = n->as_integer();
    if (!i) fail(where_.at_node(key, *n), "expected an integer");
    out = i->get();
    return true;
  }

  bool read(const std::string& key, int& out) const {
    std::int64_t wide = 0;
    if (!read(key, wide)) return false;
    if (wide < INT_MIN || wide > INT_MAX)
      fail(where_.at_node(key, *find(key)), "out of range for a 32-bit integer");
    out = static_cast<int>(wide);
    return true;
  }

  bool read(const std::string& key, std::uint64_t& out) const {
    std::int64_t wide = 0;
    if (!read(key, wide)) return false;
    if (wide < 0) fail(where_.at_node(key, *find(key)), "must be >= 0");
    out = static_cast<std::uint64_t>(wide);
    return true;
  }

  bool read(const std::string& key, bool& out) const {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto* b = n->as_boolean();
    if (!b) fail(where_.at_node(key, *n), "expected a boolean");
    out = b->get();
    return true;
  }

  bool read(const std::string& key, std::string& out) const {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto* s = n->as_string();
    if (!s) fail(where_.at_node(key, *n), "expected a string");
    out = s->get();
    return true;
  }

  bool read(const std::string& key, std::vector<int>& out) const {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto* items = n->as_array();
    if (!items) fail(where_.at_node(key, *n), "expected a list of integers");
    out.clear();
    for (const toml::node& item : *items) {
      const auto* i = item.as_integer();
      if (!i || i->get() < INT_MIN || i->get() > INT_MAX)
        fail(where_.at_node(key, *n), "expected a list of integers");
      out.push_back(static_cast<int>(i->get()));
    }
    return true;
  }

  template <class E>
  bool read_choice(const std::string& key, E& out,
                   const std::vector<std::pair<std::string, E>>& choices) const {
    std::string text;
    if (!read(key, text)) return false;
    std::vector<std::string> names;
    for (const auto& [name, value] : choices) {
      if (name == text) {
        out = value;
        return true;
      }
      names.push_back(name);
    }
    std::string allowed;
    for (const std::string& name : names) allowed += (allowed.empty() ? "\"" : ", \"") + name + "\"";
    std::string hint = suggest(text, names);
    fail(where_.at_node(key, *find(key)), "unknown value; allowed: " + allowed + hint);
  }

 private:
  const toml::table& root_;
  const Locator& where_;
};

// Reads one contact table; absent keys keep the values already in `c`.
void read_contact(const Reader& r, const std::string& table, ContactParams& c) {
  r.read(table + ".k_n", c.k_n);
  r.read(table + ".k_t", c.k_t);
  r.read(table + ".gamma_n", c.gamma_n);
  r.read(table + ".gamma_t", c.gamma_t);
  r.read(table + ".mu", c.mu);
  r.read(table + ".clamp_normal", c.clamp_normal);
}

void read_disks(const Reader& r, Scene& scene) {
  const toml::node* node = r.find("particles.disk");
  if (!node) return;
  const toml::array& items = *node->as_array();  // shape checked by check_keys
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string item = "particles.disk[" + std::to_string(i) + "]";
    DiskSpec disk;
    disk.diameter = scene.particles.diameter;
    for (const char* required : {"x", "z"})
      if (!r.has(item + "." + required))
        fail(r.where().at_node(item, *items.get(i)), std::string("missing required key ") + required);
    r.read(item + ".x", disk.x);
    r.read(item + ".z", disk.z);
    r.read(item + ".vx", disk.vx);
    r.read(item + ".vz", disk.vz);
    r.read(item + ".omega", disk.omega);
    r.read(item + ".diameter", disk.diameter);
    r.read(item + ".tracer", disk.tracer);
    scene.particles.disks.push_back(disk);
  }
}

std::string init_name(InitKind k) {
  switch (k) {
    case InitKind::kCrystalA: return "crystal-a";
    case InitKind::kCrystalB: return "crystal-b";
    case InitKind::kRandom: return "random";
    case InitKind::kList: return "list";
  }
  return "?";
}

// Fills `scene` from the (override-patched) table; only type and structure rules here.
void read_scene(const toml::table& root, const Locator& where, Scene& scene) {
  check_keys(root, "", "", where, key_names());
  const Reader r(root, where);

  r.read("gravity", scene.gravity);
  r.read("box.width", scene.box.width);
  r.read("box.height", scene.box.height);

  Scene::Drive& drive = scene.drive;
  r.read("drive.omega", drive.omega);
  r.read("drive.phase", drive.phase);
  r.read("drive.ramp_periods", drive.ramp_periods);
  r.read("drive.move_side_walls", drive.move_side_walls);
  const bool has_gamma = r.read("drive.gamma", drive.gamma);
  const bool has_amplitude = r.read("drive.amplitude", drive.amplitude);
  if (has_gamma && has_amplitude)
    fail(where.at_node("drive.amplitude", *r.find("drive.amplitude")),
         "give drive.gamma or drive.amplitude, not both (drive.gamma is set at " +
             where.origin("drive.gamma") + ")");
  if (has_gamma) {
    if (drive.omega == 0)
      fail(where.at_node("drive.gamma", *r.find("drive.gamma")),
           "needs drive.omega > 0 (amplitude = gamma g / omega^2); give drive.amplitude instead");
    if (scene.gravity == 0)
      fail(where.at_node("drive.gamma", *r.find("drive.gamma")),
           "needs gravity > 0 (amplitude = gamma g / omega^2); give drive.amplitude instead");
    drive.amplitude = drive.gamma * scene.gravity / (drive.omega * drive.omega);
  } else {
    drive.gamma = scene.gravity > 0 ? drive.amplitude * drive.omega * drive.omega / scene.gravity : 0;
  }

  read_contact(r, "contact", scene.contact);
  scene.wall = scene.contact;  // [wall] keys default to [contact], overrides included
  read_contact(r, "wall", scene.wall);

  Scene::Particles& p = scene.particles;
  const bool has_count = r.read("particles.count", p.count);
  r.read("particles.diameter", p.diameter);
  r.read("particles.density", p.density);
  r.read_choice<InitKind>("particles.init", p.init,
                          {{"crystal-a", InitKind::kCrystalA},
                           {"crystal-b", InitKind::kCrystalB},
                           {"random", InitKind::kRandom},
                           {"list", InitKind::kList}});
  r.read("particles.seed", p.seed);
  r.read("particles.pour_height", p.pour_height);
  r.read("particles.settle_speed", p.settle_speed);
  r.read("particles.tracers", p.tracers);
  read_disks(r, scene);
  if (p.init == InitKind::kList) {
    if (p.disks.empty()) {
      const std::string key = "particles.init";
      fail(where.at(key, "\"list\""), "needs at least one [[particles.disk]] entry");
    }
    if (has_count && p.count != static_cast<int>(p.disks.size()))
      fail(where.at_node("particles.count", *r.find("particles.count")),
           "does not match the " + std::to_string(p.disks.size()) +
               " [[particles.disk]] entries (leave it out with init = \"list\")");
    if (p.disks.size() > static_cast<std::size_t>(kMaxCount))
      fail(where.at("particles.disk", "[...]"),
           "more than " + std::to_string(kMaxCount) + " disks");
    p.count = static_cast<int>(p.disks.size());
  } else if (!p.disks.empty()) {
    fail(where.at_node("particles.disk", *r.find("particles.disk")),
         "disks listed but particles.init = \"" + init_name(p.init) + "\"; set particles.init = \"list\"");
  }

  Scene::Time& t = scene.time;
  const bool has_duration = r.read("time.duration", t.duration);
  const bool has_periods = r.read("time.periods", t.periods);
  if (has_duration && has_periods)
    fail(where.at_node("time.periods", *r.find("time.periods")),
         "give time.duration or time.periods, not both (time.duration is set at " +
             where.origin("time.duration") + ")");
  if (has_duration && t.duration <= 0)
    fail(where.at_node("time.duration", *r.find("time.duration")), "must be > 0");
  r.read("time.steps_per_contact", t.steps_per_contact);
  r.read("time.dt", t.dt);
  r.read_choice<IntegratorKind>("time.integrator", t.integrator,
                                {{"velocity-verlet", IntegratorKind::kVelocityVerlet},
                                 {"semi-implicit-euler", IntegratorKind::kSemiImplicitEuler},
                                 {"gear4", IntegratorKind::kGear4}});

  r.read("neighbor.skin", scene.neighbor.skin);
  r.read("neighbor.resort_every", scene.neighbor.resort_every);

  r.read("output.file", scene.output.file);
  r.read("output.every", scene.output.every);
  r.read("output.frames_per_period", scene.output.frames_per_period);
  r.read("output.every_periods", scene.output.every_periods);
  r.read("output.phases", scene.output.phases);
  r.read("output.compression", scene.output.compression);
  r.read("checkpoint.file", scene.checkpoint.file);
  r.read("checkpoint.every_periods", scene.checkpoint.every_periods);

  Scene::Measure& m = scene.measure;
  r.read("measure.tracers", m.tracers);
  r.read("measure.temperature", m.temperature);
  r.read("measure.slip", m.slip);
  r.read("measure.order", m.order);
  r.read("measure.phases_per_period", m.phases_per_period);
  r.read("measure.transient_periods", m.transient_periods);
  r.read("measure.surface_depth", m.surface_depth);
  r.read("measure.slip_threshold", m.slip_threshold);
  r.read("measure.slip_min_neighbors", m.slip_min_neighbors);
  r.read("measure.neighbor_cutoff", m.neighbor_cutoff);
  r.read("measure.hex_threshold", m.hex_threshold);
  r.read("measure.square_threshold", m.square_threshold);

  r.read("safety.max_overlap", scene.safety.max_overlap);
  r.read("safety.max_energy_growth", scene.safety.max_energy_growth);
}

// ---------------------------------------------------------------------------
// Overrides.

Overrides split_overrides(const std::vector<std::string>& overrides) {
  Overrides out;
  for (const std::string& raw : overrides) {
    const std::size_t eq = raw.find('=');
    const std::string key = trim(std::string_view(raw).substr(0, eq));
    if (eq == std::string::npos || key.empty())
      fail("--set " + raw, "expected KEY=VALUE (e.g. --set drive.gamma=2)");
    const std::string value = trim(std::string_view(raw).substr(eq + 1));
    const KeyInfo* info = key.find_first_of("[]") == std::string::npos ? find_key(key) : nullptr;
    if (key.compare(0, 15, "particles.disk.") == 0)
      fail("--set " + key + "=" + value,
           "disks cannot be set one key at a time (from --set); set the whole list, e.g. "
           "particles.disk=[{x = 0, z = 0}]");
    if (!info)
      fail("--set " + key + "=" + value,
           "unknown key " + key + " (from --set)" + suggest(key, key_names()));
    out.emplace_back(key, value);
  }
  return out;
}

// VALUE as TOML ("3", "true", "[1, 2]", "'text'"), else the bare text as a string.
toml::table override_value(const std::string& value) {
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed.clear();
  }
  if (parsed.size() != 1 || !parsed.contains("v")) {
    parsed.clear();
    parsed.insert("v", value);
  }
  return parsed;
}

void apply_overrides(toml::table& root, const Overrides& overrides, const Locator& where) {
  for (const auto& [key, value] : overrides) {
    toml::table* table = &root;
    std::string path;
    std::size_t begin = 0;
    for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', begin)) {
      const std::string part = key.substr(begin, dot - begin);
      path += (path.empty() ? "" : ".") + part;
      toml::node* next = table->get(part);
      if (!next) next = table->insert(part, toml::table{}).first->second.as_table();
      if (!next->is_table()) fail(where.at_node(path, *next), "expected a table");
      table = next->as_table();
      begin = dot + 1;
    }
    toml::table parsed = override_value(value);
    const std::string leaf = key.substr(begin);
    parsed.get("v")->visit([&](auto& concrete) { table->insert_or_assign(leaf, std::move(concrete)); });
  }
}

// ---------------------------------------------------------------------------
// Validation: ranges, then the physics that needs derived quantities.

std::string value_text(double v) { return fmt(v); }
std::string value_text(std::int64_t v) { return std::to_string(v); }
std::string value_text(int v) { return std::to_string(v); }

class Checker {
 public:
  explicit Checker(const Locator& where) : where_(where) {}

  template <class T>
  void require(bool ok, const std::string& key, T value, const std::string& rule) const {
    if (!ok) fail(where_.at(key, value_text(value)), rule);
  }
  void finite(const std::string& key, double v) const { require(std::isfinite(v), key, v, "must be finite"); }
  void positive(const std::string& key, double v) const {
    finite(key, v);
    require(v > 0, key, v, "must be > 0");
  }
  void non_negative(const std::string& key, double v) const {
    finite(key, v);
    require(v >= 0, key, v, "must be >= 0");
  }
  void unit_interval(const std::string& key, double v) const {
    finite(key, v);
    require(v > 0 && v <= 1, key, v, "must be in (0, 1]");
  }
  template <class T>
  void between(const std::string& key, T v, T lo, T hi) const {
    require(v >= lo && v <= hi, key, v, "must be between " + value_text(lo) + " and " + value_text(hi));
  }

  const Locator& where() const { return where_; }

 private:
  const Locator& where_;
};

void check_contact(const Checker& c, const std::string& table, const ContactParams& p) {
  c.positive(table + ".k_n", p.k_n);
  c.non_negative(table + ".k_t", p.k_t);
  c.non_negative(table + ".gamma_n", p.gamma_n);
  c.non_negative(table + ".gamma_t", p.gamma_t);
  c.non_negative(table + ".mu", p.mu);
}

void check_ranges(const Scene& s, const Checker& c) {
  c.non_negative("gravity", s.gravity);
  c.positive("box.width", s.box.width);
  c.positive("box.height", s.box.height);

  // One of gamma and amplitude is derived from the other: blame the one written first.
  if (c.where().written("drive.amplitude")) {
    c.non_negative("drive.amplitude", s.drive.amplitude);
    c.non_negative("drive.gamma", s.drive.gamma);
  } else {
    c.non_negative("drive.gamma", s.drive.gamma);
    c.non_negative("drive.amplitude", s.drive.amplitude);
  }
  c.non_negative("drive.omega", s.drive.omega);
  c.finite("drive.phase", s.drive.phase);
  c.non_negative("drive.ramp_periods", s.drive.ramp_periods);

  check_contact(c, "contact", s.contact);
  check_contact(c, "wall", s.wall);

  const Scene::Particles& p = s.particles;
  c.between("particles.count", p.count, 1, kMaxCount);
  c.positive("particles.diameter", p.diameter);
  c.positive("particles.density", p.density);
  c.non_negative("particles.pour_height", p.pour_height);
  c.positive("particles.settle_speed", p.settle_speed);
  c.require(p.tracers >= -1, "particles.tracers", p.tracers, "must be >= 0 (or -1: the row nearest mid-bed)");
  for (std::size_t i = 0; i < p.disks.size(); ++i) {
    const std::string item = "particles.disk[" + std::to_string(i) + "]";
    const DiskSpec& d = p.disks[i];
    c.finite(item + ".x", d.x);
    c.finite(item + ".z", d.z);
    c.finite(item + ".vx", d.vx);
    c.finite(item + ".vz", d.vz);
    c.finite(item + ".omega", d.omega);
    c.positive(item + ".diameter", d.diameter);
  }

  const Scene::Time& t = s.time;
  c.non_negative("time.duration", t.duration);
  c.positive("time.periods", t.periods);
  c.between("time.steps_per_contact", t.steps_per_contact, 2, 1'000'000);
  c.non_negative("time.dt", t.dt);

  c.positive("neighbor.skin", s.neighbor.skin);
  c.require(s.neighbor.resort_every >= 0, "neighbor.resort_every", s.neighbor.resort_every, "must be >= 0");

  c.require(s.output.every >= 0, "output.every", s.output.every, "must be >= 0");
  c.between("output.frames_per_period", s.output.frames_per_period, 1, 1'000'000);
  c.non_negative("output.every_periods", s.output.every_periods);
  c.require(!(s.output.every > 0 && s.output.every_periods > 0), "output.every_periods",
            s.output.every_periods, "give output.every (steps) or output.every_periods, not both");
  for (int k : s.output.phases)
    c.require(k >= 0 && k < s.measure.phases_per_period, "output.phases", k,
              "a phase index must be in 0 .. measure.phases_per_period - 1 = " +
                  std::to_string(s.measure.phases_per_period - 1));
  c.require(s.output.phases.empty() || s.drive.omega > 0, "drive.omega", s.drive.omega,
            "output.phases (frames at drive phases) needs drive.omega > 0");
  c.require(s.output.phases.empty() || s.output.every == 0, "output.phases", s.output.every,
            "output.phases does not combine with output.every (steps); use output.every_periods");
  c.between("output.compression", s.output.compression, 0, 9);
  c.non_negative("checkpoint.every_periods", s.checkpoint.every_periods);
  c.require(s.checkpoint.every_periods == 0 || s.drive.omega > 0, "checkpoint.every_periods",
            s.checkpoint.every_periods, "needs drive.omega > 0 (a period is 2 pi / drive.omega)");

  const Scene::Measure& m = s.measure;
  c.between("measure.phases_per_period", m.phases_per_period, 1, 1'000'000);
  c.non_negative("measure.transient_periods", m.transient_periods);
  c.non_negative("measure.surface_depth", m.surface_depth);
  c.positive("measure.slip_threshold", m.slip_threshold);
  c.between("measure.slip_min_neighbors", m.slip_min_neighbors, 1, 12);
  c.positive("measure.neighbor_cutoff", m.neighbor_cutoff);
  c.unit_interval("measure.hex_threshold", m.hex_threshold);
  c.unit_interval("measure.square_threshold", m.square_threshold);

  c.unit_interval("safety.max_overlap", s.safety.max_overlap);
  c.require(s.safety.max_energy_growth == 0 || s.safety.max_energy_growth >= 1, "safety.max_energy_growth",
            s.safety.max_energy_growth, "must be 0 (off) or >= 1 (a factor on the energy bound)");
}

double disk_mass(const Scene& s, double diameter) {
  return s.particles.density * kPi * diameter * diameter / 4;
}

// Smallest and largest disk diameter of the bed.
std::pair<double, double> diameter_range(const Scene& s) {
  const auto& disks = s.particles.disks;
  if (s.particles.init != InitKind::kList || disks.empty())
    return {s.particles.diameter, s.particles.diameter};
  auto [lo, hi] = std::minmax_element(disks.begin(), disks.end(), [](const DiskSpec& a, const DiskSpec& b) {
    return a.diameter < b.diameter;
  });
  return {lo->diameter, hi->diameter};
}

// Contact duration of the linear spring-dashpot, 0 when overdamped.
double contact_time(const ContactParams& c, double m_eff) {
  const double w2 = c.k_n / m_eff - c.gamma_n * c.gamma_n / 4;
  return w2 > 0 ? kPi / std::sqrt(w2) : 0.0;
}

std::string disk_text(const DiskSpec& d) {
  return "{x = " + fmt(d.x) + ", z = " + fmt(d.z) + ", diameter = " + fmt(d.diameter) + "}";
}

void check_list(const Scene& s, const Checker& c) {
  const auto& disks = s.particles.disks;
  const double half_w = s.box.width / 2;
  const double shift = s.drive.ramp_periods > 0 ? 0.0 : s.drive.amplitude * std::sin(s.drive.phase);
  const double bottom = -s.box.height / 2 + shift, top = s.box.height / 2 + shift;
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const DiskSpec& d = disks[i];
    const double r = d.diameter / 2;
    const std::string key = "particles.disk[" + std::to_string(i) + "]";
    std::string out;
    if (d.x - r < -half_w - kGeometryTolerance) out = "x - r = " + fmt(d.x - r) + " < -width/2 = " + fmt(-half_w);
    else if (d.x + r > half_w + kGeometryTolerance) out = "x + r = " + fmt(d.x + r) + " > width/2 = " + fmt(half_w);
    else if (d.z - r < bottom - kGeometryTolerance) out = "z - r = " + fmt(d.z - r) + " < bottom = " + fmt(bottom);
    else if (d.z + r > top + kGeometryTolerance) out = "z + r = " + fmt(d.z + r) + " > lid = " + fmt(top);
    if (!out.empty()) fail(c.where().at(key, disk_text(d)), "outside the box at t = 0 (" + out + ")");
  }

  // Sweep in x; report the overlapping pair whose later disk comes first.
  std::vector<std::size_t> order(disks.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return disks[a].x < disks[b].x; });
  const double r_max = diameter_range(s).second / 2;
  std::size_t first = 0, second = disks.size();
  double worst = 0;
  for (std::size_t a = 0; a < order.size(); ++a) {
    const DiskSpec& p = disks[order[a]];
    for (std::size_t b = a + 1; b < order.size() && disks[order[b]].x - p.x < p.diameter / 2 + r_max; ++b) {
      const DiskSpec& q = disks[order[b]];
      const double overlap = (p.diameter + q.diameter) / 2 - std::hypot(p.x - q.x, p.z - q.z);
      if (overlap <= kGeometryTolerance) continue;
      const std::size_t lo = std::min(order[a], order[b]), hi = std::max(order[a], order[b]);
      if (hi < second || (hi == second && lo < first)) {
        first = lo;
        second = hi;
        worst = overlap;
      }
    }
  }
  if (second < disks.size())
    fail(c.where().at("particles.disk[" + std::to_string(second) + "]", disk_text(disks[second])),
         "overlaps particles.disk[" + std::to_string(first) + "] by " + fmt(worst));
}

void check_fit(const Scene& s, const Checker& c) {
  const Scene::Particles& p = s.particles;
  const double d = p.diameter;
  const double room = s.box.height - 2 * s.drive.amplitude;  // height left by the drive
  const double row = d * std::sqrt(3.0) / 2;
  const std::string room_text = "height - 2 amplitude = " + fmt(room);
  if (p.init == InitKind::kCrystalA) {
    const auto wide = static_cast<std::int64_t>(std::floor(s.box.width / d + kGeometryTolerance));
    const auto narrow = static_cast<std::int64_t>(std::floor(s.box.width / d - 0.5 + kGeometryTolerance));
    const auto rows = static_cast<std::int64_t>(std::floor((room - d) / row + kGeometryTolerance)) + 1;
    const std::int64_t capacity = (rows + 1) / 2 * wide + rows / 2 * narrow;
    c.require(p.count <= capacity, "particles.count", p.count,
              "more disks than fit: a crystal-a lattice holds at most " + std::to_string(capacity) + " (" +
                  std::to_string(rows) + " rows of " + std::to_string(wide) + "/" + std::to_string(narrow) +
                  " in " + room_text + ")");
  } else if (p.init == InitKind::kCrystalB) {
    const auto columns = static_cast<std::int64_t>(std::floor((s.box.width - d) / row + kGeometryTolerance)) + 1;
    const auto tall = static_cast<std::int64_t>(std::floor(room / d + kGeometryTolerance));
    const auto short_ = static_cast<std::int64_t>(std::floor(room / d - 0.5 + kGeometryTolerance));
    const std::int64_t capacity = (columns + 1) / 2 * tall + columns / 2 * short_;
    c.require(p.count <= capacity, "particles.count", p.count,
              "more disks than fit: a crystal-b lattice holds at most " + std::to_string(capacity) + " (" +
                  std::to_string(columns) + " columns of " + std::to_string(tall) + "/" +
                  std::to_string(short_) + " in " + room_text + ")");
  } else if (p.init == InitKind::kRandom) {
    const double fraction = p.count * kPi * d * d / 4 / (s.box.width * room);
    c.require(fraction <= kMaxRandomFraction, "particles.count", p.count,
              "more disks than fit: area fraction N pi d^2/4 / (width (height - 2 amplitude)) = " +
                  fmt(fraction) + " exceeds " + fmt(kMaxRandomFraction));
  }
}

void check_physics(const Scene& s, const Checker& c) {
  const auto [d_min, d_max] = diameter_range(s);
  const double m = disk_mass(s, d_min);

  // Overdamped contacts: gamma_n^2/4 >= k_n/m_eff (disk-disk m_eff = m/2, wall m_eff = m).
  const double rate = s.contact.k_n / (m / 2);
  c.require(s.contact.gamma_n * s.contact.gamma_n / 4 < rate, "contact.gamma_n", s.contact.gamma_n,
            "overdamped (gamma_n^2/4 >= k_n/m_eff = " + fmt(rate) + "); at most " + fmt(std::sqrt(4 * rate)));
  const double wall_rate = s.wall.k_n / m;
  c.require(s.wall.gamma_n * s.wall.gamma_n / 4 < wall_rate, "wall.gamma_n", s.wall.gamma_n,
            "wall contacts overdamped (gamma_n^2/4 >= k_n/m_eff = " + fmt(wall_rate) +
                ", m_eff = m against a wall); at most " + fmt(std::sqrt(4 * wall_rate)));

  if (s.time.dt > 0) {
    const bool wall_stiffer = wall_rate > rate;
    const double limit = 2 / std::sqrt(std::max(rate, wall_rate));
    c.require(s.time.dt < limit, "time.dt", s.time.dt,
              "dt = " + fmt(s.time.dt) + (s.time.dt == limit ? " is exactly" : " exceeds") + " the stability limit 2/sqrt(k_n/m_eff) = " + fmt(limit) + " of the normal spring (" +
                  (wall_stiffer ? "disk-wall, m_eff = " + fmt(m) : "disk-disk, m_eff = " + fmt(m / 2)) + ")" +
                  (s.time.dt == limit ? "; dt must be below it" : ""));
    const double t_c = std::min(contact_time(s.contact, m / 2), contact_time(s.wall, m));
    c.require(s.time.dt <= t_c / 2, "time.dt", s.time.dt,
              "fewer than 2 steps per contact (t_c = " + fmt(t_c) + ", so dt <= " + fmt(t_c / 2) + ")");
  }
  if (s.time.integrator == IntegratorKind::kGear4) {
    // 5-value Gear on a damped spring: unstable above omega dt ~ 1.1 / 0.92 / 0.77 at
    // gamma_n/omega = 0 / 0.1 / 0.2 (src/integrator_gear.cpp); the rule is a fit below those.
    const auto gear_limit = [](double k_n, double gamma_n, double m_eff) {
      const double w = std::sqrt(k_n / m_eff);
      return 1.05 / (1 + 3.5 * gamma_n / w) / w;
    };
    const double limit = std::min(gear_limit(s.contact.k_n, s.contact.gamma_n, m / 2),
                                  gear_limit(s.wall.k_n, s.wall.gamma_n, m));
    const double dt = derive(s).dt;
    const std::string rule = "dt = " + fmt(dt) + " exceeds the stability limit " + fmt(limit) +
                             " of time.integrator = \"gear4\" (omega dt < 1.05 / (1 + 3.5 gamma_n/omega), "
                             "omega = sqrt(k_n/m_eff))";
    if (s.time.dt > 0) c.require(dt < limit, "time.dt", s.time.dt, rule);
    else c.require(dt < limit, "time.steps_per_contact", s.time.steps_per_contact, rule);
  }
  if (s.time.duration == 0 && s.drive.omega == 0) {
    const std::string rule = "a run measured in time.periods needs drive.omega > 0 (a period is 2 pi/omega); "
                             "give time.duration instead";
    if (c.where().written("time.periods")) c.require(false, "time.periods", s.time.periods, rule);
    c.require(false, "drive.omega", s.drive.omega, rule);
  }

  c.require(s.box.width >= d_max, "box.width", s.box.width,
            "narrower than one disk diameter (" + fmt(d_max) + ")");
  const double room = s.box.height - 2 * s.drive.amplitude;
  c.require(room >= d_max, "box.height", s.box.height,
            "no room for a disk: height - 2 amplitude = " + fmt(room) + " < diameter " + fmt(d_max));

  if (s.particles.init == InitKind::kList) {
    c.require(s.particles.count == static_cast<int>(s.particles.disks.size()), "particles.count",
              s.particles.count,
              "does not match the " + std::to_string(s.particles.disks.size()) + " particles.disk entries");
    check_list(s, c);
  } else {
    check_fit(s, c);
  }
  c.require(s.particles.tracers <= s.particles.count, "particles.tracers", s.particles.tracers,
            "more tracers than disks (particles.count = " + std::to_string(s.particles.count) + ")");
  c.require(s.measure.neighbor_cutoff >= d_min, "measure.neighbor_cutoff", s.measure.neighbor_cutoff,
            "smaller than the disk diameter " + fmt(d_min) + " (touching disks would not be neighbours)");
}

void check_scene(const Scene& s, const Locator& where) {
  const Checker c(where);
  // Issue 13: derived quantities (steps, cells, memory, energies) checked by include/vibrodem/limits.hpp.
  const KeyWhere keys{[&](const std::string& k, const std::string& v) { return where.at(k, v); },
                      [&](const std::string& k) { return where.written(k); }};
  check_ranges(s, c);
  check_geometry_limits(s, keys);  // before check_fit counts lattice sites in integers
  check_physics(s, c);
  check_derived_limits(s, keys);
}

}  // namespace

// ---------------------------------------------------------------------------
// Issue 13: the built-in defaults are examples/default.toml itself. Every key the file (or a
// --set) leaves out is taken from it, except where the choice is exclusive: drive.gamma when
// drive.amplitude is given (or gravity = 0 or drive.omega = 0, where Gamma = A omega^2 / g has
// no meaning: the box is static), time.periods when
// time.duration is given, particles.count with init = "list", and [wall], whose keys inherit
// from [contact].

std::vector<std::string> merge_defaults(toml::table& root, const Overrides& overrides) {
  const toml::table& defaults = default_table();
  std::vector<std::string> inserted;
  const auto given = [&](const std::string& key) {
    if (root.at_path(key).node()) return true;
    for (const auto& [k, v] : overrides)
      if (k == key || key.compare(0, k.size() + 1, k + ".") == 0) return true;
    return false;
  };
  const auto value_of = [&](const std::string& key) -> std::string {
    for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)
      if (it->first == key) return it->second;
    const toml::node* n = root.at_path(key).node();
    if (!n) return "";
    std::ostringstream os;
    n->visit([&os](const auto& concrete) { os << concrete; });
    return os.str();
  };
  const auto zero = [&](const std::string& key) {
    const std::string v = value_of(key);
    return !v.empty() && std::strtod(v.c_str(), nullptr) == 0.0;
  };
  const bool no_gravity = zero("gravity") || zero("drive.omega");
  const std::string init = value_of("particles.init");
  const auto skip = [&](const std::string& key) {
    if (key.compare(0, 5, "wall.") == 0) return true;
    if (key == "drive.gamma") return given("drive.amplitude") || no_gravity;
    if (key == "time.periods") return given("time.duration");
    if (key == "particles.count") return init.find("list") != std::string::npos;
    return false;
  };
  for (const auto& [table_key, table_node] : defaults) {
    const std::string table(table_key.str());
    if (const toml::table* t = table_node.as_table()) {
      toml::node* existing = root.get(table);
      if (existing && !existing->is_table()) continue;  // check_keys reports it
      for (const auto& [leaf_key, leaf] : *t) {
        const std::string key = table + "." + std::string(leaf_key.str());
        if (given(key) || skip(key)) continue;
        if (!existing) existing = root.insert(table, toml::table{}).first->second.as_table();
        existing->as_table()->insert(leaf_key, leaf);
        inserted.push_back(key);
      }
    } else if (!given(table) && !skip(table)) {
      root.insert(table_key, table_node);
      inserted.push_back(table);
    }
  }
  return inserted;
}

Scene parse_scene(const std::string& text, const std::string& source,
                  const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& at = e.source().begin;
    throw SceneError(source + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                     ": TOML syntax error: " + std::string(e.description()));
  }
  Scene scene;
  scene.source = source;
  scene.text = text;
  scene.overrides = split_overrides(overrides);
  std::vector<std::string> defaulted = merge_defaults(root, scene.overrides);  // issue 13
  const Locator where(source, &root, scene.overrides, std::move(defaulted));
  apply_overrides(root, scene.overrides, where);
  read_scene(root, where, scene);
  check_scene(scene, where);
  return scene;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  // Issue 13: say why a file cannot be read (missing, symlink loop, a folder, permission).
  if (const std::string problem = io::input_problem(path); !problem.empty())
    throw SceneError(path + ": cannot open scene file: " + problem);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open scene file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path + ": cannot read scene file: " + std::strerror(errno));
  // Issue 13: an empty (or truncated to nothing) scene file is refused, never run on defaults.
  try {
    if (toml::parse(text.str(), path).empty())
      throw SceneError(path + ": the scene file sets no key (empty, or only comments); refusing to run on "
                       "defaults alone (copy examples/default.toml and edit it)");
  } catch (const toml::parse_error&) {
    // parse_scene reports syntax errors with their line
  }
  return parse_scene(text.str(), path, overrides);
}

void validate_scene(const Scene& scene) {
  // Re-parse the stored text, when there is one, so messages can name lines.
  toml::table root;
  bool have_root = false;
  if (!scene.text.empty()) {
    try {
      root = toml::parse(scene.text, scene.source);
      have_root = true;
    } catch (const toml::parse_error&) {
      have_root = false;
    }
  }
  const Locator where(scene.source.empty() ? "<scene>" : scene.source, have_root ? &root : nullptr,
                      scene.overrides);
  check_scene(scene, where);
}

Derived derive(const Scene& s) {
  Derived out;
  const double d_min = diameter_range(s).first;
  out.particle_mass = disk_mass(s, s.particles.diameter);
  const double m = disk_mass(s, d_min);  // the lightest disk makes the shortest contact
  out.m_eff = m / 2;

  out.t_c = contact_time(s.contact, out.m_eff);
  out.t_c_wall = contact_time(s.wall, m);
  out.e_n = std::exp(-s.contact.gamma_n * out.t_c / 2);
  out.e_n_wall = std::exp(-s.wall.gamma_n * out.t_c_wall / 2);
  const double omega_max = std::sqrt(std::max(s.contact.k_n / out.m_eff, s.wall.k_n / m));
  out.dt_limit = 2 / omega_max;

  const double t_c_min = (out.t_c > 0 && out.t_c_wall > 0) ? std::min(out.t_c, out.t_c_wall)
                                                           : std::max(out.t_c, out.t_c_wall);
  out.dt = s.time.dt > 0 ? s.time.dt : t_c_min / s.time.steps_per_contact;

  out.period = s.drive.omega > 0 ? 2 * kPi / s.drive.omega : 0.0;
  out.steps_per_period = out.dt > 0 ? out.period / out.dt : 0.0;
  out.duration = s.time.duration > 0 ? s.time.duration : s.time.periods * out.period;
  out.total_steps = out.dt > 0 ? static_cast<std::int64_t>(std::llround(out.duration / out.dt)) : 0;

  // A scene built in code may give only gamma; one parsed from a file has both.
  out.amplitude = s.drive.amplitude;
  if (out.amplitude == 0 && s.drive.gamma > 0 && s.drive.omega > 0)
    out.amplitude = s.drive.gamma * s.gravity / (s.drive.omega * s.drive.omega);
  // Without gravity Gamma and K_m have no meaning; they are reported as 0.
  const double w2 = s.drive.omega * s.drive.omega;
  out.gamma = s.gravity > 0 ? out.amplitude * w2 / s.gravity : 0.0;
  out.k_m = s.gravity > 0 ? out.amplitude * out.amplitude * w2 / (s.particles.diameter * s.gravity) : 0.0;
  out.n_layers = s.particles.count / s.box.width;
  return out;
}

}  // namespace vibrodem
