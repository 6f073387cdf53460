// Shared helpers of the test suites: scenes for closed-form cases, the closed forms, bit comparison.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"
#include "vibrodem/snapshot.hpp"

namespace vibrodem::test {

constexpr double kPi = 3.14159265358979323846;

// Mass of a disk of diameter d with the default density (m = 1 for d = 1).
inline double disk_mass(const Scene& s, double diameter) {
  return s.particles.density * kPi * diameter * diameter / 4.0;
}

// Linear spring-dashpot closed forms (docs/model.md, "Closed forms of the contact law"):
//   t_c = pi / sqrt(k_n / m_eff - gamma_n^2 / 4),   e_n = exp(-gamma_n t_c / 2).
inline double contact_time(double k_n, double gamma_n, double m_eff) {
  return kPi / std::sqrt(k_n / m_eff - gamma_n * gamma_n / 4.0);
}
inline double restitution(double k_n, double gamma_n, double m_eff) {
  return std::exp(-gamma_n * contact_time(k_n, gamma_n, m_eff) / 2.0);
}

// Normal force of the closed-form damped oscillator over one contact, for a
// contact that starts at t = 0 with approach speed v0:
//   delta(t) = (v0 / w) e^{-b t} sin(w t),  b = gamma_n / 2,  w = sqrt(k_n/m - b^2),
//   F_n(t) = k_n delta + gamma_n m d(delta)/dt  (damping included, as the model writes it).
inline double closed_form_normal_force(double k_n, double gamma_n, double m, double v0, double t) {
  const double b = gamma_n / 2.0, w = std::sqrt(k_n / m - b * b);
  const double e = std::exp(-b * t), s = std::sin(w * t), c = std::cos(w * t);
  const double delta = v0 / w * e * s;
  const double ddelta = v0 / w * e * (w * c - b * s);
  return k_n * delta + gamma_n * m * ddelta;
}

// Integral of |F_n| over the closed-form contact (composite Simpson, 20000 intervals).
// It exceeds the normal impulse m v0 (1 + e_n) by the attractive tail of the damped force.
inline double closed_form_abs_normal_impulse(double k_n, double gamma_n, double m, double v0) {
  const double t_c = contact_time(k_n, gamma_n, m);
  const int n = 20000;
  const double h = t_c / n;
  double sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double f = std::fabs(closed_form_normal_force(k_n, gamma_n, m, v0, k * h));
    sum += f * ((k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0));
  }
  return sum * h / 3.0;
}

// A static 20 x 100 box without gravity and the given disks (particles.init = list).
inline Scene list_scene(const std::vector<DiskSpec>& disks, double gravity = 0.0) {
  Scene s;
  s.gravity = gravity;
  s.drive.amplitude = 0.0;
  s.drive.gamma = 0.0;
  s.particles.init = InitKind::kList;
  s.particles.disks = disks;
  s.particles.count = static_cast<int>(disks.size());
  s.time.duration = 1.0;
  return s;
}

inline DiskSpec disk(double x, double z, double vx = 0, double vz = 0, double omega = 0,
                     double diameter = 1.0) {
  DiskSpec d;
  d.x = x;
  d.z = z;
  d.vx = vx;
  d.vz = vz;
  d.omega = omega;
  d.diameter = diameter;
  return d;
}

// Storage slot of an original id.
inline std::size_t slot_of(const Simulation& sim, std::int32_t id) {
  const auto& ids = sim.particles().id;
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (ids[k] == id) return k;
  ADD_FAILURE() << "no disk with id " << id;
  return 0;
}

// Overlap of two disks (by original id): (R_a + R_b) - |r_a - r_b|.
inline double pair_overlap(const Snapshot& s, std::size_t a, std::size_t b) {
  const double rx = s.x[a] - s.x[b], rz = s.z[a] - s.z[b];
  return s.radius[a] + s.radius[b] - std::sqrt(rx * rx + rz * rz);
}

// Bitwise equality of two columns (memcmp), with the first difference named.
inline ::testing::AssertionResult bits_equal(const std::vector<double>& a, const std::vector<double>& b,
                                             const char* what) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << what << ": sizes " << a.size() << " vs " << b.size();
  if (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0)
    return ::testing::AssertionSuccess();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) {
      std::ostringstream m;
      m.precision(17);
      m << what << "[" << i << "]: " << a[i] << " vs " << b[i] << " (diff " << a[i] - b[i] << ")";
      return ::testing::AssertionFailure() << m.str();
    }
  return ::testing::AssertionFailure() << what << ": memcmp differs but no element does";
}

// x, z, vx, vz and omega of two snapshots identical bit for bit.
inline ::testing::AssertionResult snapshots_bitwise_equal(const Snapshot& a, const Snapshot& b) {
  for (auto [ca, cb, name] : {std::make_tuple(&a.x, &b.x, "x"), std::make_tuple(&a.z, &b.z, "z"),
                              std::make_tuple(&a.vx, &b.vx, "vx"), std::make_tuple(&a.vz, &b.vz, "vz"),
                              std::make_tuple(&a.omega, &b.omega, "omega")}) {
    auto r = bits_equal(*ca, *cb, name);
    if (!r) return r;
  }
  return ::testing::AssertionSuccess();
}

// Largest |a - b| / max(1, |a|) over x, z, vx, vz, omega.
inline double max_relative_difference(const Snapshot& a, const Snapshot& b) {
  double worst = 0.0;
  for (auto [ca, cb] : {std::make_pair(&a.x, &b.x), std::make_pair(&a.z, &b.z), std::make_pair(&a.vx, &b.vx),
                        std::make_pair(&a.vz, &b.vz), std::make_pair(&a.omega, &b.omega)}) {
    for (std::size_t i = 0; i < ca->size(); ++i) {
      const double d = std::fabs((*ca)[i] - (*cb)[i]) / std::max(1.0, std::fabs((*ca)[i]));
      worst = std::max(worst, d);
    }
  }
  return worst;
}

}  // namespace vibrodem::test
