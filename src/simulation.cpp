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
  faults_.assign(static_cast<std::size_t>(threads_), Fault{});
  rebuild(true);
  rebuilds_ = 0;
  // Forces at t = 0 for the first half kick; the springs are not advanced by it.
  if (friction_)
    compute_forces<true>(false);
  else
    compute_forces<false>(false);
}

void Simulation::rebuild(bool resort) {
  const std::size_t n = p_.size();
  if (friction_) {
    // Harvest the live springs into the shards: thread t scans its own chunk of pairs.
    const double* xi = xi_[cur_].data();
    const std::size_t pairs = list_.pair_count();
    const auto& first = list_.first();
    const auto& second = list_.second();
    const auto* id = p_.id.data();
#pragma omp parallel num_threads(threads_)
    {
      HistoryShard& shard = history_.shard(omp_get_thread_num());
      shard.clear();
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < pairs; ++k)
        if (xi[k] != 0.0) shard.insert(pair_key(id[first[k]], id[second[k]]), xi[k]);
    }
  }
  if (resort) {
    cells_.build(p_.x.data(), p_.z.data(), n);
    p_.permute(cells_.order(), scratch_d_, scratch_i_, scratch_u8_);
    rebuilds_since_resort_ = 0;
  }
  list_.build(p_.x.data(), p_.z.data(), p_.radius.data(), n, skin_, cells_);
  const std::size_t pairs = list_.pair_count();
  for (auto& buf : xi_) buf.resize(pairs);
  double* xi = xi_[cur_].data();
  if (friction_) {
    const auto& first = list_.first();
    const auto& second = list_.second();
    const auto* id = p_.id.data();
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::size_t k = 0; k < pairs; ++k) {
      double s = 0.0;
      history_.find(pair_key(id[first[k]], id[second[k]]), s);
      xi[k] = s;
    }
  }
  std::copy(p_.x.begin(), p_.x.end(), p_.x0.begin());
  std::copy(p_.z.begin(), p_.z.end(), p_.z0.begin());
  ++rebuilds_;
  ++rebuilds_since_resort_;
}

