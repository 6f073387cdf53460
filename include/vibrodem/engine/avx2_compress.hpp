// Lane compaction for AVX2 machines (no AVX-512 compress instruction): the lanes of a vector
// that a mask selects, moved to its low lanes in order, by a permutation read from a table.
// Used by the AVX2 versions of the pair pass's stage 1 (src/pair_gather.hpp) and of
// list_marked (engine/mark_list.hpp).
#pragma once

#include <cstdint>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define VIBRODEM_AVX2_COMPRESS 1
#else
#define VIBRODEM_AVX2_COMPRESS 0
#endif

namespace vibrodem::avx2 {

// For each mask, the selected lanes' indices as one byte each, lowest lane first (the bytes
// past the selected lanes are 0): of eight 32-bit lanes (`epi32`) and, as pairs of 32-bit
// lanes, of four 64-bit lanes (`pd`).
struct CompressTable {
  std::uint64_t epi32[256];
  std::uint64_t pd[16];
  // The inverse for four 64-bit lanes: each selected lane takes the next low lane (as pairs
  // of 32-bit lanes; an unselected lane takes lane 0).
  std::uint64_t pd_expand[16];
};

constexpr CompressTable make_compress_table() {
  CompressTable t{};
  for (unsigned m = 0; m < 256; ++m) {
    std::uint64_t v = 0;
    unsigned k = 0;
    for (unsigned l = 0; l < 8; ++l)
      if ((m >> l) & 1u) v |= static_cast<std::uint64_t>(l) << (8 * k++);
    t.epi32[m] = v;
  }
  for (unsigned m = 0; m < 16; ++m) {
    std::uint64_t v = 0;
    unsigned k = 0;
    for (unsigned l = 0; l < 4; ++l)
      if ((m >> l) & 1u) {
        v |= static_cast<std::uint64_t>(2 * l) << (8 * k++);
        v |= static_cast<std::uint64_t>(2 * l + 1) << (8 * k++);
      }
    t.pd[m] = v;
    std::uint64_t w = 0;
    unsigned r = 0;
    for (unsigned l = 0; l < 4; ++l)
      if ((m >> l) & 1u) {
        w |= static_cast<std::uint64_t>(2 * r) << (16 * l);
        w |= static_cast<std::uint64_t>(2 * r + 1) << (16 * l + 8);
        ++r;
      }
    t.pd_expand[m] = w;
  }
  return t;
}

inline constexpr CompressTable kCompress = make_compress_table();

#if VIBRODEM_AVX2_COMPRESS

// The lanes of v set in mask (8 bits), in order, in the low lanes (the others undefined).
inline __m256i compress_epi32(__m256i v, unsigned mask) noexcept {
  const __m256i idx =
      _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kCompress.epi32[mask & 255u])));
  return _mm256_permutevar8x32_epi32(v, idx);
}

// The lanes of v set in mask (4 bits), in order, in the low lanes (the others undefined).
inline __m256d compress_pd(__m256d v, unsigned mask) noexcept {
  const __m256i idx =
      _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kCompress.pd[mask & 15u])));
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), idx));
}

// The low lanes of v moved, in order, to the lanes set in mask (4 bits; the others undefined).
inline __m256d expand_pd(__m256d v, unsigned mask) noexcept {
  const __m256i idx = _mm256_cvtepu8_epi32(
      _mm_cvtsi64_si128(static_cast<long long>(kCompress.pd_expand[mask & 15u])));
  return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(v), idx));
}

#endif

}  // namespace vibrodem::avx2
