// Closed-form binary collisions: head-on disk-disk and disk-wall contact time and restitution,
// no tangential force head-on, oblique gross-sliding impact (tangential impulse = mu x normal).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

using test::contact_time;
using test::disk;
using test::list_scene;
using test::restitution;

// One contact followed step by step. Overlaps are sampled after every step (positions at
// t_k = k dt). The contact lasts while the overlap is positive; its ends are placed by
// linear interpolation of the overlap between the steps around each sign change (error
// O(dt^2)), and also counted in whole steps, first step with overlap to last.
struct ContactRun {
  bool ended = false;
  int first_step = -1, last_step = -1;
  double t_in = 0, t_out = 0;
  double max_overlap = 0;
  double duration() const { return t_out - t_in; }
  int steps() const { return last_step - first_step + 1; }
};

ContactRun follow_contact(Simulation& sim, const std::function<double()>& overlap, int max_steps,
                          const std::function<void()>& each_contact_step = {}) {
  ContactRun run;
  double prev = overlap();
  EXPECT_LE(prev, 0.0) << "the disks must start apart";
  for (int k = 1; k <= max_steps; ++k) {
    sim.step();
    const double d = overlap();
    if (d > 0.0) {
      if (run.first_step < 0) {
        run.first_step = k;
        run.t_in = (k - 1) * sim.dt() + sim.dt() * (-prev) / (d - prev);
      }
      run.last_step = k;
      run.max_overlap = std::max(run.max_overlap, d);
      if (each_contact_step) each_contact_step();
    } else if (run.first_step >= 0) {
      run.t_out = (k - 1) * sim.dt() + sim.dt() * prev / (prev - d);
      run.ended = true;
      // One more step: the forces after the exit are zero, so the velocities are final.
      sim.step();
      break;
    }
    prev = d;
  }
  return run;
}

// Head-on disk-disk collision along x, gravity 0, static box, disks far from the walls.
// Closed forms with m_eff = m_a m_b / (m_a + m_b):
//   t_c = pi / sqrt(k_n / m_eff - gamma_n^2 / 4),  e_n = exp(-gamma_n t_c / 2).
// Tolerances: contact time within 1% (interpolated ends) and within one step dt of t_c
// (whole steps); restitution |v_rel after| / |v_rel before| within 0.5% (the bar
// for velocity Verlet at dt = t_c / 50).
struct HeadOn {
  double speed, d_a, d_b, mu;
};

class HeadOnCollision : public ::testing::TestWithParam<HeadOn> {};

