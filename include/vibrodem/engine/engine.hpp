// Engine: the state the force passes share (disks, lists, springs, bands, mirrors), set up from a
// scene, rebuilt as the disks move.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "vibrodem/cell_list.hpp"
#include "vibrodem/contact_batch.hpp"
#include "vibrodem/contact_model.hpp"
#include "vibrodem/engine/band_split.hpp"
#include "vibrodem/engine/fault.hpp"
#include "vibrodem/engine/features.hpp"
#include "vibrodem/engine/mirrors.hpp"
#include "vibrodem/engine/spring_table.hpp"
#include "vibrodem/neighbor_list.hpp"
#include "vibrodem/particles.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/walls.hpp"

namespace vibrodem {

// The one size and mass of every disk, where they are all alike (valid).
struct UniformDisk {
  bool valid = false;
  double radius = 0.0, d = 0.0, mass = 0.0, inv_mass = 0.0, inv_inertia = 0.0, m_eff = 0.0;
  static UniformDisk of(const Particles& p) noexcept;
};

// measure.wall_forces: the force of each wall on the disks, (fx, fz) per Wall, summed over the
// time steps since the last take (Simulation::take_wall_forces). One row per band: each step a
// band adds its disks' wall forces in slot order and then that sum to its row, and the rows
// are added in band order when read, so the sums do not depend on the thread count. Off
// (`on` false) the wall loop records nothing: the choice is made outside it (disk_pass).
struct WallForceSums {
  static constexpr int kMaxBands = 16;  // BandSplit::band_count
  static constexpr int kValues = 8;     // fx, fz of kLeft, kRight, kBottom, kLid
  using Row = std::array<double, kValues>;
  bool on = false;
  alignas(64) std::array<Row, kMaxBands> band{};  // a cache line per band's row
  std::int64_t steps = 0;                         // the steps summed

  Row total() const noexcept {
    Row sum{};
    for (const Row& row : band)
      for (int k = 0; k < kValues; ++k)
        sum[static_cast<std::size_t>(k)] += row[static_cast<std::size_t>(k)];
    return sum;
  }
  void clear() noexcept {
    for (Row& row : band) row.fill(0.0);
    steps = 0;
  }
};

// What Simulation::take_wall_forces hands over: the force of each wall on the bed, (fx, fz)
// per Wall, summed over `steps` time steps.
struct WallForceTake {
  WallForceSums::Row sum{};
  std::int64_t steps = 0;
};

// The scene's numbers the passes read.
struct EngineParams {
  double dt = 0.0, gravity = 1.0, skin = 0.2, max_overlap = 0.1;
  int resort_every = 0;
  bool friction = true;
  Kicks kicks = Kicks::kVelocityVerlet;  // of the step (gear4: forces only, Gear moves the disks)
  // The forces of a Verlet step see the full-step velocities predicted from the last
  // acceleration, v(t + dt/2) + dt/2 a(t), instead of v(t + dt/2) (with contact.onset =
  // "touch"; engine/integrator.hpp): inside a batch the columns then hold v(t + dt/2) and the
  // mirror the prediction.
  bool predict = false;
  LinearSpringDashpot pair_model{}, wall_model{};
};

// A plain aggregate of the engine's parts: the passes (engine/pair_pass.hpp,
// engine/disk_pass.hpp) read and write its members directly. The storage slots are sorted by
// cell at re-sorts; p.id carries each disk's original index.
struct Engine {
  EngineParams params;
  Drive drive;
  Particles p;
  CellList cells;
  NeighborList list;
  SpringTable springs;
  BandSplit split;
  PairConstants pair;
  Mirrors mirrors;
  UniformDisk uniform;
  bool uniform_allowed = true;
  WallForceSums wall_sums;
  std::vector<ContactBatch> batches;  // one per thread: its band's touching pairs of a step
  std::int64_t rebuilds = 0;
  int rebuilds_since_resort = 0;
  std::vector<double> scratch_d;
  std::vector<std::int32_t> scratch_i;
  std::vector<std::uint8_t> scratch_u8;

  // Disks, buffers for `threads` threads, the first list and the forces at start_time.
  void init(const Scene& scene, const Derived& derived, const std::vector<DiskSpec>& disks,
            int threads, double start_time = 0.0);
  // Whether the time steps run the one-size kernels.
  bool uniform_kernel() const noexcept { return uniform_allowed && uniform.valid; }
  bool resort_due() const noexcept {
    return params.resort_every > 0 && rebuilds_since_resort >= params.resort_every;
  }
  // Harvest the springs valid at clock c, re-sort by cell if asked, build the cell and
  // neighbour lists from the columns, attach the springs by id, split the bands.
  void rebuild(bool resort, SpringClock c);
  // The band split of the current list and the batches sized for it.
  void split_bands();
  // Forces at `time` of the state in the columns, all bands on the calling thread (the
  // general kernels); with commit the springs advance one step and the wall forces are
  // recorded (a Gear step; wall_sums.steps is the caller's to count).
  Fault evaluate_forces(double time, bool commit);
  std::size_t bytes() const noexcept;
};

}  // namespace vibrodem
