// The pair pass in three stages: gather the touching pairs, the contact law lane-parallel, scatter
// in pair order.
#include "vibrodem/engine/pair_pass.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "../pair_gather.hpp"
#include "vibrodem/engine/mark_list.hpp"

namespace vibrodem {

namespace {

// The band's cross slots cleared, its disks' forces set to gravity and torques to zero.
template <class F>
void start_band(Engine& e, std::size_t lo, std::size_t hi, std::size_t cross_lo,
                std::size_t cross_hi) noexcept {
  const double g = e.params.gravity, uniform_mass = e.uniform.mass;
  const double* __restrict mass = e.p.mass.data();
  double* __restrict fx = e.p.fx.data();
  double* __restrict fz = e.p.fz.data();
  double* __restrict tq = e.p.torque.data();
  CrossForce* __restrict cross = e.split.cross_force.data();
  for (std::size_t s = cross_lo; s < cross_hi; ++s) cross[s] = CrossForce{};
  for (std::size_t i = lo; i < hi; ++i) {
    fx[i] = 0.0;
    fz[i] = -g * (F::kUniform ? uniform_mass : mass[i]);
    if constexpr (F::kFriction) tq[i] = 0.0;
  }
}

// The batch's input columns (stage 1's gather) for the contact law.
struct BatchInputs {
  const double* __restrict rx;
  const double* __restrict rz;
  const double* __restrict dist;
  const double* __restrict inv_dist;
  const double* __restrict d;
  const double* __restrict m_eff;
  const double* __restrict r_a;
  const double* __restrict r_c;
  const double* __restrict spring;
  const double* __restrict dvx;
  const double* __restrict dvz;
  const double* __restrict spin;

  explicit BatchInputs(const ContactBatch& b) noexcept
      : rx(b.rx.data()),
        rz(b.rz.data()),
        dist(b.dist.data()),
        inv_dist(b.inv_dist.data()),
        d(b.d.data()),
        m_eff(b.m_eff.data()),
        r_a(b.r_a.data()),
        r_c(b.r_c.data()),
        spring(b.spring.data()),
        dvx(b.dvx.data()),
        dvz(b.dvz.data()),
        spin(b.spin.data()) {}