// Forces and torques on every disk: gravity, the four walls, then the disk's
// partners in row order. Each pair is evaluated from its lower slot a (so both
// rows compute the same bits) and only the row of a stores the new spring.
template <bool kFriction>
void Simulation::compute_forces(bool commit) {
  const std::size_t n = p_.size();
  const BoxState b = drive_.at(time_);
  const double dt = dt_, g = gravity_, max_overlap = max_overlap_;
  const LinearSpringDashpot pm = pair_model_, wm = wall_model_;
  const double *x = p_.x.data(), *z = p_.z.data(), *vx = p_.vx.data(), *vz = p_.vz.data();
  const double *om = p_.omega.data(), *rad = p_.radius.data(), *inv_m = p_.inv_mass.data();
  const std::int32_t* id = p_.id.data();
  double *fx = p_.fx.data(), *fz = p_.fz.data(), *tq = p_.torque.data();
  double* wall_xi[4] = {p_.wall_xi[0].data(), p_.wall_xi[1].data(), p_.wall_xi[2].data(),
                        p_.wall_xi[3].data()};
  const double* xi_old = xi_[cur_].data();
  double* xi_new = xi_[cur_ ^ 1].data();
  const std::int32_t* row = list_.row_start().data();
  const std::int32_t* partner = list_.partner().data();
  const std::int32_t* pair = list_.pair_of_entry().data();
  for (auto& f : faults_) f = Fault{};

#pragma omp parallel num_threads(threads_)
  {
    Fault& fault = faults_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double xi = x[i], zi = z[i], ri = rad[i];
      if (!(xi >= b.x_left && xi <= b.x_right && zi >= b.z_bottom && zi <= b.z_lid)) {
        const bool finite = std::isfinite(xi) && std::isfinite(zi);
        record(fault, finite ? Fault::kEscaped : Fault::kNotFinite, id[i],
               std::isfinite(xi) ? zi : xi);
      }
      const double m_i = 1.0 / inv_m[i];
      double f_x = 0.0, f_z = -g * m_i, torque = 0.0;

      for (std::int32_t e = row[i]; e < row[i + 1]; ++e) {
        const std::size_t j = static_cast<std::size_t>(partner[e]);
        const std::size_t a = std::min(i, j), c = std::max(i, j);
        const std::size_t p = static_cast<std::size_t>(pair[e]);
        const double rx = x[a] - x[c], rz = z[a] - z[c];
        const double d = rad[a] + rad[c];
        const double r2 = rx * rx + rz * rz;
        if (r2 >= d * d) {
          if (kFriction && commit && i == a) xi_new[p] = 0.0;
          continue;
        }
        const double r = std::sqrt(r2);
        ContactGeometry geo;
        geo.nx = rx / r;
        geo.nz = rz / r;
        geo.delta = d - r;
        if (geo.delta > max_overlap * d) record(fault, Fault::kOverlap, id[i], geo.delta / d);
        const double dvx = vx[a] - vx[c], dvz = vz[a] - vz[c];
        geo.v_n = dvx * geo.nx + dvz * geo.nz;
        geo.m_eff = 1.0 / (inv_m[a] + inv_m[c]);
        double f_n, f_t = 0.0;
        if constexpr (kFriction) {
          geo.v_t = -dvx * geo.nz + dvz * geo.nx - (rad[a] * om[a] + rad[c] * om[c]);
          double spring = xi_old[p];
          const ContactForce cf = pm.evaluate(geo, spring, dt);
          if (commit && i == a) xi_new[p] = spring;
          f_n = cf.f_n;
          f_t = cf.f_t;
        } else {
          f_n = pm.normal(geo);
        }
        const double px = f_n * geo.nx - f_t * geo.nz, pz = f_n * geo.nz + f_t * geo.nx;
        if (i == a) {
          f_x += px;
          f_z += pz;
        } else {
          f_x -= px;
          f_z -= pz;
        }
        if constexpr (kFriction) torque -= ri * f_t;
      }

      // A wall with inward normal (nx, nz) and velocity (0, vz_wall) at overlap delta.
      const auto wall = [&](int w, double delta, double nx, double nz, double vz_wall) {
        if (delta <= 0.0) {
          if (kFriction && commit) wall_xi[w][i] = 0.0;
          return;
        }
        if (delta > max_overlap * 2.0 * ri) record(fault, Fault::kOverlap, id[i], delta / (2.0 * ri));
        ContactGeometry geo;
        geo.nx = nx;
        geo.nz = nz;
        geo.delta = delta;
        const double dvz = vz[i] - vz_wall;
        geo.v_n = vx[i] * nx + dvz * nz;
        geo.m_eff = m_i;
        double f_n, f_t = 0.0;
        if constexpr (kFriction) {
          geo.v_t = -vx[i] * nz + dvz * nx - ri * om[i];
          double spring = wall_xi[w][i];
          const ContactForce cf = wm.evaluate(geo, spring, dt);
          if (commit) wall_xi[w][i] = spring;
          f_n = cf.f_n;
          f_t = cf.f_t;
        } else {
          f_n = wm.normal(geo);
        }
        f_x += f_n * nx - f_t * nz;
        f_z += f_n * nz + f_t * nx;
        if constexpr (kFriction) torque -= ri * f_t;
      };
      wall(kLeft, ri - (xi - b.x_left), 1.0, 0.0, b.vz_sides);
      wall(kRight, ri - (b.x_right - xi), -1.0, 0.0, b.vz_sides);
      wall(kBottom, ri - (zi - b.z_bottom), 0.0, 1.0, b.vz_bottom);
      wall(kLid, ri - (b.z_lid - zi), 0.0, -1.0, b.vz_lid);

      fx[i] = f_x;
      fz[i] = f_z;
      if constexpr (kFriction) tq[i] = torque;
    }
  }
  if (kFriction && commit) cur_ ^= 1;
  Fault worst;
  for (const auto& f : faults_)
    if (f.kind != Fault::kNone && (worst.kind == Fault::kNone || f.id < worst.id)) worst = f;
  if (worst.kind != Fault::kNone) raise(worst, "force evaluation");
}

