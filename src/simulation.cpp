// Simulation: the facade that builds the engine, runs batches of steps or Gear steps, and reports
// on the state.
#include "vibrodem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "vibrodem/contact_history.hpp"
#include "vibrodem/engine/disk_pass.hpp"
#include "vibrodem/engine/pair_pass.hpp"

namespace vibrodem {

namespace {

// The team of an automatic run: as many threads as cores, and no more than bands.
int team_size(std::size_t n) {
  return std::max(1, std::min(omp_get_num_procs(), BandSplit::band_count(n)));
}

// The count the automatic choice starts from (and keeps with the Gear integrator, which
// does not measure): on the machines of docs/performance.md a second thread lost below
// 1600 disks in some runs (at 1200: 0.90x on a random bed) and paid from 800 in others,
// so the steps themselves decide (ThreadChoice).
int first_guess(std::size_t n) { return n >= 1600 ? team_size(n) : 1; }

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

Simulation::Simulation(const Scene& scene, const std::vector<DiskSpec>& disks, int threads,
                       double start_time)
    : scene_(scene), derived_(derive(scene_)) {
  gear_ = scene_.time.integrator == IntegratorKind::kGear4;
  const std::size_t n = disks.size();
  const bool automatic = threads <= 0;
  int team = threads > 0 ? threads : threads < 0 ? -threads : team_size(n);
  if (automatic && gear_) team = first_guess(n);
  region_.configure(team);
  solo_.configure(1);
  const bool adaptive = automatic && !gear_;
  const double period = scene_.drive.gamma > 0.0 ? derived_.steps_per_period : 0.0;
  choice_.configure(team, ThreadChoice::chunk_steps_for(n, period), adaptive,
                    adaptive ? std::min(team, first_guess(n)) : team);
  engine_.init(scene_, derived_, disks, team, start_time);
  if (gear_) gear_state_.configure(engine_.params.dt);
}

int Simulation::automatic_threads(std::size_t disks) { return first_guess(disks); }

void Simulation::rebuild(bool resort) { engine_.rebuild(resort, engine_.springs.clock); }

void Simulation::evaluate_forces(double time, bool commit) {
  const Fault fault = engine_.evaluate_forces(time, commit);
  if (fault.any()) throw_fault(fault, step_, time, engine_.params.max_overlap);
}

void Simulation::step() { advance(1); }

void Simulation::advance(std::int64_t steps) {
  if (steps <= 0) return;
  if (gear_) {
    advance_gear(steps);
    return;
  }
  Fault fault;
  if (!choice_.adaptive()) {
    const std::int64_t done = region_.run(engine_, step_, steps, fault);
    choice_.record(done, 0.0);
    step_ += done;
  } else {
    // In chunks, each on the count ThreadChoice names, timed.
    while (steps > 0 && !fault.any()) {
      const std::int64_t n = std::min(steps, choice_.chunk_left());
      StepRegion& region = choice_.next() == 1 ? solo_ : region_;
      const double t0 = seconds_now();
      const std::int64_t done = region.run(engine_, step_, n, fault);
      choice_.record(done, seconds_now() - t0);
      step_ += done;
      steps -= done;
    }
  }
  time_ = static_cast<double>(step_) * dt();
  if (fault.any()) throw_fault(fault, step_, time_, engine_.params.max_overlap);
}

// Gear steps: predict, rebuild if a disk moved more than skin/2 (the list must hold every
// pair in contact at the predicted positions, where the force is evaluated), evaluate at
// t + dt with the springs committed, correct. A fault is raised naming the step, with the
// predicted state left in place. The force pass is the serial one of the start-up.
void Simulation::advance_gear(std::int64_t steps) {
  Particles& p = engine_.p;
  const bool spin = engine_.params.friction;
  if (!gear_state_.started(p))
    gear_state_.start(p, spin, time_, dt(), [&](double t) { evaluate_forces(t, false); });
  else
    gear_state_.follow_storage_order(p);
  const double limit = 0.25 * engine_.params.skin * engine_.params.skin;
  for (std::int64_t s = 0; s < steps; ++s) {
    if (gear_state_.predict(p, spin, threads()) > limit) {
      engine_.rebuild(engine_.resort_due(), engine_.springs.clock);
      gear_state_.follow_storage_order(p);
    }
    ++step_;
    time_ = static_cast<double>(step_) * dt();
    evaluate_forces(time_, true);
    if (engine_.wall_sums.on) ++engine_.wall_sums.steps;
    gear_state_.correct(p, spin, threads());
  }
}

void Simulation::probe_pair_pass() {
  Fault fault;
  engine_.mirrors.fill(engine_.p, 0, engine_.p.size());
  with_features(friction(), false, uniform_kernel(), Kicks::kForcesOnly, [&](auto f, auto) {
    pair_pass<decltype(f)>(engine_, 0, bands(), engine_.springs.clock, engine_.batches[0], fault);
  });
}

void Simulation::probe_disk_pass() {
  Fault fault;
  double max_d2 = 0.0;
  const BoxState b = engine_.drive.at(time_), nb = engine_.drive.at(time_ + dt());
  const Kicks kicks = scene_.time.integrator == IntegratorKind::kSemiImplicitEuler
                          ? Kicks::kSemiImplicitEuler
                          : Kicks::kVelocityVerlet;
  with_features(friction(), false, uniform_kernel(), kicks, [&](auto f, auto i) {
    disk_pass<decltype(f), decltype(i)>(engine_, 0, bands(), b, nb,
                                        engine_.batches[0].near_wall.data(), fault, max_d2, false);
  });
}

WallForceTake Simulation::take_wall_forces() noexcept {
  WallForceTake t;
  t.sum = engine_.wall_sums.total();
  t.steps = engine_.wall_sums.steps;
  const bool on = engine_.wall_sums.on;
  engine_.wall_sums.clear();
  engine_.wall_sums.on = on;
  return t;
}

double Simulation::tangential_spring(std::int32_t id_a, std::int32_t id_b) const {
  const auto& list = engine_.list;
  const auto& id = engine_.p.id;
  const std::uint64_t key = pair_key(id_a, id_b);
  for (std::size_t q = 0; q < list.pair_count(); ++q)
    if (pair_key(id[list.first()[q]], id[list.second()[q]]) == key) return engine_.springs.at(q);
  return 0.0;
}

double Simulation::wall_spring(std::int32_t id, Wall wall) const {
  const Particles& p = engine_.p;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.id[k] == id) return p.wall_xi[wall][k];
  return 0.0;
}

std::size_t Simulation::contact_count() const {
  const Particles& p = engine_.p;
  const auto& first = engine_.list.first();
  const auto& second = engine_.list.second();
  std::size_t count = 0;
  for (std::size_t q = 0; q < engine_.list.pair_count(); ++q) {
    const auto a = static_cast<std::size_t>(first[q]), b = static_cast<std::size_t>(second[q]);
    const double rx = p.x[a] - p.x[b], rz = p.z[a] - p.z[b], d = p.radius[a] + p.radius[b];
    if (rx * rx + rz * rz < d * d) ++count;
  }
  return count;
}

void Simulation::fill_snapshot(Snapshot& s) const {
  const Particles& p = engine_.p;
  const std::size_t n = p.size();
  const BoxState b = box();
  s.step = step_;
  s.time = time_;
  s.z_bottom = b.z_bottom;
  s.z_lid = b.z_lid;
  s.box_width = engine_.drive.width;
  for (auto* c : {&s.x, &s.z, &s.vx, &s.vz, &s.omega, &s.radius, &s.mass}) c->resize(n);
  s.flags.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(p.id[k]);
    s.x[i] = p.x[k];
    s.z[i] = p.z[k];
    s.vx[i] = p.vx[k];
    s.vz[i] = p.vz[k];
    s.omega[i] = p.omega[k];
    s.radius[i] = p.radius[k];
    s.mass[i] = p.mass[k];
    s.flags[i] = p.flags[k];
  }
}

