// Energy conservation of an elastic, frictionless gas of disks under gravity, and its dt^2 scaling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

// 50 unit disks placed at random without overlap in a static 10 x 10 box, velocities
// uniform in [-2, 2]^2, gravity 1; gamma_n = gamma_t = 0 and mu = 0 for disks and walls.
Scene elastic_gas(int steps_per_contact, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-4.4, 4.4), vel(-2.0, 2.0);
  std::vector<DiskSpec> disks;
  while (disks.size() < 50) {
    const double x = pos(rng), z = pos(rng);
    bool free = true;
    for (const auto& d : disks) free = free && std::hypot(d.x - x, d.z - z) > 1.05;
    if (free) disks.push_back(test::disk(x, z, vel(rng), vel(rng)));
  }
  Scene s = test::list_scene(disks, 1.0);
  s.box.width = 10.0;
  s.box.height = 10.0;
  for (ContactParams* c : {&s.contact, &s.wall}) {
    c->gamma_n = 0.0;
    c->gamma_t = 0.0;
    c->mu = 0.0;
  }
  s.time.steps_per_contact = steps_per_contact;
  validate_scene(s);
  return s;
}

struct EnergyRun {
  double max_dev = 0;    // max |E(t) - E(0)| over the samples
  double final_dev = 0;  // E(end) - E(0)
  double k0 = 0;         // initial kinetic energy (the scale of the errors)
  double dt = 0;
  std::size_t contacts_seen = 0;
};

EnergyRun run_gas(int steps_per_contact, double duration, unsigned seed = 31415u) {
  const Scene s = elastic_gas(steps_per_contact, seed);
  Simulation sim(s, s.particles.disks, 1);
  EXPECT_FALSE(sim.friction());
  EnergyRun r;
  r.dt = sim.dt();
  r.k0 = sim.kinetic_energy();
  const double e0 = r.k0 + sim.potential_energy();
  const auto steps = static_cast<std::int64_t>(std::llround(duration / sim.dt()));
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step();
    const double e = sim.kinetic_energy() + sim.potential_energy();
    r.max_dev = std::max(r.max_dev, std::fabs(e - e0));
    if (k % 64 == 0) r.contacts_seen += sim.contact_count();
  }
  r.final_dev = sim.kinetic_energy() + sim.potential_energy() - e0;
  return r;
}

// 1e5 steps at dt = t_c / 50 (t = 4.44, thousands of disk-disk and wall collisions).
// Velocity Verlet is symplectic: the energy error oscillates during each contact and
// does not drift; what remains is a random walk of the O(dt^2) error each contact's
// entry and exit leave behind. Measured (Release, -march=native, this seed; two engine
// revisions): max |E - E0| / K0 = 2.8e-4 and 3.4e-4, final (E_end - E0) / K0 = -1.7e-4
// and -2.4e-4 (K0 = 57.8). Tolerances with margin (~4x): 1.5e-3 for the maximum, 1e-3
// for the final value.
TEST(EnergyConservation, ElasticGasOver1e5Steps) {
  const double t_c = test::kPi / std::sqrt(1e6 / 0.5);
  const EnergyRun r = run_gas(50, 1e5 * t_c / 50);
  std::printf("  elastic gas, 1e5 steps at dt = t_c/50: K0 = %.4f, max |E-E0|/K0 = %.3e, final (E-E0)/K0 = %+.3e, "
              "mean contacts %.1f\n",
              r.k0, r.max_dev / r.k0, r.final_dev / r.k0, r.contacts_seen / (1e5 / 64));
  EXPECT_NEAR(r.dt, t_c / 50, 1e-15);
  EXPECT_GT(r.contacts_seen, 0u);
  EXPECT_LT(r.max_dev / r.k0, 1.5e-3);
  EXPECT_LT(std::fabs(r.final_dev) / r.k0, 1e-3);
}

// Second order. The gas is chaotic, so runs at different dt follow different paths and
// the error of one run is noisy; the statistic is the geometric mean over three seeds of
// max |E - E0| / K0 over t = 0.3, at dt = t_c/25, t_c/50, t_c/100, t_c/200.
// Accepted: each halving of dt divides it by a factor between 2.5 and 6.5 (4 for dt^2),
// and the least-squares slope of log(error) against log(dt) lies in [1.7, 2.3].
// Measured: 2.39e-4, 7.18e-5, 1.86e-5, 3.92e-6; ratios 3.34, 3.86, 4.74; slope 1.98.
TEST(EnergyConservation, ErrorScalesAsDtSquared) {
  const int resolutions[] = {25, 50, 100, 200};
  double log_err[4] = {0, 0, 0, 0};
  const unsigned seeds[] = {31415u, 2u, 3u};
  for (unsigned seed : seeds)
    for (int r = 0; r < 4; ++r) {
      const EnergyRun run = run_gas(resolutions[r], 0.3, seed);
      log_err[r] += std::log(run.max_dev / run.k0) / 3.0;
    }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int r = 0; r < 4; ++r) {
    const double x = std::log(1.0 / resolutions[r]);
    sx += x;
    sy += log_err[r];
    sxx += x * x;
    sxy += x * log_err[r];
  }
  const double slope = (4 * sxy - sx * sy) / (4 * sxx - sx * sx);
  std::printf("  dt scaling: max |E-E0|/K0 (geometric mean of 3 seeds) = %.3e, %.3e, %.3e, %.3e "
              "for t_c/25..t_c/200; ratios %.2f, %.2f, %.2f; slope %.3f\n",
              std::exp(log_err[0]), std::exp(log_err[1]), std::exp(log_err[2]), std::exp(log_err[3]),
              std::exp(log_err[0] - log_err[1]), std::exp(log_err[1] - log_err[2]), std::exp(log_err[2] - log_err[3]),
              slope);
  for (int r = 0; r + 1 < 4; ++r) {
    const double ratio = std::exp(log_err[r] - log_err[r + 1]);
    EXPECT_GT(ratio, 2.5) << "t_c/" << resolutions[r] << " -> t_c/" << resolutions[r + 1];
    EXPECT_LT(ratio, 6.5) << "t_c/" << resolutions[r] << " -> t_c/" << resolutions[r + 1];
  }
  EXPECT_GT(slope, 1.7);
  EXPECT_LT(slope, 2.3);
}

}  // namespace
}  // namespace vibrodem
