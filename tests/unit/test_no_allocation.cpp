// The time-step loop allocates nothing: after a warm-up that sizes every buffer, thousands
// of steps of a driven bed, with neighbour rebuilds and re-sorts, on 1 and 2 threads and
// with the automatic count switching between them, leave
// the count of global operator new calls unchanged. (Counting replacement of the global
// operator new for this test executable; it forwards to malloc.)
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace {
std::atomic<long long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The nothrow form too (std::stable_sort's temporary buffer uses it): its memory comes back
// through the operator delete above, so it must come from malloc as well (else the
// sanitizer's own nothrow new would be paired with free).
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace vibrodem {
namespace {

// threads = -2: the automatic count with a team of two, switched every 500 steps (both
// step regions are used in the warm-up).
void expect_no_allocation(int threads) {
  Scene s;
  s.particles.count = 800;
  s.particles.init = InitKind::kCrystalA;
  s.drive.gamma = 2.0;
  s.drive.ramp_periods = 0.0;  // jolted: the bed flies, the list is rebuilt often
  s.neighbor.resort_every = 1;
  validate_scene(s);
  Simulation sim(s, make_initial_disks(s, std::max(1, threads)), threads);
  if (threads < 0) sim.alternate_thread_counts(500);
  sim.advance(3000);  // warm-up: the first rebuilds may still grow a buffer
  const std::int64_t rebuilds = sim.rebuilds();
  const long long before = g_allocations.load();
  sim.advance(6000);
  const long long after = g_allocations.load();
  ASSERT_GT(sim.rebuilds(), rebuilds) << "no rebuild in the measured steps";
  EXPECT_EQ(after - before, 0) << (after - before) << " allocations in 6000 steps with "
                               << (sim.rebuilds() - rebuilds) << " rebuilds, " << threads
                               << " thread(s)";
}

TEST(NoAllocation, StepLoopOneThread) { expect_no_allocation(1); }
TEST(NoAllocation, StepLoopTwoThreads) { expect_no_allocation(2); }
TEST(NoAllocation, StepLoopAutomaticCountSwitching) { expect_no_allocation(-2); }

}  // namespace
}  // namespace vibrodem
