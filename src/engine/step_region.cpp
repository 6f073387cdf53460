// StepRegion: one batch of steps, each thread taking its bands; the pair and disk passes pipelined
// between threads.
#include "vibrodem/engine/step_region.hpp"

#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <limits>
#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
#endif

#include "vibrodem/engine/disk_pass.hpp"
#include "vibrodem/engine/pair_pass.hpp"

namespace vibrodem {

struct StepRegion::Thread {
  int tid = 0;
  int band_first = 0, band_last = 0;  // the thread's bands
  bool sense = false;                 // its side of the barrier
  SpringClock clock;                  // the springs of the step it is in
  BoxState box{}, next_box{};         // at this step's time and at the next step's
  ContactBatch* batch = nullptr;
  ThreadSlot* slot = nullptr;

  std::size_t slot_begin(const Engine& e) const { return e.split.begin_of(band_first); }
  std::size_t slot_end(const Engine& e) const { return e.split.begin_of(band_last); }
};

namespace {

using Column = Eigen::Map<Eigen::ArrayXd>;
using ConstColumn = Eigen::Map<const Eigen::ArrayXd>;

// The kick of policy I on the velocity and (with friction) spin columns of slots lo .. hi.
template <class F, class I>
void kick_columns(Particles& p, std::size_t lo, std::size_t hi, double dt) noexcept {
  const auto n = static_cast<Eigen::Index>(hi - lo);
  const double h = I::kick_time(dt);
  const ConstColumn inv_m(p.inv_mass.data() + lo, n);
  Column vx(p.vx.data() + lo, n), vz(p.vz.data() + lo, n);
  vx = kicked(vx, ConstColumn(p.fx.data() + lo, n), inv_m, h);
  vz = kicked(vz, ConstColumn(p.fz.data() + lo, n), inv_m, h);
  if constexpr (F::kFriction) {
    Column w(p.omega.data() + lo, n);
    w = kicked(w, ConstColumn(p.torque.data() + lo, n), ConstColumn(p.inv_inertia.data() + lo, n),
               h);
  }
}

// A cheap monotonic tick count for the band costs: the time-stamp counter where there is
// one (a few ns to read), the steady clock elsewhere.
inline std::uint64_t ticks() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  return __rdtsc();
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

// Every 4th step of a threaded batch is timed band by band: enough samples between two
// revisions (some hundreds of steps), for about ten counter reads per thread on a timed step.
constexpr std::int64_t kTimedStepMask = 3;
// A new split is taken only if it cuts the slowest thread's time by more than this share.
constexpr double kRebalanceGain = 0.03;
// Steps between two revisions of the split when no list rebuild comes first (a power of 2).
constexpr std::int64_t kRebalanceSteps = 2048;

}  // namespace

void StepRegion::configure(int threads) {
  threads_ = threads;
  slots_.assign(static_cast<std::size_t>(threads_), ThreadSlot{});
  pipeline_ = std::vector<PipelineFlag>(static_cast<std::size_t>(threads_));
  barrier_.reset(threads_);
}

std::int64_t StepRegion::run(Engine& e, std::int64_t step0, std::int64_t steps, Fault& fault) {
  for (auto& slot : slots_) slot = ThreadSlot{};
  for (auto& flag : pipeline_) flag.pairs_done.store(0, std::memory_order_relaxed);
  barrier_.reset(threads_);  // each thread's sense starts false
  const auto bands = static_cast<std::size_t>(e.split.bands);
  if (thread_begin_.size() != static_cast<std::size_t>(threads_) + 1 ||
      band_cost_.size() != bands) {
    // BandSplit's equal split, for this region's thread count (which may be below the
    // engine's: the automatic choice runs chunks on one thread of a team).
    thread_begin_.assign(static_cast<std::size_t>(threads_) + 1, e.split.bands);
    for (int t = 0; t <= threads_; ++t)
      thread_begin_[static_cast<std::size_t>(t)] =
          static_cast<int>(static_cast<std::int64_t>(t) * e.split.bands / threads_);
    band_cost_.assign(bands, BandCost{});
    timed_steps_ = 0;
    split_cost_.assign((static_cast<std::size_t>(threads_) + 1) * (bands + 1), 0.0);
    split_choice_.assign(split_cost_.size(), 0);
  }
  std::int64_t done = 0;
  with_features(e.params.friction, true, e.uniform_kernel(), e.params.kicks, [&](auto f, auto i) {
    using F = decltype(f);
    using I = decltype(i);
    if constexpr (I::kKicks > 0) {
      if (threads_ == 1) {
        run_thread<F, I>(e, 0, step0, steps, done);
      } else {
#pragma omp parallel num_threads(threads_)
        run_thread<F, I>(e, omp_get_thread_num(), step0, steps, done);
      }
    }
  });
  if (e.params.friction) e.springs.clock.advance(done);
  if (e.wall_sums.on) e.wall_sums.steps += done;
  for (const auto& slot : slots_) {
    fault.keep_lowest(slot.pair_fault);
    fault.keep_lowest(slot.disk_fault);
  }
  return done;
}

// Faults are read only where no thread can be writing them: the disk pass's after the
// barrier that follows it, the pair pass's after the next one.
bool StepRegion::any_fault() const noexcept {
  for (const auto& other : slots_)
    if (other.disk_fault.any() || other.pair_fault.any()) return true;
  return false;
}

// The thread's first band is read by the pairs of the band below it and receives that
// band's cross shares: its disk pass waits for the pair pass of the thread below (of every
// thread below when some pair reaches beyond the next band).
void StepRegion::wait_below(const Thread& th, std::int64_t seq, bool adjacent) const noexcept {
  for (int below = adjacent ? th.tid - 1 : 0; below < th.tid; ++below) {
    const auto& flag = pipeline_[static_cast<std::size_t>(below)].pairs_done;
    spin_until([&] { return flag.load(std::memory_order_acquire) >= seq; });
  }
}

template <class F, class I>
void StepRegion::run_thread(Engine& e, int tid, std::int64_t step0, std::int64_t steps,
                            std::int64_t& done) noexcept {
  Thread th;
  th.tid = tid;
  th.band_first = thread_begin_[static_cast<std::size_t>(tid)];
  th.band_last = thread_begin_[static_cast<std::size_t>(tid) + 1];
  th.clock = e.springs.clock;
  th.batch = &e.batches[static_cast<std::size_t>(tid)];
  th.slot = &slots_[static_cast<std::size_t>(tid)];
  open_batch<F, I>(e, th, step0);
  th.next_box = e.drive.at(static_cast<double>(step0 + 1) * e.params.dt);
  for (std::int64_t s = 0; s < steps; ++s) {
    barrier_.wait(th.sense);
    if (any_fault()) {
      if (tid == 0) done = s;  // the failed step counts as done
      e.mirrors.store(e.p, th.slot_begin(e), th.slot_end(e), !e.params.predict);
      return;
    }
    rebuild_if_due(e, th, s, step0 + s);
    th.box = th.next_box;
    th.next_box = e.drive.at(static_cast<double>(step0 + s + 2) * e.params.dt);
    step_bands<F, I>(e, th, s, steps);
    if (F::kFriction) th.clock.advance();
  }
  barrier_.wait(th.sense);
  if (tid == 0) done = steps;
  // The thread's disks of the columns filled back from the mirrors (its bands as they are
  // now: a rebuild may move the band edges).
  e.mirrors.store(e.p, th.slot_begin(e), th.slot_end(e), !e.params.predict);
  if (any_fault()) return;
  close_batch<F, I>(e, th);
}

// The opening kick and drift of the first step, from the forces already there, band by
// band as every loop over disks that the compiler may vectorise; then the mirrors, the
// displacement read by step 0 and the wall marks.
template <class F, class I>
void StepRegion::open_batch(Engine& e, Thread& th, std::int64_t step0) noexcept {
  Particles& p = e.p;
  const double dt = e.params.dt;
  double max_d2 = 0.0;
  for (int band = th.band_first; band < th.band_last; ++band) {
    const std::size_t lo = e.split.begin_of(band), hi = e.split.begin_of(band + 1);
    kick_columns<F, I>(p, lo, hi, dt);
    for (std::size_t i = lo; i < hi; ++i) {
      p.x[i] += p.vx[i] * dt;
      p.z[i] += p.vz[i] * dt;
      const double dx = p.x[i] - p.x0[i], dz = p.z[i] - p.z0[i];
      max_d2 = std::max(max_d2, dx * dx + dz * dz);
    }
  }
  e.mirrors.fill(p, th.slot_begin(e), th.slot_end(e), e.params.predict ? I::kick_time(dt) : 0.0);
  th.slot->max_d2_by_parity[1] = max_d2;  // read by step 0
  mark_near_walls(e, th.band_first, th.band_last, static_cast<double>(step0 + 1) * dt);
}

// Every thread reads all threads' largest displacement of the previous step (in the
// buffer no thread writes during this one) and takes the same decision: if any disk moved
// more than skin/2, thread 0 rebuilds between two more barriers.
void StepRegion::rebuild_if_due(Engine& e, Thread& th, std::int64_t s, std::int64_t step) noexcept {
  const int read = static_cast<int>((s + 1) & 1);
  double worst = 0.0;
  for (const auto& other : slots_) worst = std::max(worst, other.max_d2_by_parity[read]);
  // A NaN displacement compares false here; the disk pass catches it.
  const bool rebuild = worst > 0.25 * e.params.skin * e.params.skin;
  // A bed at rest may go long without a rebuild: its split is revised every kRebalanceSteps.
  const bool balance = threads_ > 1 && (balance_ || cycle_splits_);
  const bool revise = balance && (step & (kRebalanceSteps - 1)) == 0;
  if (!rebuild && !revise) return;
  barrier_.wait(th.sense);  // everyone has read the maxima before they change
  if (th.tid == 0) {
    if (rebuild) {
      // the list is built (and re-sorted) from the columns
      e.mirrors.store(e.p, 0, e.p.size(), !e.params.predict);
      e.rebuild(e.resort_due(), th.clock);
    }
    if (balance) rebalance();
  }
  barrier_.wait(th.sense);
  th.band_first = thread_begin_[static_cast<std::size_t>(th.tid)];
  th.band_last = thread_begin_[static_cast<std::size_t>(th.tid) + 1];
}

// The contiguous split of the bands into the threads' ranges whose slowest thread has the
// least measured cost (a table over threads x bands), taken if it beats the current split
// by kRebalanceGain; then the costs start again. The bands themselves, and so the sums,
// stay as they are.
void StepRegion::rebalance() noexcept {
  const auto timed = timed_steps_;
  timed_steps_ = 0;
  if (cycle_splits_) {
    // Each thread's first band from a fixed pseudo-random sequence, sorted.
    const int bands = static_cast<int>(band_cost_.size());
    for (int t = 1; t < threads_; ++t) {
      cycle_state_ = cycle_state_ * 1664525u + 1013904223u;
      thread_begin_[static_cast<std::size_t>(t)] =
          static_cast<int>((cycle_state_ >> 8) % static_cast<std::uint32_t>(bands + 1));
    }
    std::sort(thread_begin_.begin() + 1, thread_begin_.end() - 1);
    ++split_changes_;
    for (auto& c : band_cost_) c.ticks = 0;
    return;
  }
  const auto k = static_cast<int>(band_cost_.size());
  const int t_count = threads_;
  std::vector<double>& best = split_cost_;  // best[t (k + 1) + j]: bands 0 .. j on threads 0 .. t
  std::vector<int>& cut = split_choice_;    // where thread t's bands start in that best split
  const auto at = [k](int t, int j) { return static_cast<std::size_t>(t * (k + 1) + j); };
  const auto cost = [&](int b) {
    return static_cast<double>(band_cost_[static_cast<std::size_t>(b)].ticks);
  };
  if (timed >= 8) {
    double current = 0.0;
    for (int t = 0; t < t_count; ++t) {
      double sum = 0.0;
      for (int b = thread_begin_[static_cast<std::size_t>(t)];
           b < thread_begin_[static_cast<std::size_t>(t) + 1]; ++b)
        sum += cost(b);
      current = std::max(current, sum);
    }
    for (int j = 0; j <= k; ++j) {
      double sum = 0.0;
      for (int b = 0; b < j; ++b) sum += cost(b);
      best[at(0, j)] = sum;
      cut[at(0, j)] = 0;
    }
    for (int t = 1; t < t_count; ++t)
      for (int j = 0; j <= k; ++j) {
        double sum = 0.0, lowest = std::numeric_limits<double>::infinity();
        int where = j;
        for (int i = j; i >= 0; --i) {  // thread t takes bands i .. j
          if (i < j) sum += cost(i);
          const double worst = std::max(best[at(t - 1, i)], sum);
          if (worst < lowest) {
            lowest = worst;
            where = i;
          }
        }
        best[at(t, j)] = lowest;
        cut[at(t, j)] = where;
      }
    if (best[at(t_count - 1, k)] < (1.0 - kRebalanceGain) * current) {
      int j = k;
      for (int t = t_count - 1; t >= 0; --t) {
        thread_begin_[static_cast<std::size_t>(t) + 1] = j;
        j = cut[at(t, j)];
      }
      thread_begin_[0] = 0;
      ++split_changes_;
    }
  }
  for (auto& c : band_cost_) c.ticks = 0;
}

// The thread's bands in order, each band's pair pass followed at once by its disk pass
// (the last step of the batch without kicks: the closing half kick follows the batch).
// Only the first band's disk pass waits for the thread below (PipelineFlag).
template <class F, class I>
void StepRegion::step_bands(Engine& e, Thread& th, std::int64_t s, std::int64_t steps) noexcept {
  const std::int64_t seq = s + 1;
  const bool last = s + 1 == steps, adjacent = e.split.adjacent, wait_first = th.tid > 0;
  const bool record_walls = e.wall_sums.on;
  auto& pairs_done = pipeline_[static_cast<std::size_t>(th.tid)].pairs_done;
  double max_d2 = 0.0;
  const auto disks = [&](int b) {
    std::int32_t* near = th.batch->near_wall.data();
    if (last)
      disk_pass<F, ForcesOnly>(e, b, b + 1, th.box, th.next_box, near, th.slot->disk_fault, max_d2,
                               record_walls);
    else
      disk_pass<F, I>(e, b, b + 1, th.box, th.next_box, near, th.slot->disk_fault, max_d2,
                      record_walls);
  };
  // On a timed step each band is charged the ticks of its two passes (not the waits).
  const bool timed = threads_ > 1 && (s & kTimedStepMask) == 0;
  if (timed && th.tid == 0) ++timed_steps_;
  std::uint64_t tick = timed ? ticks() : 0;
  const auto charge = [&](int b) {
    if (!timed) return;
    const std::uint64_t now = ticks();
    band_cost_[static_cast<std::size_t>(b)].ticks += now - tick;
    tick = now;
  };
  const auto pairs = [&](int b) {
    pair_pass<F>(e, b, b + 1, th.clock, *th.batch, th.slot->pair_fault);
    charge(b);
  };
  const auto disks_timed = [&](int b) {
    disks(b);
    charge(b);
  };
  for (int b = th.band_first; b < th.band_last; ++b) {
    pairs(b);
    if (b + 1 == th.band_last) pairs_done.store(seq, std::memory_order_release);
    if (!wait_first || (adjacent && b != th.band_first)) disks_timed(b);
  }
  if (wait_first) {
    wait_below(th, seq, adjacent);
    if (timed) tick = ticks();
    for (int b = th.band_first; b < th.band_last; ++b)
      if (!adjacent || b == th.band_first) disks_timed(b);
  }
  if (th.band_first == th.band_last) pairs_done.store(seq, std::memory_order_release);
  th.slot->max_d2_by_parity[static_cast<int>(s & 1)] = max_d2;
}

// The closing half kick of the last step (Verlet): the state is synchronised again.
template <class F, class I>
void StepRegion::close_batch(Engine& e, const Thread& th) noexcept {
  if constexpr (I::kClosingKick) {
    for (int band = th.band_first; band < th.band_last; ++band)
      kick_columns<F, I>(e.p, e.split.begin_of(band), e.split.begin_of(band + 1), e.params.dt);
  }
}

std::size_t StepRegion::bytes() const noexcept {
  return pipeline_.capacity() * sizeof(PipelineFlag) + slots_.capacity() * sizeof(ThreadSlot);
}

}  // namespace vibrodem
