// A disk sliding on the bottom wall under gravity: the Coulomb limit, deceleration mu g,
// impulse ratio mu, and the transition to rolling at v = (2/3) v0.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_support.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

using test::disk;
using test::list_scene;

// Disk of m = 1, R = 1/2, I = m R^2 / 2 resting on the floor (at its static overlap
// m g / k_n, so F_n = m g from the start), launched with v0 = 1, omega = 0; g = 1, mu = 0.6.
// Gross sliding: the floor pushes back F_x = -mu m g, so v(t) = v0 - mu g t, and the
// torque of that force at the contact point (0, -R), tau = R F_x, spins it up:
// R omega(t) = -(m R^2 / I) mu g t = -2 mu g t; the slip s = v + R omega = v0 - 3 mu g t.
// Sliding ends when s = 0: t* = v0 / (3 mu g), v* = (2/3) v0; then it rolls without
// slipping (no rolling resistance in the model).
// Checked over the sliding window t < 0.9 t* (afterwards the tangential dashpot,
// gamma_t m s < mu m g once s < 6e-3, takes the force below the cap and the slip dies
// out as a damped spring, time constant 1/(1.5 gamma_t) = 6.7e-3):
//   |F_x| / F_n = mu in every step, to 1e-9 (it is the cap), and so the impulse ratio;
//   v(t) = v0 - mu g t to 1e-4 v0;
//   a least-squares line through s(t): slope -3 mu g to 1e-3, zero crossing t* to 1e-3;
// after the transition (t = 1.5): v and -R omega equal (2/3) v0 within 1%.
TEST(Sliding, CoulombLimitThenRolling) {
  const double v0 = 1.0, mu = 0.6, g = 1.0, m = 1.0, R = 0.5;
  // (Not validate_scene: it rejects a disk that overlaps the floor at t = 0.)
  Scene s = list_scene({disk(0.0, -50.0 + R - m * g / 1e6, v0, 0.0, 0.0)}, g);
  Simulation sim(s, s.particles.disks, 1);
  const auto& p = sim.particles();
  const double dt = sim.dt();
  const double t_star = v0 / (3 * mu * g), v_star = 2.0 * v0 / 3.0;

  double impulse_t = 0.0, impulse_n = 0.0, worst_ratio_err = 0.0, worst_line_err = 0.0, worst_fn_err = 0.0;
  double st = 0, ss = 0, stt = 0, sts = 0, count = 0;  // least squares of s(t)
  double t_slip_small = -1.0;
  const auto total = static_cast<int>(1.5 / dt);
  for (int k = 1; k <= total; ++k) {
    sim.step();
    const double t = sim.time();
    const double slip = p.vx[0] + R * p.omega[0];
    const double f_n = p.fz[0] + m * g;  // floor normal force (nz = 1): F_z = f_n - m g
    const double f_t = p.fx[0];          // floor tangential force along x
    if (t < 0.9 * t_star) {
      impulse_t += f_t * dt;
      impulse_n += f_n * dt;
      worst_ratio_err = std::max(worst_ratio_err, std::fabs(-f_t / f_n - mu));
      worst_line_err = std::max(worst_line_err, std::fabs(p.vx[0] - (v0 - mu * g * t)));
      worst_fn_err = std::max(worst_fn_err, std::fabs(f_n - m * g));
      st += t;
      ss += slip;
      stt += t * t;
      sts += t * slip;
      count += 1;
    }
    if (t_slip_small < 0.0 && slip < 1e-3) t_slip_small = t;
  }
  const double slope = (count * sts - st * ss) / (count * stt - st * st);
  const double intercept = (ss - slope * st) / count;
  const double t_zero = -intercept / slope;
  const double v_final = p.vx[0], roll = -R * p.omega[0];
  std::printf("  sliding: max | |F_t|/F_n - mu | = %.3e, impulse ratio %.12f, max |v - (v0 - mu g t)| = %.3e, "
              "max |F_n - m g| = %.3e,\n"
              "           slip slope %.6f (closed form %.6f), t* fitted %.6f (closed form %.6f, %+.3e rel), "
              "slip < 1e-3 at t = %.5f,\n           v_final %.6f (%+.3e rel), -R omega %.6f\n",
              worst_ratio_err, -impulse_t / impulse_n, worst_line_err, worst_fn_err, slope, -3 * mu * g, t_zero, t_star,
              t_zero / t_star - 1, t_slip_small, v_final, v_final / v_star - 1, roll);
  EXPECT_LT(worst_ratio_err, 1e-9) << "the friction force left the Coulomb bound during gross sliding";
  EXPECT_NEAR(-impulse_t / impulse_n, mu, 1e-9);
  EXPECT_LT(worst_line_err, 1e-4 * v0) << "deceleration is not mu g";
  EXPECT_LT(worst_fn_err, 1e-6 * m * g);
  EXPECT_NEAR(slope, -3 * mu * g, 1e-3 * 3 * mu * g);
  EXPECT_NEAR(t_zero, t_star, 1e-3 * t_star);
  EXPECT_NEAR(v_final, v_star, 0.01 * v_star);
  EXPECT_NEAR(roll, v_star, 0.01 * v_star) << "not rolling without slip at the end";
  // The disk stays on the floor at its static overlap.
  EXPECT_NEAR(p.z[0], -50.0 + R - m * g / 1e6, 1e-9);
}

// The same disk sliding the other way mirrors every sign.
TEST(Sliding, MirrorImage) {
  const double v0 = -2.0, R = 0.5;
  Scene s = list_scene({disk(0.0, -50.0 + R - 1e-6, v0, 0.0, 0.0)}, 1.0);
  Simulation sim(s, s.particles.disks, 1);
  sim.advance(static_cast<std::int64_t>(2.0 / sim.dt()));  // t* = 2 / 1.8 = 1.11
  const auto& p = sim.particles();
  EXPECT_NEAR(p.vx[0], 2.0 * v0 / 3.0, 0.01 * std::fabs(v0));
  EXPECT_NEAR(-R * p.omega[0], 2.0 * v0 / 3.0, 0.01 * std::fabs(v0));
  EXPECT_GT(p.omega[0], 0.0);
}

// Spin without translation: a disk spinning at omega0 set down on the floor slides until
// v = -R omega; with I = m R^2 / 2 angular momentum about the contact point is conserved:
//   I omega0 = I omega* + m R v*  with v* = -R omega*  ->  v* = -R omega0 / 3.
TEST(Sliding, SpinningDiskSetDown) {
  const double omega0 = 6.0, R = 0.5;
  Scene s = list_scene({disk(0.0, -50.0 + R - 1e-6, 0.0, 0.0, omega0)}, 1.0);
  Simulation sim(s, s.particles.disks, 1);
  // slip v + R omega = R omega0 - 3 mu g t vanishes at t* = R omega0 / (3 mu g) = 1.67.
  sim.advance(static_cast<std::int64_t>(2.5 / sim.dt()));
  const auto& p = sim.particles();
  const double v_star = -R * omega0 / 3.0;
  std::printf("  spinning disk: v_final %.6f (closed form %.6f)\n", p.vx[0], v_star);
  EXPECT_NEAR(p.vx[0], v_star, 0.01 * std::fabs(v_star));
  EXPECT_NEAR(-R * p.omega[0], v_star, 0.01 * std::fabs(v_star));
}

}  // namespace
}  // namespace vibrodem
