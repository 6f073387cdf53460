// Simulation: time stepping, force evaluation, neighbour rebuilds and fault checks of one bed.
#include "vibrodem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "vibrodem/initial_state.hpp"

namespace vibrodem {

namespace {

int choose_threads(std::size_t n, int requested) {
  if (requested > 0) return requested;
  // Below ~1000 disks a time step is a few microseconds and the per-step
  // synchronisation of a second thread costs more than it saves (PERF_NOTES.md).
  const int cores = std::max(1, omp_get_num_procs());
  return n >= 1000 ? std::min(cores, 2) : 1;
}

void record(Fault& f, Fault::Kind kind, std::int32_t id, double value) noexcept {
  if (f.kind == Fault::kNone || id < f.id) f = Fault{kind, id, value};
}

}  // namespace

Simulation::Simulation(const Scene& scene, int threads) : scene_(scene) {
  derived_ = derive(scene_);
  threads_ = choose_threads(static_cast<std::size_t>(std::max(scene.particles.count, 0)), threads);
  init(make_initial_disks(scene_, threads_));
}

Simulation::Simulation(const Scene& scene, const std::vector<DiskSpec>& disks, int threads)
    : scene_(scene) {
  derived_ = derive(scene_);
  threads_ = choose_threads(disks.size(), threads);
  init(disks);
}

void Simulation::init(const std::vector<DiskSpec>& disks) {
  dt_ = derived_.dt;
  gravity_ = scene_.gravity;
  skin_ = scene_.neighbor.skin;
  max_overlap_ = scene_.safety.max_overlap;
  verlet_ = scene_.time.integrator != IntegratorKind::kSemiImplicitEuler;
  gear_ = scene_.time.integrator == IntegratorKind::kGear4;
  pair_model_ = LinearSpringDashpot::from(scene_.contact);
  wall_model_ = LinearSpringDashpot::from(scene_.wall);
  const auto has_friction = [](const ContactParams& c) {
    return c.mu > 0.0 && (c.k_t > 0.0 || c.gamma_t > 0.0);
  };
  friction_ = has_friction(scene_.contact) || has_friction(scene_.wall);

  drive_.width = scene_.box.width;
  drive_.height = scene_.box.height;
  drive_.amplitude = derived_.amplitude;
  drive_.omega = scene_.drive.omega;
  drive_.phase = scene_.drive.phase;
  drive_.ramp_time = scene_.drive.ramp_periods * derived_.period;
  drive_.move_side_walls = scene_.drive.move_side_walls;

  const double density = scene_.particles.density;
  double r_max = 0.0;
  for (const auto& d : disks) {
    const double mass = density * M_PI * d.diameter * d.diameter / 4.0;
    p_.push_back(d.x, d.z, d.vx, d.vz, d.omega, d.diameter, mass, d.tracer ? kTracer : 0);
    r_max = std::max(r_max, 0.5 * d.diameter);
  }
  const std::size_t n = p_.size();
  // The grid covers the box over its whole stroke.
  const double a = std::fabs(drive_.amplitude);
  cells_.configure(-0.5 * drive_.width, 0.5 * drive_.width, -0.5 * drive_.height - a - 1.0,
                   0.5 * drive_.height + a + 1.0, 2.0 * r_max + skin_);
  history_.set_threads(threads_);
  for (int t = 0; t < history_.shards(); ++t) history_.shard(t).reserve(4 * n / threads_ + 16);
  slots_.assign(static_cast<std::size_t>(threads_), ThreadSlot{});
  barrier_.reset(threads_);
  for (int b = 0; b < 2; ++b) {
    xi_[b].reserve(4 * n);
    stamp_[b].reserve(4 * n);
  }
  pair_force_.reserve(8 * n);
  rebuild(true);
  rebuilds_ = 0;
  // Forces at t = 0 for the first half kick; the springs are not advanced by it.
  evaluate_all_forces(false);
}

void Simulation::rebuild(bool resort) { rebuild_impl(resort, parity_, tick_); }

void Simulation::rebuild_impl(bool resort, int q, std::uint32_t tick) {
  const std::size_t n = p_.size();
  if (friction_) {
    // Harvest the live springs, keyed by original ids. Shard choice does not
    // affect lookups, so one shard serves when this runs inside the step region.
    HistoryShard& shard = history_.shard(0);
    for (int t = 0; t < history_.shards(); ++t) history_.shard(t).clear();
    const std::size_t pairs = list_.pair_count();
    const auto& first = list_.first();
    const auto& second = list_.second();
    for (std::size_t k = 0; k < pairs; ++k)
      if (stamp_[q][k] == tick && xi_[q][k] != 0.0)
        shard.insert(pair_key(p_.id[first[k]], p_.id[second[k]]), xi_[q][k]);
  }
  if (resort) {
    cells_.build(p_.x.data(), p_.z.data(), n);
    p_.permute(cells_.order(), scratch_d_, scratch_i_, scratch_u8_);
    rebuilds_since_resort_ = 0;
  }
  list_.build(p_.x.data(), p_.z.data(), p_.radius.data(), n, skin_, cells_);
  const std::size_t pairs = list_.pair_count();
  for (int b = 0; b < 2; ++b) {
    xi_[b].resize(pairs);
    stamp_[b].assign(pairs, tick - 1);
  }
  pair_force_.resize(2 * pairs);
  if (friction_ && history_.size() > 0) {
    const auto& first = list_.first();
    const auto& second = list_.second();
    for (std::size_t k = 0; k < pairs; ++k) {
      double s = 0.0;
      if (history_.find(pair_key(p_.id[first[k]], p_.id[second[k]]), s)) {
        xi_[q][k] = s;
        stamp_[q][k] = tick;
      }
    }
  }
  std::copy(p_.x.begin(), p_.x.end(), p_.x0.begin());
  std::copy(p_.z.begin(), p_.z.end(), p_.z0.begin());
  split_work();
  ++rebuilds_;
  ++rebuilds_since_resort_;
}

// Threads get contiguous slot ranges (slots are sorted by cell, so these are
// height slabs) of about equal work: a disk costs its list entries plus a few.
void Simulation::split_work() {
  const std::size_t n = p_.size();
  chunk_.assign(static_cast<std::size_t>(threads_) + 1, n);
  chunk_[0] = 0;
  const auto& row = list_.row_start();
  const double total = static_cast<double>(row[n]) + 4.0 * static_cast<double>(n);
  std::size_t i = 0;
  for (int t = 1; t < threads_; ++t) {
    const double target = total * t / threads_;
    while (i < n && static_cast<double>(row[i]) + 4.0 * static_cast<double>(i) < target) ++i;
    chunk_[static_cast<std::size_t>(t)] = i;
  }
}

// Pass 1 of the forces: every pair of the half list whose first disk is in the
// caller's slot range is evaluated once, and its force on each of its two disks
// (+-(f_n n + f_t t)) and the tangential force f_t are stored for both sides, so
// that pass 2 only adds. A pair out of contact stores zeros. Only the owner of a
// pair writes its spring, into the buffer of the next parity, stamped with the
// tick it is valid for.
template <bool kFriction, bool kCommit>
void Simulation::pair_forces(std::size_t pa, std::size_t pb, int q, std::uint32_t tick,
                             Fault& fault) noexcept {
  const double dt = dt_, max_overlap = max_overlap_;
  const LinearSpringDashpot pm = pair_model_;
  const double* __restrict x = p_.x.data();
  const double* __restrict z = p_.z.data();
  const double* __restrict vx = p_.vx.data();
  const double* __restrict vz = p_.vz.data();
  const double* __restrict om = p_.omega.data();
  const double* __restrict rad = p_.radius.data();
  const double* __restrict inv_m = p_.inv_mass.data();
  const std::int32_t* __restrict id = p_.id.data();
  const std::int32_t* __restrict first = list_.first().data();
  const std::int32_t* __restrict second = list_.second().data();
  const double* __restrict xi_old = xi_[q].data();
  const std::uint32_t* __restrict stamp_old = stamp_[q].data();
  double* __restrict xi_new = xi_[q ^ 1].data();
  std::uint32_t* __restrict stamp_new = stamp_[q ^ 1].data();
  PairForce* __restrict pf = pair_force_.data();

  for (std::size_t p = pa; p < pb; ++p) {
    const auto a = static_cast<std::size_t>(first[p]), c = static_cast<std::size_t>(second[p]);
    const double rx = x[a] - x[c], rz = z[a] - z[c];
    const double d = rad[a] + rad[c];
    const double r2 = rx * rx + rz * rz;
    if (r2 >= d * d) {
      pf[2 * p] = PairForce{};
      pf[2 * p + 1] = PairForce{};
      continue;
    }
    const double r = std::sqrt(r2), inv_r = 1.0 / r;
    ContactGeometry geo;
    geo.nx = rx * inv_r;
    geo.nz = rz * inv_r;
    geo.delta = d - r;
    if (geo.delta > max_overlap * d) record(fault, Fault::kOverlap, id[a], geo.delta / d);
    const double dvx = vx[a] - vx[c], dvz = vz[a] - vz[c];
    geo.v_n = dvx * geo.nx + dvz * geo.nz;
    geo.m_eff = 1.0 / (inv_m[a] + inv_m[c]);
    double f_n, f_t = 0.0;
    if constexpr (kFriction) {
      geo.v_t = -dvx * geo.nz + dvz * geo.nx - (rad[a] * om[a] + rad[c] * om[c]);
      double spring = stamp_old[p] == tick ? xi_old[p] : 0.0;
      const ContactForce cf = pm.evaluate(geo, spring, dt);
      if constexpr (kCommit) {
        xi_new[p] = spring;
        stamp_new[p] = tick + 1;
      }
      f_n = cf.f_n;
      f_t = cf.f_t;
    } else {
      f_n = pm.normal(geo);
    }
    const double px = f_n * geo.nx - f_t * geo.nz, pz = f_n * geo.nz + f_t * geo.nx;
    pf[2 * p] = PairForce{px, pz, f_t};
    pf[2 * p + 1] = PairForce{-px, -pz, f_t};
  }
}

// Pass 2: the force and torque on each disk of lo..hi: gravity, its pairs in row
// order (torque -R_i f_t on both disks of a pair, SPEC.md), then the walls. Each
// disk's sum has a fixed order whatever the thread split, and only the disk's own
// thread writes it.
template <bool kFriction, bool kCommit>
void Simulation::disk_forces(std::size_t lo, std::size_t hi, double time, Fault& fault) noexcept {
  const BoxState b = drive_.at(time);
  const double dt = dt_, g = gravity_, max_overlap = max_overlap_;
  const LinearSpringDashpot wm = wall_model_;
  const double* __restrict x = p_.x.data();
  const double* __restrict z = p_.z.data();
  const double* __restrict vx = p_.vx.data();
  const double* __restrict vz = p_.vz.data();
  const double* __restrict om = p_.omega.data();
  const double* __restrict rad = p_.radius.data();
  const double* __restrict mass = p_.mass.data();
  const std::int32_t* __restrict id = p_.id.data();
  std::uint8_t* __restrict flags = p_.flags.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tq = p_.torque.data();
  double* wall_xi[4] = {p_.wall_xi[0].data(), p_.wall_xi[1].data(), p_.wall_xi[2].data(),
                        p_.wall_xi[3].data()};
  const std::int32_t* __restrict row = list_.row_start().data();
  const std::int32_t* __restrict side = list_.side_of_entry().data();
  const PairForce* __restrict pf = pair_force_.data();

  for (std::size_t i = lo; i < hi; ++i) {
    const double xi = x[i], zi = z[i], ri = rad[i], vxi = vx[i], vzi = vz[i];
    double f_x = 0.0, f_z = -g * mass[i], sum_t = 0.0;
    for (std::int32_t e = row[i]; e < row[i + 1]; ++e) {
      const PairForce& f = pf[side[e]];
      f_x += f.fx;
      f_z += f.fz;
      if constexpr (kFriction) sum_t += f.ft;
    }
    double torque = -ri * sum_t;

    // Walls: one test for the common case of a disk clear of all four.
    const double gap = std::min(std::min(xi - b.x_left, b.x_right - xi),
                                std::min(zi - b.z_bottom, b.z_lid - zi)) - ri;
    if (!(gap > 0.0) || (kFriction && (flags[i] & kWallSpring))) {
      if (!(gap >= -ri)) {  // centre outside the box, or not a number
        const bool finite = std::isfinite(xi) && std::isfinite(zi);
        record(fault, finite ? Fault::kEscaped : Fault::kNotFinite, id[i],
               std::isfinite(xi) ? zi : xi);
      }
      bool live = false;
      // A wall with inward normal (nx, nz) and velocity (0, vz_wall) at overlap delta.
      const auto wall = [&](int w, double delta, double nx, double nz, double vz_wall) {
        if (delta <= 0.0) {
          if (kFriction && kCommit) wall_xi[w][i] = 0.0;
          return;
        }
        if (delta > max_overlap * 2.0 * ri) record(fault, Fault::kOverlap, id[i], delta / (2.0 * ri));
        ContactGeometry geo;
        geo.nx = nx;
        geo.nz = nz;
        geo.delta = delta;
        const double dvz = vzi - vz_wall;
        geo.v_n = vxi * nx + dvz * nz;
        geo.m_eff = mass[i];
        double f_n, f_t = 0.0;
        if constexpr (kFriction) {
          geo.v_t = -vxi * nz + dvz * nx - ri * om[i];
          double spring = wall_xi[w][i];
          const ContactForce cf = wm.evaluate(geo, spring, dt);
          if (kCommit) wall_xi[w][i] = spring;
          live = live || spring != 0.0;
          f_n = cf.f_n;
          f_t = cf.f_t;
          torque -= ri * f_t;
        } else {
          f_n = wm.normal(geo);
        }
        f_x += f_n * nx - f_t * nz;
        f_z += f_n * nz + f_t * nx;
      };
      wall(kLeft, ri - (xi - b.x_left), 1.0, 0.0, b.vz_sides);
      wall(kRight, ri - (b.x_right - xi), -1.0, 0.0, b.vz_sides);
      wall(kBottom, ri - (zi - b.z_bottom), 0.0, 1.0, b.vz_bottom);
      wall(kLid, ri - (b.z_lid - zi), 0.0, -1.0, b.vz_lid);
      if (kFriction && kCommit)
        flags[i] = live ? (flags[i] | kWallSpring) : (flags[i] & ~kWallSpring);
    }

    fx[i] = f_x;
    fz[i] = f_z;
    if constexpr (kFriction) tq[i] = torque;
  }
}

void Simulation::evaluate_all_forces(bool commit) {
  Fault fault;
  const std::size_t n = p_.size(), pairs = list_.pair_count();
  if (friction_) {
    if (commit) {
      pair_forces<true, true>(0, pairs, parity_, tick_, fault);
      disk_forces<true, true>(0, n, time_, fault);
      parity_ ^= 1;
      ++tick_;
    } else {
      pair_forces<true, false>(0, pairs, parity_, tick_, fault);
      disk_forces<true, false>(0, n, time_, fault);
    }
  } else {
    pair_forces<false, false>(0, pairs, parity_, tick_, fault);
    disk_forces<false, false>(0, n, time_, fault);
  }
  if (fault.kind != Fault::kNone) raise(fault);
}

// Velocity Verlet (kick-drift-kick): v += F dt/2m, x += v dt, F(x, v), v += F dt/2m.
// The damping and friction forces depend on velocity; they are evaluated with the
// half-step velocity v(t + dt/2), which keeps the scheme explicit and is first order
// in the damping term only (the contact time and restitution tests bound its effect).
// The tangential spring advances once per step, inside the force evaluation.
// Within a batch the closing half kick of one step and the opening half kick of
// the next run in the pass that sums the forces, as two separate additions: the
// same bits as stepping one at a time. Semi-implicit Euler: v += F(x, v) dt/m, x += v dt.
void Simulation::run_batch(int tid, std::int64_t steps, std::int64_t& done) {
  const double dt = dt_, kick = verlet_ ? 0.5 * dt_ : dt_;
  const bool spin = friction_;
  double* __restrict x = p_.x.data();
  double* __restrict z = p_.z.data();
  double* __restrict vx = p_.vx.data();
  double* __restrict vz = p_.vz.data();
  double* __restrict om = p_.omega.data();
  const double* __restrict fx = p_.fx.data();
  const double* __restrict fz = p_.fz.data();
  const double* __restrict tq = p_.torque.data();
  const double* __restrict inv_m = p_.inv_mass.data();
  const double* __restrict inv_i = p_.inv_inertia.data();
  const double limit = 0.25 * skin_ * skin_;
  ThreadSlot& slot = slots_[static_cast<std::size_t>(tid)];
  bool sense = false;
  const std::int64_t step0 = step_;
  int q = parity_;
  std::uint32_t tick = tick_;
  const auto t = static_cast<std::size_t>(tid);

  // Opening kick (once, or twice to close the previous step too) and drift.
  const auto kick_drift = [&](bool close_previous) {
    double max_d2 = 0.0;
    const double* __restrict x0 = p_.x0.data();
    const double* __restrict z0 = p_.z0.data();
    for (std::size_t i = chunk_[t]; i < chunk_[t + 1]; ++i) {
      const double ax = fx[i] * inv_m[i], az = fz[i] * inv_m[i];
      double ux = vx[i], uz = vz[i];
      if (close_previous) {
        ux += ax * kick;
        uz += az * kick;
      }
      ux += ax * kick;
      uz += az * kick;
      vx[i] = ux;
      vz[i] = uz;
      if (spin) {
        const double alpha = tq[i] * inv_i[i];
        double w = om[i];
        if (close_previous) w += alpha * kick;
        om[i] = w + alpha * kick;
      }
      x[i] += ux * dt;
      z[i] += uz * dt;
      const double dx = x[i] - x0[i], dz = z[i] - z0[i];
      max_d2 = std::max(max_d2, dx * dx + dz * dz);
    }
    slot.max_d2 = max_d2;
  };

  // Faults are read only where no thread can be writing them: the disk pass's
  // after the barrier that follows it, the pair pass's after the next one.
  const auto any_fault = [&](Fault ThreadSlot::*which) {
    for (const auto& other : slots_)
      if ((other.*which).kind != Fault::kNone) return true;
    return false;
  };
  kick_drift(false);
  for (std::int64_t s = 0; s < steps; ++s) {
    barrier_.wait(sense);
    if (any_fault(&ThreadSlot::disk_fault)) {  // the previous step's disk pass failed
      if (tid == 0) done = s;
      return;
    }
    double worst = 0.0;
    for (const auto& other : slots_) worst = std::max(worst, other.max_d2);
    // A NaN displacement compares false here; the disk pass catches it.
    if (worst > limit) {
      barrier_.wait(sense);  // everyone has read the maxima before they change
      if (tid == 0) {
        const int every = scene_.neighbor.resort_every;
        rebuild_impl(every > 0 && rebuilds_since_resort_ >= every, q, tick);
      }
      barrier_.wait(sense);
    }
    const double time = static_cast<double>(step0 + s + 1) * dt;
    const auto& half = list_.half_start();
    const auto pa = static_cast<std::size_t>(half[chunk_[t]]);
    const auto pb = static_cast<std::size_t>(half[chunk_[t + 1]]);
    if (friction_)
      pair_forces<true, true>(pa, pb, q, tick, slot.pair_fault);
    else
      pair_forces<false, false>(pa, pb, q, tick, slot.pair_fault);
    barrier_.wait(sense);
    if (any_fault(&ThreadSlot::pair_fault)) {
      if (tid == 0) done = s + 1;
      return;
    }
    if (friction_) {
      disk_forces<true, true>(chunk_[t], chunk_[t + 1], time, slot.disk_fault);
      q ^= 1;
      ++tick;
    } else {
      disk_forces<false, false>(chunk_[t], chunk_[t + 1], time, slot.disk_fault);
    }
    if (s + 1 < steps) kick_drift(verlet_);
  }
  barrier_.wait(sense);
  if (tid == 0) done = steps;
  if (any_fault(&ThreadSlot::disk_fault)) return;
  // Closing half kick of the last step: the state is synchronised again.
  if (verlet_) {
    for (std::size_t i = chunk_[t]; i < chunk_[t + 1]; ++i) {
      vx[i] += fx[i] * inv_m[i] * kick;
      vz[i] += fz[i] * inv_m[i] * kick;
      if (spin) om[i] += tq[i] * inv_i[i] * kick;
    }
  }
}

void Simulation::step() { advance(1); }

void Simulation::advance(std::int64_t steps) {
  if (steps <= 0) return;
  if (gear_) { advance_gear(steps); return; }
  for (auto& slot : slots_) slot = ThreadSlot{};
  barrier_.reset(threads_);  // each thread's sense starts false in run_batch
  std::int64_t done = 0;
  if (threads_ == 1) {
    run_batch(0, steps, done);
  } else {
#pragma omp parallel num_threads(threads_)
    run_batch(omp_get_thread_num(), steps, done);
  }
  step_ += done;
  time_ = static_cast<double>(step_) * dt_;
  if (friction_) {
    parity_ = static_cast<int>((parity_ + done) & 1);
    tick_ += static_cast<std::uint32_t>(done);
  }
  Fault worst;
  for (const auto& slot : slots_)
    for (const Fault& f : {slot.pair_fault, slot.disk_fault})
      if (f.kind != Fault::kNone && (worst.kind == Fault::kNone || f.id < worst.id)) worst = f;
  if (worst.kind != Fault::kNone) raise(worst);
}

void Simulation::raise(const Fault& f) const {
  std::ostringstream msg;
  msg.precision(9);
  msg << "step " << step_ << " (t = " << time_ << "): disk " << f.id << ": ";
  switch (f.kind) {
    case Fault::kNotFinite:
      msg << "position is not finite (" << f.value << ")";
      break;
    case Fault::kEscaped:
      msg << "left the box (x or z = " << f.value << ")";
      break;
    case Fault::kOverlap:
      msg << "overlap " << f.value << " of the contact diameter exceeds safety.max_overlap = "
          << max_overlap_;
      break;
    case Fault::kNone:
      break;
  }
  throw SimulationError(msg.str());
}

double Simulation::tangential_spring(std::int32_t id_a, std::int32_t id_b) const {
  const auto& first = list_.first();
  const auto& second = list_.second();
  const std::uint64_t key = pair_key(id_a, id_b);
  for (std::size_t k = 0; k < list_.pair_count(); ++k)
    if (pair_key(p_.id[first[k]], p_.id[second[k]]) == key)
      return spring_valid(k) ? xi_[parity_][k] : 0.0;
  return 0.0;
}

double Simulation::wall_spring(std::int32_t id, Wall wall) const {
  for (std::size_t k = 0; k < p_.size(); ++k)
    if (p_.id[k] == id) return p_.wall_xi[wall][k];
  return 0.0;
}

std::size_t Simulation::contact_count() const {
  std::size_t c = 0;
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < list_.pair_count(); ++k) {
    const auto a = static_cast<std::size_t>(first[k]), b = static_cast<std::size_t>(second[k]);
    const double rx = p_.x[a] - p_.x[b], rz = p_.z[a] - p_.z[b], d = p_.radius[a] + p_.radius[b];
    if (rx * rx + rz * rz < d * d) ++c;
  }
  return c;
}

