// vibrodem_accuracy: error against run time of each integrator (docs/accuracy.md), as JSON rows.
//
// For velocity Verlet, semi-implicit Euler and gear4 at dt = t_c / k, k in {5, 10, 20, 50, 100,
// 200}:
//  (a) head-on disk-disk and disk-wall collisions: relative errors of e_n and t_c against the
//      linear model's closed forms, RMS over 8 positions of the contact start within a step;
//  (b) oblique disk-wall impacts: at grazing angles (gross sliding all through the contact)
//      the tangential impulse against its closed form mu * integral |F_n| dt; at steep angles
//      (sticking) the tangential restitution and the rebound spin against a converged run
//      (velocity Verlet, dt = t_c / 2000);
//  (c) a driven bed (200 disks, crystal A, Gamma = 2): phase-averaged centre-of-mass height and
//      bed-plate gap, and the time-averaged T_g*, against a reference run at dt = t_c / 1000.
//      Trajectories of a many-disk bed diverge (chaos), so only such averages converge; a run
//      perturbed by 1e-9 sigma gives the floor below which no dt can be resolved.
//  (d) with --oblique REF.csv (tools/oblique_reference.py --grid accuracy REF.csv): the oblique
//      wall and pair impacts of REF.csv through velocity Verlet at dt = t_c/k, k = 12.5 .. 800,
//      with contact.onset = "touch" and "step", the touch at 8 phases of a step; one CSV row
//      per run into --oblique-out (tools/oblique_report.py makes the tables and the plot).
//      --oblique-only skips (a)-(c).
// Usage: vibrodem_accuracy [--out FILE.json] [--jobs N] [--bed-periods P] [--quick]
//                          [--oblique REF.csv --oblique-out RUNS.csv [--oblique-only]]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "../tests/oblique_impact.hpp"
#include "vibrodem/initial_state.hpp"
#include "vibrodem/scene.hpp"
#include "vibrodem/simulation.hpp"

