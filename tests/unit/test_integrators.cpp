// Integrators: observed order of convergence on a smooth closed-form case, Gear bookkeeping.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

// A disk resting on the floor under gravity, started from an overlap 1.5 times the
// equilibrium one at rest: the overlap is a damped harmonic oscillator that never leaves
// contact (the force is smooth, so the formal order of each scheme can show):
//   delta'' + gamma_n delta' + (k_n/m) delta = g,   delta_eq = m g / k_n,
//   delta(t) = delta_eq + (delta_0 - delta_eq) e^{-b t} (cos w t + (b / w) sin w t),
//   b = gamma_n / 2, w = sqrt(k_n/m - b^2).
// k_n = 1e4, gamma_n = 10 (gamma/omega = 0.1, the paper's wall ratio): omega = 100, so the
// overlap 1e-4 is resolved far above round-off. Error: max over the steps of
// |delta - delta_exact| / (delta_0 - delta_eq), over t in [0, 0.1] (1.6 oscillations).
constexpr double kK = 1e4, kGamma = 10, kT = 0.1;

double oscillator_error(IntegratorKind integrator, int steps, double gamma = kGamma,
                        ContactOnset onset = ContactOnset::kTouch) {
  const double m = 1.0, g = 1.0, delta_eq = m * g / kK, delta0 = 1.5 * delta_eq;
  Scene s = test::list_scene({test::disk(0.0, -50.0 + 0.5 - delta0)}, g);
  s.wall.k_n = s.contact.k_n = kK;
  s.wall.gamma_n = s.contact.gamma_n = gamma;
  s.wall.mu = s.contact.mu = 0.0;
  s.wall.onset = s.contact.onset = onset;
  s.time.dt = kT / steps;
  s.time.integrator = integrator;
  Simulation sim(s, s.particles.disks, 1);
  const double b = gamma / 2, w = std::sqrt(kK / m - b * b);
  double worst = 0;
  for (int k = 1; k <= steps; ++k) {
    sim.step();
    const double t = sim.time();
    const double exact = delta_eq + (delta0 - delta_eq) * std::exp(-b * t) * (std::cos(w * t) + b / w * std::sin(w * t));
    const double delta = 0.5 - (sim.particles().z[0] - sim.box().z_bottom);
    worst = std::max(worst, std::fabs(delta - exact));
  }
  return worst / (delta0 - delta_eq);
}

// Least-squares slope of log(error) against log(dt) over dt halvings.
double observed_order(IntegratorKind integrator, const std::vector<int>& steps, const char* name,
                      double gamma = kGamma, ContactOnset onset = ContactOnset::kTouch) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int n : steps) {
    const double x = std::log(kT / n), y = std::log(oscillator_error(integrator, n, gamma, onset));
    std::printf("  %-20s omega dt = %.4f: error %.3e\n", name, 100.0 * kT / n, std::exp(y));
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double n = static_cast<double>(steps.size());
  const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  std::printf("  %-20s observed order %.3f\n", name, order);
  return order;
}

// omega dt from 0.2 down to 0.025.
const std::vector<int> kSteps = {50, 100, 200, 400};

// Velocity Verlet with the classic scheme (contact.onset = "step"): the spring is second
// order, but the dashpot sees the half-step velocity v(t + dt/2) at x(t + dt), a
// first-order error of size ~ gamma dt. Measured at gamma/omega = 0.1: order 1.12 over
// omega dt = 0.2 .. 0.025 (the dashpot error dominates); without damping the same run is
// second order (measured 2.00).
TEST(IntegratorOrder, VelocityVerletIsFirstOrderWithTheHalfStepDashpot) {
  const double order = observed_order(IntegratorKind::kVelocityVerlet, kSteps,
                                      "velocity-verlet, step", kGamma, ContactOnset::kStep);
  EXPECT_GT(order, 0.9);
  EXPECT_LT(order, 1.4);
}

// The default (contact.onset = "touch"): the dashpot sees v(t + dt/2) + dt/2 a(t), the
// full-step velocity predicted with the last acceleration, whose error is O(dt^2): the
// scheme is second order with damping too (measured 2.02 over the same steps).
TEST(IntegratorOrder, VelocityVerletIsSecondOrderWithThePredictedDashpot) {
  const double order = observed_order(IntegratorKind::kVelocityVerlet, kSteps, "velocity-verlet");
  EXPECT_GT(order, 1.8);
  EXPECT_LT(order, 2.3);
}

TEST(IntegratorOrder, VelocityVerletIsSecondOrderWithoutDamping) {
  const double order = observed_order(IntegratorKind::kVelocityVerlet, kSteps, "velocity-verlet", 0.0);
  EXPECT_GT(order, 1.8);
  EXPECT_LT(order, 2.2);
}

// Semi-implicit Euler: first order (the whole first kick, and the velocity it reports).
TEST(IntegratorOrder, SemiImplicitEulerIsFirstOrder) {
  const double order = observed_order(IntegratorKind::kSemiImplicitEuler, kSteps, "semi-implicit-euler");
  EXPECT_GT(order, 0.8);
  EXPECT_LT(order, 1.3);
}

// gear4: the 5-value corrector, started with its higher derivatives (gear_start), measured
// order 4.13 with the dashpot and with it off; asserted >= 3.5. (Started with b3 = b4 = 0 it
// fell to 1.94: the start error of the Nordsieck vector spreads over the relaxation steps.)
TEST(IntegratorOrder, Gear4IsFourthOrder) {
  const double order = observed_order(IntegratorKind::kGear4, kSteps, "gear4");
  EXPECT_GT(order, 3.5);
  EXPECT_GT(observed_order(IntegratorKind::kGear4, kSteps, "gear4 undamped", 0.0), 3.5);
  // And clearly more accurate than velocity Verlet at the coarsest step.
  EXPECT_LT(oscillator_error(IntegratorKind::kGear4, 50), 0.1 * oscillator_error(IntegratorKind::kVelocityVerlet, 50));
}

// gear4 is really a different scheme from velocity Verlet (the enum used to fall through).
TEST(Gear4, DiffersFromVelocityVerlet) {
  EXPECT_NE(oscillator_error(IntegratorKind::kGear4, 100), oscillator_error(IntegratorKind::kVelocityVerlet, 100));
}

// The Gear columns follow the engine's re-sorting of its storage: a bed re-sorted at every
// list rebuild and one never re-sorted agree to round-off (the per-disk force sums change
// order), where a wrong mapping would give errors of order one.
TEST(Gear4, StateFollowsStorageResort) {
  Scene s;
  s.particles.count = 200;
  s.drive.gamma = 2.0;
  s.drive.ramp_periods = 0.1;
  s.time.integrator = IntegratorKind::kGear4;
  s.neighbor.skin = 0.05;  // many rebuilds
  s.neighbor.resort_every = 1;
  validate_scene(s);
  Scene never = s;
  never.neighbor.resort_every = 0;
  Simulation a(s, make_initial_disks(s, 1), 1), b(never, make_initial_disks(never, 1), 1);
  a.advance(8000);
  b.advance(8000);
  ASSERT_GT(a.rebuilds(), 3);
  EXPECT_NE(a.particles().id, b.particles().id) << "the bed was never re-sorted";
  const double diff = test::max_relative_difference(a.snapshot(), b.snapshot());
  std::printf("  %lld rebuilds; max relative difference %.3e\n", static_cast<long long>(a.rebuilds()), diff);
  EXPECT_LT(diff, 1e-6);
}

}  // namespace
}  // namespace vibrodem
