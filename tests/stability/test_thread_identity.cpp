// 1, 2 and 3 threads give the same bits: driven beds, friction on and off, crystal and random
// starts, one and several force bands per thread.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

// Runs the scene from the given disks with 1 and with `threads` threads for `steps` steps and
// compares x, z, vx, vz and omega by memcmp (tolerance: none), plus the step count,
// the number of list rebuilds, the contacts and the energies.
// With cycle, the threads' split of the bands changes at every list rebuild
// (Simulation::cycle_thread_splits); otherwise it moves as the measured band costs say.
void expect_thread_identity(const Scene& s, const std::vector<DiskSpec>& disks, std::int64_t steps,
                            int threads = 2, bool cycle = false) {
  Simulation one(s, disks, 1), two(s, disks, threads);
  two.cycle_thread_splits(cycle);
  ASSERT_EQ(one.threads(), 1);
  ASSERT_EQ(two.threads(), threads);
  // With one band the threads would have nothing to split.
  ASSERT_GE(two.bands(), threads) << "scene too small to split between the threads";
  // Compare along the way too, so a failure names the first chunk that differs.
  const std::int64_t chunk = steps / 4;
  for (int c = 0; c < 4; ++c) {
    one.advance(chunk);
    two.advance(chunk);
    ASSERT_TRUE(test::snapshots_bitwise_equal(one.snapshot(), two.snapshot()))
        << "after step " << one.step_count();
  }
  EXPECT_EQ(one.rebuilds(), two.rebuilds());
  EXPECT_GT(one.rebuilds(), 0) << "the run never rebuilt its list";
  EXPECT_EQ(one.contact_count(), two.contact_count());
  const double k1 = one.kinetic_energy(), k2 = two.kinetic_energy();
  const double p1 = one.potential_energy(), p2 = two.potential_energy();
  EXPECT_EQ(std::memcmp(&k1, &k2, sizeof k1), 0);
  EXPECT_EQ(std::memcmp(&p1, &p2, sizeof p1), 0);
  EXPECT_EQ(one.particles().id, two.particles().id) << "different storage order";
  if (cycle) {
    EXPECT_GE(two.split_changes(), std::max<std::int64_t>(1, two.rebuilds()))
        << "a rebuild kept the split";
  }
  std::printf(
      "  %zu disks, %d bands, 1 vs %d threads, %lld steps, %lld rebuilds, %zu contacts, K = %.6e, "
      "%lld changes of the threads' split: identical\n",
      disks.size(), one.bands(), threads, static_cast<long long>(one.step_count()),
      static_cast<long long>(one.rebuilds()), one.contact_count(), k1,
      static_cast<long long>(two.split_changes()));
}

// A driven scene. With ramp_periods > 0 the amplitude grows from 0, so the bed stays
// pressed on the plate for the first ~1.5 t0 (many loaded, frictional contacts); with
// no ramp the plate hits the resting bed at A omega at t = 0 and throws it up (a jolt:
// a dilute, colliding bed).
Scene driven(int count, InitKind init, double gamma, double ramp_periods) {
  Scene s;
  s.particles.count = count;
  s.particles.init = init;
  s.drive.gamma = gamma;
  s.drive.ramp_periods = ramp_periods;
  validate_scene(s);
  return s;
}

// Crystal A, 400 disks, Gamma = 2, paper's friction, amplitude ramped over half a period:
// 20000 steps with ~900 loaded contacts at the end.
TEST(ThreadIdentity, DrivenCrystal400WithFriction) {
  const Scene s = driven(400, InitKind::kCrystalA, 2.0, 0.5);
  expect_thread_identity(s, make_initial_disks(s, 1), 20000);
}

// Crystal A, 400 disks, Gamma = 2 without ramp (the jolt), frictionless (mu = 0: the
// spin-free force loop), fixed side walls (only the plate moves).
TEST(ThreadIdentity, JoltedCrystal400FrictionlessFixedSideWalls) {
  Scene s = driven(400, InitKind::kCrystalA, 2.0, 0.0);
  s.contact.mu = 0.0;
  s.wall.mu = 0.0;
  s.drive.move_side_walls = false;
  const auto disks = make_initial_disks(s, 1);
  Simulation probe(s, disks, 1);
  ASSERT_FALSE(probe.friction());
  expect_thread_identity(s, disks, 20000);
}

