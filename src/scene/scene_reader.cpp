// Scene reader: the (override-patched) TOML table into a Scene; only type and structure rules here.
#include <climits>
#include <cstdint>

#include "scene_internal.hpp"
#include "vibrodem/scene_names.hpp"

namespace vibrodem::scene_detail {
namespace {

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
  for (const ContactField& f : kContactFields) r.read(table + "." + f.name, c.*f.member);
  r.read(table + ".clamp_normal", c.clamp_normal);
  r.read_choice<ContactOnset>(table + ".onset", c.onset,
                              {{"touch", ContactOnset::kTouch}, {"step", ContactOnset::kStep}});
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
    for (const DiskField& f : kDiskFields) r.read(item + "." + f.name, disk.*f.member);
    r.read(item + ".tracer", disk.tracer);
    scene.particles.disks.push_back(disk);
  }
}

// The choices of particles.init and time.integrator, in the order of the name tables.
std::vector<std::pair<std::string, InitKind>> init_choices() {
  std::vector<std::pair<std::string, InitKind>> out;
  for (const InitName& n : kInitNames) out.emplace_back(n.scene, n.kind);
  return out;
}

std::vector<std::pair<std::string, SizeDistribution>> size_distribution_choices() {
  std::vector<std::pair<std::string, SizeDistribution>> out;
  for (const SizeDistributionName& n : kSizeDistributionNames) out.emplace_back(n.scene, n.kind);
  return out;
}

std::vector<std::pair<std::string, IntegratorKind>> integrator_choices() {
  std::vector<std::pair<std::string, IntegratorKind>> out;
  for (const IntegratorName& n : kIntegratorNames) out.emplace_back(n.scene, n.kind);
  return out;
}

// drive.*: exactly one of gamma and amplitude given; the other derived from it.
void read_drive(const Reader& r, Scene& scene) {
  const Locator& where = r.where();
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
}

// particles.*, with the [[particles.disk]] list and its agreement with init and count.
void read_particles(const Reader& r, Scene& scene) {
  const Locator& where = r.where();
  Scene::Particles& p = scene.particles;
  const bool has_count = r.read("particles.count", p.count);
  r.read("particles.diameter", p.diameter);
  r.read("particles.density", p.density);
  r.read_choice<InitKind>("particles.init", p.init, init_choices());
  r.read("particles.seed", p.seed);
  r.read("particles.jitter", p.jitter);
  r.read_choice<SizeDistribution>("particles.size_distribution", p.size_distribution,
                                  size_distribution_choices());
  r.read("particles.polydispersity", p.polydispersity);
  r.read("particles.pour_height", p.pour_height);
  r.read("particles.settle_speed", p.settle_speed);
  r.read("particles.tracers", p.tracers);
  r.read("particles.wall_gap", p.wall_gap);
  r.read("particles.allow_locked_crystal", p.allow_locked_crystal);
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
         "disks listed but particles.init = \"" + std::string(init_name(p.init).scene) +
             "\"; set particles.init = \"list\"");
  }
}

// time.*: duration or periods (not both), the step and the integrator.
void read_time(const Reader& r, Scene::Time& t) {
  const Locator& where = r.where();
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
  r.read_choice<IntegratorKind>("time.integrator", t.integrator, integrator_choices());
}

// neighbor.*, output.*, checkpoint.*, measure.* and safety.*: plain values.
void read_run_settings(const Reader& r, Scene& scene) {
  r.read("neighbor.skin", scene.neighbor.skin);
  r.read("neighbor.resort_every", scene.neighbor.resort_every);

  r.read("output.file", scene.output.file);
  r.read("output.every", scene.output.every);
  r.read("output.frames_per_period", scene.output.frames_per_period);
  r.read("output.every_periods", scene.output.every_periods);
  r.read("output.phases", scene.output.phases);
  r.read("output.compression", scene.output.compression);
  r.read("output.xdmf", scene.output.xdmf);
  r.read("checkpoint.file", scene.checkpoint.file);
  r.read("checkpoint.every_periods", scene.checkpoint.every_periods);

  Scene::Measure& m = scene.measure;
  r.read("measure.tracers", m.tracers);
  r.read("measure.temperature", m.temperature);
  r.read("measure.slip", m.slip);
  r.read("measure.order", m.order);
  r.read("measure.wall_forces", m.wall_forces);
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

}  // namespace

// Fills `scene` from the (override-patched) table; only type and structure rules here.
void read_scene(const toml::table& root, const Locator& where, Scene& scene) {
  check_keys(root, "", "", where, key_names());
  const Reader r(root, where);

  r.read("gravity", scene.gravity);
  r.read("box.width", scene.box.width);
  r.read("box.height", scene.box.height);
  read_drive(r, scene);

  read_contact(r, "contact", scene.contact);
  scene.wall = scene.contact;  // [wall] keys default to [contact], overrides included
  read_contact(r, "wall", scene.wall);

  read_particles(r, scene);
  read_time(r, scene.time);
  read_run_settings(r, scene);
}

}  // namespace vibrodem::scene_detail
