// The parts of scene loading, shared by src/scene/*.cpp: key table, messages, built-in
// defaults, reader, overrides, validation and the formulas the checks and derive() have in common.
#pragma once

#include <toml++/toml.h>

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vibrodem/scene.hpp"

namespace vibrodem::scene_detail {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxCount = 10'000'000;
// particles.jitter above this is no longer a small perturbation of a crystal [sqrt(g sigma)].
constexpr double kMaxJitter = 1.0;
constexpr double kMaxRandomFraction = 0.80;
constexpr double kGeometryTolerance = 1e-9;

using Overrides = std::vector<std::pair<std::string, std::string>>;

// ---- scene_keys.cpp: the schema, every key a scene file may hold ----

enum class KeyKind { kTable, kTableArray, kLeaf };

struct KeyInfo {
  const char* name;     // dotted; the fields of one disk under "particles.disk"
  KeyKind kind;
  const char* meaning;  // one line, with the unit
};

// The numeric fields of a contact table ([contact], [wall]) and of one [[particles.disk]],
// in the order they are read and checked (then clamp_normal, and a disk's tracer flag).
struct ContactField {
  const char* name;
  double ContactParams::*member;
};
inline constexpr ContactField kContactFields[] = {
    {"k_n", &ContactParams::k_n},         {"k_t", &ContactParams::k_t}, {"gamma_n", &ContactParams::gamma_n},
    {"gamma_t", &ContactParams::gamma_t}, {"mu", &ContactParams::mu},
};
struct DiskField {
  const char* name;
  double DiskSpec::*member;
};
inline constexpr DiskField kDiskFields[] = {
    {"x", &DiskSpec::x},         {"z", &DiskSpec::z},       {"vx", &DiskSpec::vx},
    {"vz", &DiskSpec::vz},       {"omega", &DiskSpec::omega}, {"diameter", &DiskSpec::diameter},
};

const KeyInfo* find_key(std::string_view name);
std::vector<std::string> key_names();
// "; did you mean a or b?" for the known names closest to `name`, or "".
std::string suggest(std::string_view name, const std::vector<std::string>& known);

// ---- scene_locator.cpp: message text and where a key was written ----

std::string fmt(double v);
std::string trim(std::string_view s);
std::string node_text(const toml::node& node);
[[noreturn]] void fail(const std::string& where, const std::string& rule);

// Turns a key into "FILE:LINE: KEY = VALUE" (or "--set KEY=VALUE").
class Locator {
 public:
  // `defaulted`: the keys taken from the built-in defaults (merge_defaults).
  Locator(std::string source, const toml::table* root, const Overrides& overrides,
          std::vector<std::string> defaulted = {})
      : source_(std::move(source)), root_(root), overrides_(overrides), defaulted_(std::move(defaulted)) {}

  // The --set entry that wrote `key` (itself or a table holding it), or nullptr.
  const std::pair<std::string, std::string>* override_of(const std::string& key) const;
  // A defaulted key's node is the one of examples/default.toml (named by its line there).
  const toml::node* node(const std::string& key) const;
  // A key taken from the built-in defaults (examples/default.toml) does not count as written.
  bool written(const std::string& key) const {
    const toml::node* n = node(key);
    return override_of(key) || (n && !is_default(n));
  }
  static bool is_default(const toml::node* n);
  // Where `key` was written: "--set K=V", "FILE:LINE" or just "FILE".
  std::string origin(const std::string& key) const;
  // The message prefix for `key` holding `value` (a wall key that was not
  // written is blamed on the [contact] key it inherits from).
  std::string at(const std::string& key, const std::string& value) const;
  // The message prefix for a node read from the table.
  std::string at_node(const std::string& key, const toml::node& n) const {
    return prefix(key, node_text(n), &n);
  }
  const std::string& source() const { return source_; }

 private:
  std::string with_line(const toml::node* n) const;
  std::string prefix(const std::string& key, const std::string& value, const toml::node* n) const;

  std::string source_;
  const toml::table* root_;
  const Overrides& overrides_;
  std::vector<std::string> defaulted_;
};

// ---- scene_defaults.cpp: the built-in defaults, examples/default.toml compiled in (issue 13) ----

// The built-in defaults, with their lines.
const toml::table& default_table();
// Inserts every key of the defaults that the file and the overrides leave out (but the
// exclusive choices); returns the keys it inserted.
std::vector<std::string> merge_defaults(toml::table& root, const Overrides& overrides);

// ---- scene_overrides.cpp: --set KEY=VALUE ----

// Checks each "KEY=VALUE" (a known key, not one disk field) and splits it.
Overrides split_overrides(const std::vector<std::string>& overrides);
// Writes every override into the parsed table, as if it had been in the file.
void apply_overrides(toml::table& root, const Overrides& overrides, const Locator& where);

// ---- scene_reader.cpp: the table into a Scene (types and structure only) ----

void read_scene(const toml::table& root, const Locator& where, Scene& scene);

// ---- scene_validation.cpp: ranges, then the physics that needs derived quantities ----

void check_scene(const Scene& s, const Locator& where);

// ---- scene_derived.cpp: formulas shared by the checks and derive() ----

double disk_mass(const Scene& s, double diameter);
// Smallest and largest disk diameter of the bed.
std::pair<double, double> diameter_range(const Scene& s);
// Contact duration of the linear spring-dashpot, 0 when overdamped.
double contact_time(const ContactParams& c, double m_eff);

}  // namespace vibrodem::scene_detail