TEST_P(HeadOnCollision, ContactTimeAndRestitution) {
  const HeadOn c = GetParam();
  const double dt_guess = test::contact_time(1e6, 100, 0.5) / 50;
  // Start so that the contact begins 2.37 steps in (not on a step boundary).
  const double gap = 2.37 * c.speed * dt_guess;
  const double xa = -0.5 * c.d_a - 0.5 * gap, xb = 0.5 * c.d_b + 0.5 * gap;
  Scene s = list_scene({disk(xa, 0.0, 0.5 * c.speed, 0.0, 0.0, c.d_a), disk(xb, 0.0, -0.5 * c.speed, 0.0, 0.0, c.d_b)});
  s.contact.mu = c.mu;
  s.wall.mu = c.mu;
  validate_scene(s);
  Simulation sim(s, s.particles.disks, 1);
  const double ma = test::disk_mass(s, c.d_a), mb = test::disk_mass(s, c.d_b);
  const double m_eff = ma * mb / (ma + mb);
  const double t_c = contact_time(s.contact.k_n, s.contact.gamma_n, m_eff);
  const double e_n = restitution(s.contact.k_n, s.contact.gamma_n, m_eff);
  if (c.d_a == 1.0 && c.d_b == 1.0) {
    EXPECT_NEAR(sim.derived().t_c, t_c, 1e-12 * t_c);
    EXPECT_NEAR(sim.derived().e_n, e_n, 1e-12);
  }
  const auto& p = sim.particles();
  const std::size_t a = test::slot_of(sim, 0), b = test::slot_of(sim, 1);
  const auto overlap = [&] { return p.radius[a] + p.radius[b] - std::hypot(p.x[a] - p.x[b], p.z[a] - p.z[b]); };
  const double v_before = p.vx[a] - p.vx[b];

  // Head-on: n = e_x, v_t = 0, so no tangential force, no spin, no vertical motion, bit for bit.
  bool tangential_clean = true;
  const ContactRun run = follow_contact(sim, overlap, 20 * static_cast<int>(t_c / sim.dt()) + 100, [&] {
    if (p.vz[a] != 0.0 || p.vz[b] != 0.0 || p.omega[a] != 0.0 || p.omega[b] != 0.0 ||
        sim.tangential_spring(0, 1) != 0.0 || p.z[a] != 0.0 || p.z[b] != 0.0)
      tangential_clean = false;
  });
  ASSERT_TRUE(run.ended) << "the contact did not end";
  const double v_after = p.vx[a] - p.vx[b];
  const double e = std::fabs(v_after) / std::fabs(v_before);
  const double t_err = run.duration() / t_c - 1.0, e_err = e / e_n - 1.0;
  std::printf("  head-on v=%-5g d=(%g,%g) mu=%g: t_c %.6e measured %.6e (%+.3e rel; %d steps = %+.3e), "
              "e_n %.6f measured %.6f (%+.3e rel), max overlap %.3e\n",
              c.speed, c.d_a, c.d_b, c.mu, t_c, run.duration(), t_err, run.steps(), run.steps() * sim.dt() / t_c - 1,
              e_n, e, e_err, run.max_overlap);
  EXPECT_NEAR(run.duration(), t_c, 0.01 * t_c);
  EXPECT_NEAR(run.steps() * sim.dt(), t_c, sim.dt() + 1e-3 * t_c);
  EXPECT_NEAR(e, e_n, 0.005 * e_n);
  EXPECT_LT(v_after, 0.0) << "the disks must separate (v_rel reverses)";
  EXPECT_TRUE(tangential_clean) << "a head-on contact produced tangential force, spin or vertical motion";
  // Momentum is conserved exactly by the pair force (equal and opposite).
  EXPECT_NEAR(ma * p.vx[a] + mb * p.vx[b], ma * 0.5 * c.speed - mb * 0.5 * c.speed, 1e-12 * (ma + mb) * c.speed);
}

std::vector<HeadOn> head_on_cases() {
  std::vector<HeadOn> out;
  for (double mu : {0.0, 0.6})
    for (double v : {0.1, 0.3, 1.0, 3.0, 10.0}) out.push_back({v, 1.0, 1.0, mu});
  // Unequal disks: m_eff = 1 * 1.96 / 2.96 (the pair's own m_eff, not the scene's).
  out.push_back({1.0, 1.0, 1.4, 0.0});
  out.push_back({3.0, 0.6, 1.0, 0.6});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Speeds, HeadOnCollision, ::testing::ValuesIn(head_on_cases()));

// A disk dropped on the bottom wall (gravity 0, initial downward velocity), dt = t_c_wall / 50.
// The wall has infinite mass: m_eff = m = 1, t_c_wall = pi / sqrt(k_n - gamma_n^2/4),
// e_n_wall = exp(-gamma_n t_c_wall / 2). Same tolerances as head-on: 1% and 0.5%.
class WallDrop : public ::testing::TestWithParam<double> {};

