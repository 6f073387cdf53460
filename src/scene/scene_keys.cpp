// The scene schema: every key a scene file may hold, and the "did you mean" of an unknown one.
#include <algorithm>
#include <numeric>

#include "scene_internal.hpp"

namespace vibrodem::scene_detail {
namespace {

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

}  // namespace

const KeyInfo* find_key(std::string_view name) {
  for (const KeyInfo& k : kKeys)
    if (name == k.name) return &k;
  return nullptr;
}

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


}  // namespace vibrodem::scene_detail
