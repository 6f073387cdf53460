// Issue 13: the built-in defaults are examples/default.toml itself (compiled in). Every key the
// file (or a --set) leaves out is taken from it, except where the choice is exclusive:
// drive.gamma when drive.amplitude is given (or gravity = 0 or drive.omega = 0, where
// Gamma = A omega^2 / g has no meaning: the box is static), time.periods when time.duration is
// given, particles.count with init = "list", and [wall], whose keys inherit from [contact].
#include <cstdlib>
#include <sstream>

#include "scene_internal.hpp"
#include "vibrodem/default_scene.hpp"  // generated from examples/default.toml

namespace vibrodem::scene_detail {
namespace {

// What the file and the overrides say about the keys the defaults would fill in.
class Given {
 public:
  Given(const toml::table& root, const Overrides& overrides) : root_(root), overrides_(overrides) {
    no_gravity_ = zero("gravity") || zero("drive.omega");
    init_ = value_of("particles.init");
  }

  // The file or a --set (of the key or a table holding it) wrote `key`.
  bool given(const std::string& key) const {
    if (root_.at_path(key).node()) return true;
    for (const auto& [k, v] : overrides_)
      if (k == key || key.compare(0, k.size() + 1, k + ".") == 0) return true;
    return false;
  }

  // A default left out because the file chose otherwise (see the top of this file).
  bool skip(const std::string& key) const {
    if (key.compare(0, 5, "wall.") == 0) return true;
    if (key == "drive.gamma") return given("drive.amplitude") || no_gravity_;
    if (key == "time.periods") return given("time.duration");
    if (key == "particles.count") return init_.find("list") != std::string::npos;
    return false;
  }

 private:
  std::string value_of(const std::string& key) const {
    for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it)
      if (it->first == key) return it->second;
    const toml::node* n = root_.at_path(key).node();
    if (!n) return "";
    std::ostringstream os;
    n->visit([&os](const auto& concrete) { os << concrete; });
    return os.str();
  }
  bool zero(const std::string& key) const {
    const std::string v = value_of(key);
    return !v.empty() && std::strtod(v.c_str(), nullptr) == 0.0;
  }

  const toml::table& root_;
  const Overrides& overrides_;
  bool no_gravity_ = false;
  std::string init_;
};

}  // namespace

const toml::table& default_table() {
  static const toml::table defaults = toml::parse(kDefaultSceneText, std::string(kDefaultSceneSource));
  return defaults;
}

std::vector<std::string> merge_defaults(toml::table& root, const Overrides& overrides) {
  const Given file(root, overrides);
  std::vector<std::string> inserted;
  for (const auto& [table_key, table_node] : default_table()) {
    const std::string table(table_key.str());
    if (const toml::table* t = table_node.as_table()) {
      toml::node* existing = root.get(table);
      if (existing && !existing->is_table()) continue;  // check_keys reports it
      for (const auto& [leaf_key, leaf] : *t) {
        const std::string key = table + "." + std::string(leaf_key.str());
        if (file.given(key) || file.skip(key)) continue;
        if (!existing) existing = root.insert(table, toml::table{}).first->second.as_table();
        existing->as_table()->insert(leaf_key, leaf);
        inserted.push_back(key);
      }
    } else if (!file.given(table) && !file.skip(table)) {
      root.insert(table_key, table_node);
      inserted.push_back(table);
    }
  }
  return inserted;
}

}  // namespace vibrodem::scene_detail
