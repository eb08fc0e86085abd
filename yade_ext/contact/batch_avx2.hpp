// The plumbing of a model's four-contact path (batch_lane.hpp) around its law written on lanes
// (lanes.hpp): four BasicContactBatchLanes into Lanes4, ig2_sphere_sphere's geometry of them
// (sphere_sphere_geometry, geometry.hpp), the history's δmax and ξ in and out (LaneHistory,
// spring_history.hpp), and a LaneOutput into ContactBatchResult with the engine's blow-up guard
// (core/blowup_guard_avx2.hpp). A model's kernel_batch.cpp is then: its constants per lane, these,
// and its law.
//
// Include it only inside a #pragma GCC target("avx2") region, after the model's headers (outside
// that region): it includes only headers of the same kind, so that no inline function shared with
// other files is compiled for AVX2.
#pragma once
#include "yade_ext/contact/lanes_avx2.hpp"
#include "yade_ext/core/blowup_guard_avx2.hpp"

namespace yade_ext {
namespace avx2 {

/// Lane k = l[k].*member (a Real of the lane: radius, pair constant).
template <class Lane>
inline Lanes4 lanes_of(const Lane (&l)[kContactBatchWidth], Real Lane::*member) {
  return Lanes4::set(l[0].*member, l[1].*member, l[2].*member, l[3].*member);
}

/// Lane k = *(l[k].*member) (a vector of the lane: position, velocity, spin).
template <class Lane>
inline LaneVec3<Lanes4> lanes_of(const Lane (&l)[kContactBatchWidth], const Vec3* Lane::*member) {
  const Vec3 &a = *(l[0].*member), &b = *(l[1].*member), &c = *(l[2].*member), &d = *(l[3].*member);
  return {Lanes4::set(a.x(), b.x(), c.x(), d.x()), Lanes4::set(a.y(), b.y(), c.y(), d.y()),
          Lanes4::set(a.z(), b.z(), c.z(), d.z())};
}

/// The four lanes share one material pair (then a constant of the pair is one broadcast).
template <class Lane>
inline bool same_phys(const Lane (&l)[kContactBatchWidth]) {
  return l[0].phys == l[1].phys && l[0].phys == l[2].phys && l[0].phys == l[3].phys;
}

/// Lane k = l[k].phys->*member, a constant of the lane's material pair.
template <class Lane, class Phys>
inline Lanes4 phys_lanes(const Lane (&l)[kContactBatchWidth], bool same, Real Phys::*member) {
  if (same) return Lanes4(l[0].phys->*member);
  return Lanes4::set(l[0].phys->*member, l[1].phys->*member, l[2].phys->*member, l[3].phys->*member);
}

/// ig2_sphere_sphere for the four lanes (which touch: batch_lane.hpp), and their radii.
template <class Lane>
inline void sphere_lanes_geometry(const Lane (&l)[kContactBatchWidth], Lanes4& ai, Lanes4& aj,
                                  LaneGeometry<Lanes4>& g) {
  ai = lanes_of(l, &Lane::ai);
  aj = lanes_of(l, &Lane::aj);
  const LaneVec3<Lanes4> rij = lanes_of(l, &Lane::xi) - lanes_of(l, &Lane::xj);
  sphere_sphere_geometry(rij, rij.squaredNorm(), ai + aj, ai, aj, g);
  g.relative_velocity = lanes_of(l, &Lane::vi) - lanes_of(l, &Lane::vj);
  g.angular_velocity_i = lanes_of(l, &Lane::wi);
  g.angular_velocity_j = lanes_of(l, &Lane::wj);
}

/// The lanes' δmax and ξ (SpringHistory).
template <class Lane>
inline LaneHistory<Lanes4> load_history(const Lane (&l)[kContactBatchWidth]) {
  const SpringHistory &h0 = *l[0].history, &h1 = *l[1].history, &h2 = *l[2].history, &h3 = *l[3].history;
  return {Lanes4::set(h0.max_overlap, h1.max_overlap, h2.max_overlap, h3.max_overlap),
          {Lanes4::set(h0.tangential_spring.x(), h1.tangential_spring.x(), h2.tangential_spring.x(),
                       h3.tangential_spring.x()),
           Lanes4::set(h0.tangential_spring.y(), h1.tangential_spring.y(), h2.tangential_spring.y(),
                       h3.tangential_spring.y()),
           Lanes4::set(h0.tangential_spring.z(), h1.tangential_spring.z(), h2.tangential_spring.z(),
                       h3.tangential_spring.z())}};
}

template <class Lane>
inline void store_history(const LaneHistory<Lanes4>& h, const Lane (&l)[kContactBatchWidth]) {
  alignas(32) Real mo[kContactBatchWidth], sx[kContactBatchWidth], sy[kContactBatchWidth],
      sz[kContactBatchWidth];
  _mm256_store_pd(mo, h.max_overlap.v);
  _mm256_store_pd(sx, h.tangential_spring.x.v);
  _mm256_store_pd(sy, h.tangential_spring.y.v);
  _mm256_store_pd(sz, h.tangential_spring.z.v);
  for (int k = 0; k < kContactBatchWidth; ++k) {
    l[k].history->max_overlap = mo[k];
    l[k].history->tangential_spring = Vec3(sx[k], sy[k], sz[k]);
  }
}

inline void store3(Real (&out)[3][kContactBatchWidth], const LaneVec3<Lanes4>& v) {
  _mm256_store_pd(out[0], v.x.v);
  _mm256_store_pd(out[1], v.y.v);
  _mm256_store_pd(out[2], v.z.v);
}

/// What the engine keeps of the four contacts, and the blow-up guard's bits (blowup_guard.hpp).
inline void store_result(const LaneOutput<Lanes4>& out, const Lanes4& overlap, const Lanes4& ai,
                         const Lanes4& aj, Real max_overlap_fraction, ContactBatchResult& r) {
  store3(r.force, out.force);
  store3(r.torque_i, out.torque_i);
  store3(r.torque_j, out.torque_j);
  _mm256_store_pd(r.spring_force, out.spring_force.v);
  _mm256_store_pd(r.normal_stiffness, out.normal_stiffness.v);
  _mm256_store_pd(r.overlap, overlap.v);
  const __m256d components[9] = {out.force.x.v,    out.force.y.v,    out.force.z.v,
                                 out.torque_i.x.v, out.torque_i.y.v, out.torque_i.z.v,
                                 out.torque_j.x.v, out.torque_j.y.v, out.torque_j.z.v};
  r.flagged = blown_up_lanes(overlap.v, ai.v, aj.v, max_overlap_fraction, components);
}

}  // namespace avx2
}  // namespace yade_ext
