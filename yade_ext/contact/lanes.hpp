// The lane arithmetic the contact laws are written in, so that one source serves both paths. A
// law's functions are templates on a lane type R:
//   R = Real           the scalar path: one contact, vectors Vec3 (Eigen), masks bool;
//   R = avx2::Lanes4   the four-contact path (contact/lanes_avx2.hpp): one contact per lane,
//                      vectors LaneVec3<Lanes4>, masks avx2::Mask4.
// Every operation of R is one IEEE operation per lane, and LaneVec3 does Eigen's Vec3 operations in
// Eigen's order, so every lane computes the scalar path's bits (no FMA contraction in either path:
// CMake). A branch of the scalar law is written as select(mask, a, b), with an early exit where all
// lanes agree (all_lanes, any_lane): for R = Real the compiler folds the select into the branch,
// and the four-contact path skips a side that no lane takes.
#pragma once
#include <cmath>
#include <type_traits>

#include "yade_ext/contact/inline.hpp"
#include "yade_ext/core/types.hpp"

// Marks that this header came first: contact/lanes_avx2.hpp must be included after it, inside an
// AVX2 region, without parsing this header (or Eigen) there.
#define YADE_EXT_CONTACT_LANES_HPP 1

namespace yade_ext {

// ---- the scalar lane: Real, mask bool --------------------------------------------------------
/// mask ? a : b, one lane.
YADE_EXT_INLINE Real select(bool mask, Real a, Real b) { return mask ? a : b; }
YADE_EXT_INLINE Vec3 select(bool mask, const Vec3& a, const Vec3& b) { return mask ? a : b; }
/// The mask is set in every lane, in some lane.
YADE_EXT_INLINE bool all_lanes(bool mask) { return mask; }
YADE_EXT_INLINE bool any_lane(bool mask) { return mask; }
YADE_EXT_INLINE Real lane_sqrt(Real a) { return std::sqrt(a); }
YADE_EXT_INLINE Real lane_abs(Real a) { return std::abs(a); }

// ---- any lane type ---------------------------------------------------------------------------
/// The mask type of R (bool for Real).
template <class R>
using MaskOf = decltype(std::declval<const R&>() < std::declval<const R&>());

/// std::min(a, b) lane by lane, with its semantics: b < a ? b : a (a where unordered).
template <class R>
YADE_EXT_INLINE R lane_min(const R& a, const R& b) {
  return select(b < a, b, a);
}
/// std::max(a, b) lane by lane, with its semantics: a < b ? b : a (a where unordered).
template <class R>
YADE_EXT_INLINE R lane_max(const R& a, const R& b) {
  return select(a < b, b, a);
}

/// A 3-vector of lanes (the four-contact path's Vec3): the subset of Eigen's Vec3 interface the
/// laws use, with Eigen's operation order.
template <class R>
struct LaneVec3 {
  R x, y, z;

  YADE_EXT_INLINE static LaneVec3 Zero() { return {R(0), R(0), R(0)}; }
  /// Eigen's dot and squaredNorm for a Vector3d: (a0 b0 + a1 b1) + a2 b2.
  YADE_EXT_INLINE R dot(const LaneVec3& b) const { return x * b.x + y * b.y + z * b.z; }
  YADE_EXT_INLINE R squaredNorm() const { return dot(*this); }
  YADE_EXT_INLINE R norm() const { return lane_sqrt(squaredNorm()); }
  /// Eigen's cross: (a1 b2 − a2 b1, a2 b0 − a0 b2, a0 b1 − a1 b0).
  YADE_EXT_INLINE LaneVec3 cross(const LaneVec3& b) const {
    return {y * b.z - z * b.y, z * b.x - x * b.z, x * b.y - y * b.x};
  }
  YADE_EXT_INLINE LaneVec3& operator+=(const LaneVec3& b) { return *this = *this + b; }
  YADE_EXT_INLINE LaneVec3& operator-=(const LaneVec3& b) { return *this = *this - b; }
};

template <class R>
YADE_EXT_INLINE LaneVec3<R> operator+(const LaneVec3<R>& a, const LaneVec3<R>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class R>
YADE_EXT_INLINE LaneVec3<R> operator-(const LaneVec3<R>& a, const LaneVec3<R>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class R>
YADE_EXT_INLINE LaneVec3<R> operator-(const LaneVec3<R>& a) {
  return {-a.x, -a.y, -a.z};
}
/// s v and v s: s v_k (the same bits either way).
template <class R>
YADE_EXT_INLINE LaneVec3<R> operator*(const R& s, const LaneVec3<R>& v) {
  return {s * v.x, s * v.y, s * v.z};
}
template <class R>
YADE_EXT_INLINE LaneVec3<R> operator*(const LaneVec3<R>& v, const R& s) {
  return {v.x * s, v.y * s, v.z * s};
}
/// v / s: v_k / s (Eigen divides, it does not multiply by 1/s).
template <class R>
YADE_EXT_INLINE LaneVec3<R> operator/(const LaneVec3<R>& v, const R& s) {
  return {v.x / s, v.y / s, v.z / s};
}
template <class M, class R>
YADE_EXT_INLINE LaneVec3<R> select(const M& mask, const LaneVec3<R>& a, const LaneVec3<R>& b) {
  return {select(mask, a.x, b.x), select(mask, a.y, b.y), select(mask, a.z, b.z)};
}

/// The vector type of lane type R: Vec3 for the scalar path, LaneVec3<R> otherwise.
template <class R>
struct LaneVectorOf {
  using type = LaneVec3<R>;
};
template <>
struct LaneVectorOf<Real> {
  using type = Vec3;
};
template <class R>
using Vec3Of = typename LaneVectorOf<R>::type;

/// True for the scalar path (code that only it runs: rolling and torsion, batch_eligible).
template <class R>
constexpr bool kScalarLane = std::is_same<R, Real>::value;

}  // namespace yade_ext
