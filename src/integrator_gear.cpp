// Gear predictor-corrector (time.integrator = "gear4"): 5-value Nordsieck form, one force evaluation per step.
//
// Translation, a second-order ODE x'' = F(x, v)/m, carries the scaled derivatives
//   b0 = x, b1 = dt v, b2 = dt^2/2 x'', b3 = dt^3/6 x''', b4 = dt^4/24 x''''.
// Predict with the Pascal (Taylor) matrix, evaluate the force once at the predicted
// (x, v, t + dt), then correct every value with the misfit of the acceleration
//   D = dt^2/2 F(x_p, v_p)/m - b2_p,   b_k += c_k D,   c = (19/120, 3/4, 1, 1/2, 1/12)
// (Gear 1966/1971; Allen & Tildesley, Computer Simulation of Liquids, app. E: the classic
// 5-value set for second-order equations, formally 4th order). Gear recommends c0 = 19/90
// when the force depends on velocity, as the dashpot does here; 19/120 is kept so the
// scheme is the textbook one, and bench/accuracy.cpp measures what order it reaches.
//
// Rotation: the disks carry no orientation angle (nothing in the force depends on it), so
// the spin obeys the first-order ODE omega' = tau/I, integrated with Gear's 5-value set for
// first-order equations on s0 = omega, s_k = dt^k/k! d^k omega/dt^k:
//   D = dt tau(x_p, v_p, omega_p)/I - s1_p,  s_k += d_k D,  d = (251/720, 1, 11/12, 1/3, 1/24).
// Integrating an angle as a second-order variable would only add a column nobody reads.
//
// Contact history: the tangential spring xi (and the wall springs) advance once per step,
// inside the single force evaluation, with the predicted relative velocity at t + dt:
// xi += v_t(t + dt) dt, a one-sided (first-order) quadrature. The corrector does not revisit
// it, so sticking contacts are integrated to first order in the spring whatever the order of
// the translational values; a second evaluation would double the cost of a step.
//
// Restitution and contact time with each integrator (the closed forms of SPEC.md hold for
// the exact solution of the damped spring; what each scheme reproduces):
//  - velocity Verlet: spring force at x(t + dt), dashpot and xi with the half-step velocity
//    v(t + dt/2). The spring part is second order; the lagged dashpot is a first-order error
//    of relative size ~ gamma_n dt / 2, which makes e_n converge at first order with a small
//    constant (e_n error ~1e-3 at dt = t_c/50 in docs/accuracy.md).
//  - semi-implicit Euler: v += F(x, v) dt/m, x += v dt with F evaluated at the new x and the
//    velocity that moved it. Between force evaluations it is the same recursion as velocity
//    Verlet's (its velocity plays the role of Verlet's half-step velocity), so a collision
//    entered from free flight gives the same e_n and t_c as velocity Verlet; it differs at
//    the start of a run and in every velocity it reports while forces act (first order).
//  - gear4: spring, dashpot and Coulomb cap all see the same predicted state, so a smooth
//    contact converges at high order; what limits it in a collision is the force jump when
//    the overlap changes sign inside a step (the dashpot force is not zero at delta = 0),
//    which the predictor's polynomial cannot follow, and the first-order xi above.
// Contact ends are never resolved inside a step by any of the three: a contact starts or
// ends at the first step whose overlap has changed sign.
//
// Stability: the 5-value Gear corrector is not symplectic; on an undamped spring it gains
// energy slowly at every dt and explodes above omega dt ~ 1.1 (1.0 at gamma/omega = 0.05,
// 0.92 at 0.1), against 2 for velocity Verlet; validate_scene refuses gear4 above
// omega dt = 1.05 / (1 + 3.5 gamma_n/omega) (a fit below the measured limits).
//
// Threads: the predictor and corrector are per-disk loops (no reduction but the maximum
// displacement, which is exact in any order); the force pass is the serial reference pass
// evaluate_all_forces(). Results are the same bits for any thread count.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "vibrodem/simulation.hpp"

