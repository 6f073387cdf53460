// Oblique impacts run through the engine, for the cases of tools/oblique_reference.py (the data
// tests of tests/physics/test_oblique.cpp and the accuracy report of bench/accuracy.cpp).
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem::oblique {

// One case and its reference values (a row of tests/data/oblique_reference.csv).
struct Case {
  std::string name, kind;         // kind: "wall" (the floor) or "pair"
  double d1 = 1, d2 = 1;          // diameters (mass d^2 with the default density)
  double vx = 0, vz = 0, w1 = 0;  // disk 1's velocity and spin before the contact
  double b = 0;                   // pair: impact parameter b/d (disk 2 at rest)
  double e_t = 0, omega = 0, angle = 0, energy = 0, t_contact = 0;  // reference
};

inline std::vector<Case> read_cases(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<Case> cases;
  std::string line;
  bool header = true;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::stringstream row(line);
    std::vector<std::string> cell;
    std::string c;
    while (std::getline(row, c, ',')) cell.push_back(c);
    if (cell.size() < 13) throw std::runtime_error(path + ": short row: " + line);
    Case k;
    k.name = cell[0];
    k.kind = cell[1];
    double* v[] = {&k.d1,  &k.d2,    &k.vx,    &k.vz,     &k.w1,       &k.b,
                   &k.e_t, &k.omega, &k.angle, &k.energy, &k.t_contact};
    for (int j = 0; j < 11; ++j) *v[j] = std::stod(cell[static_cast<std::size_t>(j) + 2]);
    cases.push_back(k);
  }
  return cases;
}

// A case seen in a mirror (a wall case mirrored in x, a pair case in z): the spins and the
// tangential velocities change sign, e_t and the energy do not.
inline Case mirrored(Case c) {
  if (c.kind == "wall")
    c.vx = -c.vx;
  else {
    c.vz = -c.vz;
    c.b = -c.b;
  }
  c.w1 = -c.w1;
  c.name += "_mirror";
  return c;
}

inline double contact_time(const ContactParams& p, double m_eff) {
  return 3.14159265358979323846 / std::sqrt(p.k_n / m_eff - p.gamma_n * p.gamma_n / 4);
}

struct Result {
  double e_t = 0, omega = 0, angle = 0, energy = 0;
  double vx1 = 0, vz1 = 0, w1 = 0, vx2 = 0, vz2 = 0, w2 = 0;  // after the contact
  double dt = 0, wall_seconds = 0;
  std::int64_t steps = 0;
  bool ended = false;
};

// Runs case c through the engine at dt = t_c / k (t_c of this contact) with the given onset,
// the touch placed (2 + phase) dt after the start, in a static box without gravity.
inline Result run(const Case& c, double k, ContactOnset onset, double phase,
                  IntegratorKind integrator = IntegratorKind::kVelocityVerlet) {
  Scene s;
  s.gravity = 0;
  s.contact.onset = s.wall.onset = onset;
  s.particles.init = InitKind::kList;
  s.time.integrator = integrator;
  s.time.duration = 1;
  const bool wall = c.kind == "wall";
  const double m1 = c.d1 * c.d1, m2 = c.d2 * c.d2;  // density 4/pi
  const double m_eff = wall ? m1 : m1 * m2 / (m1 + m2);
  const double dt = contact_time(wall ? s.wall : s.contact, m_eff) / k;
  s.time.dt = dt;
  const double lead = (2.0 + phase) * dt;  // free flight to the touch
  const double r1 = 0.5 * c.d1, r2 = 0.5 * c.d2;
  std::vector<DiskSpec> disks(wall ? 1 : 2);
  disks[0].diameter = c.d1;
  disks[0].vx = c.vx;
  disks[0].vz = c.vz;
  disks[0].omega = c.w1;
  double nx = 0, nz = 1;  // the normal at the touch
  if (wall) {
    disks[0].x = -c.vx * lead;
    disks[0].z = -0.5 * s.box.height + r1 - c.vz * lead;
  } else {
    const double d = r1 + r2, bz = c.b * d, ax = -std::sqrt(d * d - bz * bz);
    nx = ax / d;
    nz = bz / d;
    disks[0].x = ax - c.vx * lead;
    disks[0].z = bz - c.vz * lead;
    disks[1].diameter = c.d2;
  }
  s.particles.count = static_cast<int>(disks.size());
  Simulation sim(s, disks, 1);
  const auto& p = sim.particles();
  const auto slot = [&](int id) { return static_cast<std::size_t>(p.id[0] == id ? 0 : 1); };
  const auto overlap = [&] {
    if (wall) return r1 - (p.z[0] - sim.box().z_bottom);
    return r1 + r2 - std::hypot(p.x[0] - p.x[1], p.z[0] - p.z[1]);
  };
  Result out;
  out.dt = dt;
  const auto t0 = std::chrono::steady_clock::now();
  bool in = false;
  const auto max_steps = static_cast<std::int64_t>(20 * k) + 100;
  for (std::int64_t step = 0; step < max_steps; ++step) {
    sim.step();
    const double d = overlap();
    if (d > 0) {
      in = true;
    } else if (in) {
      sim.step();  // the forces after the exit are zero: the velocities are final
      out.ended = true;
      break;
    }
  }
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.steps = sim.step_count();
  const std::size_t a = slot(0);
  out.vx1 = p.vx[a];
  out.vz1 = p.vz[a];
  out.w1 = p.omega[a];
  if (!wall) {
    const std::size_t b = 1 - a;
    out.vx2 = p.vx[b];
    out.vz2 = p.vz[b];
    out.w2 = p.omega[b];
  }
  // The observables as tools/oblique_reference.py defines them.
  const double tx = -nz, tz = nx;
  const double i1 = m1 * c.d1 * c.d1 / 8, i2 = m2 * c.d2 * c.d2 / 8;
  const double u0 = c.vx * tx + c.vz * tz - r1 * c.w1;
  const double dvx = out.vx1 - out.vx2, dvz = out.vz1 - out.vz2;
  const double u1 = dvx * tx + dvz * tz - (r1 * out.w1 + (wall ? 0.0 : r2 * out.w2));
  out.e_t = -u1 / u0;
  out.omega = out.w1;
  const double e0 = 0.5 * m1 * (c.vx * c.vx + c.vz * c.vz) + 0.5 * i1 * c.w1 * c.w1;
  double e1 = 0.5 * m1 * (out.vx1 * out.vx1 + out.vz1 * out.vz1) + 0.5 * i1 * out.w1 * out.w1;
  if (wall) {
    out.angle = std::atan2(out.vx1, out.vz1) * 180 / 3.14159265358979323846;
  } else {
    e1 += 0.5 * m2 * (out.vx2 * out.vx2 + out.vz2 * out.vz2) + 0.5 * i2 * out.w2 * out.w2;
    out.angle = std::atan2(dvx * tx + dvz * tz, dvx * nx + dvz * nz) * 180 / 3.14159265358979323846;
  }
  out.energy = e1 / e0;
  return out;
}

}  // namespace vibrodem::oblique
