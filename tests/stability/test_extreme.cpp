// Extreme cases: stiffness 1e4..1e9, dt limits refused up front, violent drives, crushed starts,
// disks faster than a skin per step (brute-force contact oracle), blow-ups that stop cleanly.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "vibrodem/driver/run.hpp"
#include "vibrodem/safety.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/simulation.hpp"

namespace vibrodem {
namespace {

const IntegratorKind kAll[] = {IntegratorKind::kVelocityVerlet, IntegratorKind::kSemiImplicitEuler,
                               IntegratorKind::kGear4};
const char* name(IntegratorKind k) {
  if (k == IntegratorKind::kVelocityVerlet) return "velocity-verlet";
  if (k == IntegratorKind::kSemiImplicitEuler) return "semi-implicit-euler";
  return "gear4";
}

std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "extreme.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------
// Stiffness from 1e4 to 1e9 (k_t = k_n / 100, dt = t_c / 50 from the scene): a head-on
// disk-disk collision and a wall drop reproduce e_n and t_c within 1%, both with gamma_n
// scaled as sqrt(k_n) (the same e_n = 0.895 at every stiffness) and with the paper's
// gamma_n = 100. The one exception, measured: k_n = 1e4 with gamma_n = 100 is nearly
// overdamped (gamma/omega = 0.71, e_n = 0.163); the dashpot's dt error is then larger:
// e_n +0.76% (velocity Verlet, semi-implicit Euler), +1.8% (gear4, wall); t_c -1.04%
// (velocity Verlet, pair): bound 3% there.

class Stiffness : public ::testing::TestWithParam<std::tuple<double, IntegratorKind>> {};

TEST_P(Stiffness, RestitutionAndContactTimeStayRight) {
  const auto [k_n, integrator] = GetParam();
  for (const bool scaled : {false, true})
  for (const bool wall : {false, true}) {
    const double m_eff = wall ? 1.0 : 0.5;
    const double gamma_n = scaled ? 100 * std::sqrt(k_n / 1e6) : 100;
    const double tol = (!scaled && k_n < 1e5) ? 0.03 : 0.01;
    const double t_c = test::contact_time(k_n, gamma_n, m_eff), e_n = test::restitution(k_n, gamma_n, m_eff);
    Scene s = wall ? test::list_scene({test::disk(0.0, -49.5 + 0.01, 0.0, -1.0)})
                   : test::list_scene({test::disk(-0.505, 0.0, 0.5), test::disk(0.505, 0.0, -0.5)});
    for (ContactParams* c : {&s.contact, &s.wall}) {
      c->k_n = k_n;
      c->k_t = k_n / 100;
      c->gamma_n = gamma_n;
    }
    s.time.integrator = integrator;
    validate_scene(s);
    Simulation sim(s, s.particles.disks, 1);
    const auto& p = sim.particles();
    const auto overlap = [&] {
      return wall ? p.radius[0] - (p.z[0] - sim.box().z_bottom)
                  : p.radius[0] + p.radius[1] - std::hypot(p.x[0] - p.x[1], p.z[0] - p.z[1]);
    };
    double prev = overlap(), t_in = -1, t_out = -1;
    for (std::int64_t k = 0; k < 100000 && t_out < 0; ++k) {
      sim.step();
      const double d = overlap(), t = sim.time() - sim.dt();
      if (t_in < 0 && d > 0) t_in = t + sim.dt() * -prev / (d - prev);
      if (t_in >= 0 && d <= 0) t_out = t + sim.dt() * prev / (prev - d);
      prev = d;
    }
    ASSERT_GT(t_out, 0) << "no complete contact";
    sim.advance(30);
    const double e = wall ? p.vz[0] : std::fabs(p.vx[0] - p.vx[1]);
    std::printf("  k_n %.0e gamma_n %-6.4g %-19s %s: e_n %.6f (closed %.6f, %+.2e), t_c %+.2e rel\n", k_n, gamma_n, name(integrator),
                wall ? "wall" : "pair", e, e_n, e / e_n - 1, (t_out - t_in) / t_c - 1);
    EXPECT_NEAR(e, e_n, tol * e_n) << "gamma_n " << gamma_n;
    EXPECT_NEAR(t_out - t_in, t_c, tol * t_c) << "gamma_n " << gamma_n;
    EXPECT_TRUE(std::isfinite(sim.kinetic_energy()));
  }
}

INSTANTIATE_TEST_SUITE_P(Range, Stiffness,
                         ::testing::Combine(::testing::Values(1e4, 1e5, 1e6, 1e7, 1e8, 1e9), ::testing::ValuesIn(kAll)));

// A resting crystal at k_n = 1e4 and 1e9 stays at rest (no numerical heating) with each
// integrator: after 3000 steps the kinetic energy per disk is below the drop energy of
// its equilibrium overlap.
TEST(Stiffness, RestingBedStaysAtRest) {
  for (const double k_n : {1e4, 1e9})
    for (const IntegratorKind integrator : kAll) {
      Scene s;
      s.particles.count = 40;
      s.drive.amplitude = 0;
      s.drive.gamma = 0;
      s.contact.k_n = s.wall.k_n = k_n;
      s.contact.k_t = s.wall.k_t = k_n / 100;
      s.time.integrator = integrator;
      s.time.duration = 1;
      validate_scene(s);
      Simulation sim(s, make_initial_disks(s, 1), 1);
      sim.advance(3000);
      const double ke = sim.kinetic_energy() / 40;
      std::printf("  resting k_n %.0e %-19s: kinetic energy per disk %.3e\n", k_n, name(integrator), ke);
      // The settling into the equilibrium overlaps releases ~ layers (m g)^2 / k_n per disk;
      // an unstable scheme would grow without bound instead.
      EXPECT_LT(ke, 100.0 / k_n);
    }
}

// ---------------------------------------------------------------------------
// Time steps above the stability limit are refused by parse_scene/validate_scene, with the limit.

TEST(TimeStepLimit, AboveTheSpringLimitIsRefusedWithTheLimit) {
  const double limit = 2 / std::sqrt(1e6 / 0.5);  // disk-disk, m_eff = 1/2: 1.41421e-3
  const std::string e = error_of("[time]\ndt = 1.5e-3\n");
  std::printf("  %s\n", e.c_str());
  EXPECT_NE(e.find("extreme.toml:2: time.dt = 0.0015"), std::string::npos) << e;
  EXPECT_NE(e.find("stability limit"), std::string::npos) << e;
  EXPECT_NE(e.find("0.00141421"), std::string::npos) << "the limit " << limit << " is not named: " << e;
  // Below the spring limit but above half a contact: refused with the contact rule.
  const std::string half = error_of("[time]\ndt = 1.2e-3\n");
  EXPECT_NE(half.find("fewer than 2 steps per contact"), std::string::npos) << half;
  // validate_scene after an edit in code.
  Scene s;
  s.time.dt = 1.0;
  EXPECT_THROW(validate_scene(s), SceneError);
  // The stiffest spring sets it: a wall stiffer than the pairs.
  const std::string wall = error_of("[wall]\nk_n = 1e8\n[time]\ndt = 3e-4\n");
  EXPECT_NE(wall.find("disk-wall"), std::string::npos) << wall;
}

// gear4's limit is tighter (omega dt < 1.05 / (1 + 3.5 gamma/omega)): a dt that velocity
// Verlet accepts is refused for gear4, by hand or through steps_per_contact.
TEST(TimeStepLimit, Gear4HasItsOwnLimit) {
  const std::string ok = error_of("[time]\ndt = 6e-4\n");
  EXPECT_EQ(ok, "");
  const std::string e = error_of("[time]\ndt = 6e-4\nintegrator = \"gear4\"\n");
  std::printf("  %s\n", e.c_str());
  EXPECT_NE(e.find("time.dt"), std::string::npos) << e;
  EXPECT_NE(e.find("stability limit"), std::string::npos) << e;
  EXPECT_NE(e.find("gear4"), std::string::npos) << e;
  const std::string spc = error_of("[time]\nsteps_per_contact = 3\nintegrator = \"gear4\"\n");
  EXPECT_NE(spc.find("time.steps_per_contact"), std::string::npos) << spc;
  EXPECT_EQ(error_of("[time]\nsteps_per_contact = 5\nintegrator = \"gear4\"\n"), "");
}

TEST(EnergyGuardKey, ParsedAndChecked) {
  EXPECT_EQ(parse_scene("[safety]\nmax_energy_growth = 2\n", "g.toml").safety.max_energy_growth, 2.0);
  EXPECT_NE(error_of("[safety]\nmax_energy_growth = 0.5\n").find("safety.max_energy_growth"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Violent drives: Gamma up to 20 and K_m up to 100, the bed thrown against the lid. The run
// must finish without a fault, keep every disk in the box and hit the lid where it should.

struct Drive {
  double gamma, k_m, height, periods;
  bool expect_lid;
};

class ExtremeDrive : public ::testing::TestWithParam<Drive> {};

TEST_P(ExtremeDrive, RunsCleanly) {
  const Drive c = GetParam();
  Scene s;
  s.particles.count = 200;
  s.box.height = c.height;
  // Gamma = A omega^2 / g, K_m = A^2 omega^2 / (sigma g): A = K_m / Gamma, omega = sqrt(Gamma / A).
  s.drive.amplitude = c.k_m / c.gamma;
  s.drive.omega = std::sqrt(c.gamma / s.drive.amplitude);
  s.drive.gamma = c.gamma;
  s.time.periods = c.periods;
  validate_scene(s);
  Simulation sim(s, make_initial_disks(s, 1), 1);
  const std::int64_t total = sim.derived().total_steps;
  int lid_hits = 0;
  double max_speed = 0;
  for (std::int64_t done = 0; done < total;) {
    const std::int64_t chunk = std::min<std::int64_t>(500, total - done);
    ASSERT_NO_THROW(sim.advance(chunk)) << "Gamma " << c.gamma << ", K_m " << c.k_m;
    done += chunk;
    const auto& p = sim.particles();
    const BoxState b = sim.box();
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_TRUE(std::isfinite(p.x[i]) && std::isfinite(p.z[i]));
      ASSERT_GE(p.z[i], b.z_bottom - p.radius[i]);
      ASSERT_LE(p.z[i], b.z_lid + p.radius[i]);
      ASSERT_LE(std::fabs(p.x[i]), 0.5 * s.box.width + p.radius[i]);
      if (p.z[i] + p.radius[i] > b.z_lid) ++lid_hits;
      max_speed = std::max(max_speed, std::hypot(p.vx[i], p.vz[i]));
    }
  }
  std::printf("  Gamma %g K_m %g (A %.3g, omega %.3g, Lz %g): %lld steps, max |v| %.3g, %d lid contacts sampled\n",
              c.gamma, c.k_m, s.drive.amplitude, s.drive.omega, c.height, static_cast<long long>(total), max_speed,
              lid_hits);
  if (c.expect_lid) {
    EXPECT_GT(lid_hits, 0) << "the bed never reached the lid";
  }
}

INSTANTIATE_TEST_SUITE_P(Violent, ExtremeDrive,
                         ::testing::Values(Drive{20, 100, 40, 1.0, true},    // A = 5, omega = 2
                                           Drive{20, 1, 30, 2.0, false},     // A = 0.05, omega = 20
                                           Drive{4, 100, 80, 0.3, false}));  // A = 25, omega = 0.4

// ---------------------------------------------------------------------------
// Crushed starts: an explicit lattice compressed so every contact overlaps. Above
// safety.max_overlap the engine refuses at step 0 naming the disk; below it the disks fly
// apart and the run stays finite, in the box, and dissipative (no energy from nowhere).

std::vector<DiskSpec> crushed(double spacing) {
  std::vector<DiskSpec> d;
  for (int row = 0; row < 5; ++row)
    for (int col = 0; col < 6; ++col)
      d.push_back(test::disk((col - 2.5 + 0.5 * (row % 2)) * spacing, -20.0 + row * spacing * std::sqrt(3.0) / 2));
  return d;
}

TEST(CrushedStart, BeyondMaxOverlapStopsAtOnceNamingTheDisk) {
  const std::vector<DiskSpec> disks = crushed(0.85);  // overlap 0.15 d
  Scene s = test::list_scene(disks, 1.0);
  try {
    Simulation sim(s, disks, 1);
    FAIL() << "no SimulationError";
  } catch (const SimulationError& e) {
    const std::string m = e.what();
    std::printf("  %s\n", m.c_str());
    EXPECT_NE(m.find("step 0"), std::string::npos) << m;
    EXPECT_NE(m.find("disk 0"), std::string::npos) << m;
    EXPECT_NE(m.find("overlap 0.15"), std::string::npos) << m;
    EXPECT_NE(m.find("safety.max_overlap"), std::string::npos) << m;
  }
}

TEST(CrushedStart, BelowMaxOverlapRunsOrStopsCleanly) {
  for (const IntegratorKind integrator : kAll) {
    const std::vector<DiskSpec> disks = crushed(0.95);  // overlap 0.05 d: ~1250 energy per contact
    Scene s = test::list_scene(disks, 1.0);
    s.time.integrator = integrator;
    Simulation sim(s, disks, 1);
    const EnergyGuard guard(sim, 1.0);  // energy may only fall (plus gravity's share)
    const double e0 = guard.energy(sim);
    try {
      for (int c = 0; c < 40; ++c) {
        sim.advance(500);
        guard.check(sim);
        const auto& p = sim.particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
          ASSERT_TRUE(std::isfinite(p.x[i]) && std::isfinite(p.z[i]) && std::isfinite(p.vx[i]));
          ASSERT_LE(std::fabs(p.x[i]), 10.5);
        }
      }
      std::printf("  crushed start, %-19s: ran 20000 steps, energy %.4g -> %.4g\n", name(integrator), e0,
                  guard.energy(sim));
      EXPECT_LT(guard.energy(sim), e0);
    } catch (const SimulationError& e) {
      const std::string m = e.what();
      std::printf("  crushed start, %-19s: stopped: %s\n", name(integrator), m.c_str());
      EXPECT_NE(m.find("step "), std::string::npos);
      EXPECT_NE(m.find("disk "), std::string::npos);
    }
  }
}

// ---------------------------------------------------------------------------
// Disks faster than a skin per step. The engine rebuilds its list when some disk has moved
// more than skin/2 since the last build (checked every step, before the force pass), which
// guarantees that every pair in contact is listed: |r_now - r_build| <= skin. The oracle: an
// O(N^2) count of overlapping pairs after every step must equal the engine's count of
// overlapping listed pairs. A rule that rebuilt too late would lose contacts and fail here.

std::size_t brute_force_contacts(const Particles& p) {
  std::size_t c = 0;
  for (std::size_t a = 0; a < p.size(); ++a)
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      const double rx = p.x[a] - p.x[b], rz = p.z[a] - p.z[b], d = p.radius[a] + p.radius[b];
      if (rx * rx + rz * rz < d * d) ++c;
    }
  return c;
}

TEST(FastDisks, NeighbourListNeverMissesAContact) {
  for (const IntegratorKind integrator : kAll) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<DiskSpec> disks;
    for (int row = 0; row < 8; ++row)
      for (int col = 0; col < 9; ++col)
        disks.push_back(test::disk(-8.0 + 2.0 * col + 0.3 * u(rng), -7.0 + 2.0 * row + 0.3 * u(rng),
                                   60.0 * u(rng), 60.0 * u(rng)));
    Scene s = test::list_scene(disks, 0.0);
    s.box.height = 20.0;
    s.neighbor.skin = 1e-3;  // |v| dt up to 60 * 1.414 * 4.4e-5 = 3.8e-3: up to 3.8 skins per step
    s.time.integrator = integrator;
    Simulation sim(s, disks, 1);
    const double skin_steps = 60.0 * std::sqrt(2.0) * sim.dt() / s.neighbor.skin;
    std::size_t contacts_seen = 0, fast_steps = 0;
    for (int k = 0; k < 4000; ++k) {
      sim.step();
      const auto& p = sim.particles();
      double vmax = 0;
      for (std::size_t i = 0; i < p.size(); ++i) vmax = std::max(vmax, std::hypot(p.vx[i], p.vz[i]));
      if (vmax * sim.dt() > s.neighbor.skin) ++fast_steps;
      const std::size_t brute = brute_force_contacts(p);
      ASSERT_EQ(sim.contact_count(), brute) << name(integrator) << " step " << sim.step_count()
                                            << ": the neighbour list misses a contact";
      contacts_seen += brute;
    }
    std::printf("  %-19s: up to %.1f skins per step, %zu of 4000 steps with a disk moving > skin, "
                "%zu contact-steps checked, %lld rebuilds\n",
                name(integrator), skin_steps, fast_steps, contacts_seen, static_cast<long long>(sim.rebuilds()));
    EXPECT_GT(fast_steps, 1000u);
    EXPECT_GT(contacts_seen, 100u) << "too few contacts to test anything";
  }
}

// gear4's per-disk loops run on threads_ threads: 1 and 2 threads give the same bits.
TEST(Gear4Threads, SameBitsForOneAndTwoThreads) {
  Scene s;
  s.particles.count = 400;
  s.drive.gamma = 2.0;
  s.drive.ramp_periods = 0.1;
  s.time.integrator = IntegratorKind::kGear4;
  s.neighbor.resort_every = 1;
  validate_scene(s);
  Simulation one(s, make_initial_disks(s, 1), 1), two(s, make_initial_disks(s, 2), 2);
  one.advance(6000);
  two.advance(6000);
  EXPECT_GT(one.rebuilds(), 0);
  EXPECT_TRUE(test::snapshots_bitwise_equal(one.snapshot(), two.snapshot()));
}

// ---------------------------------------------------------------------------
// Runs that go wrong stop at once, name step, time, disk and quantity, and leave a readable
// H5MD file whose last frame is the last good state (marked by /observables/stopped_on_error).

std::string temp_path(const std::string& leaf) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/vibrodem_extreme_" + std::to_string(::getpid()) + "_" + leaf;
}

