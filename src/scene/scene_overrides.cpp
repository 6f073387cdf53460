// Scene overrides: --set KEY=VALUE checked against the key table and written into the parsed table.
#include "scene_internal.hpp"

namespace vibrodem::scene_detail {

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

namespace {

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

}  // namespace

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

}  // namespace vibrodem::scene_detail
