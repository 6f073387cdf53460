// StepRegion: the persistent parallel region of a batch of steps (barrier, pipeline flags, thread
// slots, fault merge).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "vibrodem/engine/engine.hpp"
#include "vibrodem/spin_barrier.hpp"

namespace vibrodem {

// Runs a batch of velocity Verlet or semi-implicit Euler steps of an Engine inside one
// parallel region (no OpenMP at all with one thread); see ARCHITECTURE.md "A time step".
class StepRegion {
 public:
  void configure(int threads);
  int threads() const noexcept { return threads_; }
  // Advances e by up to `steps` steps from step `step0`, its springs from e.springs.clock.
  // Returns the steps done (a failed step counts as done) and in `fault` the fault of the
  // lowest disk id, if any; e.springs.clock is advanced by the steps done.
  std::int64_t run(Engine& e, std::int64_t step0, std::int64_t steps, Fault& fault);
  std::size_t bytes() const noexcept;
  // Changes of the threads' split since configure (see thread_begin_).
  std::int64_t split_changes() const noexcept { return split_changes_; }
  // Tests: each revision takes the next split of a fixed sequence instead of the best one.
  void cycle_splits(bool on) noexcept { cycle_splits_ = on; }
  // Whether the split follows the band costs (default) or stays BandSplit's equal one.
  void balance(bool on) noexcept { balance_ = on; }

 private:
  struct alignas(64) ThreadSlot {
    Fault pair_fault, disk_fault;
    // Largest squared displacement since the list build, by step parity: step s writes
    // [s & 1] while the others may still read [(s - 1) & 1] at its start.
    double max_d2_by_parity[2] = {0.0, 0.0};
  };
  // The step count (within the batch) whose pair pass this thread has finished.
  struct alignas(64) PipelineFlag {
    std::atomic<std::int64_t> pairs_done{0};
  };
  // Timer ticks that band b's pair and disk passes took on the timed steps since the last
  // rebalance; written only by the thread that runs the band.
  struct alignas(64) BandCost {
    std::uint64_t ticks = 0;
  };
  // What one thread carries through the batch.
  struct Thread;

  template <class F, class I>
  void run_thread(Engine& e, int tid, std::int64_t step0, std::int64_t steps,
                  std::int64_t& done) noexcept;
  template <class F, class I>
  void open_batch(Engine& e, Thread& th, std::int64_t step0) noexcept;
  template <class F, class I>
  void step_bands(Engine& e, Thread& th, std::int64_t s, std::int64_t steps) noexcept;
  template <class F, class I>
  void close_batch(Engine& e, const Thread& th) noexcept;
  void rebuild_if_due(Engine& e, Thread& th, std::int64_t s, std::int64_t step) noexcept;
  void rebalance() noexcept;
  bool any_fault() const noexcept;
  void wait_below(const Thread& th, std::int64_t seq, bool adjacent) const noexcept;

  int threads_ = 1;
  std::vector<ThreadSlot> slots_;
  std::vector<PipelineFlag> pipeline_;
  SpinBarrier barrier_;
  // The threads' bands: thread t runs bands thread_begin_[t] .. [t + 1]. They start as
  // BandSplit's equal split and move, at list rebuilds and every 2048 steps, to the
  // split that the measured band costs balance best (rebalance). Which thread runs a band
  // never changes the bits.
  std::vector<int> thread_begin_;
  std::vector<BandCost> band_cost_;
  std::int64_t timed_steps_ = 0;    // steps timed since the last rebalance (thread 0's count)
  std::vector<double> split_cost_;  // rebalance's table, (threads + 1) x (bands + 1)
  std::vector<int> split_choice_;
  std::int64_t split_changes_ = 0;
  bool cycle_splits_ = false;
  bool balance_ = true;
  std::uint32_t cycle_state_ = 1;
};

}  // namespace vibrodem
