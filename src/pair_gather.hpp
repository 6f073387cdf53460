// Gathering one band's touching pairs into a ContactBatch (internal to the kernel).
//
// The disks' kinematics are read from two interleaved mirrors of the particle columns
// that the kernel keeps (inside a batch of steps they are the state): (x, z) per slot,
// and (vx, vz, omega, R) per slot. Building vectors from 16- and 32-byte loads of these records
// plus permutes is much cheaper on these machines than hardware gathers from the separate columns
// (docs/performance.md). With AVX-512 (F, VL, BW, DQ) the loads and the compaction are
// written with intrinsics; with AVX2 and FMA (no AVX-512) likewise, four lanes at a time with
// the compaction through a permutation table; otherwise a portable version computes the
// same quantities from the same records.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__) && \
    defined(__AVX512DQ__)
#define VIBRODEM_AVX512_GATHER 1
#include <immintrin.h>
#else
#define VIBRODEM_AVX512_GATHER 0
#endif

#include "vibrodem/engine/avx2_compress.hpp"
#if !VIBRODEM_AVX512_GATHER && VIBRODEM_AVX2_COMPRESS
#define VIBRODEM_AVX2_GATHER 1
#else
#define VIBRODEM_AVX2_GATHER 0
#endif

#include "vibrodem/contact_batch.hpp"