TEST_P(WallDrop, ContactTimeAndRestitution) {
  const double v = GetParam();
  const double t_c = contact_time(1e6, 100, 1.0), e_n = restitution(1e6, 100, 1.0);
  const double dt = t_c / 50;
  const double z0 = -50.0 + 0.5 + 3.41 * v * dt;
  Scene s = list_scene({disk(0.0, z0, 0.0, -v)});
  s.time.dt = dt;
  validate_scene(s);
  Simulation sim(s, s.particles.disks, 1);
  EXPECT_NEAR(sim.derived().t_c_wall, t_c, 1e-12 * t_c);
  EXPECT_NEAR(sim.derived().e_n_wall, e_n, 1e-12);
  const auto& p = sim.particles();
  const auto overlap = [&] { return p.radius[0] - (p.z[0] - sim.box().z_bottom); };
  const ContactRun run = follow_contact(sim, overlap, 20 * 50 + 100);
  ASSERT_TRUE(run.ended);
  const double e = p.vz[0] / v;
  std::printf("  wall drop v=%-5g: t_c %.6e measured %.6e (%+.3e rel; %d steps), e_n %.6f measured %.6f (%+.3e rel)\n", v,
              t_c, run.duration(), run.duration() / t_c - 1, run.steps(), e_n, e, e / e_n - 1);
  EXPECT_NEAR(run.duration(), t_c, 0.01 * t_c);
  EXPECT_NEAR(run.steps() * dt, t_c, dt + 1e-3 * t_c);
  EXPECT_NEAR(e, e_n, 0.005 * e_n);
  EXPECT_EQ(p.vx[0], 0.0);
  EXPECT_EQ(p.omega[0], 0.0);
}

INSTANTIATE_TEST_SUITE_P(Speeds, WallDrop, ::testing::Values(0.1, 1.0, 10.0));

// The same drop with the scene's own dt (t_c of a disk-disk pair / 50 = t_c_wall / 70.7).
TEST(WallDrop, DefaultTimeStep) {
  Scene s = list_scene({disk(3.0, -49.4, 0.0, -2.0)});
  Simulation sim(s, s.particles.disks, 1);
  const double t_c = sim.derived().t_c_wall, e_n = sim.derived().e_n_wall;
  const auto& p = sim.particles();
  const ContactRun run = follow_contact(sim, [&] { return p.radius[0] - (p.z[0] - sim.box().z_bottom); }, 100000);
  ASSERT_TRUE(run.ended);
  EXPECT_NEAR(run.duration(), t_c, 0.01 * t_c);
  EXPECT_NEAR(p.vz[0] / 2.0, e_n, 0.005 * e_n);
}

// Oblique impacts on the bottom wall, gravity 0, omega = 0 at the start.
struct ImpactRun {
  double j_n = 0, j_t = 0;      // impulses from the velocity changes: m dv_z, m dv_x
  double omega = 0;              // spin after the contact
  int steps = 0, capped = 0;     // steps in contact, and those with |F_t| = mu |F_n|
  double worst_excess = 0;       // max (|F_t| - mu |F_n|) over the contact (must be <= 0)
  double min_slip = 1e300;       // min of v_x + R omega during the contact
  std::vector<double> f_n, f_t;  // each step's forces
  double dt = 0;
};

// Integral of |F| over a window of length len in which F runs linearly from a to b.
double abs_linear_integral(double a, double b, double len) {
  if ((a >= 0) == (b >= 0)) return 0.5 * std::fabs(a + b) * len;
  return 0.5 * (a * a + b * b) / std::fabs(a - b) * len;
}

// The Coulomb bound with the touch onset's closing cone (include/vibrodem/contact_model.hpp):
// the steps k, k + 1 between which F_n changes sign apply the impulse of their kick
// windows, which may exceed mu |F_n| dt at the step (the cone is wider in the window than at
// the step, and |F_n| has its kink there); their tangential impulse must stay inside mu
// times the integral of |F_n| over the two windows, F_n linear through them. Every other
// step: |F_t| <= mu |F_n|. Returns the largest excess (<= 0 when the bound holds) and
// counts the step pairs checked in `closes`.
double coulomb_excess(const ImpactRun& r, double mu, int& closes) {
  const double dt = r.dt;
  double worst = -1e300;
  const std::size_t n = r.f_n.size();
  std::vector<bool> at_close(n, false);
  closes = 0;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if ((r.f_n[k] > 0) == (r.f_n[k + 1] > 0)) continue;
    at_close[k] = at_close[k + 1] = true;
    ++closes;
    const double a = r.f_n[k], b = r.f_n[k + 1], half = 0.5 * (b - a);
    const double cone =
        mu * (abs_linear_integral(a - half, a, 0.5 * dt) + abs_linear_integral(a, b, dt) +
              abs_linear_integral(b, b + half, 0.5 * dt));
    worst = std::max(worst, (std::fabs(r.f_t[k]) + std::fabs(r.f_t[k + 1])) * dt - cone);
  }
  for (std::size_t k = 0; k < n; ++k)
    if (!at_close[k]) worst = std::max(worst, std::fabs(r.f_t[k]) - mu * std::fabs(r.f_n[k]));
  return worst;
}

