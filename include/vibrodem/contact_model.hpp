// LinearSpringDashpot: the contact law of docs/model.md as one inline evaluator (no storage, no
// threads).
#pragma once

#include <cmath>

#include "vibrodem/scene.hpp"

namespace vibrodem {

// Geometry and kinematics of one contact, seen from disk i (partner j or a wall).
//   n = (r_i - r_j)/|r_i - r_j|, t = n turned by +90 degrees = (-n_z, n_x),
//   delta = d - |r_i - r_j| > 0,
//   v_n = (v_i - v_j) . n,
//   v_t = (v_i - v_j) . t - (R_i omega_i + R_j omega_j)   (omega x n = omega t in 2D),
//   m_eff = m_i m_j / (m_i + m_j), or m_i against a wall.
struct ContactGeometry {
  double nx, nz;
  double delta;
  double v_n, v_t;
  double m_eff;
};

// Force on i: f_n n + f_t t. Torques: tau_i = -R_i f_t and tau_j = -R_j f_t
// (docs/model.md: tau_i = -(sigma_i/2) n x F_t, and n x t = 1).
struct ContactForce {
  double f_n, f_t;
};

// F_n = k_n delta - gamma_n m_eff v_n (damping included; optionally clamped at 0),
// xi += v_t dt,  F_t = -k_t xi - gamma_t m_eff v_t,  capped at |F_t| <= mu |F_n|;
// when capped, xi is reset to the spring length that gives the capped force
// (Cundall & Strack 1979), so the disks slide with F_t = mu |F_n|.
//
// Onset and end of the tangential history (contact.onset; docs/model.md, docs/accuracy.md).
// With kTouch the events of the continuous law that fall between two steps are placed
// inside the step, from the overlap and the normal speed (delta and v_n change linearly
// over a step of free flight):
//  - touch: a contact without a spring from the previous step (xi == 0 on entry: the
//    callers pass 0 for a new contact) touched tau = delta / (-v_n) before this step
//    (tau = dt when that points before the step's start, to 1/64 of a step, or the disks
//    do not approach).
//    Its spring starts there, with the Coulomb cone of that moment (overlap
//    delta_0 = delta + v_n tau, 0 at the touch):
//      xi_0 = 0 projected onto |F_t| <= mu |k_n delta_0 - gamma_n m_eff v_n|,
//    and is advanced over the rest of the step, xi = xi_0 + v_t tau;
//  - the cone closes: F_n = k_n delta - gamma_n m_eff v_n turns attractive near the end of
//    a contact, and where it passes 0 the cone is empty, so the spring is forced to
//    xi = -gamma_t m_eff v_t / k_t whatever it held. When that happened theta =
//    -F_n / (k_n v_n) before this step (F_n one step earlier, F_n + k_n v_n dt, was > 0),
//    the spring restarts there: xi = -gamma_t m_eff v_t / k_t + v_t theta;
//  - impulses: a step's force acts over its kick window [t - dt/2, t + dt/2] (velocity
//    Verlet). The tangential force jumps at the touch (the dashpot) and at the separation,
//    and falls to 0 within a fraction of a step where the cone closes; the step that sees
//    such an event applies the impulse of its window (extended back to a touch inside it
//    and on to a separation before the next step), divided by dt: |F_t| over the window
//    at a touch or a separation; min(F0, c (theta_c - s)) up to a close theta_c =
//    F_n / (k_n v_n) after the step (the cone, c = mu k_n v_n, shrinking linearly onto the
//    free force F0) and the restarted force r (s - theta_c) after it, r = k_t |v_t|;
//    r (s + theta) in the step after a close theta before it. A sliding F_t = mu |F_n|
//    follows F_n, whose separation is not extended (e_n and t_c are the classic ones), and
//    so does a contact that slides through the close (k_t |v_t| >= c).
//    With the velocities the engine gives the dashpots under this onset (the full-step
//    velocity predicted from the last acceleration, engine/integrator.hpp), the oblique
//    cases of tests/data/oblique_reference.csv are within 1 % at dt = t_c/50 at every
//    contact-start phase (docs/accuracy.md).
// With kStep (the classic start) the first projection uses this step's cone, larger by
// mu k_n delta: with k_t << k_n the spring starts far too short whenever a contact starts
// by sliding, and that error lives through the contact; the closing cone is seen only by a
// step that lands in it; the impulses of the event steps are off by up to F_t dt / 2.
// An old spring that is exactly 0 can only be one that v_t == 0 kept there; for it both
// branches give the same spring (xi_0 = 0, v_t tau = 0): "xi == 0" marks a new contact at
// no cost in storage.
struct LinearSpringDashpot {
  double k_n, k_t, gamma_n, gamma_t, mu;
  bool clamp_normal = false;
  bool onset_touch = true;  // ContactOnset::kTouch
  // Reciprocals of the coefficients, worked out once by from() (a loop over a band's contacts
  // would otherwise divide at every call): 1/k_n and 1/k_t, 0 where the coefficient is 0.
  // A model whose k_n or k_t is changed after from() must be rebuilt.
  double inv_k_n = 0.0, inv_k_t = 0.0;

