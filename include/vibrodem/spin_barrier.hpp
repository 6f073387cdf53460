// SpinBarrier: a sense-reversing barrier for the threads of one persistent parallel region.
#pragma once

#include <atomic>
#include <thread>

namespace vibrodem {

// An OpenMP barrier costs about 1.1 us here and a spinning one about 0.3 us
// (docs/performance.md); a time step at N = 1600 on two threads is a few us. After a
// bounded spin the waiting thread yields, so an oversubscribed machine does not
// stall (bench: BM_Step/.../2).
// Spins (with the CPU's pause hint) until done() holds; after 1000 spins it yields the
// core between checks.
template <class Done>
inline void spin_until(const Done& done) noexcept {
  int spins = 0;
  while (!done()) {
    if (++spins > 1000) {
      std::this_thread::yield();
    } else {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
  }
}

class SpinBarrier {
 public:
  explicit SpinBarrier(int threads = 1) : threads_(threads) {}
  void reset(int threads) noexcept {
    threads_ = threads;
    count_.store(0, std::memory_order_relaxed);
    sense_.store(false, std::memory_order_relaxed);
  }
  // local_sense belongs to the calling thread and starts false.
  void wait(bool& local_sense) noexcept {
    if (threads_ <= 1) return;
    local_sense = !local_sense;
    if (count_.fetch_add(1, std::memory_order_acq_rel) == threads_ - 1) {
      count_.store(0, std::memory_order_relaxed);
      sense_.store(local_sense, std::memory_order_release);
      return;
    }
    spin_until([&] { return sense_.load(std::memory_order_acquire) == local_sense; });
  }

 private:
  int threads_;
  alignas(64) std::atomic<int> count_{0};
  alignas(64) std::atomic<bool> sense_{false};
};

}  // namespace vibrodem