void Simulation::forces() {
  if (friction_)
    compute_forces<true>(true);
  else
    compute_forces<false>(true);
}

// Velocity Verlet (kick-drift-kick): v += F dt/2m, x += v dt, F(x, v), v += F dt/2m.
// The damping and friction forces depend on velocity; they are evaluated with the
// half-step velocity v(t + dt/2), which keeps the scheme explicit and is first order
// in the damping term only (the contact time and restitution tests bound its effect).
// The tangential spring advances once per step, inside the force evaluation.
// Semi-implicit Euler: v += F(x, v) dt/m, x += v dt.
void Simulation::step() {
  const std::size_t n = p_.size();
  const bool verlet = scene_.time.integrator != IntegratorKind::kSemiImplicitEuler;
  const double kick = verlet ? 0.5 * dt_ : dt_, dt = dt_;
  const bool spin = friction_;
  double *x = p_.x.data(), *z = p_.z.data(), *vx = p_.vx.data(), *vz = p_.vz.data();
  double *om = p_.omega.data();
  const double *fx = p_.fx.data(), *fz = p_.fz.data(), *tq = p_.torque.data();
  const double *inv_m = p_.inv_mass.data(), *inv_i = p_.inv_inertia.data();
  const double *x0 = p_.x0.data(), *z0 = p_.z0.data();
  double max_d2 = 0.0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : max_d2)
  for (std::size_t i = 0; i < n; ++i) {
    vx[i] += fx[i] * inv_m[i] * kick;
    vz[i] += fz[i] * inv_m[i] * kick;
    if (spin) om[i] += tq[i] * inv_i[i] * kick;
    x[i] += vx[i] * dt;
    z[i] += vz[i] * dt;
    const double dx = x[i] - x0[i], dz = z[i] - z0[i];
    max_d2 = std::max(max_d2, dx * dx + dz * dz);
  }
  ++step_;
  time_ = static_cast<double>(step_) * dt_;
  // A NaN displacement compares false: it is caught by the force loop's box check.
  if (max_d2 > 0.25 * skin_ * skin_) {
    const int every = scene_.neighbor.resort_every;
    rebuild(every > 0 && rebuilds_since_resort_ >= every);
  }
  forces();
  if (verlet) {
#pragma omp parallel for num_threads(threads_) schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      vx[i] += fx[i] * inv_m[i] * kick;
      vz[i] += fz[i] * inv_m[i] * kick;
      if (spin) om[i] += tq[i] * inv_i[i] * kick;
    }
  }
}

void Simulation::advance(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) step();
}

void Simulation::raise(const Fault& f, const char* where) const {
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
  msg << " [" << where << "]";
  throw SimulationError(msg.str());
}

double Simulation::tangential_spring(std::int32_t id_a, std::int32_t id_b) const {
  const auto& first = list_.first();
  const auto& second = list_.second();
  const std::uint64_t key = pair_key(id_a, id_b);
  for (std::size_t k = 0; k < list_.pair_count(); ++k)
    if (pair_key(p_.id[first[k]], p_.id[second[k]]) == key) return xi_[cur_][k];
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
    s.mass[i] = 1.0 / p_.inv_mass[k];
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
    const double m = 1.0 / p_.inv_mass[k], inertia = 1.0 / p_.inv_inertia[k];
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
    e += gravity_ * p_.z[k] / p_.inv_mass[k];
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
    if (r < d) e += spring(scene_.contact, d - r, xi_[cur_][k]);
  }
  return e;
}

std::size_t Simulation::bytes() const noexcept {
  return p_.bytes() + cells_.bytes() + list_.bytes() + history_.bytes() +
         (xi_[0].capacity() + xi_[1].capacity()) * sizeof(double);
}

}  // namespace vibrodem