Snapshot Simulation::snapshot() const {
  Snapshot s;
  fill_snapshot(s);
  return s;
}

// The energies are sums in slot order, kept as plain loops: a vectorised reduction (Eigen's
// sum()) would add in another order and change the last bits of what a run reports.
double Simulation::kinetic_energy() const {
  const Particles& p = engine_.p;
  double e = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double m = p.mass[k], inertia = 1.0 / p.inv_inertia[k];
    e +=
        0.5 * m * (p.vx[k] * p.vx[k] + p.vz[k] * p.vz[k]) + 0.5 * inertia * p.omega[k] * p.omega[k];
  }
  return e;
}

double Simulation::potential_energy() const {
  const Particles& p = engine_.p;
  const BoxState b = box();
  double e = 0.0;
  const auto spring = [](const ContactParams& c, double delta, double xi) {
    return 0.5 * c.k_n * delta * delta + 0.5 * c.k_t * xi * xi;
  };
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double r = p.radius[k];
    e += engine_.params.gravity * p.z[k] * p.mass[k];
    const double overlap[4] = {r - (p.x[k] - b.x_left), r - (b.x_right - p.x[k]),
                               r - (p.z[k] - b.z_bottom), r - (b.z_lid - p.z[k])};
    for (int w = 0; w < 4; ++w)
      if (overlap[w] > 0) e += spring(scene_.wall, overlap[w], p.wall_xi[w][k]);
  }
  const auto& first = engine_.list.first();
  const auto& second = engine_.list.second();
  for (std::size_t q = 0; q < engine_.list.pair_count(); ++q) {
    const auto a = static_cast<std::size_t>(first[q]), c = static_cast<std::size_t>(second[q]);
    const double rx = p.x[a] - p.x[c], rz = p.z[a] - p.z[c], d = p.radius[a] + p.radius[c];
    const double r = std::sqrt(rx * rx + rz * rz);
    if (r < d) e += spring(scene_.contact, d - r, engine_.springs.at(q));
  }
  return e;
}

std::size_t Simulation::bytes() const noexcept {
  return engine_.bytes() + region_.bytes() + solo_.bytes();
}

}  // namespace vibrodem
