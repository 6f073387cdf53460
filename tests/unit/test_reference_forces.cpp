// The fast two-pass force loop against a plain serial O(N^2) reference loop over the same law.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "vibrodem/contact_model.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"
#include "vibrodem/walls.hpp"

namespace vibrodem {
namespace {

struct Forces {
  std::vector<double> fx, fz, torque;
};

// Every pair i < j and every wall, straight from docs/model.md, with fresh springs
// (xi = 0 before the step, so xi = v_t dt after it) and no lists, cells or threads.
Forces reference_forces(const Scene& s, const std::vector<DiskSpec>& d, double dt, double time) {
  const LinearSpringDashpot pm = LinearSpringDashpot::from(s.contact);
  const LinearSpringDashpot wm = LinearSpringDashpot::from(s.wall);
  Drive drive;
  drive.width = s.box.width;
  drive.height = s.box.height;
  drive.amplitude = derive(s).amplitude;
  drive.omega = s.drive.omega;
  drive.phase = s.drive.phase;
  drive.move_side_walls = s.drive.move_side_walls;
  const BoxState b = drive.at(time);
  const std::size_t n = d.size();
  std::vector<double> m(n), r(n);
  for (std::size_t i = 0; i < n; ++i) {
    m[i] = s.particles.density * M_PI * d[i].diameter * d[i].diameter / 4.0;
    r[i] = 0.5 * d[i].diameter;
  }
  Forces f{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) {
    f.fz[i] -= s.gravity * m[i];
    for (std::size_t j = i + 1; j < n; ++j) {
      const double rx = d[i].x - d[j].x, rz = d[i].z - d[j].z, dist = std::hypot(rx, rz);
      if (dist >= r[i] + r[j]) continue;
      ContactGeometry g;
      g.nx = rx / dist;
      g.nz = rz / dist;
      g.delta = r[i] + r[j] - dist;
      const double dvx = d[i].vx - d[j].vx, dvz = d[i].vz - d[j].vz;
      g.v_n = dvx * g.nx + dvz * g.nz;
      g.v_t = -dvx * g.nz + dvz * g.nx - (r[i] * d[i].omega + r[j] * d[j].omega);
      g.m_eff = m[i] * m[j] / (m[i] + m[j]);
      double xi = 0.0;
      const ContactForce c = pm.evaluate(g, xi, dt);
      const double px = c.f_n * g.nx - c.f_t * g.nz, pz = c.f_n * g.nz + c.f_t * g.nx;
      f.fx[i] += px;
      f.fz[i] += pz;
      f.fx[j] -= px;
      f.fz[j] -= pz;
      f.torque[i] -= r[i] * c.f_t;
      f.torque[j] -= r[j] * c.f_t;
    }
    const struct {
      double delta, nx, nz, vz_wall;
    } walls[4] = {{r[i] - (d[i].x - b.x_left), 1, 0, b.vz_sides},
                  {r[i] - (b.x_right - d[i].x), -1, 0, b.vz_sides},
                  {r[i] - (d[i].z - b.z_bottom), 0, 1, b.vz_bottom},
                  {r[i] - (b.z_lid - d[i].z), 0, -1, b.vz_lid}};
    for (const auto& w : walls) {
      if (w.delta <= 0) continue;
      ContactGeometry g;
      g.nx = w.nx;
      g.nz = w.nz;
      g.delta = w.delta;
      const double dvz = d[i].vz - w.vz_wall;
      g.v_n = d[i].vx * w.nx + dvz * w.nz;
      g.v_t = -d[i].vx * w.nz + dvz * w.nx - r[i] * d[i].omega;
      g.m_eff = m[i];
      double xi = 0.0;
      const ContactForce c = wm.evaluate(g, xi, dt);
      f.fx[i] += c.f_n * w.nx - c.f_t * w.nz;
      f.fz[i] += c.f_n * w.nz + c.f_t * w.nx;
      f.torque[i] -= r[i] * c.f_t;
    }
  }
  return f;
}

// A jostled, overlapping, polydisperse bed against the walls of a driven box: 456 disks,
// two force bands, so pairs across the band edge are compared too.
std::vector<DiskSpec> jostled_bed(const Scene& s, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<DiskSpec> disks;
  const double w = s.box.width, z0 = -0.5 * s.box.height;
  for (int row = 0; row < 24; ++row)
    for (int c = 0; c < 19; ++c) {
      DiskSpec d;
      d.diameter = 1.0 + 0.1 * u(rng);
      d.x = -0.5 * w + 0.5 + c * 1.04 + 0.03 * u(rng) + (row % 2) * 0.45;
      d.z = z0 + 0.47 + row * 0.9 + 0.03 * u(rng);
      d.vx = 0.5 * u(rng);
      d.vz = 0.5 * u(rng);
      d.omega = 2.0 * u(rng);
      disks.push_back(d);
    }
  return disks;
}

void expect_matches_reference(Scene s, int threads) {
  s.particles.init = InitKind::kList;
  s.drive.amplitude = 0.3;
  s.drive.gamma = 0.0;
  s.drive.phase = 0.7;  // the box moves at t = 0: wall velocities enter
  s.safety.max_overlap = 0.5;
  const auto disks = jostled_bed(s, 7);
  s.particles.count = static_cast<int>(disks.size());
  Simulation sim(s, disks, threads);
  ASSERT_GE(sim.bands(), 2);
  // The constructor evaluated the forces of the initial state with fresh springs.
  const Forces ref = reference_forces(s, disks, sim.dt(), 0.0);
  const Particles& p = sim.particles();
  std::size_t contacts = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto i = static_cast<std::size_t>(p.id[k]);
    const double scale = 1.0 + std::fabs(ref.fx[i]) + std::fabs(ref.fz[i]);
    // Sums in another order: agreement to rounding (1e-9 relative; forces reach ~1e5).
    EXPECT_NEAR(p.fx[k], ref.fx[i], 1e-9 * scale) << "disk " << i;
    EXPECT_NEAR(p.fz[k], ref.fz[i], 1e-9 * scale) << "disk " << i;
    EXPECT_NEAR(p.torque[k], ref.torque[i], 1e-9 * scale) << "disk " << i;
    if (std::fabs(ref.fx[i]) > 1.0) ++contacts;
  }
  EXPECT_GT(contacts, disks.size() / 2) << "too few loaded disks for the comparison to mean much";
}

TEST(ReferenceForces, FastLoopMatchesSerialReferenceOneThread) {
  expect_matches_reference(Scene{}, 1);
}

TEST(ReferenceForces, FastLoopMatchesSerialReferenceTwoThreads) {
  expect_matches_reference(Scene{}, 2);
}

TEST(ReferenceForces, FrictionlessMatches) {
  Scene s;
  s.contact.mu = 0.0;
  s.wall.mu = 0.0;
  expect_matches_reference(s, 1);
}

}  // namespace
}  // namespace vibrodem