ImpactRun oblique_impact(double vx0, double vz0, double mu) {
  Scene s = list_scene({disk(0.0, -49.5 + 0.3 * -vz0 * 4.4e-5, vx0, vz0)});
  s.contact.mu = mu;
  s.wall.mu = mu;
  Simulation sim(s, s.particles.disks, 1);
  const auto& p = sim.particles();
  const double R = 0.5;
  ImpactRun r;
  r.dt = sim.dt();
  const auto overlap = [&] { return p.radius[0] - (p.z[0] - sim.box().z_bottom); };
  const ContactRun run = follow_contact(sim, overlap, 100000, [&] {
    // Gravity 0 and a floor normal e_z: F_n = F_z and the tangential force is F_x.
    const double f_n = p.fz[0], f_t = p.fx[0];
    ++r.steps;
    const double excess = std::fabs(f_t) - mu * std::fabs(f_n);
    if (std::fabs(excess) <= 1e-9 * (1.0 + std::fabs(f_n))) ++r.capped;
    r.worst_excess = std::max(r.worst_excess, excess);
    r.f_n.push_back(f_n);
    r.f_t.push_back(f_t);
    r.min_slip = std::min(r.min_slip, p.vx[0] + R * p.omega[0]);
  });
  EXPECT_TRUE(run.ended);
  r.j_n = p.vz[0] - vz0;
  r.j_t = p.vx[0] - vx0;
  r.omega = p.omega[0];
  return r;
}

// Gross sliding throughout the contact: the trial force -k_t xi - gamma_t m v_t must stay
// above mu |F_n| in every step. After a capped step the engine sets
// xi = -(F_t + gamma_t m v_t) / k_t, so the next trial force is the old cap plus
// k_t |v_t| dt: the contact stays at the cap only while the cap grows more slowly than
// k_t |v_t|, i.e. mu k_n |v_n| < k_t |v_t|: |v_t| / |v_n| > mu k_n / k_t = 60 for the
// paper's values. The cases below have |v_t| / |v_n| = 100 (the slip falls by only
// 3 mu J_n / m = 1.8 |v_n|). Then |F_t| = mu |F_n| in every step and
//   J_t = mu * integral |F_n| dt   and   J_n = integral F_n dt = m |v_n| (1 + e_n);
// integral |F_n| exceeds J_n by the attractive tail of the damped normal force (the bound
// uses |F_n|), +0.3% here; the closed form gives it. Tolerances: J_t / J_n against
// mu integral |F_n| / J_n within 0.5%, against mu within 1%, J_n within 0.5%; the torque
// follows from the same force: I omega = R J_x exactly (I = m sigma^2 / 8), to 1e-9.
class GrossSlidingImpact : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(GrossSlidingImpact, TangentialImpulseIsMuTimesNormal) {
  const auto [vx0, vz0] = GetParam();
  const double mu = 0.6, m = 1.0, R = 0.5, inertia = m * 1.0 / 8.0;
  const ImpactRun r = oblique_impact(vx0, vz0, mu);
  const double e_n = restitution(1e6, 100, 1.0);
  const double j_n_closed = m * -vz0 * (1 + e_n);
  const double ratio_closed = mu * test::closed_form_abs_normal_impulse(1e6, 100, 1.0, -vz0) / j_n_closed;
  std::printf("  gross sliding v=(%g,%g): %d/%d steps at the cap, J_n %.6f (closed form %.6f, %+.2e rel), "
              "|J_t|/J_n %.6f (closed form %.6f, %+.2e rel)\n",
              vx0, vz0, r.capped, r.steps, r.j_n, j_n_closed, r.j_n / j_n_closed - 1, -r.j_t / r.j_n, ratio_closed,
              -r.j_t / r.j_n / ratio_closed - 1);
  EXPECT_EQ(r.capped, r.steps) << "the contact left the Coulomb bound: not gross sliding";
  EXPECT_GT(r.min_slip, 0.0) << "the slip reversed";
  EXPECT_LT(r.j_t, 0.0) << "friction must oppose the slip";
  EXPECT_NEAR(r.j_n, j_n_closed, 0.005 * j_n_closed);
  EXPECT_NEAR(-r.j_t / r.j_n, ratio_closed, 0.005 * ratio_closed);
  EXPECT_NEAR(-r.j_t / r.j_n, mu, 0.01 * mu);
  // Torque on the disk: tau = -R f_t with F_x = -f_t, so I (omega - 0) = R J_x.
  EXPECT_NEAR(inertia * r.omega, R * m * r.j_t, 1e-9 * std::fabs(R * m * r.j_t));
  EXPECT_LT(r.omega, 0.0) << "a disk sliding to +x on the floor spins clockwise (omega < 0)";
}

