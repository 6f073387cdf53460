// Derived quantities of a scene (t_c, e_n, dt, Gamma, K_m, ...) and the formulas the checks share.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "scene_internal.hpp"
#include "vibrodem/particles.hpp"

namespace vibrodem::scene_detail {

double disk_mass(const Scene& s, double diameter) {
  return vibrodem::disk_mass(s.particles.density, diameter);
}

std::pair<double, double> diameter_range(const Scene& s) { return diameter_bounds(s); }

double contact_time(const ContactParams& c, double m_eff) {
  const double w2 = c.k_n / m_eff - c.gamma_n * c.gamma_n / 4;
  return w2 > 0 ? kPi / std::sqrt(w2) : 0.0;
}

}  // namespace vibrodem::scene_detail

namespace vibrodem {

std::pair<double, double> diameter_bounds(const Scene& s) {
  const Scene::Particles& p = s.particles;
  const double d = p.diameter, w = p.polydispersity;
  if (p.init == InitKind::kList && !p.disks.empty()) {
    auto [lo, hi] = std::minmax_element(
        p.disks.begin(), p.disks.end(),
        [](const DiskSpec& a, const DiskSpec& b) { return a.diameter < b.diameter; });
    return {lo->diameter, hi->diameter};
  }
  if (p.init == InitKind::kRandom && p.size_distribution == SizeDistribution::kUniform)
    return {d * (1 - w), d * (1 + w)};
  if (p.init == InitKind::kRandom && p.size_distribution == SizeDistribution::kNormal)
    return {d * (1 - kNormalTruncation * w), d * (1 + kNormalTruncation * w)};
  return {d, d};
}

Derived derive(const Scene& s) {
  Derived out;
  const double d_min = scene_detail::diameter_range(s).first;
  out.particle_mass = scene_detail::disk_mass(s, s.particles.diameter);
  const double m = scene_detail::disk_mass(s, d_min);  // the lightest disk makes the shortest contact
  out.m_eff = m / 2;

  out.t_c = scene_detail::contact_time(s.contact, out.m_eff);
  out.t_c_wall = scene_detail::contact_time(s.wall, m);
  out.e_n = std::exp(-s.contact.gamma_n * out.t_c / 2);
  out.e_n_wall = std::exp(-s.wall.gamma_n * out.t_c_wall / 2);
  const double omega_max = std::sqrt(std::max(s.contact.k_n / out.m_eff, s.wall.k_n / m));
  out.dt_limit = 2 / omega_max;

  const double t_c_min = (out.t_c > 0 && out.t_c_wall > 0) ? std::min(out.t_c, out.t_c_wall)
                                                           : std::max(out.t_c, out.t_c_wall);
  out.dt = s.time.dt > 0 ? s.time.dt : t_c_min / s.time.steps_per_contact;

  out.period = s.drive.omega > 0 ? 2 * scene_detail::kPi / s.drive.omega : 0.0;
  out.steps_per_period = out.dt > 0 ? out.period / out.dt : 0.0;
  out.duration = s.time.duration > 0 ? s.time.duration : s.time.periods * out.period;
  out.total_steps = out.dt > 0 ? static_cast<std::int64_t>(std::llround(out.duration / out.dt)) : 0;

  // A scene built in code may give only gamma; one parsed from a file has both.
  out.amplitude = s.drive.amplitude;
  if (out.amplitude == 0 && s.drive.gamma > 0 && s.drive.omega > 0)
    out.amplitude = s.drive.gamma * s.gravity / (s.drive.omega * s.drive.omega);
  // Without gravity Gamma and K_m have no meaning; they are reported as 0.
  const double w2 = s.drive.omega * s.drive.omega;
  out.gamma = s.gravity > 0 ? out.amplitude * w2 / s.gravity : 0.0;
  out.k_m = s.gravity > 0 ? out.amplitude * out.amplitude * w2 / (s.particles.diameter * s.gravity) : 0.0;
  out.n_layers = s.particles.count / s.box.width;
  return out;
}

}  // namespace vibrodem
