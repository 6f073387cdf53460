// The wall step of the disk pass: the disks marked near a wall, eight lanes at a time.
#include "vibrodem/engine/wall_pass.hpp"

#include <cmath>

#include "vibrodem/engine/mark_list.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__)
#define VIBRODEM_AVX512_WALLS 1
#include <immintrin.h>
#else
#define VIBRODEM_AVX512_WALLS 0
#endif
#include "vibrodem/engine/avx2_compress.hpp"

namespace vibrodem {

namespace {

// The geometry of a wall contact: inward normal (nx, nz), overlap delta, a disk of velocity
// (vx, vz), spin w, radius r and mass m against a wall moving at vz_wall (v_t with friction).
template <bool kFriction>
inline ContactGeometry wall_geometry(double delta, double nx, double nz, double vx, double vz,
                                     double vz_wall, double r, double w, double m) noexcept {
  ContactGeometry geo;
  geo.nx = nx;
  geo.nz = nz;
  geo.delta = delta;
  const double dvz = vz - vz_wall;
  geo.v_n = vx * nx + dvz * nz;
  geo.m_eff = m;
  if constexpr (kFriction) geo.v_t = -vx * nz + dvz * nx - r * w;
  return geo;
}

// The four walls on disk i (a wall that does not touch adds nothing); faults for a centre
// outside the box, a position that is not finite, or an overlap beyond safety.max_overlap.
// kRecord: each wall's force on the disk is also added to its (fx, fz) in `sums`.
template <class F, bool kRecord>
void walls_on_disk(Engine& e, std::size_t i, const BoxState& b, Fault& fault,
                   WallForceSums::Row& sums) noexcept {
  const double dt = e.params.dt, max_overlap = e.params.max_overlap;
  const LinearSpringDashpot wm = e.params.wall_model;
  const double* xz = e.mirrors.xz.data();
  const double* vw = e.mirrors.vw.data();
  const double xi = xz[2 * i], zi = xz[2 * i + 1], ri = e.p.radius[i];
  const double vxi = vw[4 * i], vzi = vw[4 * i + 1];
  const std::int32_t id = e.p.id[i];
  double f_x = e.p.fx[i], f_z = e.p.fz[i], torque = F::kFriction ? e.p.torque[i] : 0.0;
  if (!(wall_gap(b, xi, zi, ri) >= -ri)) {  // centre outside the box, or not a number
    const bool finite = std::isfinite(xi) && std::isfinite(zi);
    fault.keep_lowest(finite ? Fault::kEscaped : Fault::kNotFinite, id,
                      std::isfinite(xi) ? zi : xi);
  }
  bool live = false;
  // A wall with inward normal (nx, nz) and velocity (0, vz_wall) at overlap delta.
  const auto wall = [&](int w, double delta, double nx, double nz, double vz_wall) {
    double& wall_spring = e.p.wall_xi[w][i];
    if (delta <= 0.0) {
      if (F::kCommit) wall_spring = 0.0;
      return;
    }
    if (delta > max_overlap * 2.0 * ri) fault.keep_lowest(Fault::kOverlap, id, delta / (2.0 * ri));
    const ContactGeometry geo = wall_geometry<F::kFriction>(
        delta, nx, nz, vxi, vzi, vz_wall, ri, F::kFriction ? vw[4 * i + 2] : 0.0, e.p.mass[i]);
    double f_n, f_t = 0.0;
    if constexpr (F::kFriction) {
      double spring = wall_spring;
      const ContactForce cf = wm.evaluate(geo, spring, dt);
      if (F::kCommit) wall_spring = spring;
      live = live || spring != 0.0;
      f_n = cf.f_n;
      f_t = cf.f_t;
      torque -= ri * f_t;
    } else {
      f_n = wm.normal(geo);
    }
    if constexpr (kRecord) {
      const double cx = f_n * nx - f_t * nz, cz = f_n * nz + f_t * nx;
      f_x += cx;
      f_z += cz;
      sums[static_cast<std::size_t>(2 * w)] += cx;
      sums[static_cast<std::size_t>(2 * w + 1)] += cz;
    } else {
      f_x += f_n * nx - f_t * nz;
      f_z += f_n * nz + f_t * nx;
    }
  };
  wall(kLeft, ri - (xi - b.x_left), 1.0, 0.0, b.vz_sides);
  wall(kRight, ri - (b.x_right - xi), -1.0, 0.0, b.vz_sides);
  wall(kBottom, ri - (zi - b.z_bottom), 0.0, 1.0, b.vz_bottom);
  wall(kLid, ri - (b.z_lid - zi), 0.0, -1.0, b.vz_lid);
  std::uint8_t& flags = e.p.flags[i];
  if (F::kCommit) flags = live ? (flags | kWallSpring) : (flags & ~kWallSpring);
  e.p.fx[i] = f_x;
  e.p.fz[i] = f_z;
  if constexpr (F::kFriction) e.p.torque[i] = torque;
}

// The walls on kWallLanes marked disks at a time, lane-parallel, in three loops: (1) each
// wall's geometry and classic law, (2) the touch law again for the wall contacts with an
// event of the touch onset, listed and padded to whole vectors like the pair pass's (the
// classic law is the touch law without an event, docs/model.md), (3) each disk's sums in the
// order of walls_on_disk, every addition a select on whether the wall touches. A disk with a
// fault or a centre outside the box is handed to walls_on_disk, which reads the columns these
// loops have not yet written and records the fault (the run stops at this step). Every loop
// is vectorised (checked with -fopt-info-vec), so a disk's bits do not depend on which loop
// took it or on the kernel's instance; a scalar loop beside a vector one gave different
// roundings (the compiler fuses multiply-adds differently), which the one-size kernels'
// identity test caught.
constexpr std::size_t kWallLanes = 8;

struct WallLanes {
  // inputs
  alignas(64) double x[kWallLanes], z[kWallLanes], r[kWallLanes], vx[kWallLanes], vz[kWallLanes],
      w[kWallLanes], m[kWallLanes], fx[kWallLanes], fz[kWallLanes], tq[kWallLanes],
      spring[4][kWallLanes];
  // each wall's contact
  alignas(64) double delta[4][kWallLanes], v_n[4][kWallLanes], v_t[4][kWallLanes],
      f_n[4][kWallLanes], f_t[4][kWallLanes], spring_out[4][kWallLanes];
  alignas(64) std::int64_t touch[4][kWallLanes], event[4][kWallLanes];
  // results
  alignas(64) double fx_out[kWallLanes], fz_out[kWallLanes], tq_out[kWallLanes], cx[4][kWallLanes],
      cz[4][kWallLanes];
  alignas(64) std::int64_t live[kWallLanes], alone[kWallLanes];
  alignas(64) std::int32_t list[4 * kWallLanes + kWallLanes];
};

// Loop 1: geometry and classic law of each wall.
template <class F>
void wall_contacts(const LinearSpringDashpot& wm, double dt, double max_overlap, const BoxState& b,
                   WallLanes& L) noexcept {
  const bool touch_onset = F::kFriction && wm.onset_touch;
#pragma omp simd
  for (std::size_t l = 0; l < kWallLanes; ++l) {
    const double xi = L.x[l], zi = L.z[l], ri = L.r[l], vxi = L.vx[l], vzi = L.vz[l];
    // Flags as 64-bit words, like the pair pass's event marks.
    std::int64_t alone = !(wall_gap(b, xi, zi, ri) >= -ri) ? 1 : 0;  // outside, or not a number
    const auto wall = [&](int k, double delta, double nx, double nz, double vz_wall)
        __attribute__((always_inline)) {
      const bool on = delta > 0.0;
      alone |= (on & (delta > max_overlap * 2.0 * ri)) ? 1 : 0;
      const ContactGeometry geo =
          wall_geometry<F::kFriction>(delta, nx, nz, vxi, vzi, vz_wall, ri, L.w[l], L.m[l]);
      double f_n, f_t = 0.0, spring = 0.0;
      std::int64_t ev = 0;
      if constexpr (F::kFriction) {
        spring = L.spring[k][l];
        ev = (on & touch_onset & wm.has_event(geo, spring, dt)) ? 1 : 0;
        const ContactForce cf = wm.template evaluate_with<false>(geo, spring, dt);
        f_n = cf.f_n;
        f_t = cf.f_t;
        L.v_t[k][l] = geo.v_t;
      } else {
        f_n = wm.normal(geo);
      }
      L.delta[k][l] = delta;
      L.v_n[k][l] = geo.v_n;
      L.f_n[k][l] = f_n;
      L.f_t[k][l] = f_t;
      L.spring_out[k][l] = on ? spring : 0.0;
      L.touch[k][l] = on ? 1 : 0;
      L.event[k][l] = ev;
    };
    wall(kLeft, ri - (xi - b.x_left), 1.0, 0.0, b.vz_sides);
    wall(kRight, ri - (b.x_right - xi), -1.0, 0.0, b.vz_sides);
    wall(kBottom, ri - (zi - b.z_bottom), 0.0, 1.0, b.vz_bottom);
    wall(kLid, ri - (b.z_lid - zi), 0.0, -1.0, b.vz_lid);
    L.alone[l] = alone;
  }
}

// Loop 2: the touch law for the wall contacts with an event (the law reads neither the
// normal nor the positions: overlap, normal and tangential speed, mass and spring).
void wall_events(const LinearSpringDashpot& wm, double dt, WallLanes& L) noexcept {
  constexpr std::size_t kAll = 4 * kWallLanes;
  const std::int64_t* ev = &L.event[0][0];
  const std::size_t n = list_marked(ev, kAll, L.list);
  if (n == 0) return;
  const std::size_t n_pad = (n + kWallLanes - 1) / kWallLanes * kWallLanes;
  for (std::size_t q = n; q < n_pad; ++q) L.list[q] = L.list[n - 1];
  double* __restrict delta = &L.delta[0][0];
  double* __restrict v_n = &L.v_n[0][0];
  double* __restrict v_t = &L.v_t[0][0];
  double* __restrict f_n = &L.f_n[0][0];
  double* __restrict f_t = &L.f_t[0][0];
  double* __restrict spring_out = &L.spring_out[0][0];
  const double* __restrict spring_in = &L.spring[0][0];
  const double* __restrict mass = L.m;
  for (std::size_t q0 = 0; q0 < n_pad; q0 += kWallLanes) {
#pragma omp simd
    for (std::size_t j = 0; j < kWallLanes; ++j) {
      const auto q = static_cast<std::size_t>(L.list[q0 + j]);
      ContactGeometry geo;
      geo.nx = 0.0;  // not read by the law
      geo.nz = 0.0;
      geo.delta = delta[q];
      geo.v_n = v_n[q];
      geo.v_t = v_t[q];
      geo.m_eff = mass[q % kWallLanes];
      double spring = spring_in[q];
      const ContactForce cf = wm.template evaluate_with<true>(geo, spring, dt);
      f_n[q] = cf.f_n;
      f_t[q] = cf.f_t;
      spring_out[q] = spring;  // (an event is a touching contact)
    }
  }
}

// Loop 3: each disk's sums, wall by wall in walls_on_disk's order.
template <class F>
void wall_sums(WallLanes& L) noexcept {
#pragma omp simd
  for (std::size_t l = 0; l < kWallLanes; ++l) {
    const double ri = L.r[l];
    double f_x = L.fx[l], f_z = L.fz[l], torque = L.tq[l];
    std::int64_t live = 0;
    const auto wall = [&](int k, double nx, double nz) __attribute__((always_inline)) {
      const bool on = L.touch[k][l] != 0;
      const double f_n = L.f_n[k][l], f_t = L.f_t[k][l];
      if constexpr (F::kFriction) {
        live |= (on & (L.spring_out[k][l] != 0.0)) ? 1 : 0;
        torque = on ? torque - ri * f_t : torque;
      }
      const double cx = f_n * nx - f_t * nz, cz = f_n * nz + f_t * nx;
      f_x = on ? f_x + cx : f_x;
      f_z = on ? f_z + cz : f_z;
      L.cx[k][l] = cx;
      L.cz[k][l] = cz;
    };
    wall(kLeft, 1.0, 0.0);
    wall(kRight, -1.0, 0.0);
    wall(kBottom, 0.0, 1.0);
    wall(kLid, 0.0, -1.0);
    L.fx_out[l] = f_x;
    L.fz_out[l] = f_z;
    L.tq_out[l] = torque;
    L.live[l] = live;
  }
}

template <class F, bool kRecord>
void walls_in_lanes(Engine& e, const std::int32_t* list, std::size_t n, const BoxState& b,
                    Fault& fault, WallForceSums::Row& sums, WallLanes& L) noexcept {
  const double dt = e.params.dt, max_overlap = e.params.max_overlap;
  const LinearSpringDashpot& wm = e.params.wall_model;
  const double* __restrict xz = e.mirrors.xz.data();
  const double* __restrict vw = e.mirrors.vw.data();
  for (std::size_t l = 0; l < kWallLanes; ++l) {  // idle lanes repeat the last disk
    const auto i = static_cast<std::size_t>(list[l < n ? l : n - 1]);
    L.x[l] = xz[2 * i];
    L.z[l] = xz[2 * i + 1];
    L.r[l] = e.p.radius[i];
    L.vx[l] = vw[4 * i];
    L.vz[l] = vw[4 * i + 1];
    L.w[l] = F::kFriction ? vw[4 * i + 2] : 0.0;
    L.m[l] = e.p.mass[i];
    L.fx[l] = e.p.fx[i];
    L.fz[l] = e.p.fz[i];
    L.tq[l] = F::kFriction ? e.p.torque[i] : 0.0;
    for (int k = 0; k < 4; ++k) L.spring[k][l] = F::kFriction ? e.p.wall_xi[k][i] : 0.0;
  }
  wall_contacts<F>(wm, dt, max_overlap, b, L);
  if constexpr (F::kFriction) {
    if (wm.onset_touch) wall_events(wm, dt, L);
  }
  wall_sums<F>(L);
  for (std::size_t l = 0; l < n; ++l) {
    const auto i = static_cast<std::size_t>(list[l]);
    if (L.alone[l] != 0) {
      walls_on_disk<F, kRecord>(e, i, b, fault, sums);
      continue;
    }
    if constexpr (F::kCommit) {
      for (int k = 0; k < 4; ++k) e.p.wall_xi[k][i] = L.spring_out[k][l];
      std::uint8_t& flags = e.p.flags[i];
      flags = L.live[l] != 0 ? (flags | kWallSpring) : (flags & ~kWallSpring);
    }
    if constexpr (kRecord) {
      for (int k = 0; k < 4; ++k) {
        if (L.touch[k][l] == 0) continue;
        sums[static_cast<std::size_t>(2 * k)] += L.cx[k][l];
        sums[static_cast<std::size_t>(2 * k + 1)] += L.cz[k][l];
      }
    }
    e.p.fx[i] = L.fx_out[l];
    e.p.fz[i] = L.fz_out[l];
    if constexpr (F::kFriction) e.p.torque[i] = L.tq_out[l];
  }
}

}  // namespace

// The walls for the disks of slots lo .. hi marked near one (a superset of those
// touching). The marked disks are listed first without a branch (a branch per disk
// mispredicts at every disk by a side wall), then taken kWallLanes at a time. kRecord (slots
// of one band): the step's wall forces of these disks, summed in slot order, are then added
// to `row`.
template <class F, bool kRecord>
void wall_forces(Engine& e, std::size_t lo, std::size_t hi, const BoxState& b, std::int32_t* near,
                 Fault& fault, WallForceSums::Row* row) noexcept {
  const std::uint8_t* __restrict flags = e.p.flags.data();
  std::size_t marked = 0, i = lo;
#if VIBRODEM_AVX512_WALLS
  // Sixteen disks at a time: the marks as a mask, the marked slots compressed into the list
  // (no branch; as the scalar loop below it was 2.7 % of a resting bed's step, perf record).
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m128i mark = _mm_set1_epi8(static_cast<char>(kNearWall));
  for (; i + 16 <= hi; i += 16) {
    const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(flags + i));
    const __mmask16 on = _mm_test_epi8_mask(f, mark);
    const __m512i slots = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(i)), lane);
    _mm512_storeu_si512(near + marked, _mm512_maskz_compress_epi32(on, slots));
    marked += static_cast<std::size_t>(__builtin_popcount(on));
  }
