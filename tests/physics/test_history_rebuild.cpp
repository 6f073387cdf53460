// Tangential contact history survives neighbour-list rebuilds and re-sorts of the storage.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/contact_history.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

using test::disk;
using test::list_scene;

// Every live spring of the simulation, by pair of original ids, and the wall springs by id.
struct Springs {
  std::map<std::uint64_t, double> pairs;
  std::map<std::pair<std::int32_t, int>, double> walls;
};

Springs springs_of(const Simulation& sim) {
  Springs out;
  const auto& l = sim.neighbors();
  const auto& id = sim.particles().id;
  for (std::size_t k = 0; k < l.pair_count(); ++k) {
    const std::int32_t a = id[static_cast<std::size_t>(l.first()[k])], b = id[static_cast<std::size_t>(l.second()[k])];
    const double xi = sim.tangential_spring(a, b);
    if (xi != 0.0) out.pairs[pair_key(a, b)] = xi;
  }
  for (std::size_t k = 0; k < sim.particles().size(); ++k)
    for (int w = 0; w < 4; ++w) {
      const double xi = sim.wall_spring(id[k], static_cast<Wall>(w));
      if (xi != 0.0) out.walls[{id[k], w}] = xi;
    }
  return out;
}

// Same keys, and every value the same bits.
::testing::AssertionResult same_springs(const Springs& a, const Springs& b) {
  if (a.pairs.size() != b.pairs.size())
    return ::testing::AssertionFailure() << a.pairs.size() << " pair springs before, " << b.pairs.size() << " after";
  for (const auto& [k, v] : a.pairs) {
    auto it = b.pairs.find(k);
    if (it == b.pairs.end()) return ::testing::AssertionFailure() << "pair " << (k >> 32) << "-" << (k & 0xffffffffu) << " lost its spring";
    if (std::memcmp(&v, &it->second, sizeof v) != 0)
      return ::testing::AssertionFailure() << "pair " << (k >> 32) << "-" << (k & 0xffffffffu) << ": " << v << " became " << it->second;
  }
  if (a.walls != b.walls) return ::testing::AssertionFailure() << "wall springs changed";
  return ::testing::AssertionSuccess();
}

// Two disks squeezed between the side walls of a box 1.998 wide (each of the three
// contacts overlaps by 0.002/3, F_n ~ 667) and sheared by opposite vertical velocities
// +-0.01, gravity 0: the disk-disk and disk-wall contacts stick (k_t xi << mu F_n)
// and their springs are loaded. A forced rebuild with re-sort must carry every spring
// over bit for bit, and the run continues exactly as without the rebuild (two disks
// in one cell: the storage order cannot change, so the force sums are the same).
TEST(HistoryRebuild, ShearedPairKeepsSpringsExactly) {
  const double delta = 0.002 / 3.0;
  Scene s = list_scene({disk(-(0.499 + delta), 0.0, 0.0, 0.01), disk(0.499 + delta, 0.0, 0.0, -0.01)});
  s.box.width = 1.998;
  // Two runs in lockstep (the engine is deterministic); only `sim` gets extra rebuilds.
  Simulation sim(s, s.particles.disks, 1), reference(s, s.particles.disks, 1);
  sim.advance(2000);
  reference.advance(2000);
  ASSERT_TRUE(test::snapshots_bitwise_equal(reference.snapshot(), sim.snapshot())) << "not deterministic";
  ASSERT_EQ(sim.contact_count(), 1u);
  const double xi01 = sim.tangential_spring(0, 1);
  ASSERT_NE(xi01, 0.0);
  EXPECT_EQ(sim.tangential_spring(1, 0), xi01);
  EXPECT_LT(std::fabs(1e4 * xi01), 0.6 * 600) << "the test assumes a sticking contact";
  ASSERT_NE(sim.wall_spring(0, kLeft), 0.0);
  ASSERT_NE(sim.wall_spring(1, kRight), 0.0);
  EXPECT_EQ(sim.wall_spring(0, kRight), 0.0);
  const Springs before = springs_of(sim);

  sim.rebuild(true);
  EXPECT_TRUE(same_springs(before, springs_of(sim)));
  EXPECT_EQ(sim.tangential_spring(0, 1), xi01);
  for (int k = 0; k < 50; ++k) {
    reference.advance(10);
    sim.advance(10);
    sim.rebuild(k % 2 == 0);
  }
  EXPECT_TRUE(test::snapshots_bitwise_equal(reference.snapshot(), sim.snapshot()));
  EXPECT_EQ(reference.tangential_spring(0, 1), sim.tangential_spring(0, 1));
}