namespace vibrodem::gather {

// The neighbour list's pair columns and the springs of this step.
struct PairColumns {
  const std::int32_t* first;
  const std::int32_t* second;
  const double* d;      // R_a + R_c
  const double* m_eff;  // m_a m_c / (m_a + m_c)
  const double* r_a;
  const double* r_c;
  const double* spring;          // spring buffer of this step's parity
  const std::uint32_t* stamp;    // tick each spring is valid for
  std::uint32_t tick;
  double uniform_d;              // d of every pair when all disks are alike (kUniform)
};

// Pads the batch from m to whole vectors with copies of pair m - 1; returns the padded size.
// (kUniform: the pair constants d, m_eff, R_a, R_c are not gathered; they are the same
// for every pair.)
template <bool kFriction, bool kUniform>
std::size_t pad(ContactBatch& b, std::size_t m) {
  if (m == 0) return 0;
  const std::size_t m_pad = (m + ContactBatch::kLanes - 1) / ContactBatch::kLanes * ContactBatch::kLanes;
  for (std::size_t k = m; k < m_pad; ++k) {
    b.pair[k] = b.pair[m - 1];
    b.first[k] = b.first[m - 1];
    b.second[k] = b.second[m - 1];
    b.rx[k] = b.rx[m - 1];
    b.rz[k] = b.rz[m - 1];
    if constexpr (!kUniform) {
      b.d[k] = b.d[m - 1];
      b.m_eff[k] = b.m_eff[m - 1];
    }
    if constexpr (kFriction) {
      if constexpr (!kUniform) {
        b.r_a[k] = b.r_a[m - 1];
        b.r_c[k] = b.r_c[m - 1];
      }
      b.spring[k] = b.spring[m - 1];
    }
  }
  return m_pad;
}

#if VIBRODEM_AVX512_GATHER

// Four 16-byte records xz[2 i[0..3]] as one vector.
inline __m512d load4x2(const double* xz, const std::int32_t* i) {
  __m512d v = _mm512_maskz_loadu_pd(0x03, xz + 2 * i[0]);
  v = _mm512_insertf64x2(v, _mm_loadu_pd(xz + 2 * i[1]), 1);
  v = _mm512_insertf64x2(v, _mm_loadu_pd(xz + 2 * i[2]), 2);
  return _mm512_insertf64x2(v, _mm_loadu_pd(xz + 2 * i[3]), 3);
}
// Two 32-byte records vw[4 i[0..1]] as one vector.
inline __m512d load2x4(const double* vw, const std::int32_t* i) {
  const __m512d v = _mm512_maskz_loadu_pd(0x0F, vw + 4 * i[0]);
  return _mm512_maskz_insertf64x4(0xFF, v, _mm256_loadu_pd(vw + 4 * i[1]), 1);
}

// Stage 1: the distance test of pairs p0 .. p1, compacting the touching ones (with their
// separation, pair constants and valid spring) into b. Returns their number.
template <bool kFriction, bool kUniform>
std::size_t touching_pairs(const PairColumns pc, const double* xz, std::size_t p0,
                           std::size_t p1, ContactBatch& b) {
  const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
  const __m512i odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i tick = _mm256_set1_epi32(static_cast<int>(pc.tick));
  std::size_t m = 0;
  alignas(32) std::int32_t tail_a[8], tail_c[8];
  // The batch's columns as plain pointers: stores through them cannot then be taken
  // to change the vectors' own data pointers, which would be reloaded for every store.
  std::int32_t* __restrict out_pair = b.pair.data();
  std::int32_t* __restrict out_a = b.first.data();
  std::int32_t* __restrict out_c = b.second.data();
  double* __restrict out_rx = b.rx.data();
  double* __restrict out_rz = b.rz.data();
  double* __restrict out_d = b.d.data();
  double* __restrict out_meff = b.m_eff.data();
  double* __restrict out_ra = b.r_a.data();
  double* __restrict out_rc = b.r_c.data();
  double* __restrict out_spring = b.spring.data();
  std::int32_t* __restrict out_group = b.touch_group.data();
  std::size_t groups = 0;
  const __m512d d_uniform = _mm512_set1_pd(pc.uniform_d);
  const __m512d d2_uniform = _mm512_mul_pd(d_uniform, d_uniform);
  for (std::size_t p = p0; p < p1; p += 8) {
    const std::size_t n8 = p1 - p < 8 ? p1 - p : 8;
    const auto live = static_cast<__mmask8>((1u << n8) - 1u);
    const std::int32_t* ia = pc.first + p;
    const std::int32_t* ic = pc.second + p;
    if (n8 < 8) {  // the band's last pairs: repeat the last one in the idle lanes
      for (std::size_t j = 0; j < 8; ++j) {
        tail_a[j] = ia[j < n8 ? j : n8 - 1];
        tail_c[j] = ic[j < n8 ? j : n8 - 1];
      }
      ia = tail_a;
      ic = tail_c;
    }
    const __m512d s0 = _mm512_sub_pd(load4x2(xz, ia), load4x2(xz, ic));
    const __m512d s1 = _mm512_sub_pd(load4x2(xz, ia + 4), load4x2(xz, ic + 4));
    const __m512d rx = _mm512_permutex2var_pd(s0, even, s1);
    const __m512d rz = _mm512_permutex2var_pd(s0, odd, s1);
    const __m512d d = kUniform ? d_uniform : _mm512_maskz_loadu_pd(live, pc.d + p);
    const __m512d r2 = _mm512_fmadd_pd(rx, rx, _mm512_mul_pd(rz, rz));
    const __mmask8 on =
        _mm512_mask_cmp_pd_mask(live, r2, kUniform ? d2_uniform : _mm512_mul_pd(d, d), _CMP_LT_OQ);
    if (on == 0) continue;
    out_group[groups++] = static_cast<std::int32_t>(256 * ((p - p0) / 8) + on);
    const auto keep = [&](double* out, __m512d v) {
      _mm512_storeu_pd(out + m, _mm512_maskz_compress_pd(on, v));
    };
    const auto keep_i = [&](std::int32_t* out, __m256i v) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + m), _mm256_maskz_compress_epi32(on, v));
    };
    keep_i(out_pair, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(p)), lane));
    keep_i(out_a, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ia)));
    keep_i(out_c, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ic)));
    keep(out_rx, rx);
    keep(out_rz, rz);
    if constexpr (!kUniform) {
      keep(out_d, d);
      keep(out_meff, _mm512_maskz_loadu_pd(live, pc.m_eff + p));
    }
    if constexpr (kFriction) {
      if constexpr (!kUniform) {
        keep(out_ra, _mm512_maskz_loadu_pd(live, pc.r_a + p));
        keep(out_rc, _mm512_maskz_loadu_pd(live, pc.r_c + p));
      }
      const __m256i stamp =
          _mm256_maskz_loadu_epi32(live, reinterpret_cast<const int*>(pc.stamp + p));
      const __mmask8 valid = _mm256_mask_cmpeq_epi32_mask(live, stamp, tick);
      keep(out_spring, _mm512_maskz_loadu_pd(valid, pc.spring + p));
    }
    m += static_cast<std::size_t>(__builtin_popcount(on));
  }
  b.touch_groups = groups;
  return m;
}

