// Oblique impacts as data: the cases of tests/data/oblique_reference.csv (floor impacts at 5-85
// degrees with and without backspin/topspin, equal and unequal pairs at b/d = 0.1-0.9), whose
// reference values come from the event-driven solve of tools/oblique_reference.py, run through
// the engine at the default dt = t_c/50 with the contact starting at several phases of a step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <string>

#include "oblique_impact.hpp"

namespace vibrodem {
namespace {

using oblique::Case;

std::vector<Case> cases() {
  static const std::vector<Case> c =
      oblique::read_cases(std::string(VIBRODEM_TEST_DATA) + "/oblique_reference.csv");
  return c;
}

// Where the touch falls within a step: the start, eight spread phases and just before the end.
const double kPhases[] = {0.0,    0.0625, 0.1875, 0.3125, 0.4375,
                          0.5625, 0.6875, 0.8125, 0.9375, 0.999};

double rel(double value, double reference) { return std::fabs(value / reference - 1.0); }

// The bar of issue 16: at t_c/50 (the default) e_t and omega' within 1 % of the reference for
// every start phase; the rebound angle within 0.2 degree (the classic start: up to 1.7); the
// energy never grows, and E'/E is within 2 % (it is e_n^2 near head-on, and the normal law is
// the classic one: a touch exactly at a step, phase 0, gives e_n +0.6 %).
TEST(ObliqueImpact, DefaultStepWithinOnePercentAtEveryPhase) {
  ASSERT_GE(cases().size(), 18u);
  double worst_e = 0, worst_w = 0;
  for (const Case& c : cases()) {
    double case_e = 0, case_w = 0;
    for (double phase : kPhases) {
      const auto r = oblique::run(c, 50, ContactOnset::kTouch, phase);
      ASSERT_TRUE(r.ended) << c.name;
      EXPECT_LT(rel(r.e_t, c.e_t), 0.01)
          << c.name << " phase " << phase << ": e_t " << r.e_t << ", reference " << c.e_t;
      EXPECT_LT(rel(r.omega, c.omega), 0.01)
          << c.name << " phase " << phase << ": omega' " << r.omega << ", reference " << c.omega;
      EXPECT_NEAR(r.angle, c.angle, 0.2) << c.name << " phase " << phase;
      EXPECT_LE(r.energy, 1.0) << c.name << " phase " << phase;
      EXPECT_NEAR(r.energy, c.energy, 0.02 * c.energy) << c.name << " phase " << phase;
      case_e = std::max(case_e, rel(r.e_t, c.e_t));
      case_w = std::max(case_w, rel(r.omega, c.omega));
    }
    std::printf("  %-18s e_t %+.5f (ref %+.5f) worst %.2e   omega' %+.5f worst %.2e\n",
                c.name.c_str(), oblique::run(c, 50, ContactOnset::kTouch, 0.5).e_t, c.e_t, case_e,
                c.omega, case_w);
    worst_e = std::max(worst_e, case_e);
    worst_w = std::max(worst_w, case_w);
  }
  std::printf("  worst over %zu cases x %zu phases: e_t %.2e, omega' %.2e\n", cases().size(),
              std::size(kPhases), worst_e, worst_w);
}

// Halving dt halves the error at least (the error is not of the classic onset's size at any
// dt): t_c/100 within 0.5 %, and the energy never grows, for either onset, at t_c/12.5 .. /200.
TEST(ObliqueImpact, FinerStepsAndEnergy) {
  for (const Case& c : cases()) {
    for (double phase : {0.125, 0.625}) {
      const auto r = oblique::run(c, 100, ContactOnset::kTouch, phase);
      EXPECT_LT(rel(r.e_t, c.e_t), 0.005) << c.name << " phase " << phase;
      EXPECT_LT(rel(r.omega, c.omega), 0.005) << c.name << " phase " << phase;
      for (const ContactOnset onset : {ContactOnset::kTouch, ContactOnset::kStep})
        for (double k : {12.5, 25.0, 200.0}) {
          const auto q = oblique::run(c, k, onset, phase);
          EXPECT_LE(q.energy, 1.0) << c.name << " k " << k;
        }
    }
  }
}

// The classic onset (contact.onset = "step") keeps its first-order error: at t_c/50 some
// sliding-start case is more than 10 % off (issue 16's table), which the touch onset removes.
TEST(ObliqueImpact, ClassicOnsetIsTheOldFirstOrderLaw) {
  double worst = 0;
  for (const Case& c : cases())
    worst = std::max(worst, rel(oblique::run(c, 50, ContactOnset::kStep, 0.5).omega, c.omega));
  EXPECT_GT(worst, 0.1);
}

// A mirrored impact gives the mirrored result to the last bit (both onsets, several phases).
TEST(ObliqueImpact, MirrorImageIsBitwise) {
  for (const Case& c : cases())
    for (const ContactOnset onset : {ContactOnset::kTouch, ContactOnset::kStep})
      for (double phase : {0.0, 0.3, 0.9}) {
        const auto a = oblique::run(c, 50, onset, phase);
        const auto b = oblique::run(oblique::mirrored(c), 50, onset, phase);
        const bool wall = c.kind == "wall";
        // (a wall case has no disk 2: its entries stay 0 on both sides)
        const double mirror_a[] = {
            wall ? -a.vx1 : a.vx1, wall ? a.vz1 : -a.vz1, -a.w1, wall ? 0.0 : a.vx2,
            wall ? 0.0 : -a.vz2,   wall ? 0.0 : -a.w2,    a.e_t, a.energy};
        const double got[] = {
            b.vx1, b.vz1,   b.w1, wall ? 0.0 : b.vx2, wall ? 0.0 : b.vz2, wall ? 0.0 : b.w2,
            b.e_t, b.energy};
        EXPECT_EQ(std::memcmp(mirror_a, got, sizeof got), 0) << c.name << " phase " << phase;
      }
}

// The Gear path evaluates the same law (its own first-order spring update aside): at t_c/200
// it is within 1 % too.
TEST(ObliqueImpact, Gear4FollowsTheSameLaw) {
  for (const Case& c : cases()) {
    const auto r = oblique::run(c, 200, ContactOnset::kTouch, 0.4, IntegratorKind::kGear4);
    EXPECT_LT(rel(r.e_t, c.e_t), 0.01) << c.name;
    EXPECT_LT(rel(r.omega, c.omega), 0.01) << c.name;
  }
}

}  // namespace
}  // namespace vibrodem