// A random pour of 400 disks, settled with 1 and with 2 threads (the settling run must
// give the same bits too), then driven at Gamma = 2 with friction, amplitude ramped over
// half a period (loaded, disordered contacts), 20000 steps.
TEST(ThreadIdentity, DrivenRandomBed400) {
  const Scene s = driven(400, InitKind::kRandom, 2.0, 0.5);
  const auto disks1 = make_initial_disks(s, 1);
  const auto disks2 = make_initial_disks(s, 2);
  ASSERT_EQ(disks1.size(), disks2.size());
  for (std::size_t i = 0; i < disks1.size(); ++i) {
    ASSERT_EQ(std::memcmp(&disks1[i].x, &disks2[i].x, sizeof(double)), 0) << "settled disk " << i;
    ASSERT_EQ(std::memcmp(&disks1[i].z, &disks2[i].z, sizeof(double)), 0) << "settled disk " << i;
  }
  expect_thread_identity(s, disks1, 20000);
}

// Spinning, sideways-moving disks in a ramped box at Gamma = 3 with a re-sort at every
// rebuild: the harvest of springs into per-thread shards must still give the same bits.
TEST(ThreadIdentity, AgitatedBedWithFrequentResorts) {
  Scene s = driven(400, InitKind::kCrystalA, 3.0, 0.25);
  s.neighbor.resort_every = 1;
  auto disks = make_initial_disks(s, 1);
  for (std::size_t i = 0; i < disks.size(); ++i) {
    disks[i].vx = 0.5 * std::sin(1.7 * static_cast<double>(i));
    disks[i].omega = 2.0 * std::cos(0.3 * static_cast<double>(i));
  }
  expect_thread_identity(s, disks, 20000);
}

// 800 disks are four bands: two per thread with 2 threads (pairs cross band edges inside
// a thread and between threads), and an uneven 1/1/2 split with 3. Jolted at Gamma = 2
// with friction, so the list is rebuilt while the bed flies.
TEST(ThreadIdentity, JoltedCrystal800TwoAndThreeThreads) {
  const Scene s = driven(800, InitKind::kCrystalA, 2.0, 0.0);
  const auto disks = make_initial_disks(s, 1);
  expect_thread_identity(s, disks, 6000, 2);
  expect_thread_identity(s, disks, 6000, 3);
}

// The threads' share of the bands moves at list rebuilds (to balance the measured band
// costs); whatever the split, threads with no band included, the bits are one thread's.
// 1600 disks (eight bands), jolted: the split cycles through a fixed sequence at every
// rebuild with 2 and 3 threads, then moves as the costs say with 2.
TEST(ThreadIdentity, JoltedCrystal1600AnyThreadSplit) {
  const Scene s = driven(1600, InitKind::kCrystalA, 2.0, 0.0);
  const auto disks = make_initial_disks(s, 1);
  expect_thread_identity(s, disks, 8000, 2, true);
  expect_thread_identity(s, disks, 8000, 3, true);
  expect_thread_identity(s, disks, 8000, 2, false);
}

// The automatic thread count steps chunks on one thread or on the team, switching between
// them as the run goes; switched every 97 steps (whatever the times, so both regions run,
// their chunks starting and ending between list rebuilds and between a rebuild's steps),
// an 800-disk jolted crystal gives one thread's bits, with teams of 2 and 3.
TEST(ThreadIdentity, AutomaticCountSwitchingEveryChunk) {
  const Scene s = driven(800, InitKind::kCrystalA, 2.0, 0.0);
  const auto disks = make_initial_disks(s, 1);
  for (const int team : {2, 3}) {
    Simulation one(s, disks, 1), automatic(s, disks, -team);
    ASSERT_EQ(automatic.threads(), team);
    ASSERT_TRUE(automatic.thread_choice().adaptive());
    automatic.alternate_thread_counts(97);
    // Uneven calls, so chunks also end inside a call and span calls.
    for (const std::int64_t n : {1000, 37, 2500, 1, 2462}) {
      one.advance(n);
      automatic.advance(n);
      ASSERT_TRUE(test::snapshots_bitwise_equal(one.snapshot(), automatic.snapshot()))
          << "team " << team << ", after step " << one.step_count();
    }
    const ThreadChoice& c = automatic.thread_choice();
    EXPECT_EQ(c.steps_on_one() + c.steps_on_team(), automatic.step_count());
    // 6000 steps in chunks of 97: 31 or 32 chunks on each count.
    EXPECT_GE(c.steps_on_one(), 30 * 97);
    EXPECT_GE(c.steps_on_team(), 30 * 97);
    EXPECT_GT(one.rebuilds(), 3) << "the run should rebuild while the counts alternate";
    EXPECT_EQ(one.rebuilds(), automatic.rebuilds());
    const double k1 = one.kinetic_energy(), k2 = automatic.kinetic_energy();
    EXPECT_EQ(std::memcmp(&k1, &k2, sizeof k1), 0);
    std::printf(
        "  team of %d: %lld steps on one thread, %lld on the team, %lld rebuilds: identical\n",
        team, static_cast<long long>(c.steps_on_one()), static_cast<long long>(c.steps_on_team()),
        static_cast<long long>(one.rebuilds()));
  }
}

