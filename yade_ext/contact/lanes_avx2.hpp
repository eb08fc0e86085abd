// The four-contact lane type of contact/lanes.hpp: Lanes4, four doubles in a 256-bit vector (one
// contact per lane), and its mask Mask4 (all bits set in a lane where true). Each operation is the
// one IEEE operation of the scalar path in every lane: + − × ÷ and √ as such, unary minus and
// |x| on the sign bit (as the compiler does them for a double), comparisons ordered and quiet
// (false where unordered, as in C++), select(m, a, b) = m ? a : b.
//
// Include it only inside a #pragma GCC target("avx2") region, after contact/lanes.hpp (outside that
// region): it includes nothing else, so that no inline function shared with other files is compiled
// for AVX2. Its functions are plain inline, not always_inline: the laws' templates (compiled for the
// default target) call them, and the compiler inlines them once the law is inlined into the AVX2
// function (an always_inline AVX2 callee in a default-target function is an error).
#pragma once
#if !defined(YADE_EXT_CONTACT_LANES_HPP)
#error "include yade_ext/contact/lanes.hpp first, outside the AVX2 region"
#endif
#include <immintrin.h>

namespace yade_ext {
namespace avx2 {

struct Mask4 {
  __m256d m;
};

struct Lanes4 {
  __m256d v;
  Lanes4() = default;
  Lanes4(double a) : v(_mm256_set1_pd(a)) {}  // implicit: a constant, the same in every lane
  explicit Lanes4(__m256d a) : v(a) {}
  /// Lane l = a_l.
  static Lanes4 set(double a0, double a1, double a2, double a3) {
    return Lanes4(_mm256_set_pd(a3, a2, a1, a0));
  }
};

inline Lanes4 operator+(const Lanes4& a, const Lanes4& b) { return Lanes4(_mm256_add_pd(a.v, b.v)); }
inline Lanes4 operator-(const Lanes4& a, const Lanes4& b) { return Lanes4(_mm256_sub_pd(a.v, b.v)); }
inline Lanes4 operator*(const Lanes4& a, const Lanes4& b) { return Lanes4(_mm256_mul_pd(a.v, b.v)); }
inline Lanes4 operator/(const Lanes4& a, const Lanes4& b) { return Lanes4(_mm256_div_pd(a.v, b.v)); }
inline Lanes4 operator-(const Lanes4& a) { return Lanes4(_mm256_xor_pd(a.v, _mm256_set1_pd(-0.0))); }
inline Lanes4 lane_sqrt(const Lanes4& a) { return Lanes4(_mm256_sqrt_pd(a.v)); }
inline Lanes4 lane_abs(const Lanes4& a) { return Lanes4(_mm256_andnot_pd(_mm256_set1_pd(-0.0), a.v)); }

inline Mask4 operator<(const Lanes4& a, const Lanes4& b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LT_OQ)}; }
inline Mask4 operator<=(const Lanes4& a, const Lanes4& b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_LE_OQ)}; }
inline Mask4 operator>(const Lanes4& a, const Lanes4& b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }
inline Mask4 operator>=(const Lanes4& a, const Lanes4& b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GE_OQ)}; }
/// Mask logic; both operands are evaluated (the laws' conditions have no side effects).
inline Mask4 operator&&(const Mask4& a, const Mask4& b) { return {_mm256_and_pd(a.m, b.m)}; }
inline Mask4 operator||(const Mask4& a, const Mask4& b) { return {_mm256_or_pd(a.m, b.m)}; }
inline Mask4 operator!(const Mask4& a) {
  return {_mm256_xor_pd(a.m, _mm256_castsi256_pd(_mm256_set1_epi64x(-1)))};
}

/// mask ? a : b, lane by lane.
inline Lanes4 select(const Mask4& mask, const Lanes4& a, const Lanes4& b) {
  return Lanes4(_mm256_blendv_pd(b.v, a.v, mask.m));
}
inline bool all_lanes(const Mask4& mask) { return _mm256_movemask_pd(mask.m) == 0xF; }
inline bool any_lane(const Mask4& mask) { return _mm256_movemask_pd(mask.m) != 0; }

}  // namespace avx2
}  // namespace yade_ext