void Simulation::fill_snapshot(Snapshot& s) const {
  const std::size_t n = p_.size();
  const BoxState b = box();
  s.step = step_;
  s.time = time_;
  s.z_bottom = b.z_bottom;
  s.z_lid = b.z_lid;
  s.box_width = drive_.width;
  for (auto* c : {&s.x, &s.z, &s.vx, &s.vz, &s.omega, &s.radius, &s.mass}) c->resize(n);
  s.flags.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(p_.id[k]);
    s.x[i] = p_.x[k];
    s.z[i] = p_.z[k];
    s.vx[i] = p_.vx[k];
    s.vz[i] = p_.vz[k];
    s.omega[i] = p_.omega[k];
    s.radius[i] = p_.radius[k];
    s.mass[i] = p_.mass[k];
    s.flags[i] = p_.flags[k];
  }
}

Snapshot Simulation::snapshot() const {
  Snapshot s;
  fill_snapshot(s);
  return s;
}

double Simulation::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t k = 0; k < p_.size(); ++k) {
    const double m = p_.mass[k], inertia = 1.0 / p_.inv_inertia[k];
    e += 0.5 * m * (p_.vx[k] * p_.vx[k] + p_.vz[k] * p_.vz[k]) +
         0.5 * inertia * p_.omega[k] * p_.omega[k];
  }
  return e;
}