// Stage 1b: relative velocity (v_a - v_c) and summed surface speed w_a R_a + w_c R_c
// of the batch's pairs 0 .. m_pad (a multiple of kLanes).
template <bool kFriction>
void relative_velocities(const double* vw, std::size_t m_pad, ContactBatch& b) {
  const __m512i lo = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13);
  const __m512i hi = _mm512_setr_epi64(2, 6, 10, 14, 3, 7, 11, 15);
  const std::int32_t* __restrict in_a = b.first.data();
  const std::int32_t* __restrict in_c = b.second.data();
  double* __restrict out_dvx = b.dvx.data();
  double* __restrict out_dvz = b.dvz.data();
  double* __restrict out_spin = b.spin.data();
  for (std::size_t k = 0; k < m_pad; k += 8) {
    const std::int32_t* ia = in_a + k;
    const std::int32_t* ic = in_c + k;
    __m512d v[4];  // records of pairs 2j, 2j+1: (dvx, dvz, spin, -)
    for (int j = 0; j < 4; ++j) {
      const __m512d ra = load2x4(vw, ia + 2 * j), rc = load2x4(vw, ic + 2 * j);
      v[j] = _mm512_sub_pd(ra, rc);
      if constexpr (kFriction) {
        // (omega, R) -> (omega R, R omega) in each record: lane 2 is the surface speed.
        const __m512d wa = _mm512_mul_pd(ra, _mm512_maskz_permute_pd(0xFF, ra, 0x66));
        const __m512d wc = _mm512_mul_pd(rc, _mm512_maskz_permute_pd(0xFF, rc, 0x66));
        v[j] = _mm512_mask_blend_pd(0x44, v[j], _mm512_add_pd(wa, wc));
      }
    }
    const __m512d u0 = _mm512_permutex2var_pd(v[0], lo, v[1]);  // dvx 0-3, dvz 0-3
    const __m512d u1 = _mm512_permutex2var_pd(v[2], lo, v[3]);  // dvx 4-7, dvz 4-7
    _mm512_storeu_pd(out_dvx + k, _mm512_maskz_shuffle_f64x2(0xFF, u0, u1, _MM_SHUFFLE(1, 0, 1, 0)));
    _mm512_storeu_pd(out_dvz + k, _mm512_maskz_shuffle_f64x2(0xFF, u0, u1, _MM_SHUFFLE(3, 2, 3, 2)));
    if constexpr (kFriction) {
      const __m512d w0 = _mm512_permutex2var_pd(v[0], hi, v[1]);
      const __m512d w1 = _mm512_permutex2var_pd(v[2], hi, v[3]);
      _mm512_storeu_pd(out_spin + k, _mm512_maskz_shuffle_f64x2(0xFF, w0, w1, _MM_SHUFFLE(1, 0, 1, 0)));
    }
  }
}

#elif VIBRODEM_AVX2_GATHER

// Two 16-byte records xz[2 i], xz[2 j] as one vector.
inline __m256d load2x2(const double* xz, std::int32_t i, std::int32_t j) {
  return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(xz + 2 * i)),
                              _mm_loadu_pd(xz + 2 * j), 1);
}

// Four doubles from q, lanes first_lane .. first_lane + 3 of a group of eight pairs, or (the
// band's last group, live < 8) only those of them below `live` (the others 0; none when
// first_lane >= live).
inline __m256d load4_live(const double* q, std::size_t first_lane, std::size_t live) {
  if (live == 8) return _mm256_loadu_pd(q);
  const __m256i lanes = _mm256_setr_epi64x(0, 1, 2, 3);
  const __m256i bound =
      _mm256_set1_epi64x(static_cast<long long>(live) - static_cast<long long>(first_lane));
  return _mm256_maskload_pd(q, _mm256_cmpgt_epi64(bound, lanes));
}
inline __m128i load4_live(const std::uint32_t* q, std::size_t first_lane, std::size_t live) {
  if (live == 8) return _mm_loadu_si128(reinterpret_cast<const __m128i*>(q));
  const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
  const __m128i bound = _mm_set1_epi32(static_cast<int>(live) - static_cast<int>(first_lane));
  return _mm_maskload_epi32(reinterpret_cast<const int*>(q), _mm_cmpgt_epi32(bound, lanes));
}