// A box 400 wide holds 800 disks in two rows: slots run along a row, so the disk above a
// disk is ~400 slots on, two bands of 200 away. Pairs then reach beyond the next band and
// every disk pass waits for all lower threads (the fallback of the pipelined step).
TEST(ThreadIdentity, WideBoxBandsNotAdjacent) {
  Scene s = driven(800, InitKind::kCrystalA, 2.0, 0.0);
  s.box.width = 400.0;
  validate_scene(s);
  const auto disks = make_initial_disks(s, 1);
  {
    Simulation probe(s, disks, 2);
    ASSERT_EQ(probe.bands(), 4);
    ASSERT_FALSE(probe.bands_adjacent()) << "the scene no longer exercises the fallback";
  }
  expect_thread_identity(s, disks, 4000, 2);
  expect_thread_identity(s, disks, 4000, 3);
}

// measure.wall_forces: the wall-force sums are the same bits with 1, 2 and 3 threads (an
// 800-disk jolted crystal: four bands, rows summed per band, bands in order), taken every
// 1000 steps; and recording them changes no bit of the trajectory.
TEST(ThreadIdentity, WallForceSums) {
  Scene s = driven(800, InitKind::kCrystalA, 2.0, 0.0);
  Scene off = s;
  s.measure.wall_forces = true;
  const auto disks = make_initial_disks(s, 1);
  Simulation one(s, disks, 1), two(s, disks, 2), three(s, disks, 3), unrecorded(off, disks, 2);
  ASSERT_EQ(two.bands(), 4);
  ASSERT_FALSE(unrecorded.records_wall_forces());
  double plate = 0.0, side = 0.0;
  for (int c = 0; c < 6; ++c) {
    for (Simulation* sim : {&one, &two, &three, &unrecorded}) sim->advance(1000);
    const WallForceTake a = one.take_wall_forces(), b = two.take_wall_forces(),
                        d = three.take_wall_forces();
    ASSERT_EQ(a.steps, 1000);
    ASSERT_EQ(b.steps, a.steps);
    ASSERT_EQ(d.steps, a.steps);
    EXPECT_EQ(std::memcmp(a.sum.data(), b.sum.data(), sizeof a.sum), 0)
        << "1 vs 2 threads, chunk " << c;
    EXPECT_EQ(std::memcmp(a.sum.data(), d.sum.data(), sizeof a.sum), 0)
        << "1 vs 3 threads, chunk " << c;
    ASSERT_TRUE(test::snapshots_bitwise_equal(two.snapshot(), unrecorded.snapshot()))
        << "recording the wall forces changed the trajectory, after step " << two.step_count();
    plate = std::max(plate, std::fabs(a.sum[2 * kBottom + 1]));
    side = std::max(side, std::fabs(a.sum[2 * kLeft]) + std::fabs(a.sum[2 * kRight + 1]));
  }
  EXPECT_GT(plate, 0.0);
  EXPECT_GT(side, 0.0);
  std::printf(
      "  wall forces: 800 disks, 4 bands, 1/2/3 threads: identical sums over 6 x 1000 steps\n");
}