int shell(const std::string& cmd, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A disk thrown at the floor at 150 sigma/t0: the overlap reaches 0.15 > safety.max_overlap
// after ~4960 steps; frames every 10000 steps, so the last good state (after the chunk ending
// at step 4096) is newer than the last frame (step 0) and becomes frame 2.
TEST(BlowUp, StopsWithTheMessageAndAReadableFile) {
  const std::string scene = temp_path("blowup.toml"), h5 = temp_path("blowup.h5");
  {
    std::ofstream f(scene);
    f << "gravity = 1.0\n[drive]\namplitude = 0.0\n[particles]\ninit = \"list\"\n"
         "[[particles.disk]]\nx = 0.0\nz = -16.5\nvz = -150.0\n"
         "[time]\nduration = 1.0\n[output]\nevery = 10000\n";
  }
  std::string out;
  const int rc = shell(std::string(VIBRODEM_BINARY) + " run " + scene + " --output " + h5, out);
  std::printf("%s", out.c_str());
  EXPECT_EQ(rc, 3);
  EXPECT_NE(out.find("step 4963 (t = "), std::string::npos) << out;
  EXPECT_NE(out.find("disk 0"), std::string::npos) << out;
  EXPECT_NE(out.find("overlap"), std::string::npos) << out;
  std::string py;
  ASSERT_EQ(shell("bash " + std::string(VIBRODEM_SOURCE_DIR) + "/tools/vibrodem_python.sh", py), 0) << py;
  while (!py.empty() && (py.back() == '\n' || py.back() == '\r')) py.pop_back();
  std::string check;
  const int ok = shell(py + " " + VIBRODEM_SOURCE_DIR + "/tools/h5md_check.py " + h5 + " --expect-frames 2", check);
  std::printf("%s", check.c_str());
  EXPECT_EQ(ok, 0) << check;
  std::string marker;
  EXPECT_EQ(shell(py + " -c \"import h5py; f = h5py.File('" + h5 +
                      "', 'r'); o = f['observables/stopped_on_error']; "
                      "p = f['particles/all/position']; print(int(o['step'][-1]), int(p['step'][-1]), float(p['value'][-1, 0, 1]))\"",
                  marker),
            0)
      << marker;
  std::printf("  stopped_on_error step, last frame step, its z: %s", marker.c_str());
  EXPECT_EQ(marker.substr(0, 10), "4096 4096 ") << marker;
  std::remove(scene.c_str());
  std::remove(h5.c_str());
}

// Energy from nowhere: a scene built in code (validate_scene would refuse it) with dt 2% above
// velocity Verlet's limit 2/omega of the wall spring, no damping: each contact multiplies the
// energy, so a disk resting on the floor bounces ever higher, then between floor and lid,
// with small overlaps and inside the box. safety.max_energy_growth stops it, naming the step.
TEST(BlowUp, EnergyGrowthWithoutASourceIsStopped) {
  Scene s = test::list_scene({test::disk(0.0, -2.5)}, 1.0);
  s.box.height = 6.0;
  s.contact.gamma_n = s.wall.gamma_n = 0;
  s.contact.mu = s.wall.mu = 0;
  s.time.dt = 1.02 * 2 / std::sqrt(s.wall.k_n);
  s.time.duration = 200.0;
  s.output.every = 1;  // with no file: the guard runs after every step
  s.safety.max_overlap = 1.0;
  s.safety.max_energy_growth = 1.5;
  EXPECT_THROW(validate_scene(s), SceneError);
  RunOptions opt;
  opt.quiet = true;
  opt.threads = 1;
  const RunResult r = run_scene(s, opt);
  std::printf("  %lld steps: %s\n", static_cast<long long>(r.steps), r.error.c_str());
  ASSERT_FALSE(r.error.empty()) << "the energy grew without being stopped (or did not grow)";
  EXPECT_NE(r.error.find("total energy"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("safety.max_energy_growth"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("fastest disk 0"), std::string::npos) << r.error;
  // The same disk at dt = t_c / 50 stays at rest.
  s.time.dt = 0;
  s.time.duration = 1.0;
  const RunResult ok = run_scene(s, opt);
  EXPECT_TRUE(ok.error.empty()) << ok.error;
}

}  // namespace
}  // namespace vibrodem