// A driven crystal (200 disks, Gamma = 2 reached by a ramp over half a period, friction
// on): for t < ~1.5 the plate carries the bed up by ~1 sigma, every contact loaded. The
// bed is never re-sorted by itself (neighbor.resort_every = 0), so by t = 1.1 the storage
// is out of cell order and a forced re-sort permutes it. Every spring must come through
// the permutation bit for bit, and through a plain rebuild too.
Scene ramped_bed() {
  Scene s;
  s.particles.count = 200;
  s.drive.gamma = 2.0;
  s.drive.ramp_periods = 0.5;
  s.neighbor.resort_every = 0;
  validate_scene(s);
  return s;
}

TEST(HistoryRebuild, ResortOfADrivenBedKeepsEverySpring) {
  const Scene ramped = ramped_bed();
  Simulation sim(ramped, make_initial_disks(ramped, 1), 1);
  sim.advance(25000);
  const Springs before = springs_of(sim);
  ASSERT_GT(before.pairs.size(), 200u) << "too few loaded contacts to test";
  const std::vector<std::int32_t> order_before = sim.particles().id;
  sim.rebuild(false);
  EXPECT_EQ(sim.particles().id, order_before) << "a rebuild without re-sort moved disks";
  EXPECT_TRUE(same_springs(before, springs_of(sim)));
  sim.rebuild(true);
  EXPECT_NE(sim.particles().id, order_before) << "the re-sort did not permute: the test is vacuous";
  EXPECT_TRUE(same_springs(before, springs_of(sim)));
  std::size_t moved = 0;
  for (std::size_t k = 0; k < order_before.size(); ++k) moved += order_before[k] != sim.particles().id[k];
  std::printf("  re-sort moved %zu of %zu disks; %zu pair springs, %zu wall springs carried over\n", moved,
              order_before.size(), before.pairs.size(), before.walls.size());
}

// Extra rebuilds must not change the physics. A rebuild changes the order of the pairs
// in each disk's row (and a re-sort the slots), hence the floating-point summation order
// of a disk's forces: bitwise equality is not promised. Over 500 steps of the ramped bed
// the trajectories with and without a forced re-sort every 10 steps must agree to
// 1e-12 relative (max |a - b| / max(1, |a|) over x, z, vx, vz, omega).
// The bed runs the classic onset ("step"), whose law is continuous in the state but for the
// Coulomb cap's kink. The touch onset's event rules are not: a contact whose overlap or cone
// sits within a rounding of a rule's threshold (a touch or separation at a step, a cone
// closing at a step) has one step's share of its tangential impulse moved to the next step
// by a last-bit difference. Measured with "touch" in the debug build: 2.2e-16 after 29 of the
// 50 chunks, 2.3e-12 after the 30th, 3.1e-11 at the end (the release build stayed at 2.2e-16:
// no contact met a threshold). The rebuilds and re-sorts of the touch onset's runs are checked
// bitwise by the thread-identity and restart tests, which rebuild at the same steps.
TEST(HistoryRebuild, ForcedRebuildsEvery10StepsLeaveTheTrajectory) {
  Scene s = ramped_bed();  // the plain run never re-sorts; the other one every 10 steps
  s.contact.onset = s.wall.onset = ContactOnset::kStep;
  for (bool resort : {false, true}) {
    // Two runs in lockstep from the same start; only `rebuilt` gets extra rebuilds.
    Simulation plain(s, make_initial_disks(s, 1), 1), rebuilt(s, make_initial_disks(s, 1), 1);
    plain.advance(20000);
    rebuilt.advance(20000);
    ASSERT_TRUE(test::snapshots_bitwise_equal(plain.snapshot(), rebuilt.snapshot())) << "not deterministic";
    for (int k = 0; k < 50; ++k) {
      plain.advance(10);
      rebuilt.advance(10);
      rebuilt.rebuild(resort);
    }
    const double diff = test::max_relative_difference(plain.snapshot(), rebuilt.snapshot());
    std::size_t moved = 0;
    for (std::size_t k = 0; k < plain.particles().size(); ++k) moved += plain.particles().id[k] != rebuilt.particles().id[k];
    if (resort) {
      EXPECT_GT(moved, 0u) << "the forced re-sorts never changed the storage order";
    }
    const bool bitwise = test::snapshots_bitwise_equal(plain.snapshot(), rebuilt.snapshot());
    std::printf("  forced rebuild%s every 10 steps, 500 steps: max relative difference %.3e (%s), "
                "%zu disks in other slots, %zu contacts\n",
                resort ? " + re-sort" : "", diff, bitwise ? "bitwise equal" : "not bitwise", moved, plain.contact_count());
    EXPECT_LT(diff, 1e-12) << (resort ? "with re-sort" : "without re-sort");
  }
}

}  // namespace
}  // namespace vibrodem
