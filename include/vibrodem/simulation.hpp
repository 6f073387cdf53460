// Simulation: one shaken bed; owns the particles, lists and history, and advances them in time.
#pragma once

#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrodem/aligned.hpp"
#include "vibrodem/cell_list.hpp"
#include "vibrodem/contact_batch.hpp"
#include "vibrodem/contact_history.hpp"
#include "vibrodem/contact_model.hpp"
#include "vibrodem/neighbor_list.hpp"
#include "vibrodem/particles.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/snapshot.hpp"
#include "vibrodem/spin_barrier.hpp"
#include "vibrodem/walls.hpp"

namespace vibrodem {

struct EngineState;  // io/checkpoint.hpp

// A run that went numerically wrong: the message names step, time, disk id and quantity.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a kernel found wrong; the lowest disk id wins so the report is thread-independent.
struct Fault {
  enum Kind : int { kNone = 0, kNotFinite, kEscaped, kOverlap } kind = kNone;
  std::int32_t id = 0;
  double value = 0.0;
};

class Simulation {
 public:
  // threads <= 0 chooses the thread count from the number of disks.
  explicit Simulation(const Scene& scene, int threads = 0);
  // Starts from explicit disks instead of the scene's initial state.
  Simulation(const Scene& scene, const std::vector<DiskSpec>& disks, int threads);

  void step();
  void advance(std::int64_t steps);

  // The thread count the engine takes for a bed of this many disks when none is asked for.
  static int automatic_threads(std::size_t disks);

  std::int64_t step_count() const noexcept { return step_; }
  double time() const noexcept { return time_; }
  double dt() const noexcept { return dt_; }
  BoxState box() const noexcept { return drive_.at(time_); }
  const Scene& scene() const noexcept { return scene_; }
  const Derived& derived() const noexcept { return derived_; }
  int threads() const noexcept { return threads_; }
  // Bands of the force split (fixed by the number of disks; see band_count in simulation.cpp).
  int bands() const noexcept { return bands_; }
  // Whether every pair crossing a band edge ends in the next band (else each disk pass
  // waits for the pair passes of all lower threads).
  bool bands_adjacent() const noexcept { return adjacent_; }
  bool friction() const noexcept { return friction_; }
  // Whether the time steps run the kernels specialised for disks of one size and mass
  // (chosen at the start when every disk is alike; the results are the same bits as the
  // general kernels'). allow_uniform_kernel(false) forces the general ones (tests,
  // benchmarks).
  bool uniform_kernel() const noexcept { return uniform_kernel_ && uniform_.valid; }
  void allow_uniform_kernel(bool allow) noexcept { uniform_kernel_ = allow; }

  const Particles& particles() const noexcept { return p_; }
  Particles& mutable_particles() noexcept { return p_; }
  const NeighborList& neighbors() const noexcept { return list_; }
  std::int64_t rebuilds() const noexcept { return rebuilds_; }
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
  void init(const std::vector<DiskSpec>& disks);
  // One thread's share of a batch of steps inside the persistent parallel region.
  void run_batch(int tid, std::int64_t steps, std::int64_t& done);
  // kUniform: every disk has the same size and mass (uniform_), so the kernels use
  // those numbers instead of reading per-disk and per-pair columns (the same bits).
  template <bool kFriction, bool kCommit, bool kUniform = false>
  void pair_forces(int b0, int b1, int q, std::uint32_t tick, ContactBatch& batch,
                   Fault& fault) noexcept;
  // Copies slots lo .. hi of the particle columns into the mirrors xz_ and vw_, and back.
  void sync_mirror(std::size_t lo, std::size_t hi) noexcept;
  void sync_columns(std::size_t lo, std::size_t hi) noexcept;
  // kKicks: 0 = forces only; 1 = then v += a dt and drift (semi-implicit Euler);
  // 2 = then two half kicks (closing this step, opening the next) and drift (Verlet).
  template <bool kFriction, bool kCommit, int kKicks, bool kUniform = false>
  // near: room for one slot per disk of the bands, plus one.
  void disk_forces(int b0, int b1, const BoxState& b, const BoxState& nb, std::int32_t* near,
                   Fault& fault, double& max_d2) noexcept;
  template <bool kFriction, bool kCommit, bool kUniform>
  void disk_kicks(int kicks, int b0, int b1, const BoxState& b, const BoxState& nb,
                  std::int32_t* near, Fault& fault, double& max_d2) noexcept;
  // The two passes for this scene's features (friction or none; the one-size kernels when
  // uniform), dispatched once per band.
  template <bool kCommit>
  void pair_pass(bool uniform, int b0, int b1, int q, std::uint32_t tick, ContactBatch& batch,
                 Fault& fault) noexcept;
  template <bool kCommit>
  void disk_pass(bool uniform, int kicks, int b0, int b1, const BoxState& b, const BoxState& nb,
                 std::int32_t* near, Fault& fault, double& max_d2) noexcept;
  void mark_near_walls(int b0, int b1, double t) noexcept;
  void mark_near_walls_band(std::size_t lo, std::size_t hi, double t) noexcept;
  void evaluate_all_forces(bool commit);
  void rebuild_impl(bool resort, int q, std::uint32_t tick);
  void split_work();
  void raise(const Fault& f) const;
  bool spring_valid(std::size_t k) const noexcept { return stamp_[parity_][k] == tick_; }
  // Gear predictor-corrector (time.integrator = "gear4"), src/integrator_gear.cpp.
  void advance_gear(std::int64_t steps);
  void gear_start();
  void gear_follow_storage_order();