namespace {

using vibrodem::DiskSpec;
using vibrodem::IntegratorKind;
using vibrodem::Scene;
using vibrodem::Simulation;

constexpr double kPi = 3.14159265358979323846;

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Integrator {
  const char* name;
  IntegratorKind kind;
};
const Integrator kIntegrators[] = {{"velocity-verlet", IntegratorKind::kVelocityVerlet},
                                   {"semi-implicit-euler", IntegratorKind::kSemiImplicitEuler},
                                   {"gear4", IntegratorKind::kGear4}};

// One result: the error of one metric for one integrator and k, with its cost.
struct Row {
  std::string group, metric, integrator;
  int k = 0;
  double dt = 0, value = 0, reference = 0, error = 0;
  double wall_seconds = 0, particle_steps = 0;
};

// Linear spring-dashpot closed forms (docs/model.md): t_c and e_n, and the integral of |F_n| over
// one contact entered at speed v0 (the tangential impulse of a sliding contact is mu times it).
double contact_time(double k_n, double gamma_n, double m) {
  return kPi / std::sqrt(k_n / m - gamma_n * gamma_n / 4);
}
double restitution(double k_n, double gamma_n, double m) {
  return std::exp(-gamma_n * contact_time(k_n, gamma_n, m) / 2);
}
double abs_normal_impulse(double k_n, double gamma_n, double m, double v0) {
  const double b = gamma_n / 2, w = std::sqrt(k_n / m - b * b), t_c = kPi / w;
  const int n = 20000;
  const double h = t_c / n;
  double sum = 0;
  for (int j = 0; j <= n; ++j) {
    const double t = j * h, e = std::exp(-b * t);
    const double delta = v0 / w * e * std::sin(w * t);
    const double rate = v0 / w * e * (w * std::cos(w * t) - b * std::sin(w * t));
    const double f = std::fabs(k_n * delta + gamma_n * m * rate);
    sum += f * ((j == 0 || j == n) ? 1 : (j % 2 ? 4 : 2));
  }
  return sum * h / 3;
}

DiskSpec disk(double x, double z, double vx, double vz) {
  DiskSpec d;
  d.x = x;
  d.z = z;
  d.vx = vx;
  d.vz = vz;
  return d;
}

// A static box without gravity holding the given disks.
Scene collision_scene(const std::vector<DiskSpec>& disks, IntegratorKind integrator, double dt) {
  Scene s;
  s.gravity = 0;
  s.particles.init = vibrodem::InitKind::kList;
  s.particles.disks = disks;
  s.particles.count = static_cast<int>(disks.size());
  s.time.duration = 1;
  s.time.dt = dt;
  s.time.integrator = integrator;
  return s;
}

// One contact, stepped until it has ended and the velocities are final.
struct Contact {
  bool ended = false;
  double t_in = 0, t_out = 0;
  double vx = 0, vz = 0, omega = 0;  // of disk 0 after the contact
  double rel_vx = 0;                 // vx(0) - vx(1) after, for two disks
  std::int64_t steps = 0;
  double wall = 0;
};

// Contact ends by linear interpolation of the overlap between the steps around each sign
// change; 30 steps after the end (gear4's higher derivatives relax) the velocities are read.
Contact follow(Simulation& sim, const std::function<double(const Simulation&)>& overlap, int max_steps) {
  Contact c;
  const double t0 = now();
  double prev = overlap(sim);
  bool in = false;
  const auto& p = sim.particles();
  for (int k = 1; k <= max_steps; ++k) {
    sim.step();
    const double d = overlap(sim);
    const double t = sim.time() - sim.dt();
    if (!in && d > 0) {
      in = true;
      c.t_in = t + sim.dt() * (-prev) / (d - prev);
    } else if (in && d <= 0) {
      c.t_out = t + sim.dt() * prev / (prev - d);
      c.ended = true;
      sim.advance(30);
      break;
    }
    prev = d;
  }
  c.steps = sim.step_count();
  c.wall = now() - t0;
  const std::size_t a = p.id[0] == 0 ? 0 : 1;
  c.vx = p.vx[a];
  c.vz = p.vz[a];
  c.omega = p.omega[a];
  if (p.size() > 1) c.rel_vx = p.vx[a] - p.vx[1 - a];
  return c;
}

constexpr int kPhases = 8;  // positions of the contact start within a step

// (a) Head-on collisions at relative speed 1.
void head_on(const Integrator& in, int k, std::vector<Row>& rows) {
  const Scene base;
  const double k_n = base.contact.k_n, g_n = base.contact.gamma_n;
  for (const bool wall : {false, true}) {
    const double m_eff = wall ? 1.0 : 0.5;
    const double t_c = contact_time(k_n, g_n, m_eff), e_n = restitution(k_n, g_n, m_eff);
    const double dt = t_c / k;
    double se = 0, st = 0, wall_s = 0, ps = 0, mean_e = 0, mean_t = 0;
    for (int j = 0; j < kPhases; ++j) {
      const double gap = (2.0 + (j + 0.5) / kPhases) * dt;  // speed 1: contact after 2.x steps
      std::vector<DiskSpec> disks;
      if (wall) disks = {disk(0.0, -50.0 + 0.5 + gap, 0.0, -1.0)};
      else disks = {disk(-0.5 - 0.5 * gap, 0.0, 0.5, 0.0), disk(0.5 + 0.5 * gap, 0.0, -0.5, 0.0)};
      Simulation sim(collision_scene(disks, in.kind, dt), disks, 1);
      const auto overlap = [wall](const Simulation& s) {
        const auto& p = s.particles();
        if (wall) return p.radius[0] - (p.z[0] - s.box().z_bottom);
        return p.radius[0] + p.radius[1] - std::hypot(p.x[0] - p.x[1], p.z[0] - p.z[1]);
      };
      const Contact c = follow(sim, overlap, 100 * k + 100);
      if (!c.ended) {
        std::fprintf(stderr, "accuracy: %s k=%d: the head-on contact did not end\n", in.name, k);
        std::exit(1);
      }
      const double e = wall ? c.vz / 1.0 : -c.rel_vx / 1.0;
      const double t = c.t_out - c.t_in;
      se += (e / e_n - 1) * (e / e_n - 1);
      st += (t / t_c - 1) * (t / t_c - 1);
      mean_e += e / kPhases;
      mean_t += t / kPhases;
      wall_s += c.wall;
      ps += static_cast<double>(c.steps) * static_cast<double>(disks.size());
    }
    const std::string who = wall ? "disk-wall" : "disk-disk";
    rows.push_back({"collision", who + " e_n", in.name, k, dt, mean_e, e_n, std::sqrt(se / kPhases), wall_s, ps});
    rows.push_back({"collision", who + " t_c", in.name, k, dt, mean_t, t_c, std::sqrt(st / kPhases), wall_s, ps});
  }
}

// (b) Oblique impact on the bottom wall at speed 1, angle theta from the normal.
struct Oblique {
  double j_t = 0, j_n = 0, e_t = 0, omega = 0, wall = 0, steps = 0;
  bool sliding_all_through = true;
};

Oblique oblique(IntegratorKind integrator, double dt, double theta, double phase) {
  const double vx = std::sin(theta), vz = -std::cos(theta);
  const double gap = (2.0 + phase) * dt * std::fabs(vz);
  const std::vector<DiskSpec> disks = {disk(0.0, -50.0 + 0.5 + gap, vx, vz)};
  Scene s = collision_scene(disks, integrator, dt);
  Simulation sim(s, disks, 1);
  const double mu = s.wall.mu;
  Oblique o;
  const auto& p = sim.particles();
  const double t0 = now();
  bool in = false;
  for (int step = 0; step < 1000000; ++step) {
    sim.step();
    const double d = p.radius[0] - (p.z[0] - sim.box().z_bottom);
    if (d > 0) {
      in = true;
      // The force at this step acts over the next: capped means |F_t| = mu |F_n|.
      if (std::fabs(p.fx[0]) < mu * std::fabs(p.fz[0]) * (1 - 1e-9)) o.sliding_all_through = false;
    } else if (in) {
      sim.advance(30);
      break;
    }
  }
  o.wall = now() - t0;
  o.steps = static_cast<double>(sim.step_count());
  const double R = p.radius[0], m = p.mass[0];
  o.j_t = m * std::fabs(p.vx[0] - vx);
  o.j_n = m * (p.vz[0] - vz);
  const double u0 = vx, u1 = p.vx[0] + R * p.omega[0];  // slip velocity of the contact point
  o.e_t = -u1 / u0;
  o.omega = p.omega[0];
  return o;
}

// Sliding all through the contact needs |v_t|/|v_n| > mu k_n / k_t = 60 (after a capped step
// the spring is reset so that the next trial force grows by k_t |v_t| dt, and it must keep up
// with the cap mu k_n |v_n|; tests/physics/test_collisions.cpp): tan(theta) = 100 and 200.
const double kSlideAngles[] = {89.427061302316517, 89.713521090291};  // atan(100), atan(200) in degrees
const double kStickAngles[] = {10, 20, 30, 45};  // degrees: sticking or partly sticking

void oblique_rows(const Integrator& in, int k, const std::vector<Oblique>& stick_ref, std::vector<Row>& rows) {
  const Scene base;
  const double t_c = contact_time(base.wall.k_n, base.wall.gamma_n, 1.0), dt = t_c / k;
  double s_j = 0, s_e = 0, s_w = 0, wall_s = 0, ps = 0, mean_j = 0, ref_j = 0, mean_e = 0, mean_w = 0;
  int n_j = 0, n_s = 0;
  for (double deg : kSlideAngles) {
    const double th = deg * kPi / 180;
    const double exact = base.wall.mu * abs_normal_impulse(base.wall.k_n, base.wall.gamma_n, 1.0, std::cos(th));
    for (int j = 0; j < kPhases; ++j) {
      const Oblique o = oblique(in.kind, dt, th, (j + 0.5) / kPhases);
      s_j += (o.j_t / exact - 1) * (o.j_t / exact - 1);
      mean_j += o.j_t;
      ref_j += exact;
      ++n_j;
      wall_s += o.wall;
      ps += o.steps;
    }
  }
  rows.push_back({"oblique", "sliding J_t", in.name, k, dt, mean_j / n_j, ref_j / n_j, std::sqrt(s_j / n_j), wall_s, ps});
  wall_s = ps = 0;
  for (std::size_t a = 0; a < std::size(kStickAngles); ++a) {
    const double th = kStickAngles[a] * kPi / 180;
    for (int j = 0; j < kPhases; ++j) {
      const Oblique o = oblique(in.kind, dt, th, (j + 0.5) / kPhases);
      s_e += (o.e_t - stick_ref[a].e_t) * (o.e_t - stick_ref[a].e_t);
      s_w += (o.omega / stick_ref[a].omega - 1) * (o.omega / stick_ref[a].omega - 1);
      mean_e += o.e_t;
      mean_w += o.omega;
      ++n_s;
      wall_s += o.wall;
      ps += o.steps;
    }
  }
  double ref_e = 0, ref_w = 0;
  for (const auto& r : stick_ref) {
    ref_e += r.e_t / static_cast<double>(stick_ref.size());
    ref_w += r.omega / static_cast<double>(stick_ref.size());
  }
  rows.push_back({"oblique", "sticking e_t", in.name, k, dt, mean_e / n_s, ref_e, std::sqrt(s_e / n_s), wall_s, ps});
  rows.push_back({"oblique", "sticking spin", in.name, k, dt, mean_w / n_s, ref_w, std::sqrt(s_w / n_s), wall_s, ps});
}

// (c) The driven bed. Samples at kBedPhases phases per period over the measured periods.
constexpr int kBedPhases = 64;

struct BedRun {
  std::string label;
  IntegratorKind kind = IntegratorKind::kVelocityVerlet;
  int k = 50;
  double perturb = 0;                            // shift of disk 0 in x at the start [sigma]
  std::vector<double> height, gap;               // per phase, averaged over the periods
  double temperature = 0;                        // T_g* averaged over every sample
  double wall = 0, particle_steps = 0, dt = 0;
  std::string error;
};

Scene bed_scene(IntegratorKind kind, int k, double periods) {
  Scene s;
  s.particles.count = 200;
  s.particles.init = vibrodem::InitKind::kCrystalA;
  s.drive.gamma = 2.0;
  s.drive.omega = 1.0;
  s.drive.ramp_periods = 0.5;  // no jolt: the amplitude grows over half a period
  s.time.integrator = kind;
  s.time.steps_per_contact = k;
  s.time.periods = periods;
  return s;
}

void run_bed(BedRun& r, double transient_periods, double measured_periods) {
  const Scene s = bed_scene(r.kind, r.k, transient_periods + measured_periods);
  std::vector<DiskSpec> disks = vibrodem::make_initial_disks(s, 1);
  disks[0].x += r.perturb;
  Simulation sim(s, disks, 1);
  const vibrodem::Derived& d = sim.derived();
  r.dt = d.dt;
  r.height.assign(kBedPhases, 0.0);
  r.gap.assign(kBedPhases, 0.0);
  const std::int64_t total = std::max<std::int64_t>(1, std::llround(measured_periods * kBedPhases));
  std::vector<int> count(kBedPhases, 0);
  const double t0 = now();
  int samples = 0;
  try {
    for (std::int64_t j = 0; j < total; ++j) {
        const int ph = static_cast<int>(j % kBedPhases);
        const double t = (transient_periods + static_cast<double>(j) / kBedPhases) * d.period;
        sim.advance(std::llround(t / d.dt) - sim.step_count());
        const auto& p = sim.particles();
        const double zb = sim.box().z_bottom;
        double m = 0, zc = 0, vx = 0, vz = 0, low = 1e300;
        for (std::size_t i = 0; i < p.size(); ++i) {
          m += p.mass[i];
          zc += p.mass[i] * p.z[i];
          vx += p.mass[i] * p.vx[i];
          vz += p.mass[i] * p.vz[i];
          low = std::min(low, p.z[i] - p.radius[i]);
        }
        zc /= m;
        vx /= m;
        vz /= m;
        double tg = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
          tg += 0.5 * p.mass[i] * ((p.vx[i] - vx) * (p.vx[i] - vx) + (p.vz[i] - vz) * (p.vz[i] - vz));
        r.height[ph] += zc - zb;
        r.gap[ph] += low - zb;
        ++count[ph];
        r.temperature += tg / static_cast<double>(p.size());  // m g sigma = 1
        ++samples;
    }
  } catch (const vibrodem::SimulationError& e) {
    r.error = e.what();
  }
  r.temperature /= std::max(samples, 1);
  // Phases never sampled (a short --quick run) are left out of both sides.
  std::vector<double> h, g;
  for (int ph = 0; ph < kBedPhases; ++ph)
    if (count[ph] > 0) {
      h.push_back(r.height[ph] / count[ph]);
      g.push_back(r.gap[ph] / count[ph]);
    }
  r.height = h;
  r.gap = g;
  r.wall = now() - t0;
  r.particle_steps = static_cast<double>(sim.step_count()) * static_cast<double>(sim.particles().size());
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}
double mean(const std::vector<double>& a) {
  double s = 0;
  for (double v : a) s += v;
  return s / static_cast<double>(a.size());
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// (d) Every case x onset x k x phase of the oblique grid, one CSV row per run.
int oblique_grid(const std::string& ref_path, const std::string& out_path, bool quick) {
  const auto cases = vibrodem::oblique::read_cases(ref_path);
  std::vector<double> ks = {12.5, 25, 50, 100, 200, 400, 800};
  if (quick) ks = {25, 50};
  const int phases = quick ? 2 : 8;
  std::ofstream f(out_path);
  f.precision(12);
  f << "case,kind,onset,k,phase,dt,e_t,omega,angle,energy,ref_e_t,ref_omega,ref_angle,ref_energy,"
       "wall_seconds,steps\n";
  const double t0 = now();
  for (const auto& c : cases)
    for (const auto onset : {vibrodem::ContactOnset::kTouch, vibrodem::ContactOnset::kStep})
      for (double k : ks)
        for (int j = 0; j < phases; ++j) {
          const double phase = (j + 0.5) / phases;
          const auto r = vibrodem::oblique::run(c, k, onset, phase);
          if (!r.ended) {
            std::fprintf(stderr, "accuracy: %s k=%g: the contact did not end\n", c.name.c_str(), k);
            return 1;
          }
          f << c.name << ',' << c.kind << ','
            << (onset == vibrodem::ContactOnset::kTouch ? "touch" : "step") << ',' << k << ','
            << phase << ',' << r.dt << ',' << r.e_t << ',' << r.omega << ',' << r.angle << ','
            << r.energy << ',' << c.e_t << ',' << c.omega << ',' << c.angle << ',' << c.energy
            << ',' << r.wall_seconds << ',' << r.steps << '\n';
        }
  if (!f) {
    std::fprintf(stderr, "accuracy: cannot write %s\n", out_path.c_str());
    return 1;
  }
  std::fprintf(stderr, "accuracy: oblique grid (%zu cases) written to %s in %.1f s\n", cases.size(),
               out_path.c_str(), now() - t0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "accuracy.json";
  int jobs = 2;
  double measured = 2.0, transient = 1.0;
  bool quick = false, oblique_only = false;
  std::string oblique_ref, oblique_out = "oblique_runs.csv";
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const auto value = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "accuracy: %s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--out") out = value();
    else if (arg == "--jobs") jobs = std::max(1, std::atoi(value().c_str()));
    else if (arg == "--bed-periods") measured = std::atof(value().c_str());
    else if (arg == "--transient-periods") transient = std::atof(value().c_str());
    else if (arg == "--quick") quick = true;
    else if (arg == "--oblique")
      oblique_ref = value();
    else if (arg == "--oblique-out")
      oblique_out = value();
    else if (arg == "--oblique-only")
      oblique_only = true;
    else {
      std::fprintf(stderr,
                   "usage: vibrodem_accuracy [--out FILE.json] [--jobs N] [--bed-periods P] "
                   "[--transient-periods P] [--quick] [--oblique REF.csv --oblique-out RUNS.csv "
                   "[--oblique-only]]\n");
      return 2;
    }
  }
  if (!oblique_ref.empty()) {
    if (const int rc = oblique_grid(oblique_ref, oblique_out, quick)) return rc;
    if (oblique_only) return 0;
  }
  std::vector<int> ks = {5, 10, 20, 50, 100, 200};
  if (quick) {
    ks = {10, 50};
    measured = 0.25;
    transient = 0.25;
  }
  std::vector<Row> rows;
  const double start = now();

  // (a) and (b): cheap, serial.
  const Scene base;
  const double t_c_wall = contact_time(base.wall.k_n, base.wall.gamma_n, 1.0);
  std::vector<Oblique> stick_ref;
  for (double deg : kStickAngles) stick_ref.push_back(oblique(IntegratorKind::kVelocityVerlet, t_c_wall / 2000, deg * kPi / 180, 0.5));
  for (double deg : kSlideAngles) {
    const Oblique o = oblique(IntegratorKind::kVelocityVerlet, t_c_wall / 2000, deg * kPi / 180, 0.5);
    if (!o.sliding_all_through)
      std::fprintf(stderr, "accuracy: warning: the %g degree impact is not sliding all through\n", deg);
  }
  for (const auto& in : kIntegrators)
    for (int k : ks) {
      head_on(in, k, rows);
      oblique_rows(in, k, stick_ref, rows);
    }
  std::fprintf(stderr, "accuracy: collisions done in %.1f s\n", now() - start);

  // (c): the bed runs, the longest first, jobs at a time (one thread each).
  std::vector<BedRun> bed;
  bed.push_back({"reference", IntegratorKind::kVelocityVerlet, quick ? 200 : 1000, 0.0, {}, {}, 0, 0, 0, 0, {}});
  bed.push_back({"perturbed", IntegratorKind::kVelocityVerlet, 50, 1e-9, {}, {}, 0, 0, 0, 0, {}});
  for (const auto& in : kIntegrators)
    for (int k : ks) bed.push_back({in.name, in.kind, k, 0.0, {}, {}, 0, 0, 0, 0, {}});
  std::vector<std::size_t> order(bed.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bed[a].k > bed[b].k; });
#pragma omp parallel for num_threads(jobs) schedule(dynamic, 1)
  for (std::size_t j = 0; j < order.size(); ++j) {
    BedRun& r = bed[order[j]];
    run_bed(r, transient, measured);
#pragma omp critical
    std::fprintf(stderr, "accuracy: bed %s k=%d: %.1f s%s%s\n", r.label.c_str(), r.k, r.wall,
                 r.error.empty() ? "" : ": ", r.error.c_str());
  }
  const BedRun& ref = bed[0];
  if (!ref.error.empty()) {
    std::fprintf(stderr, "accuracy: the reference bed run failed: %s\n", ref.error.c_str());
    return 1;
  }
  const auto bed_rows = [&](const BedRun& r, const std::string& name) {
    if (!r.error.empty()) return;  // a failed run has no error to report; the log names it
    const double ph = r.particle_steps;
    rows.push_back({"bed", "COM height", name, r.k, r.dt, mean(r.height), mean(ref.height),
                    rms_difference(r.height, ref.height), r.wall, ph});
    rows.push_back({"bed", "bed-plate gap", name, r.k, r.dt, mean(r.gap), mean(ref.gap),
                    rms_difference(r.gap, ref.gap), r.wall, ph});
    rows.push_back({"bed", "T_g*", name, r.k, r.dt, r.temperature, ref.temperature,
                    std::fabs(r.temperature / ref.temperature - 1), r.wall, ph});
  };
  bed_rows(bed[1], "chaos floor");
  for (std::size_t i = 2; i < bed.size(); ++i) bed_rows(bed[i], bed[i].label);