// A polydisperse random pour (issue 15): 400 disks, diameters uniform in 1 +- 0.2, each disk's
// mass from its own size, the general kernels; falling (unsettled) into a box driven at
// Gamma = 2, stirred (speeds of about 2), so it collides and rebuilds at once: the same bits
// with 1 and 2 threads over 16000 steps.
TEST(ThreadIdentity, PolydisperseBed400) {
  Scene s = driven(400, InitKind::kRandom, 2.0, 0.5);
  s.particles.size_distribution = SizeDistribution::kUniform;
  s.particles.polydispersity = 0.2;
  validate_scene(s);
  double height = 0.0;
  auto disks = random_pour(s, height);
  for (std::size_t i = 0; i < disks.size(); ++i) {  // stirred, so disks collide at once
    disks[i].vx = 2.0 * std::sin(1.7 * static_cast<double>(i));
    disks[i].vz = 2.0 * std::cos(2.3 * static_cast<double>(i));
  }
  {
    Simulation probe(s, disks, 1);
    ASSERT_FALSE(probe.uniform_kernel());
    const Particles& p = probe.particles();
    for (std::size_t k = 0; k < p.size(); ++k)
      ASSERT_EQ(p.mass[k], disk_mass(s.particles.density, 2.0 * p.radius[k]));
  }
  expect_thread_identity(s, disks, 16000);
}

// A polydisperse bed of 800 disks (Gaussian sizes, sd 0.15 d, truncated at +-3 sd) runs: the
// unsettled pour, stirred to speeds of about 2, runs 6000 steps in the driven box without a
// fault, colliding and rebuilding its list.
TEST(Polydisperse, Bed800Runs) {
  Scene s = driven(800, InitKind::kRandom, 2.0, 0.5);
  s.particles.size_distribution = SizeDistribution::kNormal;
  s.particles.polydispersity = 0.15;
  validate_scene(s);
  double height = 0.0;
  auto disks = random_pour(s, height);
  ASSERT_EQ(disks.size(), 800u);
  for (std::size_t i = 0; i < disks.size(); ++i) {
    disks[i].vx = 2.0 * std::sin(1.7 * static_cast<double>(i));
    disks[i].vz = 2.0 * std::cos(2.3 * static_cast<double>(i));
  }
  Simulation sim(s, disks);
  EXPECT_FALSE(sim.uniform_kernel());
  ASSERT_NO_THROW(sim.advance(6000));
  const double k = sim.kinetic_energy();
  EXPECT_TRUE(std::isfinite(k));
  EXPECT_GT(sim.rebuilds(), 0);
  std::printf(
      "  800 polydisperse disks, %d bands: 6000 steps, %lld rebuilds, K = %.4e, %zu contacts\n",
      sim.bands(), static_cast<long long>(sim.rebuilds()), k, sim.contact_count());
}

// The kernels specialised for disks of one size and mass give the general kernels' bits:
// an 800-disk jolted crystal (four bands, two threads) with and without friction, run
// once each way, compared every 1500 steps; and a bed with one disk of another size
// runs the general kernels.
TEST(KernelIdentity, UniformDiskKernelsGiveTheGeneralKernelsBits) {
  for (const bool friction : {true, false}) {
    Scene s = driven(800, InitKind::kCrystalA, 2.0, 0.0);
    if (!friction) s.contact.mu = s.wall.mu = 0.0;
    const auto disks = make_initial_disks(s, 1);
    Simulation uniform(s, disks, 2), general(s, disks, 2);
    general.allow_uniform_kernel(false);
    ASSERT_TRUE(uniform.uniform_kernel());
    ASSERT_FALSE(general.uniform_kernel());
    ASSERT_EQ(uniform.friction(), friction);
    for (int c = 0; c < 4; ++c) {
      uniform.advance(1500);
      general.advance(1500);
      ASSERT_TRUE(test::snapshots_bitwise_equal(uniform.snapshot(), general.snapshot()))
          << "friction " << friction << ", after step " << uniform.step_count();
    }
    EXPECT_GT(uniform.rebuilds(), 0);
    EXPECT_EQ(uniform.rebuilds(), general.rebuilds());
    EXPECT_EQ(uniform.contact_count(), general.contact_count());
  }
  Scene s = driven(200, InitKind::kCrystalA, 2.0, 0.5);
  auto disks = make_initial_disks(s, 1);
  disks[7].diameter = 0.9;
  EXPECT_FALSE(Simulation(s, disks, 1).uniform_kernel());
}

}  // namespace
}  // namespace vibrodem