  Scene scene_;
  Derived derived_;
  Drive drive_;
  Particles p_;
  CellList cells_;
  NeighborList list_;
  ContactHistory history_;
  // Tangential spring per pair of list_, double-buffered by parity: a step reads
  // buffer q and its pair's owner (lower slot) writes buffer q^1, stamped with
  // the tick it is valid for, so pairs out of contact cost no write at all.
  std::vector<double> xi_[2];
  std::vector<std::uint32_t> stamp_[2];
  int parity_ = 0;
  std::uint32_t tick_ = 1;
  // Bands: a fixed split of the storage slots into contiguous ranges (slots are
  // sorted by cell, so bands are height slabs) that depends on the number of disks
  // only, never on the thread count; a thread takes whole bands. In the pair pass a
  // pair whose two disks share a band adds its force to both directly, in row order;
  // a pair that crosses into a later band (its second disk is beyond the band) leaves
  // its share for that disk in cross_force_, which the disk pass adds afterwards in
  // pair order. So every disk's sum has a fixed order whatever the threads.
  struct CrossForce {
    double fx = 0.0, fz = 0.0, tq = 0.0;
  };
  int bands_ = 1;
  std::vector<std::size_t> band_;        // slots of band b: band_[b] .. band_[b+1]
  std::vector<std::size_t> cross_band_;  // cross slots of band b's pairs
  std::vector<std::int32_t> cross_;      // cross slot of pair p, or -1
  std::vector<CrossForce> cross_force_;
  std::vector<std::int32_t> cross_in_start_;  // cross slots received by disk i:
  std::vector<std::int32_t> cross_in_;        //   cross_in_[cross_in_start_[i] .. [i+1]]
  std::vector<std::int32_t> recv_;            // disks receiving cross shares, ascending
  std::vector<std::size_t> recv_band_;        // those of band b: recv_band_[b] .. [b+1]
  std::vector<double> pair_d_;                // contact distance R_a + R_c of pair p
  std::vector<double> pair_meff_;             // m_a m_c / (m_a + m_c) of pair p
  std::vector<double> pair_ra_, pair_rc_;     // R_a and R_c of pair p
  // Mirrors of the particle columns, interleaved per slot for the kernels' vector loads
  // (src/pair_gather.hpp): (x, z) and (vx, vz, omega, R). Inside a batch of steps they
  // are the state: run_batch fills them from the columns after its opening kick, the
  // disk passes advance them, and the columns are filled back before a rebuild, when
  // the batch stops on a fault and before the closing half kick. evaluate_all_forces
  // fills them from the columns.
  AlignedVector<double> xz_, vw_;
  // Per thread: its band's touching pairs of the step, gathered for the contact law.
  std::vector<ContactBatch> batch_;

  struct alignas(64) ThreadSlot {
    Fault pair_fault, disk_fault;
    // Largest squared displacement since the list build, by step parity: step s
    // writes [s & 1] while the others may still read [(s - 1) & 1] at its start.
    double max_d2_by_parity[2] = {0.0, 0.0};
  };
  std::vector<ThreadSlot> slots_;
  // Step count (within the batch) whose pair pass this thread has finished.
  struct alignas(64) PipelineFlag {
    std::atomic<std::int64_t> pairs_done{0};
  };
  std::vector<PipelineFlag> pipeline_;
  bool adjacent_ = true;            // every pair crossing a band edge ends in the next band
  std::vector<int> thread_band_;    // bands of thread t: thread_band_[t] .. [t+1]
  SpinBarrier barrier_;
  std::vector<double> scratch_d_;
  std::vector<std::int32_t> scratch_i_;
  std::vector<std::uint8_t> scratch_u8_;

  // The one size and mass of every disk, where they are all alike (valid).
  struct UniformDisk {
    bool valid = false;
    double radius = 0.0, d = 0.0, mass = 0.0, inv_mass = 0.0, inv_inertia = 0.0, m_eff = 0.0;
  };
  UniformDisk uniform_;
  bool uniform_kernel_ = true;

  int threads_ = 1;
  bool friction_ = true;
  bool verlet_ = true;
  std::int64_t step_ = 0;
  double time_ = 0.0, dt_ = 0.0;
  double gravity_ = 1.0, skin_ = 0.2;
  std::int64_t rebuilds_ = 0;
  int rebuilds_since_resort_ = 0;
  LinearSpringDashpot pair_model_{}, wall_model_{};
  double max_overlap_ = 0.1;

  // Gear state beyond x, v (in p_) and omega: scaled derivatives b_k = dt^k/k! d^k x/dt^k
  // (k = 2..4) of the position and s_k = dt^k/k! d^k omega/dt^k (k = 1..4) of the spin,
  // per storage slot; id records the slot order they were stored in.
  struct GearState {
    std::vector<double> bx[3], bz[3], s[4];
    std::vector<std::int32_t> id;
    std::vector<std::int32_t> scratch;
  };
  bool gear_ = false;
  GearState gear_state_;
};

}  // namespace vibrodem
