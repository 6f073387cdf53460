// LAMMPS input deck and data file equivalent to a vibrodem scene (docs/lammps.md).
#include "vibrodem/io/lammps_deck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vibrodem {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The shortest of %.15g, %.16g, %.17g that reads back as the same double.
std::string num(double v) {
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// "hooke/history kn kt gamma_n gamma_t mu dampflag [limit_damping]", or the spring-less "hooke"
// when k_t = 0 (LAMMPS's history styles divide by k_t when they rescale the shear).
std::string gran_args(const ContactParams& c) {
  std::string s = c.k_t > 0 ? "hooke/history" : "hooke";
  s += " " + num(c.k_n) + " " + (c.k_t > 0 ? num(c.k_t) : "NULL") + " " + num(c.gamma_n) + " " +
       num(c.gamma_t) + " " + num(c.mu) + " " + (c.gamma_t > 0 ? "1" : "0");
  if (c.clamp_normal) s += " limit_damping";
  return s;
}

// The phase in (-pi, pi].
double wrapped(double phase) {
  double p = std::fmod(phase, 2 * kPi);
  if (p <= -kPi) p += 2 * kPi;
  if (p > kPi) p -= 2 * kPi;
  return p;
}

}  // namespace

LammpsDeck lammps_deck(const Scene& s, const std::vector<DiskSpec>& disks, const LammpsDeckOptions& options) {
  const Derived d = derive(s);
  const double a = d.amplitude, w = s.drive.omega;
  const bool driven = a > 0 && w > 0;
  if (driven && std::fabs(wrapped(s.drive.phase) + kPi / 2) > 1e-9)
    throw ExportError(s.source + ": drive.phase = " + num(s.drive.phase) +
                      ": LAMMPS's wiggle starts its wall at the lowest point (lo + A (1 - cos omega t)); "
                      "export needs drive.phase = -pi/2 (--set drive.phase=-1.5707963267948966)");
  if (driven && s.drive.ramp_periods > 0)
    throw ExportError(s.source + ": drive.ramp_periods = " + num(s.drive.ramp_periods) +
                      ": LAMMPS's wiggle has a constant amplitude; export needs drive.ramp_periods = 0");
  if (s.gravity < 0) throw ExportError(s.source + ": gravity < 0 is not exported");

  LammpsDeck deck;
  deck.steps = d.total_steps;
  const double period = d.period;
  deck.dump_every = options.dump_every > 0
                        ? options.dump_every
                        : std::max<std::int64_t>(1, std::llround(d.steps_per_period / s.measure.phases_per_period));

  double d_max = s.particles.diameter;
  for (const auto& k : disks) d_max = std::max(d_max, k.diameter);
  const double W = s.box.width, H = s.box.height;
  const double lo = driven ? -0.5 * H - a : -0.5 * H;  // wiggle: lo + A (1 - cos) = -H/2 - A cos

  // What LAMMPS does differently, or where the match needs a word.
  auto& u = deck.unmatched;
  u.push_back("Tangential springs: LAMMPS keeps a 3D shear displacement per contact and removes its "
              "normal component each step (its length shrinks by the cosine of the contact's rotation "
              "in that step); vibrodem keeps one signed number that turns with the contact (docs/model.md). "
              "A second-order difference per step.");
  if (s.wall.k_t > 0)
    u.push_back("Wall springs: fix wall/gran hooke/history of LAMMPS 29 Sep 2021 (Debian 12) applies the "
                "stated wall spring; LAMMPS 19 Nov 2024 was found (issue 17) to act as if k_t were 0 at "
                "walls. Check yours with the one-disk case: tools/lammps_compare.sh wall.");
  else
    u.push_back("wall.k_t = 0: the walls use fix wall/gran hooke (viscous tangential force capped by "
                "Coulomb, no spring), which is the stated law with k_t = 0.");
  if (s.contact.k_t == 0)
    u.push_back("contact.k_t = 0: pair gran/hooke (no shear history), the stated law with k_t = 0.");
  if (s.contact.clamp_normal || s.wall.clamp_normal)
    u.push_back("clamp_normal = true: mapped to limit_damping, which LAMMPS applies to the damping "
                "only (F_n = k_n delta - gamma_n m_eff v_n set to 0 when negative): the same law.");
  if (s.time.integrator != IntegratorKind::kVelocityVerlet)
    u.push_back("time.integrator: LAMMPS integrates with velocity Verlet (fix nve/sphere), not the "
                "scene's integrator.");
  u.push_back("The lid: a plane at the bottom + height in the bottom's own fix (moving with it) when "
              "drive.move_side_walls = true, otherwise static at +height/2, as in vibrodem; a disk "
              "cannot touch bottom and lid at once, so the shared shear history of that fix is exact.");
  if (s.drive.move_side_walls && driven)
    u.push_back("Moving side walls: xplane walls with wiggle y move only by their velocity (an "
                "infinite plane moving along itself), which is all vibrodem's moving side walls do.");
  u.push_back("Not in LAMMPS: vibrodem's safety checks (safety.max_overlap, energy guard), observers, "
              "tracers and checkpoints; the dump holds positions, velocities and spins at "
              "every dump step for tools/lammps_compare.py.");

  std::ostringstream in;
  in << "# LAMMPS input deck exported by vibrodem " << VIBRODEM_VERSION << " from " << s.source << "\n"
     << "# (vibrodem export SCENE.toml --format lammps-input -o DIR; docs/lammps.md).\n"
     << "# vibrodem's (x, z, omega) are LAMMPS's (x, y, omegaz); reduced units (m = sigma = g = 1).\n"
     << "# Needs the GRANULAR package (pair gran/hooke/history, fix wall/gran, nve/sphere disc).\n#\n"
     << "# What LAMMPS cannot match, or matches only with a word:\n";
  for (const auto& line : u) {
    // Wrap at ~90 columns.
    std::istringstream words(line);
    std::string word, cur = "#  -";
    while (words >> word) {
      if (cur.size() + 1 + word.size() > 92) {
        in << cur << "\n";
        cur = "#   ";
      }
      cur += " " + word;
    }
    in << cur << "\n";
  }
  in << "#\n"
     << "# Override with -var: steps (run length), dump_every, dump_file.\n"
     << "variable steps index " << deck.steps << "\n"
     << "variable dump_every index " << deck.dump_every << "\n"
     << "variable dump_file index " << options.dump_file << "\n\n"
     << "units lj\ndimension 2\natom_style sphere\natom_modify map array\n"
     << "boundary f f p\ncomm_modify vel yes\n"
     << "read_data " << options.data_file << "\n\n"
     << "# Disk-disk: F_n = k_n delta - gamma_n m_eff v_n, F_t = -k_t xi - gamma_t m_eff v_t, |F_t| <= mu |F_n|.\n"
     << "pair_style gran/" << gran_args(s.contact) << "\n"
     << "pair_coeff * *\n"
     << "neighbor " << num(s.neighbor.skin) << " bin\n"
     << "neigh_modify delay 0 every 1 check yes\n"
     << "timestep " << num(d.dt) << "\n\n"
     << "# I = m r^2 / 2 (vibrodem: m sigma^2 / 8).\n"
     << "fix integrate all nve/sphere disc\n";
  if (s.gravity > 0) in << "fix gravity all gravity " << num(s.gravity) << " vector 0 -1 0\n";
  const std::string wall = gran_args(s.wall);
  const std::string wiggle = driven ? " wiggle y " + num(a) + " " + num(period) : "";
  in << "# Bottom z_b = " << num(-0.5 * H) << (driven ? " + A sin(omega t - pi/2) = lo + A (1 - cos omega t)" : "")
     << ", A = " << num(a) << ", omega = " << num(w) << ".\n";
  if (s.drive.move_side_walls && driven) {
    in << "fix bottom_lid all wall/gran " << wall << " yplane " << num(lo) << " " << num(lo + H) << wiggle << "\n"
       << "fix sides all wall/gran " << wall << " xplane " << num(-0.5 * W) << " " << num(0.5 * W) << wiggle << "\n";
  } else {
    in << "fix bottom all wall/gran " << wall << " yplane " << num(lo) << " NULL" << wiggle << "\n"
       << "fix lid all wall/gran " << wall << " yplane NULL " << num(0.5 * H) << "\n"
       << "fix sides all wall/gran " << wall << " xplane " << num(-0.5 * W) << " " << num(0.5 * W) << "\n";
  }
  in << "fix planar all enforce2d\n\n"
     << "compute spin all property/atom omegaz\n"
     << "dump frames all custom ${dump_every} ${dump_file} id radius mass x y vx vy c_spin\n"
     << "dump_modify frames sort id format float %.17g\n"
     << "thermo_style custom step time atoms ke\n"
     << "thermo " << std::max<std::int64_t>(1, deck.steps / 10) << "\n"
     << "run ${steps}\n";
  deck.input = in.str();

  std::ostringstream data;
  data << "vibrodem initial state of " << s.source << " (atom_style sphere: id type diameter density x y z)\n\n"
       << disks.size() << " atoms\n1 atom types\n\n"
       << num(-0.5 * W - d_max) << " " << num(0.5 * W + d_max) << " xlo xhi\n"
       << num(std::min(lo, -0.5 * H - a) - d_max) << " " << num(0.5 * H + a + d_max) << " ylo yhi\n"
       << "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n";
  const double density_to_mass = s.particles.density * kPi / 4;  // vibrodem: m = density pi d^2 / 4
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const DiskSpec& k = disks[i];
    const double r = 0.5 * k.diameter;
    const double mass = density_to_mass * k.diameter * k.diameter;
    data << i + 1 << " 1 " << num(k.diameter) << " " << num(mass / (4.0 / 3.0 * kPi * r * r * r)) << " "
         << num(k.x) << " " << num(k.z) << " 0\n";
  }
  data << "\nVelocities\n\n";
  for (std::size_t i = 0; i < disks.size(); ++i) {
    const DiskSpec& k = disks[i];
    data << i + 1 << " " << num(k.vx) << " " << num(k.vz) << " 0 0 0 " << num(k.omega) << "\n";
  }
  deck.data = data.str();
  return deck;
}

LammpsDeck write_lammps_deck(const Scene& scene, const std::vector<DiskSpec>& disks, const std::string& dir,
                             const LammpsDeckOptions& options) {
  LammpsDeck deck = lammps_deck(scene, disks, options);
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const auto write = [](const fs::path& path, const std::string& text) {
    std::ofstream out(path);
    out << text;
    if (!out) throw std::runtime_error(path.string() + ": cannot write");
  };
  write(fs::path(dir) / "in.vibrodem", deck.input);
  write(fs::path(dir) / options.data_file, deck.data);
  return deck;
}

}  // namespace vibrodem
