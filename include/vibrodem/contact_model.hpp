// LinearSpringDashpot: the contact law of SPEC.md as one inline evaluator (no storage, no threads).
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
// (SPEC.md: tau_i = -(sigma_i/2) n x F_t, and n x t = 1).
struct ContactForce {
  double f_n, f_t;
};

// F_n = k_n delta - gamma_n m_eff v_n (damping included; optionally clamped at 0),
// xi += v_t dt,  F_t = -k_t xi - gamma_t m_eff v_t,  capped at |F_t| <= mu |F_n|;
// when capped, xi is reset to the spring length that gives the capped force
// (Cundall & Strack 1979), so the disks slide with F_t = mu |F_n|.
struct LinearSpringDashpot {
  double k_n, k_t, gamma_n, gamma_t, mu;
  bool clamp_normal = false;

  static LinearSpringDashpot from(const ContactParams& p) noexcept {
    return {p.k_n, p.k_t, p.gamma_n, p.gamma_t, p.mu, p.clamp_normal};
  }

  double normal(const ContactGeometry& g) const noexcept {
    const double f_n = k_n * g.delta - gamma_n * g.m_eff * g.v_n;
    return (clamp_normal && f_n < 0.0) ? 0.0 : f_n;
  }

  // Updates the tangential spring xi of this contact and returns the force. Written
  // with selects rather than branches: whether a contact slides is not predictable,
  // and a mispredicted branch here costs more than the arithmetic (docs/profiling.md).
  ContactForce evaluate(const ContactGeometry& g, double& xi, double dt) const noexcept {
    const double f_n = normal(g);
    const double s = xi + g.v_t * dt;
    const double damping = gamma_t * g.m_eff * g.v_t;
    const double f_free = -k_t * s - damping;
    const double f_max = mu * std::fabs(f_n);
    const bool slide = std::fabs(f_free) > f_max;
    const double f_cap = std::copysign(f_max, f_free);
    // 1/k_t is loop-invariant where this is inlined: no division per contact.
    const double inv_k_t = k_t > 0.0 ? 1.0 / k_t : 0.0;
    const double s_cap = -(f_cap + damping) * inv_k_t;
    xi = slide ? s_cap : s;
    return {f_n, slide ? f_cap : f_free};
  }
};

}  // namespace vibrodem
