// LinearSpringDashpot::evaluate against forces worked out by hand
// (include/vibrodem/contact_model.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "vibrodem/contact_model.hpp"

namespace vibrodem {
namespace {

// The paper's coefficients: k_n = 1e6, k_t = 1e4, gamma_n = gamma_t = 100, mu = 0.6, with the
// classic onset (contact.onset = "step"), whose arithmetic the hand values below follow; the
// default onset ("touch") has its own hand values at the end.
LinearSpringDashpot paper_model() {
  ContactParams p;
  p.onset = ContactOnset::kStep;
  return LinearSpringDashpot::from(p);
}
LinearSpringDashpot touch_model() { return LinearSpringDashpot::from(ContactParams{}); }

ContactGeometry geometry(double delta, double v_n, double v_t, double m_eff = 0.5) {
  ContactGeometry g;
  g.nx = 1.0;
  g.nz = 0.0;
  g.delta = delta;
  g.v_n = v_n;
  g.v_t = v_t;
  g.m_eff = m_eff;
  return g;
}

// Hand values are exact to a few ulps; 1e-12 relative covers the rounding of the products.
constexpr double kRel = 1e-12;
#define EXPECT_REL(actual, expected) \
  EXPECT_NEAR(actual, expected, kRel* std::fabs(expected) + 1e-300)

TEST(LinearSpringDashpot, FromCopiesParameters) {
  ContactParams p;
  p.k_n = 2e5;
  p.k_t = 3e3;
  p.gamma_n = 7;
  p.gamma_t = 9;
  p.mu = 0.25;
  p.clamp_normal = true;
  const LinearSpringDashpot m = LinearSpringDashpot::from(p);
  EXPECT_EQ(m.k_n, 2e5);
  EXPECT_EQ(m.k_t, 3e3);
  EXPECT_EQ(m.gamma_n, 7);
  EXPECT_EQ(m.gamma_t, 9);
  EXPECT_EQ(m.mu, 0.25);
  EXPECT_TRUE(m.clamp_normal);
  EXPECT_FALSE(paper_model().clamp_normal);  // the paper's default: damping included, unclamped
  EXPECT_TRUE(touch_model().onset_touch);    // the default onset
  p.onset = ContactOnset::kStep;
  EXPECT_FALSE(LinearSpringDashpot::from(p).onset_touch);
}

// Pure normal overlap at rest: F_n = k_n delta = 1e6 * 1e-3 = 1000, no tangential force,
// and the spring does not move (v_t = 0).
TEST(LinearSpringDashpot, PureNormalOverlap) {
  double xi = 0.0;
  const ContactForce f = paper_model().evaluate(geometry(1e-3, 0.0, 0.0), xi, 1e-4);
  EXPECT_REL(f.f_n, 1000.0);
  EXPECT_EQ(f.f_t, 0.0);
  EXPECT_EQ(xi, 0.0);
}

// F_n = k_n delta - gamma_n m_eff v_n with v_n = (v_i - v_j) . n:
//   approaching (v_n = -0.5):  1000 + 100 * 0.5 * 0.5 = 1025 (damping pushes apart harder),
//   receding    (v_n = +0.5):  1000 - 25 = 975,
//   receding at tiny overlap (delta = 1e-5, v_n = 1): 10 - 50 = -40 (attractive, kept as written).
TEST(LinearSpringDashpot, NormalDampingSign) {
  const LinearSpringDashpot m = paper_model();
  EXPECT_REL(m.normal(geometry(1e-3, -0.5, 0.0)), 1025.0);
  EXPECT_REL(m.normal(geometry(1e-3, +0.5, 0.0)), 975.0);
  EXPECT_REL(m.normal(geometry(1e-5, 1.0, 0.0)), -40.0);
  double xi = 0.0;
  EXPECT_REL(m.evaluate(geometry(1e-5, 1.0, 0.0), xi, 1e-4).f_n, -40.0);
  // m_eff enters the damping: m_eff = 1 (a wall contact) doubles it: 1000 + 100 * 1 * 0.5.
  EXPECT_REL(m.normal(geometry(1e-3, -0.5, 0.0, 1.0)), 1050.0);
}

// clamp_normal: a negative F_n becomes 0; a positive one is unchanged.
TEST(LinearSpringDashpot, ClampNormalOption) {
  LinearSpringDashpot m = paper_model();
  m.clamp_normal = true;
  EXPECT_EQ(m.normal(geometry(1e-5, 1.0, 0.0)), 0.0);
  EXPECT_REL(m.normal(geometry(1e-3, 0.5, 0.0)), 975.0);
  // With F_n clamped to 0 the Coulomb bound is 0: F_t = 0, and xi is reset to
  // -(0 + gamma_t m_eff v_t) / k_t = -(100 * 0.5 * 0.01) / 1e4 = -5e-5.
  double xi = 1e-4;
  const ContactForce f = m.evaluate(geometry(1e-5, 1.0, 0.01), xi, 1e-4);
  EXPECT_EQ(f.f_n, 0.0);
  EXPECT_EQ(f.f_t, 0.0);
  EXPECT_REL(xi, -5e-5);
}

// Below the Coulomb cap: xi += v_t dt = 1e-4 + 0.01 * 1e-4 = 1.01e-4,
//   F_t = -k_t xi - gamma_t m_eff v_t = -1.01 - 0.5 = -1.51;  |F_t| < mu F_n = 600.
TEST(LinearSpringDashpot, TangentialSpringBelowCap) {
  double xi = 1e-4;
  const ContactForce f = paper_model().evaluate(geometry(1e-3, 0.0, 0.01), xi, 1e-4);
  EXPECT_REL(xi, 1.01e-4);
  EXPECT_REL(f.f_t, -1.51);
  EXPECT_REL(f.f_n, 1000.0);
  // The spring accumulates over steps: three more steps at v_t = -0.02 take 3 * 2e-6 off.
  for (int s = 0; s < 3; ++s) paper_model().evaluate(geometry(1e-3, 0.0, -0.02), xi, 1e-4);
  EXPECT_REL(xi, 1.01e-4 - 6e-6);
}

// Above the cap: xi = 0.06 + 2 * 1e-4 = 0.0602, trial F_t = -602 - 100 * 0.5 * 2 = -702,
//   |F_t| > mu |F_n| = 600, so F_t = -600 (opposite v_t > 0) and
//   xi = -(F_t + gamma_t m_eff v_t) / k_t = -(-600 + 100) / 1e4 = 0.05.
TEST(LinearSpringDashpot, TangentialAboveCapSlides) {
  double xi = 0.06;
  const ContactForce f = paper_model().evaluate(geometry(1e-3, 0.0, 2.0), xi, 1e-4);
  EXPECT_REL(f.f_t, -600.0);
  EXPECT_REL(xi, 0.05);
  // Mirror image: v_t < 0 and xi < 0 give F_t = +600, xi = -0.05.
  double xi2 = -0.06;
  const ContactForce g = paper_model().evaluate(geometry(1e-3, 0.0, -2.0), xi2, 1e-4);
  EXPECT_REL(g.f_t, 600.0);
  EXPECT_REL(xi2, -0.05);
  // After the reset the spring alone plus damping gives exactly the capped force.
  EXPECT_REL(-1e4 * xi - 100 * 0.5 * 2.0, -600.0);
}

// The cap is mu |F_n| with the whole normal force, damping included: at v_n = -0.5,
// F_n = 1025 and the cap is 615 (not 600). A fresh contact (xi = 0):
//   v_t = -3:  xi = -3e-4, F_t = 3 + 150 = 153 < 615: below the cap, kept;
//   v_t = -30: xi = -3e-3, trial F_t = 30 + 1500 = 1530 > 615, so F_t = +615 and
//              xi = -(615 - 1500) / 1e4 = 0.0885.
TEST(LinearSpringDashpot, CapUsesWholeNormalForce) {
  double xi = 0.0;
  ContactForce f = paper_model().evaluate(geometry(1e-3, -0.5, -3.0), xi, 1e-4);
  EXPECT_REL(f.f_t, 153.0);
  EXPECT_REL(xi, -3e-4);
  xi = 0.0;
  f = paper_model().evaluate(geometry(1e-3, -0.5, -30.0), xi, 1e-4);
  EXPECT_REL(f.f_t, 615.0);
  EXPECT_REL(xi, 0.0885);
  // An attractive normal force (F_n = -40) still bounds |F_t| by mu |F_n| = 24.
  xi = 0.0;
  f = paper_model().evaluate(geometry(1e-5, 1.0, 1.0), xi, 1e-4);
  EXPECT_REL(f.f_n, -40.0);
  EXPECT_REL(f.f_t, -24.0);
  EXPECT_REL(xi, -(-24.0 + 50.0) / 1e4);
}

// Frictionless (mu = 0): F_t = 0 whatever the slip; k_t = 0 with a cap leaves xi = 0.
TEST(LinearSpringDashpot, FrictionlessAndNoSpring) {
  ContactParams p;
  p.onset = ContactOnset::kStep;
  p.mu = 0.0;
  LinearSpringDashpot m = LinearSpringDashpot::from(p);
  double xi = 0.0;
  ContactForce f = m.evaluate(geometry(1e-3, 0.0, 1.0), xi, 1e-4);
  EXPECT_EQ(f.f_t, 0.0);
  EXPECT_REL(xi, -(0.0 + 50.0) / 1e4);
  p.mu = 0.6;
  p.k_t = 0.0;
  m = LinearSpringDashpot::from(p);
  xi = 0.0;
  f = m.evaluate(geometry(1e-3, 0.0, 100.0), xi, 1e-4);  // damping 5000 > 600
  EXPECT_REL(f.f_t, -600.0);
  EXPECT_EQ(xi, 0.0);
}

// The evaluator of a111419 (before contact.onset), verbatim: contact.onset = "step" must give
// its bits for any input, new contacts (xi = 0) included.
ContactForce classic_a111419(const LinearSpringDashpot& m, const ContactGeometry& g, double& xi,
                             double dt) {
  const double f_n = m.normal(g);
  const double s = xi + g.v_t * dt;
  const double damping = m.gamma_t * g.m_eff * g.v_t;
  const double f_free = -m.k_t * s - damping;
  const double f_max = m.mu * std::fabs(f_n);
  const bool slide = std::fabs(f_free) > f_max;
  const double f_cap = std::copysign(f_max, f_free);
  const double inv_k_t = m.k_t > 0.0 ? 1.0 / m.k_t : 0.0;
  const double s_cap = -(f_cap + damping) * inv_k_t;
  xi = slide ? s_cap : s;
  return {f_n, slide ? f_cap : f_free};
}

TEST(LinearSpringDashpot, StepOnsetGivesTheClassicBits) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const LinearSpringDashpot m = paper_model();
  for (int k = 0; k < 100000; ++k) {
    const ContactGeometry g =
        geometry(1e-3 * (1.0 + u(rng)), 2.0 * u(rng), 3.0 * u(rng), 0.5 + 0.4 * u(rng));
    const double xi0 = k % 3 == 0 ? 0.0 : 1e-2 * u(rng);
    double xi_a = xi0, xi_b = xi0;
    const ContactForce a = m.evaluate(g, xi_a, 4.4e-5);
    const ContactForce b = classic_a111419(m, g, xi_b, 4.4e-5);
    ASSERT_EQ(std::memcmp(&a.f_n, &b.f_n, sizeof(double)), 0) << k;
    ASSERT_EQ(std::memcmp(&a.f_t, &b.f_t, sizeof(double)), 0) << k;
    ASSERT_EQ(std::memcmp(&xi_a, &xi_b, sizeof(double)), 0) << k;
  }
}

// The pair pass runs the classic law on every contact and the touch law again only where
// has_event says so: everywhere else the two laws must give the same bits. Random contacts
// (new and old springs, approaching and separating, near the end of a contact, v_t = 0).
TEST(LinearSpringDashpot, TouchLawEqualsTheClassicOneWithoutAnEvent) {
  std::mt19937_64 rng(1616);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const LinearSpringDashpot m = touch_model();
  const double dt = 4.4e-5;
  int events = 0, plain = 0;
  for (int k = 0; k < 200000; ++k) {
    const double delta = k % 5 == 0 ? 1e-6 * (1.0 + u(rng)) : 1e-3 * (1.0 + u(rng));
    const double v_t = k % 7 == 0 ? 0.0 : 3.0 * u(rng);
    const ContactGeometry g = geometry(delta, 2.0 * u(rng), v_t, 0.5 + 0.4 * u(rng));
    const double xi0 = k % 3 == 0 ? 0.0 : 1e-2 * u(rng);
    if (m.has_event(g, xi0, dt)) {
      ++events;
      continue;
    }
    ++plain;
    double xi_t = xi0, xi_c = xi0;
    const ContactForce t = m.evaluate_with<true>(g, xi_t, dt);
    const ContactForce c = m.evaluate_with<false>(g, xi_c, dt);
    ASSERT_EQ(std::memcmp(&t.f_n, &c.f_n, sizeof(double)), 0) << k;
    ASSERT_EQ(std::memcmp(&t.f_t, &c.f_t, sizeof(double)), 0) << k;
    ASSERT_EQ(std::memcmp(&xi_t, &xi_c, sizeof(double)), 0) << k;
  }
  EXPECT_GT(events, 10000);
  EXPECT_GT(plain, 10000);
}

// Touch onset, a new contact that touched tau = delta / (-v_n) = 1e-5 before this step
// (dt = 4e-5, m_eff = 1, v_n = -1, v_t = 2, delta = 1e-5):
//   at the touch F_n = -gamma_n m v_n = 100, cone 60 < damping 200: the spring starts at the
//   cap, xi_0 = -(-60 + 200) / 1e4 = -0.014; then xi = xi_0 + v_t tau = -0.01398 and
//   F_t = 139.8 - 200 = -60.2, inside this step's cone 0.6 * (10 + 100) = 66 (it sticks);
//   the window of the step in which it acts is tau + dt/2 = 3e-5 of 4e-5: F_t = -45.15.
// The classic start slides at this step's cone instead: F_t = -66, xi = -(-66 + 200)/1e4.
TEST(LinearSpringDashpot, TouchOnsetStartsTheSpringAtTheTouch) {
  const ContactGeometry g = geometry(1e-5, -1.0, 2.0, 1.0);
  double xi = 0.0;
  const ContactForce f = touch_model().evaluate(g, xi, 4e-5);
  EXPECT_REL(f.f_n, 110.0);
  EXPECT_NEAR(xi, -0.01398, 1e-15);
  EXPECT_NEAR(f.f_t, -60.2 * 0.75, 1e-9);
  double xs = 0.0;
  const ContactForce c = paper_model().evaluate(g, xs, 4e-5);
  EXPECT_REL(c.f_t, -66.0);
  EXPECT_REL(xs, -(-66.0 + 200.0) / 1e4);
  // An old contact (xi != 0) is the classic step whatever its overlap.
  double xo = -0.01, xc = -0.01;
  const ContactForce o = touch_model().evaluate(geometry(1e-3, -1.0, 2.0, 1.0), xo, 4e-5);
  const ContactForce oc = paper_model().evaluate(geometry(1e-3, -1.0, 2.0, 1.0), xc, 4e-5);
  EXPECT_EQ(o.f_t, oc.f_t);
  EXPECT_EQ(xo, xc);
}

// Touch onset, the cone closed inside this step (delta = 9e-5, v_n = 1, v_t = 0.1, m = 1,
// dt = 4e-5): F_n = 90 - 100 = -10 now and +30 one step earlier; it passed 0
// theta = 10 / (k_n v_n) = 1e-5 ago, where the spring was forced to -gamma_t m v_t / k_t =
// -1e-3. Then xi = -1e-3 + v_t theta = -9.99e-4 and F_t = 9.99 - 10 = -0.01 (inside the
// cone 6), the restarted force k_t v_t (s + theta) at s = 0 (k_t v_t = 1e3 < mu k_n v_n:
// it sticks again). The step's window [-dt/2, dt/2] starts before the close, so the force
// acts from -theta: the impulse 1e3 (dt/2 + theta)^2 / 2 = 4.5e-7 over dt, F_t = -0.01125.
// The classic step keeps the old spring 1e-3 and slides at the cap (-6).
TEST(LinearSpringDashpot, TouchOnsetRestartsTheSpringWhereTheConeCloses) {
  const ContactGeometry g = geometry(9e-5, 1.0, 0.1, 1.0);
  double xi = 1e-3, xs = 1e-3;
  const ContactForce f = touch_model().evaluate(g, xi, 4e-5);
  EXPECT_REL(f.f_n, -10.0);
  EXPECT_NEAR(xi, -9.99e-4, 1e-15);
  EXPECT_NEAR(f.f_t, -0.01125, 1e-9);
  const ContactForce c = paper_model().evaluate(g, xs, 4e-5);
  EXPECT_REL(c.f_t, -6.0);
}

// Touch onset, a contact that ends sigma = delta / v_n = 1e-5 after this step (before the
// next; delta = 1e-5, v_n = 1, v_t = 0.01, m = 1, dt = 4e-5, spring 1e-4): F_n = 10 - 100 =
// -90 (the cone closed before the previous step, -50 < 0 then: no restart), the spring steps
// as in the classic law, F_t = -1e4 (1e-4 + 4e-7) - 1 = -2.004 (inside the cone 54), and acts
// over dt/2 + sigma of the step's window: F_t = -2.004 * 0.75. F_n is not weighted.
TEST(LinearSpringDashpot, TouchOnsetWeightsTheLastStep) {
  const ContactGeometry g = geometry(1e-5, 1.0, 0.01, 1.0);
  double xi = 1e-4, xs = 1e-4;
  const ContactForce f = touch_model().evaluate(g, xi, 4e-5);
  const ContactForce c = paper_model().evaluate(g, xs, 4e-5);
  EXPECT_REL(c.f_t, -2.004);
  EXPECT_EQ(xi, xs);
  EXPECT_REL(f.f_t, -2.004 * 0.75);
  EXPECT_EQ(f.f_n, c.f_n);
}

}  // namespace
}  // namespace vibrodem
