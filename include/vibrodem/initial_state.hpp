// Initial states of docs/model.md: hexagonal crystals A and B, a settled random pour, an explicit
// list.
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "vibrodem/scene.hpp"

namespace vibrodem {

// Where the settling of a random pour stands: its stage (0: soft springs, 1: the scene's),
// the time settled so far in that stage and the largest speed of a disk.
struct SettleProgress {
  int stage = 0;
  double time = 0.0, max_speed = 0.0;
};
using SettleCallback = std::function<void(const SettleProgress&)>;

// Disks of the scene's initial state, in id order, tracers flagged: the step a driver takes
// before it builds the Simulation. Random pours are settled under gravity here (threads
// used for that run, <= 0: chosen from the number of disks; progress, when given, is told
// at every check of the settling). Throws SceneError when a pour cannot settle.
std::vector<DiskSpec> make_initial_disks(const Scene& scene, int threads = 1,
                                         const SettleCallback& progress = {});

// Crystal orientation A: close-packed rows horizontal, rows of floor(W/d) touching
// disks alternating with offset rows of floor(W/d - 1/2), resting on the bottom, with
// W = Lx - 2 particles.wall_gap; the rows are centred.
std::vector<DiskSpec> crystal_a(const Scene& scene);
// Crystal orientation B: close-packed columns vertical, sqrt(3)/2 d apart, as many as fit
// in W = Lx - 2 particles.wall_gap; the gap left over at the side walls
// (Lx - d - (n_cols - 1) sqrt(3)/2 d) is split equally.
std::vector<DiskSpec> crystal_b(const Scene& scene);
// Random sequential placement without overlap in a pour region of the box's width
// (taller than the box when needed); not yet settled. The diameters follow
// particles.size_distribution (drawn first, in id order, from the seeded generator; none
// drawn for "mono"), the positions follow.
std::vector<DiskSpec> random_pour(const Scene& scene, double& pour_height);
// Gaps between the crystal of the scene (crystal-a or crystal-b) and the left and right
// side walls; below kLockedCrystalGap diameters the crystal counts as touching a wall.
std::pair<double, double> crystal_side_gaps(const Scene& scene);
inline constexpr double kLockedCrystalGap = 0.01;
// Lets disks fall in a static box until max |v| < scene.particles.settle_speed.
std::vector<DiskSpec> settle(const Scene& scene, std::vector<DiskSpec> disks, double pour_height,
                             int threads, const SettleCallback& progress = {});

// Crystals (make_initial_disks calls it for crystal-a and crystal-b): gives each disk velocity
// components uniform in [-jitter, jitter] sqrt(g sigma) (sigma the mean diameter, g = 1 when
// gravity is 0), drawn in id order from std::mt19937_64(particles.seed), then removes the
// mass-weighted mean, so the jitter carries no momentum. Nothing changes (bitwise) when
// particles.seed or particles.jitter is 0. Positions are not touched.
void jitter_velocities(const Scene& scene, std::vector<DiskSpec>& disks);

// Flags as tracers the disks of one horizontal line at mid-bed: with count < 0 the
// disks crossed by the line (for a crystal, the row nearest mid-height), otherwise
// the count disks nearest to it.
void mark_tracers(std::vector<DiskSpec>& disks, int count);

}  // namespace vibrodem
