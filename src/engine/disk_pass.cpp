// The disk pass: cross shares, wall contacts, and the kick-drift of the integrator policy.
#include "vibrodem/engine/disk_pass.hpp"

#include <cmath>

#include "vibrodem/engine/wall_pass.hpp"

#if defined(__AVX2__) && defined(__FMA__) && !defined(__AVX512F__)
#define VIBRODEM_AVX2_KICKS 1
#include <immintrin.h>
#else
#define VIBRODEM_AVX2_KICKS 0
#endif

namespace vibrodem {

namespace {

// A disk's flags with the near-wall mark for a wall gap (see mark_near_walls).
inline std::uint8_t with_near_mark(std::uint8_t flags, double gap) noexcept {
  const bool near = !(gap > 0.0) || (flags & kWallSpring) != 0;
  return static_cast<std::uint8_t>((flags & ~kNearWall) | (near ? kNearWall : 0));
}

template <class F>
void add_cross_shares(Engine& e, int b0, int b1) noexcept {
  double* __restrict fx = e.p.fx.data();
  double* __restrict fz = e.p.fz.data();
  double* __restrict tq = e.p.torque.data();
  const std::int32_t* __restrict begin = e.split.received_begin.data();
  const std::int32_t* __restrict received = e.split.received.data();
  const CrossForce* __restrict cross = e.split.cross_force.data();
  const std::int32_t* receivers = e.split.receivers.data();
  for (std::size_t r = e.split.receiver_begin[static_cast<std::size_t>(b0)];
       r < e.split.receiver_begin[static_cast<std::size_t>(b1)]; ++r) {
    const auto i = static_cast<std::size_t>(receivers[r]);
    double f_x = fx[i], f_z = fz[i], torque = F::kFriction ? tq[i] : 0.0;
    for (std::int32_t s = begin[i]; s < begin[i + 1]; ++s) {
      const CrossForce& f = cross[received[s]];
      f_x += f.fx;
      f_z += f.fz;
      if constexpr (F::kFriction) torque += f.tq;
    }
    fx[i] = f_x;
    fz[i] = f_z;
    if constexpr (F::kFriction) tq[i] = torque;
  }
}

// The drift of disk i by (ux, uz) dt in the position mirror; returns its squared displacement
// since the list build.
inline double drifted(double* __restrict xz, std::size_t i, double ux, double uz, double dt,
                      const double* __restrict x0, const double* __restrict z0) noexcept {
  const double nx = xz[2 * i] + ux * dt, nz = xz[2 * i + 1] + uz * dt;
  xz[2 * i] = nx;
  xz[2 * i + 1] = nz;
  const double dx = nx - x0[i], dz = nz - z0[i];
  return dx * dx + dz * dz;
}

#if VIBRODEM_AVX2_KICKS
// The predicted Verlet kicks and the drift (kick_drift's `predict` loop, with friction) of
// disks i .. i + 4k < hi, four at a time with AVX2; returns the first disk left. The same
// operations as the loop (a kick v + f/m h as fma(f/m, h, v), the drift x + u dt as
// fma(u, dt, x), d^2 = fma(dx, dx, dz dz)), but the mirrors' records are written whole:
// (vx, vz, omega, R) transposed from the columns, (x, z) as two records per vector, where the
// compiler's loop stored each lane of each record on its own.
template <class F>
std::size_t predicted_kicks4(Engine& e, std::size_t i, std::size_t hi, double kick,
                             double& worst) noexcept {
  const UniformDisk u = e.uniform;
  const double* __restrict rad = e.p.radius.data();
  const double* __restrict inv_m = e.p.inv_mass.data();
  const double* __restrict inv_i = e.p.inv_inertia.data();
  const double* __restrict x0 = e.p.x0.data();
  const double* __restrict z0 = e.p.z0.data();
  const double* __restrict fx = e.p.fx.data();
  const double* __restrict fz = e.p.fz.data();
  const double* __restrict tq = e.p.torque.data();
  double* __restrict col_vx = e.p.vx.data();
  double* __restrict col_vz = e.p.vz.data();
  double* __restrict col_w = e.p.omega.data();
  double* __restrict xz = e.mirrors.xz.data();
  double* __restrict vw = e.mirrors.vw.data();
  const __m256d h = _mm256_set1_pd(kick), dt = _mm256_set1_pd(e.params.dt);
  __m256d far = _mm256_set1_pd(worst);
  for (; i + 4 <= hi; i += 4) {
    const __m256d im = F::kUniform ? _mm256_set1_pd(u.inv_mass) : _mm256_loadu_pd(inv_m + i);
    const __m256d ii = F::kUniform ? _mm256_set1_pd(u.inv_inertia) : _mm256_loadu_pd(inv_i + i);
    const __m256d ax = _mm256_mul_pd(_mm256_loadu_pd(fx + i), im);
    const __m256d az = _mm256_mul_pd(_mm256_loadu_pd(fz + i), im);
    const __m256d aw = _mm256_mul_pd(_mm256_loadu_pd(tq + i), ii);
    const __m256d ux = _mm256_fmadd_pd(ax, h, _mm256_fmadd_pd(ax, h, _mm256_loadu_pd(col_vx + i)));
    const __m256d uz = _mm256_fmadd_pd(az, h, _mm256_fmadd_pd(az, h, _mm256_loadu_pd(col_vz + i)));
    const __m256d w = _mm256_fmadd_pd(aw, h, _mm256_fmadd_pd(aw, h, _mm256_loadu_pd(col_w + i)));
    _mm256_storeu_pd(col_vx + i, ux);
    _mm256_storeu_pd(col_vz + i, uz);
    _mm256_storeu_pd(col_w + i, w);
    // The mirror's records: the predicted velocities and the radius.
    const __m256d px = _mm256_fmadd_pd(ax, h, ux), pz = _mm256_fmadd_pd(az, h, uz);
    const __m256d pw = _mm256_fmadd_pd(aw, h, w), r = _mm256_loadu_pd(rad + i);
    const __m256d t0 = _mm256_unpacklo_pd(px, pz), t1 = _mm256_unpackhi_pd(px, pz);
    const __m256d t2 = _mm256_unpacklo_pd(pw, r), t3 = _mm256_unpackhi_pd(pw, r);
    _mm256_storeu_pd(vw + 4 * i, _mm256_permute2f128_pd(t0, t2, 0x20));
    _mm256_storeu_pd(vw + 4 * i + 4, _mm256_permute2f128_pd(t1, t3, 0x20));
    _mm256_storeu_pd(vw + 4 * i + 8, _mm256_permute2f128_pd(t0, t2, 0x31));
    _mm256_storeu_pd(vw + 4 * i + 12, _mm256_permute2f128_pd(t1, t3, 0x31));
    // The drift on the (x, z) records of disks 0 1 and 2 3.
    const __m256d s0 = _mm256_unpacklo_pd(ux, uz), s1 = _mm256_unpackhi_pd(ux, uz);
    const __m256d q01 =
        _mm256_fmadd_pd(_mm256_permute2f128_pd(s0, s1, 0x20), dt, _mm256_loadu_pd(xz + 2 * i));
    const __m256d q23 =
        _mm256_fmadd_pd(_mm256_permute2f128_pd(s0, s1, 0x31), dt, _mm256_loadu_pd(xz + 2 * i + 4));
    _mm256_storeu_pd(xz + 2 * i, q01);
    _mm256_storeu_pd(xz + 2 * i + 4, q23);
    // x and z of disks 0 2 1 3 (the lane order does not matter for the largest), against the
    // list build's positions in the same order.
    const __m256d dx = _mm256_sub_pd(_mm256_unpacklo_pd(q01, q23),
                                     _mm256_permute4x64_pd(_mm256_loadu_pd(x0 + i), 0xD8));
    const __m256d dz = _mm256_sub_pd(_mm256_unpackhi_pd(q01, q23),
                                     _mm256_permute4x64_pd(_mm256_loadu_pd(z0 + i), 0xD8));
    // d2 > far ? d2 : far, as the loop's reduction.
    far = _mm256_max_pd(_mm256_fmadd_pd(dx, dx, _mm256_mul_pd(dz, dz)), far);
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, far);
  for (const double d2 : lanes) worst = d2 > worst ? d2 : worst;
  return i;
}
#endif

// The kicks of policy I (Verlet: the closing half kick of this step and the opening one of
// the next, as two additions, so batching does not change a bit), the drift, the largest
// squared displacement since the list build and the wall marks for the next step.
// Lane-parallel, band by band, so each disk takes the same lane whatever the threads.
template <class F, class I>
void kick_drift(Engine& e, int b0, int b1, const BoxState& next_box, double& max_d2) noexcept {
  const double dt = e.params.dt, kick = I::kick_time(e.params.dt);
  const UniformDisk u = e.uniform;
  const double* __restrict rad = e.p.radius.data();
  const double* __restrict inv_m = e.p.inv_mass.data();
  const double* __restrict inv_i = e.p.inv_inertia.data();
  const double* __restrict x0 = e.p.x0.data();
  const double* __restrict z0 = e.p.z0.data();
  const double* __restrict fx = e.p.fx.data();
  const double* __restrict fz = e.p.fz.data();
  const double* __restrict tq = e.p.torque.data();
  std::uint8_t* __restrict flags = e.p.flags.data();
  double* __restrict mirror_xz = e.mirrors.xz.data();
  double* __restrict mirror_vw = e.mirrors.vw.data();
  double worst = max_d2;
  // EngineParams::predict (Verlet): the columns carry v(t + dt/2), the mirror gets the
  // forces' prediction of the next step, one kick more with the forces of this one.
  const bool predict = I::kKicks == 2 && e.params.predict;
  double* __restrict col_vx = e.p.vx.data();
  double* __restrict col_vz = e.p.vz.data();
  double* __restrict col_w = e.p.omega.data();
  for (int band = b0; band < b1; ++band) {
    const std::size_t lo = e.split.begin_of(band), hi = e.split.begin_of(band + 1);
    if (predict) {
      std::size_t first = lo;
#if VIBRODEM_AVX2_KICKS
      if constexpr (F::kFriction) first = predicted_kicks4<F>(e, lo, hi, kick, worst);
#endif
#pragma omp simd reduction(max : worst)
      for (std::size_t i = first; i < hi; ++i) {
        const double im = F::kUniform ? u.inv_mass : inv_m[i];
        double ux = col_vx[i], uz = col_vz[i];
        for (int k = 0; k < I::kKicks; ++k) {
          ux = kicked(ux, fx[i], im, kick);
          uz = kicked(uz, fz[i], im, kick);
        }
        col_vx[i] = ux;
        col_vz[i] = uz;
        mirror_vw[4 * i] = kicked(ux, fx[i], im, kick);
        mirror_vw[4 * i + 1] = kicked(uz, fz[i], im, kick);
        if constexpr (F::kFriction) {
          const double ii = F::kUniform ? u.inv_inertia : inv_i[i];
          double w = col_w[i];
          for (int k = 0; k < I::kKicks; ++k) w = kicked(w, tq[i], ii, kick);
          col_w[i] = w;
          mirror_vw[4 * i + 2] = kicked(w, tq[i], ii, kick);
        }
        const double d2 = drifted(mirror_xz, i, ux, uz, dt, x0, z0);
        worst = d2 > worst ? d2 : worst;
      }
    } else {
#pragma omp simd reduction(max : worst)
      for (std::size_t i = lo; i < hi; ++i) {
        const double im = F::kUniform ? u.inv_mass : inv_m[i];
        double ux = mirror_vw[4 * i], uz = mirror_vw[4 * i + 1];
        for (int k = 0; k < I::kKicks; ++k) {
          ux = kicked(ux, fx[i], im, kick);
          uz = kicked(uz, fz[i], im, kick);
        }
        mirror_vw[4 * i] = ux;
        mirror_vw[4 * i + 1] = uz;
        if constexpr (F::kFriction) {
          const double ii = F::kUniform ? u.inv_inertia : inv_i[i];
          double w = mirror_vw[4 * i + 2];
          for (int k = 0; k < I::kKicks; ++k) w = kicked(w, tq[i], ii, kick);
          mirror_vw[4 * i + 2] = w;
        }
        const double d2 = drifted(mirror_xz, i, ux, uz, dt, x0, z0);
        worst = d2 > worst ? d2 : worst;
      }
    }
    // The wall marks in a loop of their own: a byte column in the loop above would make
    // the compiler vectorise it 64 disks at a time (spilling).
#pragma omp simd
    for (std::size_t i = lo; i < hi; ++i)
      flags[i] = with_near_mark(flags[i], wall_gap(next_box, mirror_xz[2 * i], mirror_xz[2 * i + 1],
                                                   F::kUniform ? u.radius : rad[i]));
  }
  max_d2 = worst;
}

}  // namespace

template <class F, class I>
void disk_pass(Engine& e, int b0, int b1, const BoxState& box, const BoxState& next_box,
               std::int32_t* near, Fault& fault, double& max_d2, bool record_walls) noexcept {
  add_cross_shares<F>(e, b0, b1);
  if (record_walls) {  // measure.wall_forces: band by band, into each band's row
    for (int band = b0; band < b1; ++band)
      wall_forces<F, true>(e, e.split.begin_of(band), e.split.begin_of(band + 1), box, near, fault,
                           &e.wall_sums.band[static_cast<std::size_t>(band)]);
  } else {
    wall_forces<F, false>(e, e.split.begin_of(b0), e.split.begin_of(b1), box, near, fault, nullptr);
  }
  if constexpr (I::kKicks > 0) kick_drift<F, I>(e, b0, b1, next_box, max_d2);
}

void mark_near_walls(Engine& e, int b0, int b1, double t) noexcept {
  const BoxState b = e.drive.at(t);
  const double* __restrict x = e.p.x.data();
  const double* __restrict z = e.p.z.data();
  const double* __restrict rad = e.p.radius.data();
  std::uint8_t* __restrict flags = e.p.flags.data();
  for (int band = b0; band < b1; ++band) {
    const std::size_t lo = e.split.begin_of(band), hi = e.split.begin_of(band + 1);
#pragma omp simd
    for (std::size_t i = lo; i < hi; ++i)
      flags[i] = with_near_mark(flags[i], wall_gap(b, x[i], z[i], rad[i]));
  }
}

#define VIBRODEM_INSTANTIATE_FOR(f, c, u, I)                                                     \
  template void disk_pass<Features<f, c, u>, I>(Engine&, int, int, const BoxState&,              \
                                                const BoxState&, std::int32_t*, Fault&, double&, \
                                                bool) noexcept;
#define VIBRODEM_INSTANTIATE(f, c, u)                  \
  VIBRODEM_INSTANTIATE_FOR(f, c, u, VelocityVerlet)    \
  VIBRODEM_INSTANTIATE_FOR(f, c, u, SemiImplicitEuler) \
  VIBRODEM_INSTANTIATE_FOR(f, c, u, ForcesOnly)
VIBRODEM_FEATURE_SETS(VIBRODEM_INSTANTIATE)
#undef VIBRODEM_INSTANTIATE
#undef VIBRODEM_INSTANTIATE_FOR

}  // namespace vibrodem
