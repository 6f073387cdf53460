// list_marked: the positions of the marked entries of a column of 0/1 marks, listed without a
// branch (the touch onset's events of the pair pass and of the wall step).
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#define VIBRODEM_AVX512_MARKS 1
#else
#define VIBRODEM_AVX512_MARKS 0
#endif

#include "vibrodem/engine/avx2_compress.hpp"

namespace vibrodem {

// Writes k for every marks[k] != 0 (each mark 0 or 1), k = 0 .. count, in order, to list and
// returns how many. count is a multiple of 8 and list has room for count entries. With
// AVX-512 eight marks at a time, their positions compressed into the list (a branch per group
// on whether it holds a mark mispredicted about as often as a group held one); with AVX2 the
// same through a permutation table (avx2_compress.hpp); otherwise each position is written and
// the cursor moves on by the mark.
inline std::size_t list_marked(const std::int64_t* marks, std::size_t count,
                               std::int32_t* list) noexcept {
  std::size_t n = 0;
#if VIBRODEM_AVX512_MARKS
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (std::size_t k = 0; k < count; k += 8) {
    const __m512i m = _mm512_loadu_si512(marks + k);
    const __mmask8 on = _mm512_test_epi64_mask(m, m);
    const __m256i q = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(list + n), _mm256_maskz_compress_epi32(on, q));
    n += static_cast<std::size_t>(__builtin_popcount(on));
  }
#elif VIBRODEM_AVX2_COMPRESS
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i zero = _mm256_setzero_si256();
  for (std::size_t k = 0; k < count; k += 8) {
    const __m256i m0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(marks + k));
    const __m256i m1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(marks + k + 4));
    const auto off0 = static_cast<unsigned>(
        _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(m0, zero))));
    const auto off1 = static_cast<unsigned>(
        _mm256_movemask_pd(_mm256_castsi256_pd(_mm256_cmpeq_epi64(m1, zero))));
    const unsigned on = ~(off0 | off1 << 4) & 255u;
    const __m256i q = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(list + n), avx2::compress_epi32(q, on));
    n += static_cast<std::size_t>(__builtin_popcount(on));
  }
#else
  for (std::size_t k = 0; k < count; ++k) {
    list[n] = static_cast<std::int32_t>(k);
    n += static_cast<std::size_t>(marks[k]);
  }
#endif
  return n;
}

}  // namespace vibrodem