INSTANTIATE_TEST_SUITE_P(Grazing, GrossSlidingImpact,
                         ::testing::Values(std::make_pair(10.0, -0.1), std::make_pair(5.0, -0.05),
                                           std::make_pair(-20.0 * -1.0, -0.2)));

// Steeper impacts (|v_t| / |v_n| = 20 and 3, below mu k_n / k_t = 60): the cap rises faster
// than the tangential spring can follow, so while F_n grows the force stays below the
// bound although the contact slips at ~10 (see above); only the unloading half is capped.
// The Coulomb bound must hold in every step (at the closing cone, in its two steps' windows:
// coulomb_excess), |J_t| < mu integral |F_n|, and the friction still opposes the slip.
// Measured (dt = t_c/70.7): |J_t|/J_n = 0.355 at v = (10, -0.5), 0.114 at v = (3, -1) (0.365
// and 0.134 with the half-step velocities), against mu integral |F_n| / J_n = 0.603.
TEST(SteepImpact, FrictionStaysWithinTheCoulombBound) {
  for (auto [vx0, vz0] : {std::make_pair(10.0, -0.5), std::make_pair(3.0, -1.0)}) {
    const double mu = 0.6;
    const ImpactRun r = oblique_impact(vx0, vz0, mu);
    const double bound = mu * test::closed_form_abs_normal_impulse(1e6, 100, 1.0, -vz0);
    std::printf("  steep impact v=(%g,%g): %d/%d steps at the cap, |J_t|/J_n %.4f, mu int|F_n| / J_n %.4f\n", vx0, vz0,
                r.capped, r.steps, -r.j_t / r.j_n, bound / r.j_n);
    int closes = 0;
    const double excess = coulomb_excess(r, mu, closes);
    EXPECT_EQ(closes, 1) << "the cone closes once, near the end of the contact";
    EXPECT_LE(excess, 1e-9 * 1e3) << "|F_t| exceeded mu |F_n|";
    EXPECT_LT(-r.j_t, bound);
    EXPECT_GT(-r.j_t, 0.0);
    EXPECT_GT(r.min_slip, 0.0);
  }
}

// A frictionless oblique impact leaves v_x and omega untouched.
TEST(SteepImpact, FrictionlessKeepsTangentialVelocity) {
  const ImpactRun r = oblique_impact(3.0, -1.0, 0.0);
  EXPECT_EQ(r.j_t, 0.0);
  EXPECT_EQ(r.omega, 0.0);
  EXPECT_NEAR(r.j_n, 1.0 + restitution(1e6, 100, 1.0), 0.005 * r.j_n);
}

}  // namespace
}  // namespace vibrodem
