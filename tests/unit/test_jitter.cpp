// particles.jitter: the seeded velocity perturbation of crystal initial states (docs/model.md,
// "Initial states"): today's crystal without it, zero net momentum, bounded, portable, and
// independent trajectories for different seeds with the same bits on any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

Scene crystal_scene(const std::vector<std::string>& overrides) {
  std::vector<std::string> all = {"particles.count=400", "drive.gamma=3", "drive.ramp_periods=0"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return parse_scene("", "jitter.toml", all);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Positions, velocities and spins bit for bit.
::testing::AssertionResult same_disks(const std::vector<DiskSpec>& a, const std::vector<DiskSpec>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << a.size() << " vs " << b.size() << " disks";
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same_bits(a[i].x, b[i].x) || !same_bits(a[i].z, b[i].z) || !same_bits(a[i].vx, b[i].vx) ||
        !same_bits(a[i].vz, b[i].vz) || !same_bits(a[i].omega, b[i].omega) || a[i].tracer != b[i].tracer)
      return ::testing::AssertionFailure() << "disk " << i << " differs";
  return ::testing::AssertionSuccess();
}

TEST(CrystalJitter, SeedZeroOrJitterZeroIsTheUnperturbedCrystal) {
  for (const char* init : {"particles.init='crystal-a'", "particles.init='crystal-b'"}) {
    const Scene plain = crystal_scene({init, "particles.jitter=0"});
    std::vector<DiskSpec> lattice = plain.particles.init == InitKind::kCrystalA ? crystal_a(plain) : crystal_b(plain);
    mark_tracers(lattice, plain.particles.tracers);
    for (const DiskSpec& d : lattice) ASSERT_TRUE(d.vx == 0.0 && d.vz == 0.0 && d.omega == 0.0);
    EXPECT_TRUE(same_disks(make_initial_disks(plain), lattice)) << init;
    EXPECT_TRUE(same_disks(make_initial_disks(crystal_scene({init, "particles.seed=0"})), lattice)) << init;
    // The default (jitter 1e-3, seed 1) moves the disks but leaves them where the lattice has them.
    const std::vector<DiskSpec> jittered = make_initial_disks(crystal_scene({init}));
    ASSERT_EQ(jittered.size(), lattice.size());
    int moving = 0;
    for (std::size_t i = 0; i < lattice.size(); ++i) {
      EXPECT_TRUE(same_bits(jittered[i].x, lattice[i].x) && same_bits(jittered[i].z, lattice[i].z));
      EXPECT_EQ(jittered[i].omega, 0.0);
      moving += jittered[i].vx != 0.0 && jittered[i].vz != 0.0;
    }
    EXPECT_EQ(moving, static_cast<int>(lattice.size())) << init;
  }
}

TEST(CrystalJitter, NoNetMomentumAndBoundedAmplitude) {
  for (const double g : {1.0, 0.0, 4.0}) {
    const double jitter = 0.01;
    // A static box (drive.gamma needs gravity), disks of diameter 0.5.
    const Scene s = parse_scene("", "jitter.toml",
                                {"particles.count=400", "gravity=" + std::to_string(g), "particles.jitter=0.01",
                                 "particles.seed=7", "particles.diameter=0.5", "box.width=10"});
    const std::vector<DiskSpec> disks = make_initial_disks(s);
    const double scale = jitter * std::sqrt((g > 0 ? g : 1.0) * 0.5);  // sqrt(g sigma), g = 1 without gravity
    double px = 0.0, pz = 0.0, max_v = 0.0, sum_sq = 0.0;
    for (const DiskSpec& d : disks) {
      px += d.vx;
      pz += d.vz;
      max_v = std::max({max_v, std::fabs(d.vx), std::fabs(d.vz)});
      sum_sq += d.vx * d.vx + d.vz * d.vz;
    }
    const double n = static_cast<double>(disks.size());
    EXPECT_LT(std::fabs(px / n), 1e-15 * scale) << "g = " << g;
    EXPECT_LT(std::fabs(pz / n), 1e-15 * scale) << "g = " << g;
    // Uniform in [-scale, scale] minus a mean of order scale / sqrt(N).
    EXPECT_LE(max_v, scale * (1.0 + 4.0 / std::sqrt(n))) << "g = " << g;
    EXPECT_GT(max_v, 0.9 * scale) << "g = " << g;
    // Per component variance scale^2 / 3 (400 disks, 800 draws: within 15 %).
    EXPECT_NEAR(sum_sq / (2.0 * n), scale * scale / 3.0, 0.15 * scale * scale / 3.0) << "g = " << g;
  }
}

// The numbers come from std::mt19937_64 (fixed by the standard) and a hand-made conversion,
// so they are the same with every standard library: these are the first values, by id.
TEST(CrystalJitter, PortableNumbers) {
  const std::vector<DiskSpec> disks = make_initial_disks(crystal_scene({"particles.jitter=1e-3"}));
  const double expected[4] = {-0.00072547174743573775, -0.00077247115113859941, -9.07952277717268e-05,
                               -0.0010032367670375398};
  const double got[4] = {disks[0].vx, disks[0].vz, disks[1].vx, disks[1].vz};
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(got[k], expected[k]) << k;
}

std::vector<double> positions_after(const Scene& s, int threads, std::int64_t steps) {
  Simulation sim(s, make_initial_disks(s), threads);
  sim.advance(steps);
  const Snapshot snap = sim.snapshot();
  std::vector<double> out(snap.x.begin(), snap.x.end());
  out.insert(out.end(), snap.z.begin(), snap.z.end());
  return out;
}

TEST(CrystalJitter, SeedsGiveDifferentTrajectoriesAndTheSameSeedTheSameBits) {
  // A quarter period at Gamma = 3: the plate has started to push the bed.
  const std::int64_t steps = 35'000;
  const std::vector<double> a1 = positions_after(crystal_scene({"particles.seed=1"}), 1, steps);
  const std::vector<double> a2 = positions_after(crystal_scene({"particles.seed=1"}), 2, steps);
  const std::vector<double> b1 = positions_after(crystal_scene({"particles.seed=2"}), 1, steps);
  const std::vector<double> plain = positions_after(crystal_scene({"particles.jitter=0"}), 1, steps);
  ASSERT_EQ(a1.size(), a2.size());
  for (std::size_t k = 0; k < a1.size(); ++k) ASSERT_TRUE(same_bits(a1[k], a2[k])) << "coordinate " << k;
  double d_seed = 0.0, d_plain = 0.0;
  for (std::size_t k = 0; k < a1.size(); ++k) {
    d_seed = std::max(d_seed, std::fabs(a1[k] - b1[k]));
    d_plain = std::max(d_plain, std::fabs(a1[k] - plain[k]));
  }
  std::printf("  largest coordinate difference after %lld steps: seeds 1/2 %.3g, seed 1/no jitter %.3g\n",
              static_cast<long long>(steps), d_seed, d_plain);
  // Measured: 0.77 and 0.65 sigma (the plate starts at full speed, a jolt that amplifies any
  // difference); an unseeded or ignored jitter gives exactly 0.
  EXPECT_GT(d_seed, 1e-7);
  EXPECT_GT(d_plain, 1e-7);
}

}  // namespace
}  // namespace vibrodem
