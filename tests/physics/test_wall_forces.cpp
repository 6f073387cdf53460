// measure.wall_forces (issue 15): the plate carries the weight of a bed at rest, and the force
// on a bouncing disk integrates to its momentum change.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_support.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/observers/wall_force_observer.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

// [f_normal, f_tangential] of wall w, averaged over the take's steps.
std::array<double, 2> mean_force(const WallForceTake& t, Wall w) {
  const double n = static_cast<double>(t.steps);
  const auto k = static_cast<std::size_t>(2 * w);
  return WallForceObserver::components(w, t.sum[k] / n, t.sum[k + 1] / n);
}

// Crystal A, 200 disks (10 rows of 20 and 19, touching both side walls), no jitter, static
// box, frictionless walls (wall.mu = 0: the side walls push sideways only, so the plate alone
// carries the weight; disk-disk friction as the paper's) and gamma_n = 1000 (so the compression
// wave of the start dies within a fraction of t0). After 2 t0 of settling, the plate's normal
// force averaged over the next 1 t0 is the weight N m g = 200 within 1e-6 relative; no wall
// has a tangential force and the lid none at all.
TEST(WallForces, PlateCarriesTheWeightOfABedAtRest) {
  Scene s;
  s.particles.init = InitKind::kCrystalA;
  s.particles.count = 200;
  s.particles.jitter = 0.0;
  s.contact.gamma_n = 1000.0;
  s.wall = s.contact;
  s.wall.mu = 0.0;
  s.measure.wall_forces = true;
  validate_scene(s);
  const std::vector<DiskSpec> disks = make_initial_disks(s, 1);
  Simulation sim(s, disks, 1);
  ASSERT_TRUE(sim.records_wall_forces());
  double weight = 0.0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    weight += sim.particles().mass[i] * s.gravity;
  const auto steps_of = [&](double t) {
    return static_cast<std::int64_t>(std::llround(t / sim.dt()));
  };
  sim.advance(steps_of(2.0));
  sim.take_wall_forces();  // the settling is not measured
  const std::int64_t window = steps_of(1.0);
  sim.advance(window);
  const WallForceTake t = sim.take_wall_forces();
  ASSERT_EQ(t.steps, window);
  const auto plate = mean_force(t, kBottom);
  const double err = plate[0] / weight - 1;
  std::printf(
      "  bed at rest: plate normal %.12f, weight %.1f (%+.3e rel), tangential %.3e, "
      "left %.3e, right %.3e, lid %.3e\n",
      plate[0], weight, err, plate[1], mean_force(t, kLeft)[0], mean_force(t, kRight)[0],
      mean_force(t, kLid)[0]);
  EXPECT_NEAR(err, 0.0, 1e-6);
  for (Wall w : {kLeft, kRight, kBottom, kLid}) EXPECT_EQ(mean_force(t, w)[1], 0.0);
  EXPECT_EQ(mean_force(t, kLid)[0], 0.0);
  // The side walls hold the lattice's sideways push, equal and opposite.
  EXPECT_NEAR(mean_force(t, kLeft)[0], mean_force(t, kRight)[0], 1e-6 * weight);
  // The sums restart at every take.
  EXPECT_EQ(sim.take_wall_forces().steps, 0);
}

// One disk (m = 1) falls on the plate at vz = -1 with vx = 0.3 and bounces off, gravity 0,
// friction on: the time integral of the plate's force over the contact, dt times the sum of
// the steps' forces, equals m (v_out - v_in) in both components, up to rounding (stated
// tolerance 1e-12 m |v_in|). Velocity Verlet and semi-implicit Euler both kick with each
// step's force once.
class WallImpulse : public ::testing::TestWithParam<IntegratorKind> {};

TEST_P(WallImpulse, PlateForceIntegratesToTheMomentumChange) {
  Scene s = test::list_scene({test::disk(0.0, -50.0 + 0.5 + 0.004, 0.3, -1.0)});
  s.time.integrator = GetParam();
  s.measure.wall_forces = true;
  validate_scene(s);
  Simulation sim(s, s.particles.disks, 1);
  const double m = sim.particles().mass[0];
  const double vx_in = sim.particles().vx[0], vz_in = sim.particles().vz[0];
  sim.take_wall_forces();
  const std::int64_t steps = static_cast<std::int64_t>(std::llround(0.02 / sim.dt()));
  sim.advance(steps);  // approach (0.004 t0), contact (3.1e-3 t0), flight away
  const double vx_out = sim.particles().vx[0], vz_out = sim.particles().vz[0];
  ASSERT_GT(vz_out, 0.5) << "the disk did not bounce";
  const WallForceTake t = sim.take_wall_forces();
  const double jz = t.sum[2 * kBottom + 1] * sim.dt(), jx = t.sum[2 * kBottom] * sim.dt();
  std::printf("  bounce: impulse (%.15f, %.15f), m dv (%.15f, %.15f); errors %.3e, %.3e\n", jx, jz,
              m * (vx_out - vx_in), m * (vz_out - vz_in), jx - m * (vx_out - vx_in),
              jz - m * (vz_out - vz_in));
  EXPECT_NE(vx_out, vx_in) << "friction should act";
  EXPECT_NEAR(jz, m * (vz_out - vz_in), 1e-12);
  EXPECT_NEAR(jx, m * (vx_out - vx_in), 1e-12);
  EXPECT_EQ(t.sum[2 * kLeft], 0.0);
  EXPECT_EQ(t.sum[2 * kLid + 1], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Integrators, WallImpulse,
                         ::testing::Values(IntegratorKind::kVelocityVerlet,
                                           IntegratorKind::kSemiImplicitEuler));

}  // namespace
}  // namespace vibrodem
