// Simulation: time stepping, force evaluation, neighbour rebuilds and fault checks of one bed.
#include "vibrodem/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "vibrodem/initial_state.hpp"
#include "pair_gather.hpp"

namespace vibrodem {

namespace {

// Bands of the force split: a power of two near N/200 (at most 16), so a band holds
// some hundreds of disks and the pairs crossing band edges stay a few per cent. It
// depends on N only: the sums, and so the bits, do not depend on the thread count.
int band_count(std::size_t n) {
  int k = 1;
  while (k < 16 && static_cast<std::size_t>(2 * k) * 200 <= n) k *= 2;
  return k;
}

// std::min by value: the same choice (b < a ? b : a), but in a vectorised loop GCC
// turns std::min's reference result into selected addresses and hardware gathers.
inline double min_value(double a, double b) { return b < a ? b : a; }

int choose_threads(std::size_t n, int requested) {
  if (requested > 0) return requested;
  // Below 1600 disks a second thread lost in some runs (at 1200: 0.90x on a random
  // bed, docs/performance.md): the two vCPUs share a core's throughput, and the free
  // flight gains nothing from a second thread here. Threads beyond the bands would have
  // nothing to do.
  const int cores = std::max(1, omp_get_num_procs());
  return n >= 1600 ? std::min(cores, band_count(n)) : 1;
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
  uniform_ = UniformDisk{};
  if (n > 0) {
    uniform_.valid = true;
    for (std::size_t i = 1; i < n; ++i)
      uniform_.valid = uniform_.valid && p_.radius[i] == p_.radius[0] &&
                       p_.mass[i] == p_.mass[0] && p_.inv_mass[i] == p_.inv_mass[0] &&
                       p_.inv_inertia[i] == p_.inv_inertia[0];
    // The same expressions as the per-pair constants of split_work.
    uniform_.radius = p_.radius[0];
    uniform_.d = p_.radius[0] + p_.radius[0];
    uniform_.mass = p_.mass[0];
    uniform_.inv_mass = p_.inv_mass[0];
    uniform_.inv_inertia = p_.inv_inertia[0];
    uniform_.m_eff = 1.0 / (p_.inv_mass[0] + p_.inv_mass[0]);
  }
  // The grid covers the box over its whole stroke.
  const double a = std::fabs(drive_.amplitude);
  cells_.configure(-0.5 * drive_.width, 0.5 * drive_.width, -0.5 * drive_.height - a - 1.0,
                   0.5 * drive_.height + a + 1.0, 2.0 * r_max + skin_);
  history_.set_threads(threads_);
  for (int t = 0; t < history_.shards(); ++t) history_.shard(t).reserve(4 * n / threads_ + 16);
  slots_.assign(static_cast<std::size_t>(threads_), ThreadSlot{});
  pipeline_ = std::vector<PipelineFlag>(static_cast<std::size_t>(threads_));
  barrier_.reset(threads_);
  for (int b = 0; b < 2; ++b) {
    xi_[b].reserve(4 * n);
    stamp_[b].reserve(4 * n);
  }
  bands_ = band_count(n);
  pair_d_.reserve(4 * n);
  pair_meff_.reserve(4 * n);
  pair_ra_.reserve(4 * n);
  pair_rc_.reserve(4 * n);
  xz_.assign(2 * n, 0.0);
  vw_.assign(4 * n, 0.0);
  // A band's list holds about 2.9 pairs per disk (hexagonal packing: 3); room for 3.5
  // before a rebuild would have to grow a batch.
  batch_.assign(static_cast<std::size_t>(threads_), ContactBatch{});
  for (auto& batch : batch_) batch.reserve(7 * n / (2 * static_cast<std::size_t>(bands_)) + 64);
  for (auto& batch : batch_) batch.near_wall.assign(n + 1, 0);
  cross_.reserve(4 * n);
  cross_force_.reserve(n);
  cross_in_.reserve(n);
  recv_.reserve(n);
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
    sync_mirror(0, n);
    rebuilds_since_resort_ = 0;
  }
  list_.build(p_.x.data(), p_.z.data(), p_.radius.data(), n, skin_, cells_);
  const std::size_t pairs = list_.pair_count();
  for (int b = 0; b < 2; ++b) {
    xi_[b].resize(pairs);
    stamp_[b].assign(pairs, tick - 1);
  }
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

// Bands are contiguous slot ranges of about equal work (a disk costs its pairs plus
// a few), chosen from the list alone; threads take whole bands. Then the pairs that
// cross a band edge get their cross slots, in pair order, and each disk the list of
// cross slots it receives, again in pair order.
void Simulation::split_work() {
  const std::size_t n = p_.size(), pairs = list_.pair_count();
  const auto& half = list_.half_start();
  const auto& first = list_.first();
  const auto& second = list_.second();
  const auto k = static_cast<std::size_t>(bands_);
  band_.assign(k + 1, n);
  band_[0] = 0;
  const double total = static_cast<double>(half[n]) + 2.0 * static_cast<double>(n);
  std::size_t i = 0;
  for (std::size_t b = 1; b < k; ++b) {
    const double target = total * static_cast<double>(b) / static_cast<double>(k);
    while (i < n && static_cast<double>(half[i]) + 2.0 * static_cast<double>(i) < target) ++i;
    band_[b] = i;
  }
  thread_band_.assign(static_cast<std::size_t>(threads_) + 1, bands_);
  for (int t = 0; t <= threads_; ++t)
    thread_band_[static_cast<std::size_t>(t)] =
        static_cast<int>(static_cast<std::int64_t>(t) * bands_ / threads_);

  pair_d_.resize(pairs);
  pair_meff_.resize(pairs);
  pair_ra_.resize(pairs);
  pair_rc_.resize(pairs);
  std::size_t band_pairs = 0;
  for (std::size_t b = 0; b < k; ++b)
    band_pairs = std::max(band_pairs, static_cast<std::size_t>(half[band_[b + 1]] - half[band_[b]]));
  for (auto& batch : batch_) batch.resize(band_pairs);
  cross_.assign(pairs, -1);
  cross_band_.assign(k + 1, 0);
  cross_in_start_.assign(n + 1, 0);
  std::int32_t slots = 0;
  adjacent_ = true;
  for (std::size_t b = 0; b < k; ++b) {
    cross_band_[b] = static_cast<std::size_t>(slots);
    for (auto p = static_cast<std::size_t>(half[band_[b]]);
         p < static_cast<std::size_t>(half[band_[b + 1]]); ++p) {
      const auto a = static_cast<std::size_t>(first[p]), c = static_cast<std::size_t>(second[p]);
      pair_d_[p] = p_.radius[a] + p_.radius[c];
      pair_ra_[p] = p_.radius[a];
      pair_rc_[p] = p_.radius[c];
      pair_meff_[p] = 1.0 / (p_.inv_mass[a] + p_.inv_mass[c]);
      if (c >= band_[b + 1]) {
        if (b + 2 <= k && c >= band_[std::min(b + 2, k)]) adjacent_ = false;
        cross_[p] = slots++;
        ++cross_in_start_[c + 1];
      }
    }
  }
  cross_band_[k] = static_cast<std::size_t>(slots);
  for (std::size_t j = 0; j < n; ++j) cross_in_start_[j + 1] += cross_in_start_[j];
  recv_.clear();
  recv_band_.assign(k + 1, 0);
  for (std::size_t b = 0; b < k; ++b) {
    recv_band_[b] = recv_.size();
    for (std::size_t j = band_[b]; j < band_[b + 1]; ++j)
      if (cross_in_start_[j + 1] > cross_in_start_[j])
        recv_.push_back(static_cast<std::int32_t>(j));
  }
  recv_band_[k] = recv_.size();
  cross_force_.assign(static_cast<std::size_t>(slots), CrossForce{});
  cross_in_.resize(static_cast<std::size_t>(slots));
  std::vector<std::int32_t>& cursor = scratch_i_;
  cursor.assign(cross_in_start_.begin(), cross_in_start_.end() - 1);
  for (std::size_t p = 0; p < pairs; ++p)
    if (cross_[p] >= 0)
      cross_in_[static_cast<std::size_t>(cursor[static_cast<std::size_t>(second[p])]++)] =
          cross_[p];
}

// Pass 1 of the forces, over whole bands b0 .. b1: each band starts its disks from
// gravity, then evaluates its pairs in row order once each and adds the force
// (+-(f_n n + f_t t)) and torque (-R f_t, on both disks, SPEC.md) to both disks when
// they share the band; a pair into a later band stores its second disk's share in
// its cross slot (zero when out of contact) for the disk pass. Only the owner of a
// pair writes its spring, into the buffer of the next parity, stamped with the tick
// it is valid for, so pairs out of contact write nothing.
template <bool kFriction, bool kCommit, bool kUniform>
void Simulation::pair_forces(int b0, int b1, int q, std::uint32_t tick, ContactBatch& batch,
                             Fault& fault) noexcept {
  const double dt = dt_, max_overlap = max_overlap_, g = gravity_;
  const LinearSpringDashpot pm = pair_model_;
  const double* __restrict mass = p_.mass.data();
  const std::int32_t* __restrict id = p_.id.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tq = p_.torque.data();
  const std::int32_t* __restrict half = list_.half_start().data();
  const std::int32_t* __restrict cross = cross_.data();
  CrossForce* __restrict cf_out = cross_force_.data();
  double* __restrict xi_new = xi_[q ^ 1].data();
  std::uint32_t* __restrict stamp_new = stamp_[q ^ 1].data();
  const gather::PairColumns columns{list_.first().data(), list_.second().data(),
                                    pair_d_.data(),       pair_meff_.data(),
                                    pair_ra_.data(),      pair_rc_.data(),
                                    xi_[q].data(),        stamp_[q].data(),
                                    tick,                 uniform_.d};
  const UniformDisk u = uniform_;

  for (int b = b0; b < b1; ++b) {
    const std::size_t lo = band_[static_cast<std::size_t>(b)];
    const std::size_t hi = band_[static_cast<std::size_t>(b) + 1];
    for (std::size_t k = cross_band_[static_cast<std::size_t>(b)];
         k < cross_band_[static_cast<std::size_t>(b) + 1]; ++k)
      cf_out[k] = CrossForce{};
    for (std::size_t i = lo; i < hi; ++i) {
      fx[i] = 0.0;
      fz[i] = -g * (kUniform ? u.mass : mass[i]);
      if constexpr (kFriction) tq[i] = 0.0;
    }
    // Stage 1: which of the band's pairs touch, without a branch per pair (most do not
    // in flight, most do in the packed bed, and which ones is not predictable); the
    // touching ones are gathered into the batch with their relative kinematics.
    const auto p0 = static_cast<std::size_t>(half[lo]), p1 = static_cast<std::size_t>(half[hi]);
    const std::size_t m =
        gather::touching_pairs<kFriction, kUniform>(columns, xz_.data(), p0, p1, batch);
    const std::size_t m_pad = gather::pad<kFriction, kUniform>(batch, m);
    gather::relative_velocities<kFriction>(vw_.data(), m_pad, batch);
    // Stage 2: the contact law, lane-parallel over contiguous columns (no branches, no
    // stores to the disks), into per-contact results.
    double worst_overlap = 0.0;
    const double* __restrict in_rx = batch.rx.data();
    const double* __restrict in_rz = batch.rz.data();
    const double* __restrict in_d = batch.d.data();
    const double* __restrict in_meff = batch.m_eff.data();
    const double* __restrict in_ra = batch.r_a.data();
    const double* __restrict in_rc = batch.r_c.data();
    const double* __restrict in_xi = batch.spring.data();
    const double* __restrict in_dvx = batch.dvx.data();
    const double* __restrict in_dvz = batch.dvz.data();
    const double* __restrict in_spin = batch.spin.data();
    double* __restrict out_px = batch.px.data();
    double* __restrict out_pz = batch.pz.data();
    double* __restrict out_ta = batch.ta.data();
    double* __restrict out_tc = batch.tc.data();
    double* __restrict out_xi = batch.spring_new.data();
    double* __restrict out_ov = batch.overlap.data();
    {
#pragma omp simd reduction(max : worst_overlap)
      for (std::size_t k = 0; k < m_pad; ++k) {
        const double rx = in_rx[k], rz = in_rz[k], d = kUniform ? u.d : in_d[k];
        const double r = std::sqrt(rx * rx + rz * rz), inv_r = 1.0 / r;
        ContactGeometry geo;
        geo.nx = rx * inv_r;
        geo.nz = rz * inv_r;
        geo.delta = d - r;
        const double dvx = in_dvx[k], dvz = in_dvz[k];
        geo.v_n = dvx * geo.nx + dvz * geo.nz;
        geo.m_eff = kUniform ? u.m_eff : in_meff[k];
        double f_n, f_t = 0.0, spring = 0.0, ra = 0.0, rc = 0.0;
        if constexpr (kFriction) {
          ra = kUniform ? u.radius : in_ra[k];
          rc = kUniform ? u.radius : in_rc[k];
          geo.v_t = -dvx * geo.nz + dvz * geo.nx - in_spin[k];
          spring = in_xi[k];
          const ContactForce cf = pm.evaluate(geo, spring, dt);
          f_n = cf.f_n;
          f_t = cf.f_t;
        } else {
          f_n = pm.normal(geo);
        }
        out_px[k] = f_n * geo.nx - f_t * geo.nz;
        out_pz[k] = f_n * geo.nz + f_t * geo.nx;
        out_ta[k] = ra * f_t;
        out_tc[k] = rc * f_t;
        out_xi[k] = spring;
        // The overlap where it breaks safety.max_overlap (relative to d; divided by d
        // only when reported, in stage 3).
        const double ov = geo.delta > max_overlap * d ? geo.delta : 0.0;
        out_ov[k] = ov;
        worst_overlap = ov > worst_overlap ? ov : worst_overlap;
      }
    }
    // Stage 3: add the results to the disks in pair order, keep the springs.
    const std::int32_t* __restrict in_p = batch.pair.data();
    const std::int32_t* __restrict in_a = batch.a.data();
    const std::int32_t* __restrict in_c = batch.c.data();
    if (worst_overlap > 0.0) {  // (rare) some contact breaks safety.max_overlap
      for (std::size_t k = 0; k < m; ++k)
        if (out_ov[k] > 0.0)
          record(fault, Fault::kOverlap, id[in_a[k]], out_ov[k] / (kUniform ? u.d : in_d[k]));
    }
    for (std::size_t k = 0; k < m; ++k) {
      const auto p = static_cast<std::size_t>(in_p[k]);
      const auto a = static_cast<std::size_t>(in_a[k]), c = static_cast<std::size_t>(in_c[k]);
      const double px = out_px[k], pz = out_pz[k];
      fx[a] += px;
      fz[a] += pz;
      if constexpr (kFriction) {
        tq[a] -= out_ta[k];
        if constexpr (kCommit) {
          xi_new[p] = out_xi[k];
          stamp_new[p] = tick + 1;
        }
      }
      if (c < hi) {
        fx[c] -= px;
        fz[c] -= pz;
        if constexpr (kFriction) tq[c] -= out_tc[k];
      } else {
        cf_out[cross[p]] = CrossForce{-px, -pz, kFriction ? -out_tc[k] : 0.0};
      }
    }
  }
}

void Simulation::sync_mirror(std::size_t lo, std::size_t hi) noexcept {
  for (std::size_t i = lo; i < hi; ++i) {
    xz_[2 * i] = p_.x[i];
    xz_[2 * i + 1] = p_.z[i];
    vw_[4 * i] = p_.vx[i];
    vw_[4 * i + 1] = p_.vz[i];
    vw_[4 * i + 2] = p_.omega[i];
    vw_[4 * i + 3] = p_.radius[i];
  }
}

void Simulation::sync_columns(std::size_t lo, std::size_t hi) noexcept {
  for (std::size_t i = lo; i < hi; ++i) {
    p_.x[i] = xz_[2 * i];
    p_.z[i] = xz_[2 * i + 1];
    p_.vx[i] = vw_[4 * i];
    p_.vz[i] = vw_[4 * i + 1];
    p_.omega[i] = vw_[4 * i + 2];
  }
}

// Marks the disks of bands b0 .. b1 that the wall pass must visit at time t: clear of
// no wall, not finite, or holding a live wall spring. Lane-parallel; like every
// vectorised loop over disks here it runs band by band, so each disk takes the same
// lane (vector body or remainder) whatever the threads.
void Simulation::mark_near_walls(int b0, int b1, double t) noexcept {
  for (int bb = b0; bb < b1; ++bb)
    mark_near_walls_band(band_[static_cast<std::size_t>(bb)],
                         band_[static_cast<std::size_t>(bb) + 1], t);
}

void Simulation::mark_near_walls_band(std::size_t lo, std::size_t hi, double t) noexcept {
  const BoxState b = drive_.at(t);
  const double* __restrict x = p_.x.data();
  const double* __restrict z = p_.z.data();
  const double* __restrict rad = p_.radius.data();
  std::uint8_t* __restrict flags = p_.flags.data();
#pragma omp simd
  for (std::size_t i = lo; i < hi; ++i) {
    const double gap = min_value(min_value(x[i] - b.x_left, b.x_right - x[i]),
                                 min_value(z[i] - b.z_bottom, b.z_lid - z[i])) -
                       rad[i];
    const bool near = !(gap > 0.0) || (flags[i] & kWallSpring) != 0;
    flags[i] = static_cast<std::uint8_t>((flags[i] & ~kNearWall) | (near ? kNearWall : 0));
  }
}

// Pass 2, for the disks of bands b0 .. b1: the shares of pairs from earlier bands (in
// pair order), then the walls for the disks marked near one; then, with kKicks > 0,
// the kicks and the drift of velocity Verlet or semi-implicit Euler, the displacement
// since the list build, and the wall marks for the next step. b is the box at this
// step's time, nb at the next step's. Only the disk's own thread writes the disk. It
// reads and writes positions, velocities and spins in the mirrors xz_ and vw_.
template <bool kFriction, bool kCommit, int kKicks, bool kUniform>
void Simulation::disk_forces(int b0, int b1, const BoxState& b, const BoxState& nb,
                             std::int32_t* near, Fault& fault, double& max_d2) noexcept {
  const std::size_t lo = band_[static_cast<std::size_t>(b0)];
  const std::size_t hi = band_[static_cast<std::size_t>(b1)];
  const double dt = dt_, max_overlap = max_overlap_;
  const double kick = kKicks == 1 ? dt_ : 0.5 * dt_;
  const LinearSpringDashpot wm = wall_model_;
  // Positions, velocities and spins: the mirrors (the state inside a batch, see run_batch).
  const double* __restrict rad = p_.radius.data();
  const double* __restrict mass = p_.mass.data();
  const double* __restrict inv_m = p_.inv_mass.data();
  const double* __restrict inv_i = p_.inv_inertia.data();
  const double* __restrict x0 = p_.x0.data();
  const double* __restrict z0 = p_.z0.data();
  const std::int32_t* __restrict id = p_.id.data();
  std::uint8_t* __restrict flags = p_.flags.data();
  double* __restrict fx = p_.fx.data();
  double* __restrict fz = p_.fz.data();
  double* __restrict tq = p_.torque.data();
  double* wall_xi[4] = {p_.wall_xi[0].data(), p_.wall_xi[1].data(), p_.wall_xi[2].data(),
                        p_.wall_xi[3].data()};
  double* __restrict mxz = xz_.data();
  double* __restrict mvw = vw_.data();
  const std::int32_t* __restrict in_start = cross_in_start_.data();
  const std::int32_t* __restrict in = cross_in_.data();
  const CrossForce* __restrict cf_in = cross_force_.data();

  // Shares of pairs from earlier bands.
  for (std::size_t r = recv_band_[static_cast<std::size_t>(b0)];
       r < recv_band_[static_cast<std::size_t>(b1)]; ++r) {
    const auto i = static_cast<std::size_t>(recv_[r]);
    double f_x = fx[i], f_z = fz[i], torque = kFriction ? tq[i] : 0.0;
    for (std::int32_t e = in_start[i]; e < in_start[i + 1]; ++e) {
      const CrossForce& f = cf_in[in[e]];
      f_x += f.fx;
      f_z += f.fz;
      if constexpr (kFriction) torque += f.tq;
    }
    fx[i] = f_x;
    fz[i] = f_z;
    if constexpr (kFriction) tq[i] = torque;
  }

  // Walls, for the disks marked near one (a superset of those touching: a wall
  // that does not touch adds nothing). The marked disks are listed first without a
  // branch (a branch per disk mispredicts at every disk by a side wall).
  std::size_t marked = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    near[marked] = static_cast<std::int32_t>(i);
    marked += (flags[i] & kNearWall) != 0 ? 1 : 0;
  }
  for (std::size_t j = 0; j < marked; ++j) {
    const auto i = static_cast<std::size_t>(near[j]);
    const double xi = mxz[2 * i], zi = mxz[2 * i + 1], ri = rad[i];
    const double vxi = mvw[4 * i], vzi = mvw[4 * i + 1];
    double f_x = fx[i], f_z = fz[i], torque = kFriction ? tq[i] : 0.0;
    const double gap =
        std::min(std::min(xi - b.x_left, b.x_right - xi), std::min(zi - b.z_bottom, b.z_lid - zi)) -
        ri;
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
        geo.v_t = -vxi * nz + dvz * nx - ri * mvw[4 * i + 2];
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
    fx[i] = f_x;
    fz[i] = f_z;
    if constexpr (kFriction) tq[i] = torque;
  }

