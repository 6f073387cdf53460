// Initial states: hexagonal crystals A and B, a random pour settled under gravity, explicit lists.
#include "vibrodem/initial_state.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "vibrodem/simulation.hpp"

namespace vibrodem {

namespace {

// Bottom of the box at t = 0 (the drive's start phase may lift it).
double bottom_at_start(const Scene& s) {
  const Derived d = derive(s);
  const double a = s.drive.ramp_periods > 0 ? 0.0 : d.amplitude;
  return -0.5 * s.box.height + a * std::sin(s.drive.phase);
}

// Uniform in [0, 1) from the top 53 bits: the same numbers on every platform.
// Below this largest speed the pour counts as landed and is quenched to rest.
constexpr double kQuenchBelow = 0.05;
// The quench halves only disks whose net force is below this fraction of their weight.
constexpr double kQuenchForce = 0.05;

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// A standard normal number by Box-Muller (one per pair of uniforms; 1 - u keeps the
// logarithm's argument in (0, 1]). No std::normal_distribution: its algorithm is the
// library's choice, so its numbers differ between platforms.
double standard_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

// The diameters of a random pour in id order, drawn first from the pour's generator: none
// for "mono" (so a monodisperse pour is the one of earlier versions), d (1 + w (2u - 1)) for
// "uniform", d (1 + w z) for "normal" with z standard normal, drawn again while |z| > 3.
std::vector<double> pour_diameters(const Scene& s, std::mt19937_64& rng) {
  const double d = s.particles.diameter, w = s.particles.polydispersity;
  std::vector<double> out(static_cast<std::size_t>(s.particles.count), d);
  if (s.particles.size_distribution == SizeDistribution::kUniform) {
    for (double& di : out) di = d * (1.0 + w * (2.0 * uniform01(rng) - 1.0));
  } else if (s.particles.size_distribution == SizeDistribution::kNormal) {
    for (double& di : out) {
      double z = standard_normal(rng);
      while (std::fabs(z) > kNormalTruncation) z = standard_normal(rng);
      di = d * (1.0 + w * z);
    }
  }
  return out;
}

// Keeps the first n disks in row-major order (lowest rows first, then by x), with a
// partial last row centred horizontally.
std::vector<DiskSpec> fill_rows(std::vector<std::vector<DiskSpec>> rows, std::size_t n) {
  std::vector<DiskSpec> out;
  for (auto& row : rows) {
    if (out.size() >= n) break;
    const std::size_t take = std::min(n - out.size(), row.size());
    const std::size_t skip = (row.size() - take) / 2;
    out.insert(out.end(), row.begin() + static_cast<std::ptrdiff_t>(skip),
               row.begin() + static_cast<std::ptrdiff_t>(skip + take));
  }
  return out;
}

}  // namespace

std::vector<DiskSpec> crystal_a(const Scene& s) {
  const double d = s.particles.diameter, r = 0.5 * d, w = s.box.width;
  const double z0 = bottom_at_start(s) + r, row_gap = d * std::sqrt(3.0) / 2.0;
  const double room = w - 2.0 * s.particles.wall_gap;
  const auto full = static_cast<int>(std::floor(room / d + 1e-9));
  const auto offset = static_cast<int>(std::floor(room / d - 0.5 + 1e-9));
  const auto count = static_cast<std::size_t>(s.particles.count);
  std::vector<std::vector<DiskSpec>> rows;
  std::size_t placed = 0;
  for (int k = 0; placed < count; ++k) {
    const bool odd = k % 2 == 1;
    const int m = odd ? offset : full;
    if (m <= 0) break;
    std::vector<DiskSpec> row;
    // The lattice (even rows of `full`, odd ones of `offset` shifted by a radius) is centred:
    // it touches both walls when Lx/d is whole and wall_gap = 0.
    const double extent = std::max(d * full, d * offset + r);
    const double x0 = -0.5 * w + r + 0.5 * (w - extent) + (odd ? r : 0.0);
    for (int c = 0; c < m; ++c) {
      DiskSpec disk;
      disk.x = x0 + c * d;
      disk.z = z0 + k * row_gap;
      disk.diameter = d;
      row.push_back(disk);
    }
    placed += row.size();
    rows.push_back(std::move(row));
  }
  return fill_rows(std::move(rows), count);
}

std::vector<DiskSpec> crystal_b(const Scene& s) {
  const double d = s.particles.diameter, r = 0.5 * d, w = s.box.width;
  const double col_gap = d * std::sqrt(3.0) / 2.0;
  const double room = w - 2.0 * s.particles.wall_gap;
  const int cols = 1 + static_cast<int>(std::floor((room - d) / col_gap + 1e-9));
  const double gap = w - d - (cols - 1) * col_gap;  // split equally between the two walls
  const double z0 = bottom_at_start(s) + r;
  const auto count = static_cast<std::size_t>(s.particles.count);
  // Level k holds one disk per column: even columns at z0 + k d, odd ones half a diameter up.
  std::vector<std::vector<DiskSpec>> rows;
  std::size_t placed = 0;
  for (int k = 0; placed < count; ++k) {
    for (int parity = 0; parity < 2 && placed < count; ++parity) {
      std::vector<DiskSpec> row;
      for (int c = parity; c < cols; c += 2) {
        DiskSpec disk;
        disk.x = -0.5 * w + r + 0.5 * gap + c * col_gap;
        disk.z = z0 + k * d + parity * r;
        disk.diameter = d;
        row.push_back(disk);
      }
      placed += row.size();
      rows.push_back(std::move(row));
    }
  }
  return fill_rows(std::move(rows), count);
}

std::pair<double, double> crystal_side_gaps(const Scene& s) {
  const std::vector<DiskSpec> disks = s.particles.init == InitKind::kCrystalB ? crystal_b(s) : crystal_a(s);
  double left = s.box.width, right = s.box.width;
  for (const auto& d : disks) {
    left = std::min(left, std::max(0.0, d.x - 0.5 * d.diameter + 0.5 * s.box.width));
    right = std::min(right, std::max(0.0, 0.5 * s.box.width - d.x - 0.5 * d.diameter));
  }
  return {left, right};
}

std::vector<DiskSpec> random_pour(const Scene& s, double& pour_height) {
  const double w = s.box.width;
  const auto n = static_cast<std::size_t>(s.particles.count);
  std::mt19937_64 rng(s.particles.seed);
  const std::vector<double> diameters = pour_diameters(s, rng);
  double d = s.particles.diameter, area = n * M_PI * d * d / 4.0;
  if (s.particles.size_distribution != SizeDistribution::kMono) {
    d = *std::max_element(diameters.begin(), diameters.end());
    area = 0.0;
    for (double di : diameters) area += M_PI * di * di / 4.0;
  }
  // Random sequential placement jams near 55% in 2D: pour at 35% into a region as
  // tall as that needs, which may be taller than the box (settling takes it down).
  pour_height = s.particles.pour_height > 0 ? s.particles.pour_height
                                            : std::max(2.0 * d, area / (0.35 * w) + d);
  const double cell = d;  // the largest diameter: overlapping disks sit in adjacent cells
  const int nx = std::max(1, static_cast<int>(w / cell));
  const int nz = std::max(1, static_cast<int>(pour_height / cell) + 1);
  std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(nx) * nz);
  std::vector<DiskSpec> disks;
  disks.reserve(n);
  const double z_base = bottom_at_start(s);
  const std::size_t max_attempts = 2000 * n + 100000;
  std::size_t attempts = 0;
  while (disks.size() < n) {
    if (++attempts > max_attempts) {
      std::ostringstream msg;
      msg << s.source << ": particles.init = \"random\": could place only " << disks.size()
          << " of " << n << " disks without overlap in a pour region " << w << " x "
          << pour_height << "; raise particles.pour_height";
      throw SceneError(msg.str());
    }
    const double di = diameters[disks.size()], ri = 0.5 * di;
    const double px = -0.5 * w + ri + uniform01(rng) * (w - di);
    const double pz = ri + uniform01(rng) * (pour_height - di);
    const int cx = std::min(nx - 1, static_cast<int>((px + 0.5 * w) / w * nx));
    const int cz = std::min(nz - 1, static_cast<int>(pz / pour_height * nz));
    bool free = true;
    for (int gz = std::max(0, cz - 1); gz <= std::min(nz - 1, cz + 1) && free; ++gz)
      for (int gx = std::max(0, cx - 1); gx <= std::min(nx - 1, cx + 1) && free; ++gx)
        for (std::int32_t k : grid[static_cast<std::size_t>(gz) * nx + gx]) {
          const double dx = disks[k].x - px, dz = disks[k].z - (z_base + pz);
          const double contact = 0.5 * (di + disks[k].diameter);
          if (dx * dx + dz * dz < contact * contact) {
            free = false;
            break;
          }
        }
    if (!free) continue;
    grid[static_cast<std::size_t>(cz) * nx + cx].push_back(static_cast<std::int32_t>(disks.size()));
    DiskSpec disk;
    disk.x = px;
    disk.z = z_base + pz;
    disk.diameter = di;
    disks.push_back(disk);
  }
  return disks;
}