  // Contact j's geometry and kinematics (v_t with friction only), from its distance and
  // reciprocal (distances()).
  template <class F>
  ContactGeometry geometry(const UniformDisk& u, std::size_t j) const noexcept {
    const double x = rx[j], z = rz[j], dj = F::kUniform ? u.d : d[j];
    const double r = dist[j], inv_r = inv_dist[j];
    ContactGeometry geo;
    geo.nx = x * inv_r;
    geo.nz = z * inv_r;
    geo.delta = dj - r;
    const double vx = dvx[j], vz = dvz[j];
    geo.v_n = vx * geo.nx + vz * geo.nz;
    geo.m_eff = F::kUniform ? u.m_eff : m_eff[j];
    geo.v_t = F::kFriction ? -vx * geo.nz + vz * geo.nx - spin[j] : 0.0;
    return geo;
  }
};

// Stage 2: the contact law, lane-parallel over the batch's contiguous columns 0 .. m_pad
// (no branches, no stores to the disks), into the per-contact results. Returns the largest
// overlap that breaks safety.max_overlap (0 if none).
// The contacts of stage 2 marked with an event of the touch onset (1-5 % of a step's
// contacts in the shaken bed, about 2.5 per band: those that start or end, or whose cone
// closes), evaluated once more with the touch law; the normal force and the overlap are the
// same. The marks are listed without a branch (list_marked, engine/mark_list.hpp), the list
// is padded to whole groups of eight with copies of its last entry, and the touch law runs
// eight lanes at a time over that list (a copy computes and stores the same values as its
// original). With a plain loop over the list the compiler ran the few events of a band
// through its scalar remainder loop.
template <class F>
void redo_events(const Engine& e, ContactBatch& batch, std::size_t m_pad) noexcept {
  constexpr std::size_t kLanes = ContactBatch::kLanes;
  const double dt = e.params.dt;
  const LinearSpringDashpot pm = e.params.pair_model;
  const UniformDisk u = e.uniform;
  const std::int64_t* __restrict marks = batch.event.data();
  std::int32_t* __restrict list = batch.event_list.data();
  const std::size_t n = list_marked(marks, m_pad, list);
  if (n == 0) return;
  // n <= m_pad, a multiple of kLanes, and the list has m_pad + 2 kLanes entries.
  const std::size_t n_pad = (n + kLanes - 1) / kLanes * kLanes;
  for (std::size_t q = n; q < n_pad; ++q) list[q] = list[n - 1];
  const BatchInputs in(batch);
  const ContactBatch::Results<double> out = batch.results();
  for (std::size_t q0 = 0; q0 < n_pad; q0 += kLanes) {
#pragma omp simd
    for (std::size_t l = 0; l < kLanes; ++l) {
      const auto j = static_cast<std::size_t>(list[q0 + l]);
      const ContactGeometry geo = in.template geometry<F>(u, j);
      double spring = in.spring[j];
      const ContactForce cf = pm.template evaluate_with<true>(geo, spring, dt);
      const double ra = F::kUniform ? u.radius : in.r_a[j];
      const double rc = F::kUniform ? u.radius : in.r_c[j];
      out.px[j] = cf.f_n * geo.nx - cf.f_t * geo.nz;
      out.pz[j] = cf.f_n * geo.nz + cf.f_t * geo.nx;
      out.ta[j] = ra * cf.f_t;
      if constexpr (!F::kUniform) out.tc[j] = rc * cf.f_t;  // one size: tc = ta
      out.spring_new[j] = spring;
    }
  }
}

// Stage 2's first loop: each contact's distance and its reciprocal, the contact law's only
// long-latency operations (a square root and a division). On their own in a short loop
// their chains overlap across many contacts; inside the contact law's long loop body the
// core held only a few contacts in flight and waited on them (perf on the resting crystal:
// a quarter of the step in stage 2). The same operations, so the same bits.
inline void distances(ContactBatch& batch, std::size_t m_pad) noexcept {
  const double* __restrict rx = batch.rx.data();
  const double* __restrict rz = batch.rz.data();
  double* __restrict dist = batch.dist.data();
  double* __restrict inv_dist = batch.inv_dist.data();
#pragma omp simd
  for (std::size_t j = 0; j < m_pad; ++j) {
    const double r = std::sqrt(rx[j] * rx[j] + rz[j] * rz[j]);
    dist[j] = r;
    inv_dist[j] = 1.0 / r;
  }
}

template <class F, bool kTouch>
double evaluate_contacts_with(const Engine& e, ContactBatch& batch, std::size_t m_pad) noexcept {
  distances(batch, m_pad);
  const double dt = e.params.dt, max_overlap = e.params.max_overlap;
  const LinearSpringDashpot pm = e.params.pair_model;
  const UniformDisk u = e.uniform;
  double worst_overlap = 0.0;
  const BatchInputs in(batch);
  const ContactBatch::Results<double> out = batch.results();
  std::int64_t* __restrict out_event = batch.event.data();
#pragma omp simd reduction(max : worst_overlap)
  for (std::size_t j = 0; j < m_pad; ++j) {
    const double d = F::kUniform ? u.d : in.d[j];
    const ContactGeometry geo = in.template geometry<F>(u, j);
    double f_n, f_t = 0.0, spring = 0.0, ra = 0.0, rc = 0.0;
    if constexpr (F::kFriction) {
      ra = F::kUniform ? u.radius : in.r_a[j];
      rc = F::kUniform ? u.radius : in.r_c[j];
      spring = in.spring[j];
      // The classic law lane-parallel; with the touch onset the contacts with an event are
      // marked and evaluated again below (the same result as the touch law everywhere).
      if constexpr (kTouch) {
        out_event[j] = pm.has_event(geo, spring, dt) ? 1 : 0;
      }
      const ContactForce cf = pm.template evaluate_with<false>(geo, spring, dt);
      f_n = cf.f_n;
      f_t = cf.f_t;
    } else {
      f_n = pm.normal(geo);
    }
    out.px[j] = f_n * geo.nx - f_t * geo.nz;
    out.pz[j] = f_n * geo.nz + f_t * geo.nx;
    out.ta[j] = ra * f_t;
    if constexpr (!F::kUniform) out.tc[j] = rc * f_t;  // one size: tc = ta, not stored
    out.spring_new[j] = spring;
    // The overlap where it breaks safety.max_overlap (relative to d; divided by d only
    // when reported, in stage 3).
    const double ov = geo.delta > max_overlap * d ? geo.delta : 0.0;
    out.overlap[j] = ov;
    worst_overlap = ov > worst_overlap ? ov : worst_overlap;
  }
  if constexpr (kTouch) {
    redo_events<F>(e, batch, m_pad);
  }
  return worst_overlap;
}

// The onset rule (contact.onset) chosen once per band, outside the lane-parallel loop.
template <class F>
double evaluate_contacts(const Engine& e, ContactBatch& batch, std::size_t m_pad) noexcept {
  if (F::kFriction && e.params.pair_model.onset_touch)
    return evaluate_contacts_with<F, true>(e, batch, m_pad);
  return evaluate_contacts_with<F, false>(e, batch, m_pad);
}

// Stage 3: the results of contacts 0 .. m added to the disks in pair order (a disk beyond
// slot hi gets its share through the pair's cross slot), the springs kept (with AVX-512 or
// AVX2 by commit_springs instead, before the scatter).
template <class F>
void scatter_contacts(Engine& e, const ContactBatch& batch, std::size_t m, std::size_t hi,
                      SpringClock clock, bool overlap_fault, Fault& fault) noexcept {
  const std::int32_t* __restrict id = e.p.id.data();
  double* __restrict fx = e.p.fx.data();
  double* __restrict fz = e.p.fz.data();
  double* __restrict tq = e.p.torque.data();
  const std::int32_t* __restrict cross_slot = e.split.cross_slot.data();
  CrossForce* __restrict cross = e.split.cross_force.data();
#if !VIBRODEM_AVX512_GATHER && !VIBRODEM_AVX2_GATHER
  double* __restrict xi_next = e.springs.value[clock.parity ^ 1].data();
  std::uint32_t* __restrict stamp_next = e.springs.stamp[clock.parity ^ 1].data();
#else
  (void)clock;
#endif
  const std::int32_t* __restrict in_pair = batch.pair.data();
  const std::int32_t* __restrict in_first = batch.first.data();
  const std::int32_t* __restrict in_second = batch.second.data();
  const double* __restrict in_d = batch.d.data();
  const ContactBatch::Results<const double> out = batch.results();
  if (overlap_fault) {  // (rare) some contact breaks safety.max_overlap
    for (std::size_t j = 0; j < m; ++j)
      if (out.overlap[j] > 0.0)
        fault.keep_lowest(Fault::kOverlap, id[in_first[j]],
                          out.overlap[j] / (F::kUniform ? e.uniform.d : in_d[j]));
  }
  if (m == 0) return;
  // The pairs of a band come in the order of their first disk, so a first disk's additions
  // are one run of contacts: its sums are kept in registers over the run and stored at its
  // end (the same additions in the same order as adding to memory each time, without the
  // chain of a store and a reload per contact). A second disk is never the run's first
  // (c != a), so its additions go to memory at once.
  auto cur = static_cast<std::size_t>(in_first[0]);
  double sx = fx[cur], sz = fz[cur], st = F::kFriction ? tq[cur] : 0.0;
  for (std::size_t j = 0; j < m; ++j) {
    const auto a = static_cast<std::size_t>(in_first[j]),
               c = static_cast<std::size_t>(in_second[j]);
    if (a != cur) {
      fx[cur] = sx;
      fz[cur] = sz;
      if constexpr (F::kFriction) tq[cur] = st;
      cur = a;
      sx = fx[a];
      sz = fz[a];
      if constexpr (F::kFriction) st = tq[a];
    }
    const double px = out.px[j], pz = out.pz[j];
    const double tc = F::kFriction ? (F::kUniform ? out.ta[j] : out.tc[j]) : 0.0;
    sx += px;
    sz += pz;
    if constexpr (F::kFriction) {
      st -= out.ta[j];
#if !VIBRODEM_AVX512_GATHER && !VIBRODEM_AVX2_GATHER  // (else: commit_springs)
      if constexpr (F::kCommit) {
        xi_next[in_pair[j]] = out.spring_new[j];
        stamp_next[in_pair[j]] = clock.stamp + 1;
      }
#endif
    }
    if (c < hi) {
      fx[c] -= px;
      fz[c] -= pz;
      if constexpr (F::kFriction) tq[c] -= tc;
    } else {
      cross[cross_slot[in_pair[j]]] = CrossForce{-px, -pz, F::kFriction ? -tc : 0.0};
    }
  }
  fx[cur] = sx;
  fz[cur] = sz;
  if constexpr (F::kFriction) tq[cur] = st;
}

#if VIBRODEM_AVX512_GATHER
// The springs of the band's touching pairs (from p0), stamped for the next step, into the
// other parity's buffer, eight pairs at a time over the groups that stage 1 listed as holding
// a touching pair: a group's contacts are consecutive in the batch, so their new springs are
// expanded back to the group's touching lanes and stored under that mask.
// The same values in the same places as a store per contact in the scatter, without its two
// scalar stores and two loads per contact.
template <class F>
void commit_springs(Engine& e, const ContactBatch& batch, std::size_t p0,
                    SpringClock clock) noexcept {
  double* __restrict xi_next = e.springs.value[clock.parity ^ 1].data();
  std::uint32_t* __restrict stamp_next = e.springs.stamp[clock.parity ^ 1].data();
  const std::int32_t* __restrict group = batch.touch_group.data();
  const double* __restrict spring_new = batch.spring_new.data();
  const __m256i stamp = _mm256_set1_epi32(static_cast<int>(clock.stamp + 1));
  std::size_t j = 0;
  for (std::size_t k = 0; k < batch.touch_groups; ++k) {
    const std::size_t p = p0 + 8 * static_cast<std::size_t>(group[k] / 256);
    const auto on = static_cast<__mmask8>(group[k] & 255);
    const __m512d v = _mm512_maskz_expand_pd(on, _mm512_loadu_pd(spring_new + j));
    _mm512_mask_storeu_pd(xi_next + p, on, v);
    _mm256_mask_storeu_epi32(stamp_next + p, on, stamp);
    j += static_cast<std::size_t>(__builtin_popcount(on));
  }
}
#elif VIBRODEM_AVX2_GATHER
// As with AVX-512, four lanes at a time: a group's new springs expanded to its touching lanes
// (avx2_compress.hpp) and blended into the group's eight springs and stamps, which are
// loaded and stored whole. Only the band's own pairs may be loaded and stored so (the
// springs of the next band's pairs are another thread's): the band's last group, when it
// reaches past the band's pairs (p1), is stored pair by pair.
template <class F>
void commit_springs(Engine& e, const ContactBatch& batch, std::size_t p0, std::size_t p1,
                    SpringClock clock) noexcept {
  double* __restrict xi_next = e.springs.value[clock.parity ^ 1].data();
  std::uint32_t* __restrict stamp_next = e.springs.stamp[clock.parity ^ 1].data();
  const std::int32_t* __restrict group = batch.touch_group.data();
  const double* __restrict spring_new = batch.spring_new.data();
  const __m256i stamp = _mm256_set1_epi32(static_cast<int>(clock.stamp + 1));
  const __m256i bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
  std::size_t j = 0;
  for (std::size_t k = 0; k < batch.touch_groups; ++k) {
    const std::size_t p = p0 + 8 * static_cast<std::size_t>(group[k] / 256);
    const auto on = static_cast<unsigned>(group[k] & 255);
    if (p + 8 <= p1) {
      const unsigned lo = on & 15u, hi = on >> 4;
      const auto n_lo = static_cast<std::size_t>(__builtin_popcount(lo));
      const __m256i sel =
          _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(static_cast<int>(on)), bit), bit);
      const __m256d sel_lo =
          _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_castsi256_si128(sel)));
      const __m256d sel_hi =
          _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm256_extracti128_si256(sel, 1)));
      const __m256d v_lo = avx2::expand_pd(_mm256_loadu_pd(spring_new + j), lo);
      const __m256d v_hi = avx2::expand_pd(_mm256_loadu_pd(spring_new + j + n_lo), hi);
      _mm256_storeu_pd(xi_next + p, _mm256_blendv_pd(_mm256_loadu_pd(xi_next + p), v_lo, sel_lo));
      _mm256_storeu_pd(xi_next + p + 4,
                       _mm256_blendv_pd(_mm256_loadu_pd(xi_next + p + 4), v_hi, sel_hi));
      auto* st = reinterpret_cast<__m256i*>(stamp_next + p);
      _mm256_storeu_si256(st, _mm256_blendv_epi8(_mm256_loadu_si256(st), stamp, sel));
    } else {
      std::size_t r = j;
      for (unsigned l = 0; l < 8; ++l)
        if ((on >> l) & 1u) {
          xi_next[p + l] = spring_new[r++];
          stamp_next[p + l] = clock.stamp + 1;
        }
    }
    j += static_cast<std::size_t>(__builtin_popcount(on));
  }
}
#endif

}  // namespace

