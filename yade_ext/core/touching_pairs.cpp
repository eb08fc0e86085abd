// Pass 1 of the pair loop four pairs at a time, AVX2 (touching_pairs.hpp). Where
// YADE_EXT_BATCH_AVX2 is defined (CMake: GCC on x86-64, not -march=native) the function below is
// compiled for AVX2 through #pragma GCC target, the file with -ffp-contract=off, so that the
// distance test has the bits of pair_touching (the scalar test) on every CPU.
#include "yade_ext/core/touching_pairs.hpp"

#include <stdexcept>

#if defined(YADE_EXT_BATCH_AVX2)
#include <immintrin.h>

#include <cstring>
#endif

namespace yade_ext {

#if defined(YADE_EXT_BATCH_AVX2)

bool touching_batch_available() {
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  return has_avx2;
}

#pragma GCC push_options
#pragma GCC target("avx2")

namespace {
using V = __m256d;
inline V sub(V a, V b) { return _mm256_sub_pd(a, b); }
inline V add(V a, V b) { return _mm256_add_pd(a, b); }
inline V mul(V a, V b) { return _mm256_mul_pd(a, b); }
constexpr int kWidth = 4;
}  // namespace

TouchingCounts find_touching_pairs(const PairListView& v, long begin, long end, std::uint8_t* active,
                                   std::int32_t* touching, std::int32_t* opened) {
  TouchingRecorder r{active, touching, opened};
  const double* px = v.pos[0].data();
  long c = begin;
  for (; c + kWidth <= end; c += kWidth) {
    std::int32_t images;
    std::memcpy(&images, v.pair_image + c, sizeof images);
    if (images != 0) {  // a seam pair among the four (rare): rotated partner, scalar
      for (int k = 0; k < kWidth; ++k) r.add(c + k, pair_touching(v, c + k));
      continue;
    }
    // Masked gathers with every lane on: the same loads, without GCC 12's -Wmaybe-uninitialized
    // false positive on the plain gather's undefined source.
    const V all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    auto gather = [&](const double* base, __m128i index) {
      return _mm256_mask_i32gather_pd(_mm256_setzero_pd(), base, index, all, 8);
    };
    const __m128i i = _mm_loadu_si128(reinterpret_cast<const __m128i*>(v.pair_i + c));
    const __m128i j = _mm_loadu_si128(reinterpret_cast<const __m128i*>(v.pair_j + c));
    const __m128i i3 = _mm_add_epi32(_mm_slli_epi32(i, 1), i), j3 = _mm_add_epi32(_mm_slli_epi32(j, 1), j);
    // (x_i − x_j)² + …: Eigen's squaredNorm order, (dx² + dy²) + dz².
    const V dx = sub(gather(px, i3), gather(px, j3));
    const V dy = sub(gather(px + 1, i3), gather(px + 1, j3));
    const V dz = sub(gather(px + 2, i3), gather(px + 2, j3));
    const V d2 = add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz));
    const V sum = add(gather(v.radius, i), gather(v.radius, j));
    // !(d² ≥ s² || d² ≤ 0), NaN included (a NaN d² counts as touching, as in the scalar test).
    const V apart = _mm256_or_pd(_mm256_cmp_pd(d2, mul(sum, sum), _CMP_GE_OQ),
                                 _mm256_cmp_pd(d2, _mm256_setzero_pd(), _CMP_LE_OQ));
    const int apart_bits = _mm256_movemask_pd(apart);
    for (int k = 0; k < kWidth; ++k) r.add(c + k, static_cast<std::uint8_t>(((apart_bits >> k) & 1) ^ 1));
  }
  for (; c < end; ++c) r.add(c, pair_touching(v, c));
  return r.n;
}

#pragma GCC pop_options

#else  // no AVX2 pass in this build

bool touching_batch_available() { return false; }

TouchingCounts find_touching_pairs(const PairListView&, long, long, std::uint8_t*, std::int32_t*,
                                   std::int32_t*) {
  throw std::logic_error("find_touching_pairs: not compiled in (touching_batch_available() is false)");
}

#endif

}  // namespace yade_ext