std::vector<DiskSpec> settle(const Scene& s, std::vector<DiskSpec> disks, double pour_height,
                             int threads, const SettleCallback& progress) {
  // Settle in a static box tall enough for the pour, with its bottom where the real
  // bottom is at t = 0: first with springs up to 100x softer (up to 10x larger steps, the same
  // restitution, at most 15% overlap on landing), then with the real ones, each
  // until max |v| < settle_speed
  // (with the quench below once max |v| < kQuenchBelow).
  const double z_bottom = bottom_at_start(s);
  Scene box = s;
  box.drive.amplitude = 0.0;
  box.drive.gamma = 0.0;
  box.drive.ramp_periods = 0.0;
  box.box.height = std::max(s.box.height, pour_height + 2.0 * s.particles.diameter);
  box.time.dt = 0.0;
  box.time.integrator = IntegratorKind::kVelocityVerlet;
  box.output.file.clear();
  box.measure.wall_forces = false;
  const double shift = z_bottom - (-0.5 * box.box.height);
  for (auto& d : disks) d.z -= shift;
  for (int stage = 0; stage < 2; ++stage) {
    Scene sc = box;
    if (stage == 0) {
      // Softer springs keep the restitution when the damping scales with the
      // square root of the stiffness; they are kept stiff enough that a disk
      // falling the whole pour height overlaps by at most 15% on landing (a
      // transient of the pour only: the second stage re-settles with the real springs).
      const double v_fall = std::sqrt(2.0 * std::max(s.gravity, 0.0) * pour_height);
      const double m = disk_mass(s.particles.density, s.particles.diameter);
      const double k_needed = m * std::pow(v_fall / (0.15 * s.particles.diameter), 2.0);
      const double f = std::min(1.0, std::max(0.01, k_needed / s.contact.k_n));
      for (ContactParams* c : {&sc.contact, &sc.wall}) {
        c->k_n *= f;
        c->k_t *= f;
        c->gamma_n *= std::sqrt(f);
        c->gamma_t *= std::sqrt(f);
      }
      sc.safety.max_overlap = std::max(sc.safety.max_overlap, 0.45);
    }
    Simulation sim(sc, disks, threads);
    const double t_max = 50.0 + 5.0 * std::sqrt(2.0 * pour_height / std::max(s.gravity, 1e-12));
    const std::int64_t check = 200;
    // By then a disk dropped from the top of the pour has landed.
    const double t_landed =
        stage == 0 ? 1.5 * std::sqrt(2.0 * pour_height / std::max(s.gravity, 1e-12)) : 0.0;
    double v_max = 0.0;
    while (true) {
      try {
        sim.advance(check);
      } catch (const SimulationError& e) {
        throw SceneError(s.source + ": particles.init = \"random\": settling the pour failed: " +
                         e.what());
      }
      auto& p = sim.mutable_particles();
      v_max = 0.0;
      for (std::size_t k = 0; k < p.size(); ++k)
        v_max = std::max(v_max, std::hypot(p.vx[k], p.vz[k]));
      if (progress) progress(SettleProgress{stage, sim.time(), v_max});
      if (sim.time() > 1.0 && v_max < s.particles.settle_speed) break;
      // Once nothing is falling any more (after t_landed), rattlers and disks rolling on the
      // surface would keep the pour from coming to rest: halve the velocity and spin of every
      // disk whose forces nearly balance (|F| < kQuenchForce m g) at each check until it does
      // (an initialisation device only). A disk that still feels a net force is left alone:
      // one rolling down a neighbour's flank, halved at every check, would crawl at
      // 2 |F|/m (check time) for ever instead of reaching a pocket.
      if (sim.time() > t_landed && v_max < kQuenchBelow) {
        for (std::size_t k = 0; k < p.size(); ++k) {
          const double f_limit = kQuenchForce * p.mass[k] * std::max(s.gravity, 0.0);
          if (!(std::hypot(p.fx[k], p.fz[k]) < f_limit)) continue;
          p.vx[k] *= 0.5;
          p.vz[k] *= 0.5;
          p.omega[k] *= 0.5;
        }
      }
      if (sim.time() > t_max) {
        std::ostringstream msg;
        msg << s.source << ": particles.init = \"random\": the pour did not settle within t = "
            << t_max << " (max |v| = " << v_max << ", settle_speed = " << s.particles.settle_speed
            << ")";
        throw SceneError(msg.str());
      }
    }
    const Snapshot snap = sim.snapshot();
    for (std::size_t k = 0; k < disks.size(); ++k) {
      disks[k].x = snap.x[k];
      disks[k].z = snap.z[k];
      disks[k].vx = disks[k].vz = disks[k].omega = 0.0;
    }
  }
  for (auto& d : disks) d.z += shift;
  // The bed must fit under the real lid.
  double top = -1e300;
  for (const auto& d : disks) top = std::max(top, d.z + 0.5 * d.diameter);
  const double lid = z_bottom + s.box.height;
  if (top > lid) {
    std::ostringstream msg;
    msg << s.source << ": particles.count = " << s.particles.count
        << ": the settled random bed reaches z = " << top << ", above the lid at " << lid;
    throw SceneError(msg.str());
  }
  return disks;
}