  if constexpr (kKicks > 0) {
    // Verlet: the closing half kick of this step and the opening one of the next,
    // as two additions (the same bits as stepping one at a time).
    const UniformDisk u = uniform_;
    double worst = max_d2;
    for (int bb = b0; bb < b1; ++bb) {
      const std::size_t blo = band_[static_cast<std::size_t>(bb)];
      const std::size_t bhi = band_[static_cast<std::size_t>(bb) + 1];
#pragma omp simd reduction(max : worst)
      for (std::size_t i = blo; i < bhi; ++i) {
        const double im = kUniform ? u.inv_mass : inv_m[i];
        const double ri = kUniform ? u.radius : rad[i];
        const double ax = fx[i] * im, az = fz[i] * im;
        double ux = mvw[4 * i], uz = mvw[4 * i + 1];
        if constexpr (kKicks == 2) {
          ux += ax * kick;
          uz += az * kick;
        }
        ux += ax * kick;
        uz += az * kick;
        mvw[4 * i] = ux;
        mvw[4 * i + 1] = uz;
        if constexpr (kFriction) {
          const double alpha = tq[i] * (kUniform ? u.inv_inertia : inv_i[i]);
          double w = mvw[4 * i + 2];
          if constexpr (kKicks == 2) w += alpha * kick;
          mvw[4 * i + 2] = w + alpha * kick;
        }
        const double nx = mxz[2 * i] + ux * dt, nz = mxz[2 * i + 1] + uz * dt;
        mxz[2 * i] = nx;
        mxz[2 * i + 1] = nz;
        const double dx = nx - x0[i], dz = nz - z0[i];
        const double d2 = dx * dx + dz * dz;
        worst = d2 > worst ? d2 : worst;
        const double gap = min_value(min_value(nx - nb.x_left, nb.x_right - nx),
                                     min_value(nz - nb.z_bottom, nb.z_lid - nz)) -
                           ri;
        const bool near = !(gap > 0.0) || (flags[i] & kWallSpring) != 0;
        flags[i] = static_cast<std::uint8_t>((flags[i] & ~kNearWall) | (near ? kNearWall : 0));
      }
    }
    max_d2 = worst;
  }
}

template <bool kFriction, bool kCommit, bool kUniform>
void Simulation::disk_kicks(int kicks, int b0, int b1, const BoxState& b, const BoxState& nb,
                            std::int32_t* near, Fault& fault, double& max_d2) noexcept {
  if (kicks == 2)
    disk_forces<kFriction, kCommit, 2, kUniform>(b0, b1, b, nb, near, fault, max_d2);
  else if (kicks == 1)
    disk_forces<kFriction, kCommit, 1, kUniform>(b0, b1, b, nb, near, fault, max_d2);
  else
    disk_forces<kFriction, kCommit, 0, kUniform>(b0, b1, b, nb, near, fault, max_d2);
}

// The passes with this scene's compile-time features: friction (springs written when
// kCommit) or none, and the one-size kernels when `uniform`.
template <bool kCommit>
void Simulation::pair_pass(bool uniform, int b0, int b1, int q, std::uint32_t tick,
                           ContactBatch& batch, Fault& fault) noexcept {
  if (friction_ && uniform)
    pair_forces<true, kCommit, true>(b0, b1, q, tick, batch, fault);
  else if (friction_)
    pair_forces<true, kCommit, false>(b0, b1, q, tick, batch, fault);
  else if (uniform)
    pair_forces<false, false, true>(b0, b1, q, tick, batch, fault);
  else
    pair_forces<false, false, false>(b0, b1, q, tick, batch, fault);
}

template <bool kCommit>
void Simulation::disk_pass(bool uniform, int kicks, int b0, int b1, const BoxState& b,
                           const BoxState& nb, std::int32_t* near, Fault& fault,
                           double& max_d2) noexcept {
  if (friction_ && uniform)
    disk_kicks<true, kCommit, true>(kicks, b0, b1, b, nb, near, fault, max_d2);
  else if (friction_)
    disk_kicks<true, kCommit, false>(kicks, b0, b1, b, nb, near, fault, max_d2);
  else if (uniform)
    disk_kicks<false, false, true>(kicks, b0, b1, b, nb, near, fault, max_d2);
  else
    disk_kicks<false, false, false>(kicks, b0, b1, b, nb, near, fault, max_d2);
}

void Simulation::evaluate_all_forces(bool commit) {
  Fault fault;
  double unused = 0.0;
  const BoxState box = drive_.at(time_);
  sync_mirror(0, p_.size());
  mark_near_walls(0, bands_, time_);
  if (friction_) {
    if (commit) {
      pair_forces<true, true>(0, bands_, parity_, tick_, batch_[0], fault);
      disk_forces<true, true, 0>(0, bands_, box, box, batch_[0].near_wall.data(), fault, unused);
      parity_ ^= 1;
      ++tick_;
    } else {
      pair_forces<true, false>(0, bands_, parity_, tick_, batch_[0], fault);
      disk_forces<true, false, 0>(0, bands_, box, box, batch_[0].near_wall.data(), fault, unused);
    }
  } else {
    pair_forces<false, false>(0, bands_, parity_, tick_, batch_[0], fault);
    disk_forces<false, false, 0>(0, bands_, box, box, batch_[0].near_wall.data(), fault, unused);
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
  ContactBatch& batch = batch_[static_cast<std::size_t>(tid)];
  bool sense = false;
  const std::int64_t step0 = step_;
  int q = parity_;
  std::uint32_t tick = tick_;
  const auto t = static_cast<std::size_t>(tid);
  const int kicks = verlet_ ? 2 : 1;
  const bool uniform = uniform_kernel();

  // Faults are read only where no thread can be writing them: the disk pass's
  // after the barrier that follows it, the pair pass's after the next one.
  const auto any_fault = [&](Fault ThreadSlot::*which) {
    for (const auto& other : slots_)
      if ((other.*which).kind != Fault::kNone) return true;
    return false;
  };
  // Opening kick and drift of the first step, from the forces already there (band
  // by band, as every loop over disks that the compiler may vectorise).
  {
    double max_d2 = 0.0;
    const double* __restrict x0 = p_.x0.data();
    const double* __restrict z0 = p_.z0.data();
    for (int bb = thread_band_[t]; bb < thread_band_[t + 1]; ++bb) {
      for (std::size_t i = band_[static_cast<std::size_t>(bb)];
           i < band_[static_cast<std::size_t>(bb) + 1]; ++i) {
        const double ux = vx[i] + fx[i] * inv_m[i] * kick, uz = vz[i] + fz[i] * inv_m[i] * kick;
        vx[i] = ux;
        vz[i] = uz;
        if (spin) om[i] += tq[i] * inv_i[i] * kick;
        x[i] += ux * dt;
        z[i] += uz * dt;
        const double dx = x[i] - x0[i], dz = z[i] - z0[i];
        max_d2 = std::max(max_d2, dx * dx + dz * dz);
      }
    }
    sync_mirror(band_[static_cast<std::size_t>(thread_band_[t])],
                band_[static_cast<std::size_t>(thread_band_[t + 1])]);
    slot.max_d2_by_parity[1] = max_d2;  // read by step 0
    mark_near_walls(thread_band_[t], thread_band_[t + 1], static_cast<double>(step0 + 1) * dt);
  }
  // One step: a barrier (every drift of the previous step is done, and its largest
  // displacement known), the rebuild if one is due, then this thread's bands in order,
  // each band's pair pass followed at once by its disk pass (kicks and drift). Only
  // the thread's first band waits, for the pair pass of the thread below: that pass
  // reads the band's disks and leaves cross shares for it (PipelineFlag). Bands whose
  // pairs reach beyond the next band (tiny bands) make every disk pass wait for the
  // pair passes of all threads below.
  const int b_first = thread_band_[t], b_last = thread_band_[t + 1];
  // Fills this thread's disks of the columns back from the mirrors (its bands as they are
  // now: a rebuild may move the band edges).
  const auto sync_own_columns = [&] {
    sync_columns(band_[static_cast<std::size_t>(b_first)], band_[static_cast<std::size_t>(b_last)]);
  };
  const auto wait_below = [&](std::int64_t seq) {
    for (int below = adjacent_ ? tid - 1 : 0; below < tid; ++below) {
      const auto& flag = pipeline_[static_cast<std::size_t>(below)].pairs_done;
      spin_until([&] { return flag.load(std::memory_order_acquire) >= seq; });
    }
  };
  BoxState next_box = drive_.at(static_cast<double>(step0 + 1) * dt);
  for (std::int64_t s = 0; s < steps; ++s) {
    barrier_.wait(sense);
    if (any_fault(&ThreadSlot::disk_fault) || any_fault(&ThreadSlot::pair_fault)) {
      if (tid == 0) done = s;  // the failed step counts as done
      sync_own_columns();
      return;
    }
    // Maxima of the previous step, in the buffer no thread writes during this one.
    const int read = static_cast<int>((s + 1) & 1), write = static_cast<int>(s & 1);
    double worst = 0.0;
    for (const auto& other : slots_) worst = std::max(worst, other.max_d2_by_parity[read]);
    // A NaN displacement compares false here; the disk pass catches it.
    if (worst > limit) {
      barrier_.wait(sense);  // everyone has read the maxima before they change
      if (tid == 0) {
        const int every = scene_.neighbor.resort_every;
        sync_columns(0, p_.size());  // the list is built (and re-sorted) from the columns
        rebuild_impl(every > 0 && rebuilds_since_resort_ >= every, q, tick);
      }
      barrier_.wait(sense);
    }
    // The box at this step's time (the previous step's next) and at the next step's.
    const BoxState box = next_box;
    next_box = drive_.at(static_cast<double>(step0 + s + 2) * dt);
    const int k = s + 1 < steps ? kicks : 0;
    const std::int64_t seq = s + 1;
    double max_d2 = 0.0;
    const auto pairs = [&](int b) {
      pair_pass<true>(uniform, b, b + 1, q, tick, batch, slot.pair_fault);
    };
    const auto disks = [&](int b) {
      disk_pass<true>(uniform, k, b, b + 1, box, next_box, batch.near_wall.data(), slot.disk_fault,
                      max_d2);
    };
    const bool wait_first = tid > 0;
    for (int b = b_first; b < b_last; ++b) {
      pairs(b);
      if (b + 1 == b_last) pipeline_[t].pairs_done.store(seq, std::memory_order_release);
      if (!wait_first || (adjacent_ && b != b_first)) disks(b);
    }
    if (wait_first) {
      wait_below(seq);
      for (int b = b_first; b < b_last; ++b)
        if (!adjacent_ || b == b_first) disks(b);
    }
    if (b_first == b_last) pipeline_[t].pairs_done.store(seq, std::memory_order_release);
    slot.max_d2_by_parity[write] = max_d2;
    if (friction_) {
      q ^= 1;
      ++tick;
    }
  }
  barrier_.wait(sense);
  if (tid == 0) done = steps;
  sync_own_columns();
  if (any_fault(&ThreadSlot::disk_fault) || any_fault(&ThreadSlot::pair_fault)) return;
  // Closing half kick of the last step: the state is synchronised again.
  if (verlet_) {
    for (int bb = thread_band_[t]; bb < thread_band_[t + 1]; ++bb) {
      for (std::size_t i = band_[static_cast<std::size_t>(bb)];
           i < band_[static_cast<std::size_t>(bb) + 1]; ++i) {
        vx[i] += fx[i] * inv_m[i] * kick;
        vz[i] += fz[i] * inv_m[i] * kick;
        if (spin) om[i] += tq[i] * inv_i[i] * kick;
      }
    }
  }
}

int Simulation::automatic_threads(std::size_t disks) { return choose_threads(disks, 0); }

void Simulation::probe_pair_pass() {
  Fault fault;
  sync_mirror(0, p_.size());
  pair_pass<false>(uniform_kernel(), 0, bands_, parity_, tick_, batch_[0], fault);
}

void Simulation::probe_disk_pass() {
  Fault fault;
  double max_d2 = 0.0;
  const BoxState b = drive_.at(time_), nb = drive_.at(time_ + dt_);
  disk_pass<false>(uniform_kernel(), verlet_ ? 2 : 1, 0, bands_, b, nb, batch_[0].near_wall.data(),
                   fault, max_d2);
}

void Simulation::step() { advance(1); }

void Simulation::advance(std::int64_t steps) {
  if (steps <= 0) return;
  if (gear_) {
    advance_gear(steps);
    return;
  }
  for (auto& slot : slots_) slot = ThreadSlot{};
  for (auto& flag : pipeline_) flag.pairs_done.store(0, std::memory_order_relaxed);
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
      msg << "overlap " << f.value
          << " of the contact diameter exceeds safety.max_overlap = " << max_overlap_;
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
  std::size_t batch_bytes = 0;
  for (const auto& batch : batch_) batch_bytes += sizeof(ContactBatch) + batch.bytes();
  return p_.bytes() + cells_.bytes() + list_.bytes() + history_.bytes() +
         (xi_[0].capacity() + xi_[1].capacity()) * sizeof(double) +
         (stamp_[0].capacity() + stamp_[1].capacity()) * sizeof(std::uint32_t) +
         (pair_d_.capacity() + pair_meff_.capacity()) * sizeof(double) +
         (pair_ra_.capacity() + pair_rc_.capacity()) * sizeof(double) +
         cross_.capacity() * sizeof(std::int32_t) +
         (xz_.capacity() + vw_.capacity()) * sizeof(double) +
         pipeline_.capacity() * sizeof(PipelineFlag) +
         (band_.capacity() + cross_band_.capacity() + recv_band_.capacity()) * sizeof(std::size_t) +
         cross_force_.capacity() * sizeof(CrossForce) +
         (cross_in_.capacity() + cross_in_start_.capacity() + recv_.capacity()) *
             sizeof(std::int32_t) +
         slots_.capacity() * sizeof(ThreadSlot) + batch_bytes;
}

}  // namespace vibrodem