// Stage 1 as with AVX-512, eight pairs at a time in two halves of four: the same distance
// test (r^2 = fma(rx, rx, rz rz) < d^2) and the same values kept, the compaction through the
// permutation table of avx2_compress.hpp.
template <bool kFriction, bool kUniform>
std::size_t touching_pairs(const PairColumns pc, const double* xz, std::size_t p0, std::size_t p1,
                           ContactBatch& b) {
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m128i tick = _mm_set1_epi32(static_cast<int>(pc.tick));
  std::size_t m = 0;
  alignas(32) std::int32_t tail_a[8], tail_c[8];
  std::int32_t* __restrict out_pair = b.pair.data();
  std::int32_t* __restrict out_a = b.first.data();
  std::int32_t* __restrict out_c = b.second.data();
  double* __restrict out_rx = b.rx.data();
  double* __restrict out_rz = b.rz.data();
  double* __restrict out_d = b.d.data();
  double* __restrict out_meff = b.m_eff.data();
  double* __restrict out_ra = b.r_a.data();
  double* __restrict out_rc = b.r_c.data();
  double* __restrict out_spring = b.spring.data();
  std::int32_t* __restrict out_group = b.touch_group.data();
  std::size_t groups = 0;
  const __m256d d_uniform = _mm256_set1_pd(pc.uniform_d);
  const __m256d d2_uniform = _mm256_mul_pd(d_uniform, d_uniform);
  // Two loops. The first has only the distance test: each group's (rx, rz) stored in pair
  // order at p - p0 of the batch's columns, and the groups that hold a touching pair listed
  // (without a branch). Its groups do not depend on one another, so the core runs many at
  // once. The second compacts the listed groups: where a group's contacts go (m) then
  // depends only on the list, not on a chain of dependent loads, a square and a comparison
  // per group. The compacted (rx, rz) overwrite the pair-order ones in place: m <= p - p0,
  // and a group's two halves are loaded before they are stored.
  const auto indices = [&](std::size_t p, std::size_t n8, const std::int32_t*& ia,
                           const std::int32_t*& ic) {
    ia = pc.first + p;
    ic = pc.second + p;
    if (n8 < 8) {  // the band's last pairs: repeat the last one in the idle lanes
      for (std::size_t j = 0; j < 8; ++j) {
        tail_a[j] = ia[j < n8 ? j : n8 - 1];
        tail_c[j] = ic[j < n8 ? j : n8 - 1];
      }
      ia = tail_a;
      ic = tail_c;
    }
  };
  for (std::size_t p = p0; p < p1; p += 8) {
    const std::size_t n8 = p1 - p < 8 ? p1 - p : 8;
    const std::int32_t *ia, *ic;
    indices(p, n8, ia, ic);
    unsigned on = 0;
    for (int h = 0; h < 2; ++h) {
      const std::int32_t* a = ia + 4 * h;
      const std::int32_t* c = ic + 4 * h;
      // (x, z) of pairs 0 and 2, and of pairs 1 and 3, of the half: unpacked in pair order.
      const __m256d s02 = _mm256_sub_pd(load2x2(xz, a[0], a[2]), load2x2(xz, c[0], c[2]));
      const __m256d s13 = _mm256_sub_pd(load2x2(xz, a[1], a[3]), load2x2(xz, c[1], c[3]));
      const __m256d rx = _mm256_unpacklo_pd(s02, s13);
      const __m256d rz = _mm256_unpackhi_pd(s02, s13);
      _mm256_storeu_pd(out_rx + (p - p0) + 4 * h, rx);
      _mm256_storeu_pd(out_rz + (p - p0) + 4 * h, rz);
      const __m256d d2 = kUniform ? d2_uniform : [&] {
        const __m256d d = load4_live(pc.d + p + 4 * h, 4 * h, n8);
        return _mm256_mul_pd(d, d);
      }();
      const __m256d r2 = _mm256_fmadd_pd(rx, rx, _mm256_mul_pd(rz, rz));
      on |= static_cast<unsigned>(_mm256_movemask_pd(_mm256_cmp_pd(r2, d2, _CMP_LT_OQ))) << (4 * h);
    }
    on &= (1u << n8) - 1u;
    out_group[groups] = static_cast<std::int32_t>(256 * ((p - p0) / 8) + on);
    groups += on != 0 ? 1 : 0;
  }
  for (std::size_t k = 0; k < groups; ++k) {
    const auto on = static_cast<unsigned>(out_group[k] & 255);
    const std::size_t p = p0 + 8 * static_cast<std::size_t>(out_group[k] / 256);
    const std::size_t n8 = p1 - p < 8 ? p1 - p : 8;
    const std::int32_t *ia, *ic;
    indices(p, n8, ia, ic);
    __m256d rx[2], rz[2], d[2];
    for (int h = 0; h < 2; ++h) {
      rx[h] = _mm256_loadu_pd(out_rx + (p - p0) + 4 * h);
      rz[h] = _mm256_loadu_pd(out_rz + (p - p0) + 4 * h);
      d[h] = kUniform ? d_uniform : load4_live(pc.d + p + 4 * h, 4 * h, n8);
    }
    const unsigned lo = on & 15u, hi = on >> 4;
    const auto n_lo = static_cast<std::size_t>(__builtin_popcount(lo));
    const auto keep = [&](double* out, __m256d v_lo, __m256d v_hi) {
      _mm256_storeu_pd(out + m, avx2::compress_pd(v_lo, lo));
      _mm256_storeu_pd(out + m + n_lo, avx2::compress_pd(v_hi, hi));
    };
    const auto keep_i = [&](std::int32_t* out, __m256i v) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + m), avx2::compress_epi32(v, on));
    };
    keep_i(out_pair, _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(p)), lane));
    keep_i(out_a, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ia)));
    keep_i(out_c, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ic)));
    keep(out_rx, rx[0], rx[1]);
    keep(out_rz, rz[0], rz[1]);
    if constexpr (!kUniform) {
      keep(out_d, d[0], d[1]);
      keep(out_meff, load4_live(pc.m_eff + p, 0, n8), load4_live(pc.m_eff + p + 4, 4, n8));
    }
    if constexpr (kFriction) {
      if constexpr (!kUniform) {
        keep(out_ra, load4_live(pc.r_a + p, 0, n8), load4_live(pc.r_a + p + 4, 4, n8));
        keep(out_rc, load4_live(pc.r_c + p, 0, n8), load4_live(pc.r_c + p + 4, 4, n8));
      }
      // The spring where its stamp is this step's (else +0, as a masked load gives).
      __m256d s[2];
      for (int h = 0; h < 2; ++h) {
        const __m128i valid = _mm_cmpeq_epi32(load4_live(pc.stamp + p + 4 * h, 4 * h, n8), tick);
        s[h] = _mm256_and_pd(load4_live(pc.spring + p + 4 * h, 4 * h, n8),
                             _mm256_castsi256_pd(_mm256_cvtepi32_epi64(valid)));
      }
      keep(out_spring, s[0], s[1]);
    }
    m += static_cast<std::size_t>(__builtin_popcount(on));
  }
  b.touch_groups = groups;
  return m;
}