void mark_tracers(std::vector<DiskSpec>& disks, int count) {
  if (disks.empty() || count == 0) return;
  double lo = 1e300, hi = -1e300;
  for (const auto& d : disks) {
    lo = std::min(lo, d.z - 0.5 * d.diameter);
    hi = std::max(hi, d.z + 0.5 * d.diameter);
  }
  double line = 0.5 * (lo + hi);
  if (count < 0) {
    // Snap the line to the centre of the disk nearest to it, so that in a crystal
    // the line runs through one row.
    const auto nearest = std::min_element(disks.begin(), disks.end(), [&](const auto& a, const auto& b) {
      return std::fabs(a.z - line) < std::fabs(b.z - line);
    });
    line = nearest->z;
    for (auto& d : disks) d.tracer = std::fabs(d.z - line) < 0.5 * d.diameter;
    return;
  }
  std::vector<std::size_t> idx(disks.size());
  for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = k;
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return std::fabs(disks[a].z - line) < std::fabs(disks[b].z - line);
  });
  for (std::size_t k = 0; k < idx.size(); ++k) disks[idx[k]].tracer = k < static_cast<std::size_t>(count);
}

void jitter_velocities(const Scene& s, std::vector<DiskSpec>& disks) {
  if (s.particles.seed == 0 || s.particles.jitter == 0.0 || disks.empty()) return;
  double sigma = 0.0;
  for (const auto& d : disks) sigma += d.diameter;
  sigma /= static_cast<double>(disks.size());
  const double g = s.gravity > 0.0 ? s.gravity : 1.0;
  const double scale = s.particles.jitter * std::sqrt(g * sigma);
  // mt19937_64's sequence is fixed by the standard and uniform01 converts it by hand
  // (std::uniform_real_distribution's output is implementation-defined), so the jitter is
  // the same on every platform. Drawn in id order: vx, vz of disk 0, then disk 1, ...
  std::mt19937_64 rng(s.particles.seed);
  double mx = 0.0, mz = 0.0, m = 0.0;
  for (auto& d : disks) {
    d.vx = scale * (2.0 * uniform01(rng) - 1.0);
    d.vz = scale * (2.0 * uniform01(rng) - 1.0);
    const double mi = disk_mass(s.particles.density, d.diameter);
    mx += mi * d.vx;
    mz += mi * d.vz;
    m += mi;
  }
  // No net momentum: the bed's centre of mass must not drift because of the jitter.
  const double ux = mx / m, uz = mz / m;
  for (auto& d : disks) {
    d.vx -= ux;
    d.vz -= uz;
  }
}

std::vector<DiskSpec> make_initial_disks(const Scene& s, int threads,
                                         const SettleCallback& progress) {
  std::vector<DiskSpec> disks;
  bool explicit_tracers = false;
  switch (s.particles.init) {
    case InitKind::kCrystalA:
      disks = crystal_a(s);
      jitter_velocities(s, disks);
      break;
    case InitKind::kCrystalB:
      disks = crystal_b(s);
      jitter_velocities(s, disks);
      break;
    case InitKind::kRandom: {
      double pour_height = 0.0;
      disks = random_pour(s, pour_height);
      disks = settle(s, std::move(disks), pour_height, threads, progress);
      break;
    }
    case InitKind::kList:
      disks = s.particles.disks;
      for (const auto& d : disks) explicit_tracers = explicit_tracers || d.tracer;
      break;
  }
  if (!explicit_tracers) mark_tracers(disks, s.particles.tracers);
  return disks;
}

}  // namespace vibrodem
