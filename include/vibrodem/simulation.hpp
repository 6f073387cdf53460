// Simulation: one shaken bed; the facade over the engine's parts that advances it in time.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vibrodem/engine/engine.hpp"
#include "vibrodem/engine/engine_state.hpp"
#include "vibrodem/engine/fault.hpp"
#include "vibrodem/engine/gear.hpp"
#include "vibrodem/engine/step_region.hpp"
#include "vibrodem/engine/thread_choice.hpp"
#include "vibrodem/neighbor_list.hpp"
#include "vibrodem/particles.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/snapshot.hpp"
#include "vibrodem/walls.hpp"

namespace vibrodem {

class Simulation {
 public:
  // Starts from these disks (make_initial_disks builds the scene's initial state; a random
  // pour is settled there, not here). threads > 0: that many threads. threads = 0: the
  // automatic count, which runs chunks of steps on one thread or on a team of min(cores,
  // bands) threads and keeps whichever it measures faster (engine/thread_choice.hpp; the
  // Gear integrator keeps automatic_threads). threads = -T: the same with a team of T
  // (tests, benchmarks). start_time: the time of the disks' state (a checkpoint's, before
  // load_state): the forces and checks at construction see the box of that time.
  Simulation(const Scene& scene, const std::vector<DiskSpec>& disks, int threads = 0,
             double start_time = 0.0);

  void step();
  void advance(std::int64_t steps);

  // The thread count an automatic run starts from for a bed of this many disks (and keeps
  // with the Gear integrator).
  static int automatic_threads(std::size_t disks);

  std::int64_t step_count() const noexcept { return step_; }
  double time() const noexcept { return time_; }
  double dt() const noexcept { return engine_.params.dt; }
  BoxState box() const noexcept { return engine_.drive.at(time_); }
  const Scene& scene() const noexcept { return scene_; }
  const Derived& derived() const noexcept { return derived_; }
  // The threads the engine is built for (an automatic run's team).
  int threads() const noexcept { return region_.threads(); }
  // The automatic count's record: whether it measures, the count it holds now, the steps
  // run on one thread and on the team, its switches and probes.
  const ThreadChoice& thread_choice() const noexcept { return choice_; }
  // Tests: an automatic run alternates one thread and the team every `chunk_steps` steps,
  // whatever the times.
  void alternate_thread_counts(std::int64_t chunk_steps) noexcept {
    choice_.alternate(true);
    choice_.set_chunk_steps(chunk_steps);
  }
  // Bands of the force split (fixed by the number of disks; BandSplit::band_count).
  int bands() const noexcept { return engine_.split.bands; }
  // Whether every pair crossing a band edge ends in the next band (else each disk pass
  // waits for the pair passes of all lower threads).
  bool bands_adjacent() const noexcept { return engine_.split.adjacent; }
  // How often the threads' share of the bands has moved (at list rebuilds and every 2048
  // steps, to balance the measured band costs; it never changes a bit of the results).
  std::int64_t split_changes() const noexcept { return region_.split_changes(); }
  // Tests: at every list rebuild and every 2048 steps the threads take a different split of
  // the bands (some threads none), whatever the costs, so that identity across splits is
  // exercised.
  void cycle_thread_splits(bool on) noexcept { region_.cycle_splits(on); }
  // Benchmarks: balance_threads(false) keeps the equal split of the bands.
  void balance_threads(bool on) noexcept { region_.balance(on); }
  bool friction() const noexcept { return engine_.params.friction; }
  // Whether the time steps run the kernels specialised for disks of one size and mass
  // (chosen at the start when every disk is alike; the results are the same bits as the
  // general kernels'). allow_uniform_kernel(false) forces the general ones (tests,
  // benchmarks).
  bool uniform_kernel() const noexcept { return engine_.uniform_kernel(); }
  void allow_uniform_kernel(bool allow) noexcept { engine_.uniform_allowed = allow; }

  const Particles& particles() const noexcept { return engine_.p; }
  Particles& mutable_particles() noexcept { return engine_.p; }
  const NeighborList& neighbors() const noexcept { return engine_.list; }
  std::int64_t rebuilds() const noexcept { return engine_.rebuilds; }
  // Tangential spring of the pair of original ids (0 when not in contact).
  double tangential_spring(std::int32_t id_a, std::int32_t id_b) const;
  double wall_spring(std::int32_t id, Wall wall) const;
  std::size_t contact_count() const;

  // Rebuild the neighbour list now (and re-sort by cell if resort is true).
  void rebuild(bool resort);

  // Entry points for the kernel micro-benchmarks (bench/bm_kernels.cpp), on the calling
  // thread over every band. probe_pair_pass: the pair pass (force loop) of the current
  // state, springs not advanced. probe_disk_pass: the disk pass (cross shares, walls, the
  // two half kicks and the drift) with the forces there, on the mirrors, from the state
  // of the last probe_pair_pass or refresh. Both overwrite the forces; use them on a
  // Simulation that is not stepped afterwards.
  void probe_pair_pass();
  void probe_disk_pass();

  // measure.wall_forces: whether the steps record the wall forces, and the sums of the
  // steps since the last take (engine/engine.hpp WallForceSums; cleared by the take). The
  // sums are the same bits for any thread count and are kept by checkpoints.
  bool records_wall_forces() const noexcept { return engine_.wall_sums.on; }
  WallForceTake take_wall_forces() noexcept;

  void fill_snapshot(Snapshot& s) const;
  Snapshot snapshot() const;
  double kinetic_energy() const;    // translational + rotational
  double potential_energy() const;  // gravity (relative to z = 0) + normal and tangential springs
  std::size_t bytes() const noexcept;

  // Checkpoint and restart (src/simulation_state.cpp): save_state copies every bit the
  // next steps depend on; load_state puts it back into a Simulation built from the same
  // scene and disks (any thread count) and rebuilds the neighbour list from the saved
  // build positions, checking that it comes out pair for pair as saved.
  void save_state(EngineState& state) const;
  void load_state(const EngineState& state);

 private:
  // Forces of the state in the columns at `time` (start-up, Gear); throws on a fault.
  void evaluate_forces(double time, bool commit);
  void advance_gear(std::int64_t steps);

  Scene scene_;
  Derived derived_;
  Engine engine_;
  StepRegion region_;  // the team's region (all steps unless the count is automatic)
  StepRegion solo_;    // one thread: the automatic count's chunks on one thread
  ThreadChoice choice_;
  bool gear_ = false;
  Gear gear_state_;
  std::int64_t step_ = 0;
  double time_ = 0.0;
};

}  // namespace vibrodem