// Stage 1b as with AVX-512: each contact's two 32-byte records (vx, vz, omega, R) read whole,
// four contacts' differences transposed into the columns.
template <bool kFriction>
void relative_velocities(const double* vw, std::size_t m_pad, ContactBatch& b) {
  const std::int32_t* __restrict in_a = b.first.data();
  const std::int32_t* __restrict in_c = b.second.data();
  double* __restrict out_dvx = b.dvx.data();
  double* __restrict out_dvz = b.dvz.data();
  double* __restrict out_spin = b.spin.data();
  for (std::size_t k = 0; k < m_pad; k += 4) {
    __m256d v[4];  // contact k + j: (dvx, dvz, spin, -)
    for (int j = 0; j < 4; ++j) {
      const __m256d ra = _mm256_loadu_pd(vw + 4 * in_a[k + static_cast<std::size_t>(j)]);
      const __m256d rc = _mm256_loadu_pd(vw + 4 * in_c[k + static_cast<std::size_t>(j)]);
      v[j] = _mm256_sub_pd(ra, rc);
      if constexpr (kFriction) {
        // (omega, R) -> (omega R, R omega): lane 2 is the surface speed.
        const __m256d wa = _mm256_mul_pd(ra, _mm256_permute_pd(ra, 0x5));
        const __m256d wc = _mm256_mul_pd(rc, _mm256_permute_pd(rc, 0x5));
        v[j] = _mm256_blend_pd(v[j], _mm256_add_pd(wa, wc), 0x4);
      }
    }
    const __m256d t0 = _mm256_unpacklo_pd(v[0], v[1]);  // dvx 0 1, spin 0 1
    const __m256d t1 = _mm256_unpackhi_pd(v[0], v[1]);  // dvz 0 1
    const __m256d t2 = _mm256_unpacklo_pd(v[2], v[3]);
    const __m256d t3 = _mm256_unpackhi_pd(v[2], v[3]);
    _mm256_storeu_pd(out_dvx + k, _mm256_permute2f128_pd(t0, t2, 0x20));
    _mm256_storeu_pd(out_dvz + k, _mm256_permute2f128_pd(t1, t3, 0x20));
    if constexpr (kFriction) _mm256_storeu_pd(out_spin + k, _mm256_permute2f128_pd(t0, t2, 0x31));
  }
}