#elif VIBRODEM_AVX2_COMPRESS
  // The same eight disks at a time with AVX2 (the compaction through avx2_compress.hpp).
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m128i mark = _mm_set1_epi8(static_cast<char>(kNearWall));
  for (; i + 8 <= hi; i += 8) {
    const __m128i f = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(flags + i));
    const __m128i off = _mm_cmpeq_epi8(_mm_and_si128(f, mark), _mm_setzero_si128());
    const unsigned on = ~static_cast<unsigned>(_mm_movemask_epi8(off)) & 255u;
    const __m256i slots = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(i)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(near + marked), avx2::compress_epi32(slots, on));
    marked += static_cast<std::size_t>(__builtin_popcount(on));
  }
#endif
  for (; i < hi; ++i) {
    near[marked] = static_cast<std::int32_t>(i);
    marked += (flags[i] & kNearWall) != 0 ? 1 : 0;
  }
  WallForceSums::Row step;  // written only when recording
  if constexpr (kRecord) step.fill(0.0);
  WallLanes lanes;
  for (std::size_t j = 0; j < marked; j += kWallLanes)
    walls_in_lanes<F, kRecord>(e, near + j, marked - j < kWallLanes ? marked - j : kWallLanes, b,
                               fault, step, lanes);
  if constexpr (kRecord) {
    for (std::size_t k = 0; k < step.size(); ++k) (*row)[k] += step[k];
  }
}

#define VIBRODEM_INSTANTIATE(f, c, u)                                                         \
  template void wall_forces<Features<f, c, u>, false>(Engine&, std::size_t, std::size_t,      \
                                                      const BoxState&, std::int32_t*, Fault&, \
                                                      WallForceSums::Row*) noexcept;          \
  template void wall_forces<Features<f, c, u>, true>(Engine&, std::size_t, std::size_t,       \
                                                     const BoxState&, std::int32_t*, Fault&,  \
                                                     WallForceSums::Row*) noexcept;
VIBRODEM_FEATURE_SETS(VIBRODEM_INSTANTIATE)
#undef VIBRODEM_INSTANTIATE

}  // namespace vibrodem
