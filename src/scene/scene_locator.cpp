// Scene messages: value text, and where a key was written ("FILE:LINE: KEY = VALUE", "--set K=V").
#include <algorithm>
#include <sstream>

#include "scene_internal.hpp"
#include "vibrodem/default_scene.hpp"  // generated from examples/default.toml

namespace vibrodem::scene_detail {

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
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

const std::pair<std::string, std::string>* Locator::override_of(const std::string& key) const {
  for (auto it = overrides_.rbegin(); it != overrides_.rend(); ++it) {
    const std::string& k = it->first;
    if (key == k || (key.size() > k.size() && key.compare(0, k.size(), k) == 0 &&
                     (key[k.size()] == '.' || key[k.size()] == '[')))
      return &*it;
  }
  return nullptr;
}

const toml::node* Locator::node(const std::string& key) const {
  if (root_ && std::find(defaulted_.begin(), defaulted_.end(), key) != defaulted_.end())
    return default_table().at_path(key).node();  // named by its line in examples/default.toml
  return root_ ? root_->at_path(key).node() : nullptr;
}

bool Locator::is_default(const toml::node* n) {
  return n && n->source().path && *n->source().path == kDefaultSceneSource;
}

std::string Locator::origin(const std::string& key) const {
  if (const auto* o = override_of(key)) return "--set " + o->first + "=" + o->second;
  return with_line(node(key));
}

std::string Locator::at(const std::string& key, const std::string& value) const {
  std::string k = key;
  if (!written(k) && k.compare(0, 5, "wall.") == 0 && written("contact." + k.substr(5)))
    k = "contact." + k.substr(5);
  return prefix(k, value, node(k));
}

std::string Locator::with_line(const toml::node* n) const {
  const std::string& file = is_default(n) ? *n->source().path : source_;
  if (n && n->source().begin.line > 0)
    return file + ":" + std::to_string(n->source().begin.line);
  return file;
}

std::string Locator::prefix(const std::string& key, const std::string& value, const toml::node* n) const {
  const std::string pair = value.empty() ? key : key + " = " + value;
  if (const auto* o = override_of(key)) {
    const std::string set = "--set " + o->first + "=" + o->second;
    return o->first == key ? set : set + ": " + pair;
  }
  return with_line(n) + ": " + pair;
}

}  // namespace vibrodem::scene_detail
