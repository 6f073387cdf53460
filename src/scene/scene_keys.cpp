// The scene schema: every key a scene file may hold, and the "did you mean" of an unknown one.
#include <algorithm>
#include <numeric>

#include "scene_internal.hpp"

namespace vibrodem::scene_detail {
namespace {

// Every key with its meaning; the defaults are the member initialisers of Scene
// (include/vibrodem/scene.hpp), the one place they are written.
constexpr KeyInfo kKeys[] = {
    {"gravity", KeyKind::kLeaf, "g, downwards [g]; 0 for collision tests"},
    {"box", KeyKind::kTable, "the cell"},
    {"box.width", KeyKind::kLeaf, "Lx [sigma]"},
    {"box.height", KeyKind::kLeaf, "Lz, bottom to lid at rest [sigma]"},
    {"drive", KeyKind::kTable, "the sinusoidal shaking z_b(t) = -Lz/2 + A(t) sin(omega t + phase)"},
    {"drive.gamma", KeyKind::kLeaf, "Gamma = A omega^2 / g (or give amplitude)"},
    {"drive.amplitude", KeyKind::kLeaf, "A [sigma] (or give gamma)"},
    {"drive.omega", KeyKind::kLeaf, "angular frequency [1/t0]"},
    {"drive.phase", KeyKind::kLeaf, "start phase [rad]"},
    {"drive.ramp_periods", KeyKind::kLeaf, "A ramps linearly from 0 over this many periods"},
    {"drive.move_side_walls", KeyKind::kLeaf, "side walls and lid move with the bottom (the experiment)"},
    {"contact", KeyKind::kTable, "disk-disk linear spring-dashpot with Coulomb friction"},
    {"contact.k_n", KeyKind::kLeaf, "normal stiffness [m g / sigma]"},
    {"contact.k_t", KeyKind::kLeaf, "tangential stiffness [m g / sigma]"},
    {"contact.gamma_n", KeyKind::kLeaf, "normal damping rate [sqrt(g / sigma)]"},
    {"contact.gamma_t", KeyKind::kLeaf, "tangential damping rate [sqrt(g / sigma)]"},
    {"contact.mu", KeyKind::kLeaf, "static friction coefficient"},
    {"contact.clamp_normal", KeyKind::kLeaf, "clamp F_n >= 0"},
    {"contact.onset", KeyKind::kLeaf, "where a new contact's spring starts: \"touch\" or \"step\""},
    {"wall", KeyKind::kTable, "disk-wall contact; each key defaults to its [contact] value"},
    {"wall.k_n", KeyKind::kLeaf, "normal stiffness against a wall"},
    {"wall.k_t", KeyKind::kLeaf, "tangential stiffness against a wall"},
    {"wall.gamma_n", KeyKind::kLeaf, "normal damping rate against a wall"},
    {"wall.gamma_t", KeyKind::kLeaf, "tangential damping rate against a wall"},
    {"wall.mu", KeyKind::kLeaf, "friction coefficient against a wall"},
    {"wall.clamp_normal", KeyKind::kLeaf, "clamp F_n >= 0 against a wall"},
    {"wall.onset", KeyKind::kLeaf, "contact.onset against a wall"},
    {"particles", KeyKind::kTable, "the disks"},
    {"particles.count", KeyKind::kLeaf, "N (with init = \"list\": the number of disks listed)"},
    {"particles.diameter", KeyKind::kLeaf, "d [sigma]"},
    {"particles.density", KeyKind::kLeaf, "mass per area: m = density pi d^2 / 4"},
    {"particles.init", KeyKind::kLeaf, "initial state: crystal-a, crystal-b, random, list"},
    {"particles.seed", KeyKind::kLeaf, "generator seed: random pour, crystal jitter (0: no jitter)"},
    {"particles.jitter", KeyKind::kLeaf, "crystals: initial velocity components uniform in +-jitter [sqrt(g sigma)], net momentum removed"},
    {"particles.size_distribution", KeyKind::kLeaf, "random pour: diameters \"mono\", \"uniform\" in d (1 +- w) or \"normal\" (sd w d, truncated at +-3 sd)"},
    {"particles.polydispersity", KeyKind::kLeaf, "random pour: relative width w of the size distribution"},
    {"particles.pour_height", KeyKind::kLeaf, "random pour: height of the pour region (0 = automatic)"},
    {"particles.settle_speed", KeyKind::kLeaf, "random pour: at rest when max |v| is below this [sqrt(g sigma)]"},
    {"particles.tracers", KeyKind::kLeaf, "tracer disks (-1: the row nearest mid-bed)"},
    {"particles.wall_gap", KeyKind::kLeaf, "crystals: at least this gap between the lattice and each side wall [sigma]"},
    {"particles.allow_locked_crystal", KeyKind::kLeaf, "run a crystal touching both static frictional side walls of a driven box (the start-up trap)"},
    {"particles.disk", KeyKind::kTableArray, "init = \"list\": one table per disk"},
    {"particles.disk.x", KeyKind::kLeaf, "centre x [sigma] (required)"},
    {"particles.disk.z", KeyKind::kLeaf, "centre z [sigma] (required)"},
    {"particles.disk.vx", KeyKind::kLeaf, "velocity x"},
    {"particles.disk.vz", KeyKind::kLeaf, "velocity z"},
    {"particles.disk.omega", KeyKind::kLeaf, "spin"},
    {"particles.disk.diameter", KeyKind::kLeaf, "diameter (default particles.diameter)"},
    {"particles.disk.tracer", KeyKind::kLeaf, "a tracer disk"},
    {"time", KeyKind::kTable, "duration and step"},
    {"time.duration", KeyKind::kLeaf, "simulated time [t0] (or give periods)"},
    {"time.periods", KeyKind::kLeaf, "drive periods to simulate (or give duration)"},
    {"time.steps_per_contact", KeyKind::kLeaf, "dt = t_c / steps_per_contact"},
    {"time.dt", KeyKind::kLeaf, "explicit dt (0 = derive from steps_per_contact)"},
    {"time.integrator", KeyKind::kLeaf, "velocity-verlet, semi-implicit-euler or gear4"},
    {"neighbor", KeyKind::kTable, "the Verlet list"},
    {"neighbor.skin", KeyKind::kLeaf, "skin [sigma]"},
    {"neighbor.resort_every", KeyKind::kLeaf, "re-sort by cell every this many list rebuilds (0 = never)"},
    {"output", KeyKind::kTable, "the H5MD trajectory"},
    {"output.file", KeyKind::kLeaf, "path (\"\" = no trajectory)"},
    {"output.every", KeyKind::kLeaf, "steps between frames (0 = frames_per_period)"},
    {"output.frames_per_period", KeyKind::kLeaf, "frames per drive period when every = 0"},
    {"output.every_periods", KeyKind::kLeaf, "a frame every this many periods (long runs; 0 = off)"},
    {"output.phases", KeyKind::kLeaf, "with every_periods: frames at these phase indices of measure.phases_per_period"},
    {"output.compression", KeyKind::kLeaf, "deflate level 0-9 of the trajectory's datasets"},
    {"output.xdmf", KeyKind::kLeaf, "true: an XDMF sidecar FILE.xdmf beside the trajectory, for ParaView"},
    {"checkpoint", KeyKind::kTable, "restart files (vibrodem resume)"},
    {"checkpoint.file", KeyKind::kLeaf, "path (\"\" = no checkpoints)"},
    {"checkpoint.every_periods", KeyKind::kLeaf, "also one every this many periods (0 = at the end and on a signal)"},
    {"measure", KeyKind::kTable, "the measurements, sampled at fixed drive phases"},
    {"measure.tracers", KeyKind::kLeaf, "convection s_c and bouncing s_b from the tracer disks"},
    {"measure.temperature", KeyKind::kLeaf, "granular temperature T_g*"},
    {"measure.slip", KeyKind::kLeaf, "slip probability p_s in the bulk"},
    {"measure.order", KeyKind::kLeaf, "fractions of hexagonal, square and disordered disks"},
    {"measure.wall_forces", KeyKind::kLeaf, "force of each wall on the bed (normal, tangential), averaged between samples"},
    {"measure.phases_per_period", KeyKind::kLeaf, "N_k, samples per drive period"},
    {"measure.transient_periods", KeyKind::kLeaf, "periods skipped before the first sample"},
    {"measure.surface_depth", KeyKind::kLeaf, "bulk: farther than this below the free surface [sigma]"},
    {"measure.slip_threshold", KeyKind::kLeaf, "relative displacement that counts as slip [sigma]"},
    {"measure.slip_min_neighbors", KeyKind::kLeaf, "neighbours a disk must have slipped against"},
    {"measure.neighbor_cutoff", KeyKind::kLeaf, "nearest neighbours: centres closer than this [sigma]"},
    {"measure.hex_threshold", KeyKind::kLeaf, "hexagonal when |psi_6| is above this"},
    {"measure.square_threshold", KeyKind::kLeaf, "square when |psi_4| is above this (and not hexagonal)"},
    {"safety", KeyKind::kTable, "stop rules"},
    {"safety.max_overlap", KeyKind::kLeaf, "stop when an overlap exceeds this fraction of the pair's d"},
    {"safety.max_energy_growth", KeyKind::kLeaf, "stop when the energy exceeds this factor of its bound (0 = off)"},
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
