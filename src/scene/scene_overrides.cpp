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

// When a value of a key is a choice of its either/or pair (issue 15): any value, only a
// number other than 0 (time.dt = 0 means "derive it"), or only a non-empty list.
enum class Choice { kAny, kNonZero, kNonEmpty };

struct Exclusive {
  const char* a;
  Choice a_choice;
  const char* b;
  Choice b_choice;
};

// The pairs of keys of which a scene gives one: the reader or the validation refuses both, or
// the first silently wins over the second (time.dt over time.steps_per_contact, output.every
// over output.frames_per_period). A --set of one replaces the other where the file (or the
// built-in defaults) gave it; --set of both is refused.
constexpr Exclusive kExclusive[] = {
    {"drive.gamma", Choice::kAny, "drive.amplitude", Choice::kAny},
    {"time.duration", Choice::kAny, "time.periods", Choice::kAny},
    {"time.dt", Choice::kNonZero, "time.steps_per_contact", Choice::kAny},
    {"output.every", Choice::kNonZero, "output.every_periods", Choice::kNonZero},
    {"output.every", Choice::kNonZero, "output.frames_per_period", Choice::kAny},
    {"output.every", Choice::kNonZero, "output.phases", Choice::kNonEmpty},
    {"output.every_periods", Choice::kNonZero, "output.frames_per_period", Choice::kAny},
};

// The last --set of `key`, or nullptr.
const std::pair<std::string, std::string>* last_override(const Overrides& overrides,
                                                         const std::string& key) {
  for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)
    if (it->first == key) return &*it;
  return nullptr;
}

bool is_choice(const std::string& value, Choice choice) {
  if (choice == Choice::kAny) return true;
  const toml::table parsed = override_value(value);
  const toml::node* v = parsed.get("v");
  if (choice == Choice::kNonEmpty) return !(v->is_array() && v->as_array()->empty());
  if (v->is_integer()) return v->as_integer()->get() != 0;
  if (v->is_floating_point()) return v->as_floating_point()->get() != 0.0;
  return true;  // not a number: the reader names the type error
}

// Removes the dotted key from the table, when it is there.
void erase_key(toml::table& root, const std::string& key) {
  const std::size_t dot = key.rfind('.');
  toml::table* table = &root;
  if (dot != std::string::npos) {
    toml::node* parent = root.at_path(key.substr(0, dot)).node();
    if (!parent || !parent->is_table()) return;
    table = parent->as_table();
  }
  table->erase(dot == std::string::npos ? key : key.substr(dot + 1));
}

// Issue 15: the command line wins over the file's half of an either/or pair.
void resolve_exclusive(toml::table& root, const Overrides& overrides) {
  for (const Exclusive& pair : kExclusive) {
    const auto* a = last_override(overrides, pair.a);
    const auto* b = last_override(overrides, pair.b);
    const bool chose_a = a && is_choice(a->second, pair.a_choice);
    const bool chose_b = b && is_choice(b->second, pair.b_choice);
    if (chose_a && chose_b)
      fail("--set " + a->first + "=" + a->second + " and --set " + b->first + "=" + b->second,
           std::string("give ") + pair.a + " or " + pair.b + ", not both");
    if (chose_a) erase_key(root, pair.b);
    if (chose_b) erase_key(root, pair.a);
  }
}

}  // namespace

void apply_overrides(toml::table& root, const Overrides& overrides, const Locator& where) {
  resolve_exclusive(root, overrides);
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