  static LinearSpringDashpot from(const ContactParams& p) noexcept {
    LinearSpringDashpot m{
        p.k_n, p.k_t, p.gamma_n, p.gamma_t, p.mu, p.clamp_normal, p.onset == ContactOnset::kTouch};
    m.inv_k_n = p.k_n > 0.0 ? 1.0 / p.k_n : 0.0;
    m.inv_k_t = p.k_t > 0.0 ? 1.0 / p.k_t : 0.0;
    return m;
  }

  double normal_at(double delta, const ContactGeometry& g) const noexcept {
    const double f_n = k_n * delta - gamma_n * g.m_eff * g.v_n;
    return (clamp_normal & (f_n < 0.0)) ? 0.0 : f_n;
  }
  double normal(const ContactGeometry& g) const noexcept { return normal_at(g.delta, g); }

  // Updates the tangential spring xi of this contact and returns the force. Written
  // with selects rather than branches: whether a contact slides is not predictable,
  // and a mispredicted branch here costs more than the arithmetic (docs/profiling.md).
  // The onset rule of this model (a branch taken once per contact; a loop over contacts
  // calls evaluate_with<kTouch> with the rule chosen outside it). The touch law only where
  // the contact has an event: elsewhere the classic law gives its bits at about half the
  // cost (for scalar callers: the wall step's fault path, the tests).
  ContactForce evaluate(const ContactGeometry& g, double& xi, double dt) const noexcept {
    return onset_touch && has_event(g, xi, dt) ? evaluate_with<true>(g, xi, dt)
                                               : evaluate_with<false>(g, xi, dt);
  }

  // Whether a contact of spring xi (0: new) may have an event of the touch onset in this step:
  // it starts, it ends before the next step, or its cone closes in it or before the next.
  // Without one the touch onset gives the classic law's result, to the bit (w = 1, xi_0 =
  // xi, h = dt), so a loop may run the classic law everywhere and redo only these; a
  // superset is harmless (the touch law of a contact without an event is the classic one).
  // One comparison besides xi == 0: F_n <= K = k_n (v_n dt) (F_n unclamped) holds for every
  // separating contact whose cone closed in the step (-K < F_n <= 0) or closes before the
  // next (0 < F_n < K), and for every one that ends before the next step (v_n dt > delta:
  // F_n <= k_n delta <= K, in floating point too, as the rounding is monotone); it adds only
  // contacts whose cone closed more than a step ago (F_n <= -K), about one step per contact.
  // A contact that starts in the step is new (xi == 0).
  bool has_event(const ContactGeometry& g, double xi, double dt) const noexcept {
    const double f_raw = k_n * g.delta - gamma_n * g.m_eff * g.v_n;
    return (xi == 0.0) | (f_raw <= k_n * (g.v_n * dt));
  }

  template <bool kTouch>
  ContactForce evaluate_with(const ContactGeometry& g, double& xi, double dt) const noexcept {
    const double f_n = normal(g);
    const double damping = gamma_t * g.m_eff * g.v_t;
    if constexpr (!kTouch) {  // the classic law
      const double s = xi + g.v_t * dt;
      const double f_free = -k_t * s - damping;
      const double f_max = mu * std::fabs(f_n);
      const bool slide = std::fabs(f_free) > f_max;
      const double f_cap = std::copysign(f_max, f_free);
      const double s_cap = -(f_cap + damping) * inv_k_t;
      xi = slide ? s_cap : s;
      return {f_n, slide ? f_cap : f_free};
    } else {
      return evaluate_touch(g, xi, dt, f_n, damping);
    }
  }

