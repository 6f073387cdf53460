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
//    (tau = dt when that points before the step's start or the disks do not approach).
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
//    such an event weights F_t by w = (a + b) / dt, the time of the window (extended to
//    the event) in which the force acts: a = tau at a touch (else dt/2); b = sigma =
//    delta / v_n when the contact ends before the next step sticking, (theta_c + theta_b)/2
//    when the cone closes theta_c = F_n / (k_n v_n) after this step, having bound |F_t|
//    theta_b after it (the cone shrinks linearly to 0), and the contact sticks again after
//    (k_t |v_t| < mu k_n v_n), else dt/2. A sliding F_t = mu |F_n| follows F_n, which is not
//    weighted (e_n and t_c are the classic ones); the weighted force stays inside the cone.
//    Each rule removes an error of order dt; together the oblique cases of
//    tests/data/oblique_reference.csv are within 1 % at dt = t_c/50 at every phase.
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
  // would otherwise divide at every call): 1/k_n, 1/k_t and 1/(mu k_n), 0 where the
  // coefficient is 0. A model whose k_n, k_t or mu is changed after from() must be rebuilt.
  double inv_k_n = 0.0, inv_k_t = 0.0, inv_mu_k_n = 0.0;

  static LinearSpringDashpot from(const ContactParams& p) noexcept {
    LinearSpringDashpot m{
        p.k_n, p.k_t, p.gamma_n, p.gamma_t, p.mu, p.clamp_normal, p.onset == ContactOnset::kTouch};
    m.inv_k_n = p.k_n > 0.0 ? 1.0 / p.k_n : 0.0;
    m.inv_k_t = p.k_t > 0.0 ? 1.0 / p.k_t : 0.0;
    m.inv_mu_k_n = p.mu > 0.0 ? m.inv_k_n / p.mu : 0.0;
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
  // cost (the walls, a scalar loop).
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
    const bool starts = approach * dt > g.delta;  // the touch lies inside this step
    const bool ends = g.v_n * dt > g.delta;       // the separation, before the next step
    const double k_step = k_n * (g.v_n * dt);     // what F_n changes by in a step
    const bool closed = (f_raw <= 0.0) & (f_raw + k_step > 0.0);  // the cone closed in it
    const bool closes = (f_raw > 0.0) & (f_raw < k_step);         // before the next
    // 1/|v_n| (one division): delta/|v_n| is tau at a touch, sigma at the separation.
    const double inv_v = 1.0 / ((starts | ends | closed | closes) ? std::fabs(g.v_n) : 1.0);
    const double until = g.delta * inv_v;
    const double tau = starts ? until : dt;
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
    // The window of this step in which F_t acts.
    const double theta_c = f_raw * inv_v * inv_k_n;  // until the cone closes (when closes)
    const double bound_in = theta_c - std::fabs(f_t) * inv_v * inv_mu_k_n;
    const double theta_b = bound_in > 0.0 ? bound_in : 0.0;
    // w - 1 = (a - dt/2 + b - dt/2) / dt: exactly 1 in a step without an event.
    // A contact that slides follows mu |F_n|, whose separation the classic F_n has (no
    // weight at its end); one that slides on after the cone closes (the free force outruns the
    // reopening cone, k_t |v_t| > mu k_n v_n) follows mu |F_n| through the kink (no weight).
    const bool resticks = k_t * std::fabs(g.v_t) < mu * k_n * g.v_n;
    const double a = (fresh & starts) ? tau - 0.5 * dt : 0.0;
    const double b = (closes & resticks) ? 0.5 * (theta_c + theta_b - dt)
                                         : ((ends & !slide) ? until - 0.5 * dt : 0.0);
    const double f_w = std::fabs(f_t) * (1.0 + (a + b) * inv_dt);
    return {f_n, std::copysign(f_w < f_max ? f_w : f_max, f_t)};
  }
};

}  // namespace vibrodem
