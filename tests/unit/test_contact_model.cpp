// LinearSpringDashpot::evaluate against forces worked out by hand (include/vibrodem/contact_model.hpp).
#include "vibrodem/contact_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace vibrodem {
namespace {

// The paper's coefficients: k_n = 1e6, k_t = 1e4, gamma_n = gamma_t = 100, mu = 0.6.
LinearSpringDashpot paper_model() { return LinearSpringDashpot::from(ContactParams{}); }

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
#define EXPECT_REL(actual, expected) EXPECT_NEAR(actual, expected, kRel * std::fabs(expected) + 1e-300)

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
  LinearSpringDashpot m = paper_model();
  m.mu = 0.0;
  double xi = 0.0;
  ContactForce f = m.evaluate(geometry(1e-3, 0.0, 1.0), xi, 1e-4);
  EXPECT_EQ(f.f_t, 0.0);
  EXPECT_REL(xi, -(0.0 + 50.0) / 1e4);
  m = paper_model();
  m.k_t = 0.0;
  xi = 0.0;
  f = m.evaluate(geometry(1e-3, 0.0, 100.0), xi, 1e-4);  // damping 5000 > 600
  EXPECT_REL(f.f_t, -600.0);
  EXPECT_EQ(xi, 0.0);
}

}  // namespace
}  // namespace vibrodem