#else  // portable

template <bool kFriction, bool kUniform>
std::size_t touching_pairs(const PairColumns pc, const double* xz, std::size_t p0,
                           std::size_t p1, ContactBatch& b) {
  std::uint8_t* touch = b.touch.data();
  const std::int32_t* first = pc.first;
  const std::int32_t* second = pc.second;
  const double* pair_d = pc.d;
#pragma omp simd
  for (std::size_t p = p0; p < p1; ++p) {
    const auto a = static_cast<std::size_t>(first[p]), c = static_cast<std::size_t>(second[p]);
    const double rx = xz[2 * a] - xz[2 * c], rz = xz[2 * a + 1] - xz[2 * c + 1];
    const double d = kUniform ? pc.uniform_d : pair_d[p];
    touch[p - p0] = (rx * rx + rz * rz < d * d) ? 1 : 0;
  }
  // Compaction, skipping runs of eight pairs none of which touches (the flight).
  std::size_t m = 0, j = 0;
  const std::size_t n = p1 - p0;
  std::int32_t* pair = b.pair.data();
  for (; j + 8 <= n; j += 8) {
    std::uint64_t word;
    std::memcpy(&word, touch + j, sizeof word);
    if (word == 0) continue;
    for (std::size_t q = j; q < j + 8; ++q) {
      pair[m] = static_cast<std::int32_t>(p0 + q);
      m += touch[q];
    }
  }
  for (; j < n; ++j) {
    pair[m] = static_cast<std::int32_t>(p0 + j);
    m += touch[j];
  }
  for (std::size_t k = 0; k < m; ++k) {
    const auto p = static_cast<std::size_t>(pair[k]);
    const std::int32_t ia = first[p], ic = second[p];
    const auto a = static_cast<std::size_t>(ia), c = static_cast<std::size_t>(ic);
    b.first[k] = ia;
    b.second[k] = ic;
    b.rx[k] = xz[2 * a] - xz[2 * c];
    b.rz[k] = xz[2 * a + 1] - xz[2 * c + 1];
    if constexpr (!kUniform) {
      b.d[k] = pair_d[p];
      b.m_eff[k] = pc.m_eff[p];
    }
    if constexpr (kFriction) {
      if constexpr (!kUniform) {
        b.r_a[k] = pc.r_a[p];
        b.r_c[k] = pc.r_c[p];
      }
      b.spring[k] = pc.stamp[p] == pc.tick ? pc.spring[p] : 0.0;
    }
  }
  return m;
}

template <bool kFriction>
void relative_velocities(const double* vw, std::size_t m_pad, ContactBatch& b) {
  const std::int32_t* ia = b.first.data();
  const std::int32_t* ic = b.second.data();
  double* dvx = b.dvx.data();
  double* dvz = b.dvz.data();
  double* spin = b.spin.data();
#pragma omp simd
  for (std::size_t k = 0; k < m_pad; ++k) {
    const auto a = static_cast<std::size_t>(ia[k]), c = static_cast<std::size_t>(ic[k]);
    dvx[k] = vw[4 * a] - vw[4 * c];
    dvz[k] = vw[4 * a + 1] - vw[4 * c + 1];
    if constexpr (kFriction) {
      const double wa = vw[4 * a + 2] * vw[4 * a + 3], wc = vw[4 * c + 2] * vw[4 * c + 3];
      spin[k] = wa + wc;
    }
  }
}

#endif

}  // namespace vibrodem::gather