template <class F>
void pair_pass(Engine& e, int b0, int b1, SpringClock clock, ContactBatch& batch,
               Fault& fault) noexcept {
  const std::int32_t* __restrict half = e.list.half_start().data();
  const gather::PairColumns columns{e.list.first().data(),
                                    e.list.second().data(),
                                    e.pair.d.data(),
                                    e.pair.m_eff.data(),
                                    e.pair.r_a.data(),
                                    e.pair.r_c.data(),
                                    e.springs.value[clock.parity].data(),
                                    e.springs.stamp[clock.parity].data(),
                                    clock.stamp,
                                    e.uniform.d};
  for (int b = b0; b < b1; ++b) {
    const std::size_t lo = e.split.begin_of(b), hi = e.split.begin_of(b + 1);
    start_band<F>(e, lo, hi, e.split.cross_begin[static_cast<std::size_t>(b)],
                  e.split.cross_begin[static_cast<std::size_t>(b) + 1]);
    // Stage 1: which of the band's pairs touch, without a branch per pair (most do not in
    // flight, most do in the packed bed, and which ones is not predictable); the touching
    // ones are gathered into the batch with their relative kinematics.
    const auto p0 = static_cast<std::size_t>(half[lo]), p1 = static_cast<std::size_t>(half[hi]);
    const std::size_t m = gather::touching_pairs<F::kFriction, F::kUniform>(
        columns, e.mirrors.xz.data(), p0, p1, batch);
    const std::size_t m_pad = gather::pad<F::kFriction, F::kUniform>(batch, m);
    gather::relative_velocities<F::kFriction>(e.mirrors.vw.data(), m_pad, batch);
    const double worst_overlap = evaluate_contacts<F>(e, batch, m_pad);
#if VIBRODEM_AVX512_GATHER
    if constexpr (F::kCommit) commit_springs<F>(e, batch, p0, clock);
#elif VIBRODEM_AVX2_GATHER
    if constexpr (F::kCommit) commit_springs<F>(e, batch, p0, p1, clock);
#endif
    scatter_contacts<F>(e, batch, m, hi, clock, worst_overlap > 0.0, fault);
  }
}

#define VIBRODEM_INSTANTIATE(f, c, u)                                                       \
  template void pair_pass<Features<f, c, u>>(Engine&, int, int, SpringClock, ContactBatch&, \
                                             Fault&) noexcept;
VIBRODEM_FEATURE_SETS(VIBRODEM_INSTANTIATE)
#undef VIBRODEM_INSTANTIATE

}  // namespace vibrodem