  std::ofstream f(out);
  f.precision(10);
  f << "{\n  \"wall_seconds\": " << now() - start << ",\n  \"jobs\": " << jobs
    << ",\n  \"bed\": {\"particles\": 200, \"gamma\": 2, \"transient_periods\": " << transient
    << ", \"measured_periods\": " << measured << ", \"phases\": " << kBedPhases << ", \"reference_k\": " << ref.k
    << ", \"reference_wall_seconds\": " << ref.wall << "},\n  \"failed\": [";
  bool first = true;
  for (const auto& r : bed)
    if (!r.error.empty()) {
      f << (first ? "" : ", ") << "{\"integrator\": " << json_string(r.label) << ", \"k\": " << r.k
        << ", \"error\": " << json_string(r.error) << "}";
      first = false;
    }
  f << "],\n  \"rows\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    f << "    {\"group\": " << json_string(r.group) << ", \"metric\": " << json_string(r.metric)
      << ", \"integrator\": " << json_string(r.integrator) << ", \"k\": " << r.k << ", \"dt\": " << r.dt
      << ", \"value\": " << r.value << ", \"reference\": " << r.reference << ", \"error\": " << r.error
      << ", \"wall_seconds\": " << r.wall_seconds << ", \"particle_steps\": " << r.particle_steps << "}"
      << (i + 1 < rows.size() ? ",\n" : "\n");
  }
  f << "  ]\n}\n";
  if (!f) {
    std::fprintf(stderr, "accuracy: cannot write %s\n", out.c_str());
    return 1;
  }
  std::fprintf(stderr, "accuracy: %zu rows written to %s in %.1f s\n", rows.size(), out.c_str(), now() - start);
  return 0;
}