namespace vibrodem {

namespace {
constexpr double kC0 = 19.0 / 120.0, kC1 = 3.0 / 4.0, kC3 = 1.0 / 2.0, kC4 = 1.0 / 12.0;
constexpr double kD0 = 251.0 / 720.0, kD2 = 11.0 / 12.0, kD3 = 1.0 / 3.0, kD4 = 1.0 / 24.0;
}  // namespace

// Start from x, v, omega at time t: b2 = dt^2/2 a, and the higher derivatives from central
// differences of the force along the Taylor trajectory at t -/+ eps (eps = dt), iterated
// twice: b3, b4 (and s2, s3 of the spin) come out accurate to O(eps^2). Started with them
// zero instead, the Nordsieck vector relaxes over a few steps and the global error falls
// to second order (measured: tests/unit/test_integrators.cpp). The trial evaluations do not
// advance the tangential springs, so their part of the jerk is approximate.
void Simulation::gear_start() {
  const std::size_t n = p_.size();
  GearState& g = gear_state_;
  for (int k = 0; k < 3; ++k) {
    g.bx[k].assign(n, 0.0);
    g.bz[k].assign(n, 0.0);
  }
  for (auto& col : g.s) col.assign(n, 0.0);
  g.id = p_.id;

  const std::vector<double> x = p_.x, z = p_.z, vx = p_.vx, vz = p_.vz, om = p_.omega;
  const double t = time_, eps = dt_;
  evaluate_all_forces(false);
  std::vector<double> ax(n), az(n), al(n);
  for (std::size_t i = 0; i < n; ++i) {
    ax[i] = p_.fx[i] * p_.inv_mass[i];
    az[i] = p_.fz[i] * p_.inv_mass[i];
    al[i] = friction_ ? p_.torque[i] * p_.inv_inertia[i] : 0.0;
  }
  // Jerk j, snap q of the position; first and second derivatives d1, d2 of alpha.
  std::vector<double> jx(n, 0.0), jz(n, 0.0), qx(n, 0.0), qz(n, 0.0), d1(n, 0.0), d2(n, 0.0);
  std::vector<double> fx[2], fz[2], tq[2];
  const auto restore = [&] {
    p_.x = x;
    p_.z = z;
    p_.vx = vx;
    p_.vz = vz;
    p_.omega = om;
    time_ = t;
  };
  try {
    for (int iteration = 0; iteration < 2; ++iteration) {
      for (int side = 0; side < 2; ++side) {
        const double h = side ? eps : -eps, h2 = h * h / 2, h3 = h2 * h / 3, h4 = h3 * h / 4;
        for (std::size_t i = 0; i < n; ++i) {
          p_.x[i] = x[i] + h * vx[i] + h2 * ax[i] + h3 * jx[i] + h4 * qx[i];
          p_.z[i] = z[i] + h * vz[i] + h2 * az[i] + h3 * jz[i] + h4 * qz[i];
          p_.vx[i] = vx[i] + h * ax[i] + h2 * jx[i] + h3 * qx[i];
          p_.vz[i] = vz[i] + h * az[i] + h2 * jz[i] + h3 * qz[i];
          p_.omega[i] = om[i] + h * al[i] + h2 * d1[i] + h3 * d2[i];
        }
        time_ = t + h;
        evaluate_all_forces(false);
        fx[side] = p_.fx;
        fz[side] = p_.fz;
        tq[side] = p_.torque;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const double im = p_.inv_mass[i], ii = friction_ ? p_.inv_inertia[i] : 0.0;
        jx[i] = (fx[1][i] - fx[0][i]) * im / (2 * eps);
        jz[i] = (fz[1][i] - fz[0][i]) * im / (2 * eps);
        qx[i] = (fx[1][i] * im - 2 * ax[i] + fx[0][i] * im) / (eps * eps);
        qz[i] = (fz[1][i] * im - 2 * az[i] + fz[0][i] * im) / (eps * eps);
        d1[i] = (tq[1][i] - tq[0][i]) * ii / (2 * eps);
        d2[i] = (tq[1][i] * ii - 2 * al[i] + tq[0][i] * ii) / (eps * eps);
      }
    }
  } catch (...) {
    restore();
    evaluate_all_forces(false);
    throw;
  }
  restore();
  evaluate_all_forces(false);  // the forces of the state itself, as before
  const double c2 = dt_ * dt_ / 2, c3 = c2 * dt_ / 3, c4 = c3 * dt_ / 4;
  for (std::size_t i = 0; i < n; ++i) {
    g.bx[0][i] = c2 * ax[i];
    g.bz[0][i] = c2 * az[i];
    g.bx[1][i] = c3 * jx[i];
    g.bz[1][i] = c3 * jz[i];
    g.bx[2][i] = c4 * qx[i];
    g.bz[2][i] = c4 * qz[i];
    if (friction_) {
      g.s[0][i] = dt_ * al[i];
      g.s[1][i] = c2 * d1[i];
      g.s[2][i] = c3 * d2[i];
    }
  }
}

// The engine re-sorts its storage by cell from time to time (rebuild with resort, inside
// a Gear run or by a caller): carry the Gear columns to the new slot order by original id.
void Simulation::gear_follow_storage_order() {
  GearState& g = gear_state_;
  if (g.id == p_.id) return;
  const std::size_t n = p_.size();
  g.scratch.resize(n);
  for (std::size_t k = 0; k < n; ++k) g.scratch[static_cast<std::size_t>(g.id[k])] = static_cast<std::int32_t>(k);
  std::vector<double> tmp(n);
  const auto remap = [&](std::vector<double>& col) {
    for (std::size_t k = 0; k < n; ++k) tmp[k] = col[static_cast<std::size_t>(g.scratch[static_cast<std::size_t>(p_.id[k])])];
    col.swap(tmp);
  };
  for (int k = 0; k < 3; ++k) {
    remap(g.bx[k]);
    remap(g.bz[k]);
  }
  for (auto& col : g.s) remap(col);
  g.id = p_.id;
}

void Simulation::advance_gear(std::int64_t steps) {
  const std::int64_t n = static_cast<std::int64_t>(p_.size());
  if (gear_state_.id.size() != p_.size()) gear_start();
  else gear_follow_storage_order();

  const double dt = dt_, inv_dt = 1.0 / dt_, h2 = 0.5 * dt_ * dt_;
  const double limit = 0.25 * skin_ * skin_;
  const bool spin = friction_;
  const bool parallel = threads_ > 1;
  const int threads = threads_;
  GearState& g = gear_state_;

  for (std::int64_t s = 0; s < steps; ++s) {
    double* __restrict x = p_.x.data();
    double* __restrict z = p_.z.data();
    double* __restrict vx = p_.vx.data();
    double* __restrict vz = p_.vz.data();
    double* __restrict om = p_.omega.data();
    const double* __restrict x0 = p_.x0.data();
    const double* __restrict z0 = p_.z0.data();
    double* __restrict bx2 = g.bx[0].data();
    double* __restrict bx3 = g.bx[1].data();
    double* __restrict bx4 = g.bx[2].data();
    double* __restrict bz2 = g.bz[0].data();
    double* __restrict bz3 = g.bz[1].data();
    double* __restrict bz4 = g.bz[2].data();
    double* __restrict s1 = g.s[0].data();
    double* __restrict s2 = g.s[1].data();
    double* __restrict s3 = g.s[2].data();
    double* __restrict s4 = g.s[3].data();

    // Predict: b <- P b with P the Pascal matrix.
    double worst = 0.0;
#pragma omp parallel for num_threads(threads) if (parallel) schedule(static) reduction(max : worst)
    for (std::int64_t i = 0; i < n; ++i) {
      x[i] += vx[i] * dt + bx2[i] + bx3[i] + bx4[i];
      z[i] += vz[i] * dt + bz2[i] + bz3[i] + bz4[i];
      vx[i] += (2.0 * bx2[i] + 3.0 * bx3[i] + 4.0 * bx4[i]) * inv_dt;
      vz[i] += (2.0 * bz2[i] + 3.0 * bz3[i] + 4.0 * bz4[i]) * inv_dt;
      bx2[i] += 3.0 * bx3[i] + 6.0 * bx4[i];
      bz2[i] += 3.0 * bz3[i] + 6.0 * bz4[i];
      bx3[i] += 4.0 * bx4[i];
      bz3[i] += 4.0 * bz4[i];
      if (spin) {
        om[i] += s1[i] + s2[i] + s3[i] + s4[i];
        s1[i] += 2.0 * s2[i] + 3.0 * s3[i] + 4.0 * s4[i];
        s2[i] += 3.0 * s3[i] + 6.0 * s4[i];
        s3[i] += 4.0 * s4[i];
      }
      const double dx = x[i] - x0[i], dz = z[i] - z0[i];
      worst = std::max(worst, dx * dx + dz * dz);
    }
    // The list must hold every pair in contact at the predicted positions, where the force
    // is evaluated: the same rule as run_batch (rebuild once a disk moved more than skin/2).
    if (worst > limit) {
      const int every = scene_.neighbor.resort_every;
      rebuild_impl(every > 0 && rebuilds_since_resort_ >= every, parity_, tick_);
      gear_follow_storage_order();
      x = p_.x.data();
      z = p_.z.data();
      vx = p_.vx.data();
      vz = p_.vz.data();
      om = p_.omega.data();
      bx2 = g.bx[0].data();
      bx3 = g.bx[1].data();
      bx4 = g.bx[2].data();
      bz2 = g.bz[0].data();
      bz3 = g.bz[1].data();
      bz4 = g.bz[2].data();
      s1 = g.s[0].data();
      s2 = g.s[1].data();
      s3 = g.s[2].data();
      s4 = g.s[3].data();
    }
    // Evaluate at t + dt (springs committed, parity and tick advanced); a fault is raised
    // naming this step, with the predicted state left in place.
    ++step_;
    time_ = static_cast<double>(step_) * dt_;
    evaluate_all_forces(true);

    // Correct.
    const double* __restrict fx = p_.fx.data();
    const double* __restrict fz = p_.fz.data();
    const double* __restrict tq = p_.torque.data();
    const double* __restrict inv_m = p_.inv_mass.data();
    const double* __restrict inv_i = p_.inv_inertia.data();
#pragma omp parallel for num_threads(threads) if (parallel) schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      const double ex = h2 * fx[i] * inv_m[i] - bx2[i];
      const double ez = h2 * fz[i] * inv_m[i] - bz2[i];
      x[i] += kC0 * ex;
      z[i] += kC0 * ez;
      vx[i] += kC1 * ex * inv_dt;
      vz[i] += kC1 * ez * inv_dt;
      bx2[i] += ex;
      bz2[i] += ez;
      bx3[i] += kC3 * ex;
      bz3[i] += kC3 * ez;
      bx4[i] += kC4 * ex;
      bz4[i] += kC4 * ez;
      if (spin) {
        const double e = dt * tq[i] * inv_i[i] - s1[i];
        om[i] += kD0 * e;
        s1[i] += e;
        s2[i] += kD2 * e;
        s3[i] += kD3 * e;
        s4[i] += kD4 * e;
      }
    }
  }
}

}  // namespace vibrodem