 private:
  ContactForce evaluate_touch(const ContactGeometry& g, double& xi, double dt, double f_n,
                              double damping) const noexcept {
    const double inv_dt = 1.0 / dt;                                  // loop-invariant
    const double f_raw = k_n * g.delta - gamma_n * g.m_eff * g.v_n;  // F_n before any clamp
    const double approach = -g.v_n;
    // The flags are combined with & and | (not && and ||): both sides are always evaluated,
    // so the loop over the marked contacts if-converts and runs lane-parallel (with
    // -fno-trapping-math on src/engine/pair_pass.cpp, CMakeLists.txt).
    const bool fresh = xi == 0.0;
    // The touch lies inside this step. A fresh contact touched after the previous step, so a
    // touch computed up to 1/64 of a step before this step's start is taken as at its start:
    // delta / |v_n| is the touch time only to first order in the turn of the normal over the
    // step (a pair passing at an offset), which can put it a hair before the start.
    const bool starts = approach * dt * (1.0 + 1.0 / 64.0) > g.delta;
    const bool ends = g.v_n * dt > g.delta;    // the separation, before the next step
    const double k_step = k_n * (g.v_n * dt);  // what F_n changes by in a step
    const bool closed = (f_raw <= 0.0) & (f_raw + k_step > 0.0);  // the cone closed in it
    const bool closes = (f_raw > 0.0) & (f_raw < k_step);         // before the next
    // 1/|v_n| (one division): delta/|v_n| is tau at a touch, sigma at the separation.
    const double inv_v = 1.0 / ((starts | ends | closed | closes) ? std::fabs(g.v_n) : 1.0);
    const double until = g.delta * inv_v;
    const double tau = starts ? (until < dt ? until : dt) : dt;
    const double f_max_0 = mu * std::fabs(normal_at(starts ? 0.0 : g.delta - approach * dt, g));
    const bool slide_0 = std::fabs(damping) > f_max_0;
    const double xi_touch = slide_0 ? -(std::copysign(f_max_0, -damping) + damping) * inv_k_t : 0.0;
    const double theta = -f_raw * inv_v * inv_k_n;  // since the cone closed (when closed)
    const double xi_0 = fresh ? xi_touch : (closed ? -damping * inv_k_t : xi);
    const double h = fresh ? tau : (closed ? theta : dt);
    const double s = xi_0 + g.v_t * h;
    const double f_free = -k_t * s - damping;
    const double f_max = mu * std::fabs(f_n);
    const bool slide = std::fabs(f_free) > f_max;
    const double f_cap = std::copysign(f_max, f_free);
    const double s_cap = -(f_cap + damping) * inv_k_t;
    xi = slide ? s_cap : s;
    const double f_t = slide ? f_cap : f_free;
    // The impulse of this step's kick window [-dt/2, dt/2] (velocity Verlet), extended back
    // to a touch inside it and on to a separation before the next step (the force of a
    // sliding contact follows mu |F_n|, whose separation the classic F_n has: not extended),
    // divided by dt. Where the cone closes theta_c = F_n / (k_n v_n) after this step the
    // force is min(F0, c (theta_c - s)) up to the close (F0 = |f_free|, c = mu k_n v_n: the
    // cone shrinking linearly) and r (s - theta_c) after it, r = k_t |v_t| (the restarted
    // spring); in the step after a close theta before it, r (s + theta), from the close or
    // the window's start.
    const double a = (fresh & starts) ? tau : 0.5 * dt;       // the window reaches back this far
    const double s_end = (ends & !slide) ? until : 0.5 * dt;  // and on to this
    const double c = mu * k_n * g.v_n;
    // The spring outruns the reopening cone (k_t |v_t| >= c): the contact slides through the
    // close with F_t = mu |F_n|, like F_n not weighted (F_t stays mu |F_n| at every step).
    const bool through = k_t * std::fabs(g.v_t) >= c;
    // A clamped F_n leaves no cone after the close (r is used only where the cone closes,
    // f_raw < k_step; the flag in the form of normal_at's, which GCC vectorises).
    const double r = (clamp_normal & (f_raw < k_step)) ? 0.0 : k_t * std::fabs(g.v_t);
    const double theta_c = f_raw * inv_v * inv_k_n;  // until the cone closes (when closes)
    const double f0 = std::fabs(f_free);
    const double t_max = theta_c + a;  // from the window's start to the close
    // The cone reaches F0 f0 / c before the close (c > 0 where the cone closes; with mu = 0
    // it is the first branch, 0).
    const bool cone_bound = f0 >= c * t_max;
    const double shrink =
        cone_bound ? 0.5 * c * t_max * t_max : f0 * (t_max - 0.5 * f0 / (c > 0.0 ? c : 1.0));
    const double after_c = s_end > theta_c ? s_end - theta_c : 0.0;
    const double start_r = theta > 0.5 * dt ? theta - 0.5 * dt : 0.0;
    const double reach_r = s_end + theta;
    const double i_closes = shrink + 0.5 * r * after_c * after_c;
    const double i_closed = 0.5 * r * (reach_r * reach_r - start_r * start_r);
    // Elsewhere the force is |F_t| over the window from -a to s_end: |F_t| w with w exactly 1
    // in a step without an event (the classic law's bits).
    const double w = 1.0 + ((a - 0.5 * dt) + (s_end - 0.5 * dt)) * inv_dt;
    // The plain window stays inside this step's cone; a closing cone's impulse may not: it
    // comes from a window in which the cone was wider than at this step (it stays inside
    // mu times the integral of |F_n| over the window, F_n linear in it). Nested selects, not
    // a combined flag: GCC 12 does not vectorise (closes | closed) & !through as a bool.
    const double f_plain = std::fabs(f_t) * w;
    const double f_plain_in = f_plain < f_max ? f_plain : f_max;
    const double f_event = (closes ? i_closes : i_closed) * inv_dt;
    const double f_close = through ? f_plain_in : f_event;
    const double f_w = (closes | closed) ? f_close : f_plain_in;
    return {f_n, std::copysign(f_w, f_t)};
  }
};

}  // namespace vibrodem