double Simulation::potential_energy() const {
  const BoxState b = box();
  double e = 0.0;
  const auto spring = [](const ContactParams& c, double delta, double xi) {
    return 0.5 * c.k_n * delta * delta + 0.5 * c.k_t * xi * xi;
  };
  for (std::size_t k = 0; k < p_.size(); ++k) {
    const double r = p_.radius[k];
    e += gravity_ * p_.z[k] * p_.mass[k];
    const double overlap[4] = {r - (p_.x[k] - b.x_left), r - (b.x_right - p_.x[k]),
                               r - (p_.z[k] - b.z_bottom), r - (b.z_lid - p_.z[k])};
    for (int w = 0; w < 4; ++w)
      if (overlap[w] > 0) e += spring(scene_.wall, overlap[w], p_.wall_xi[w][k]);
  }
  const auto& first = list_.first();
  const auto& second = list_.second();
  for (std::size_t k = 0; k < list_.pair_count(); ++k) {
    const auto a = static_cast<std::size_t>(first[k]), c = static_cast<std::size_t>(second[k]);
    const double rx = p_.x[a] - p_.x[c], rz = p_.z[a] - p_.z[c], d = p_.radius[a] + p_.radius[c];
    const double r = std::sqrt(rx * rx + rz * rz);
    if (r < d) e += spring(scene_.contact, d - r, spring_valid(k) ? xi_[parity_][k] : 0.0);
  }
  return e;
}

std::size_t Simulation::bytes() const noexcept {
  return p_.bytes() + cells_.bytes() + list_.bytes() + history_.bytes() +
         (xi_[0].capacity() + xi_[1].capacity()) * sizeof(double) +
         (stamp_[0].capacity() + stamp_[1].capacity()) * sizeof(std::uint32_t) +
         pair_force_.capacity() * sizeof(PairForce) +
         slots_.capacity() * sizeof(ThreadSlot);
}

}  // namespace vibrodem
