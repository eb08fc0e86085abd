// Contact geometry produced by the Ig2 functors and consumed by every Law2 kernel.
// Header-only and free of engine includes so that unit tests can build geometries by hand.
// The sphere–sphere arithmetic is written once on lanes (lanes.hpp): ig2_sphere_sphere is its scalar
// path, the models' four-contact paths its other.
#pragma once
#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/lanes.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Geometry of one contact between body i and partner j (a sphere, an image of a sphere, or a wall).
/// Conventions (docs/PHYSICS.md §2.1): the normal points from j to i; overlap δ = a_i + a_j − |r_ij|.
struct ContactGeometry {
  Vec3 normal = Vec3::UnitZ();             ///< unit normal, from j to i
  Real overlap = 0;                        ///< δ [m], > 0 in contact
  Real contact_radius = 0;                 ///< a12 = 2 a_i a_j/(a_i + a_j); 2 a_i for a wall [m]
  Real branch_i = 0;                       ///< a'_i = a_i − δ/2: centre of i to contact point [m]
  Real branch_j = 0;                       ///< a'_j = a_j − δ/2; 0 for a wall [m]
  Real rolling_radius = 0;                 ///< a'_i a'_j/(a'_i + a'_j); a'_i for a wall [m]
  Vec3 relative_velocity = Vec3::Zero();   ///< v_i − v_j at the centres (wall: v_wall at c) [m/s]
  Vec3 angular_velocity_i = Vec3::Zero();  ///< ω_i [rad/s]
  Vec3 angular_velocity_j = Vec3::Zero();  ///< ω_j [rad/s] (0 for a wall)
  Vec3 contact_point = Vec3::Zero();       ///< c = r_i − a'_i n [m]
};

/// What a law reads of ContactGeometry, on lanes R (the four-contact path; the scalar path reads
/// ContactGeometry itself): no rolling radius and contact point (rolling and torsion are scalar).
template <class R>
struct LaneGeometry {
  LaneVec3<R> normal;
  R overlap, contact_radius, branch_i, branch_j;
  LaneVec3<R> relative_velocity, angular_velocity_i, angular_velocity_j;
};

/// The geometry of touching spheres i and j (docs/PHYSICS.md §2.1) from r_ij = x_i − x_j, d² = |r_ij|²
/// and a_i + a_j: normal, overlap, contact radius, branches, for G = ContactGeometry (R = Real) or
/// LaneGeometry<R>. The touching test and the velocities are the caller's (a four-contact path's
/// lanes touch by contract, and it gathers the velocities where it needs them).
template <class R, class V, class G>
YADE_EXT_INLINE void sphere_sphere_geometry(const V& rij, const R& d2, const R& sum, const R& ai, const R& aj,
                                            G& g) {
  const R d = lane_sqrt(d2);
  g.normal = rij / d;
  g.overlap = sum - d;
  g.contact_radius = 2 * ai * aj / sum;
  g.branch_i = ai - 0.5 * g.overlap;
  g.branch_j = aj - 0.5 * g.overlap;
}

/// The geometry of ig2_sphere_sphere (below) without its touching test, for a pair the caller has tested
/// (the engine's pass 1): also for spheres apart (δ ≤ 0) that a model with an interaction range
/// reaches. Needs x_i ≠ x_j.
inline void sphere_sphere_pair_geometry(const Vec3& xi, Real ai, const Vec3& vi, const Vec3& wi,
                                        const Vec3& xj, Real aj, const Vec3& vj, const Vec3& wj,
                                        ContactGeometry& g, bool rolling_radius = true) {
  const Vec3 rij = xi - xj;
  const Real d2 = rij.squaredNorm();
  const Real sum = ai + aj;
  sphere_sphere_geometry(rij, d2, sum, ai, aj, g);
  if (rolling_radius) g.rolling_radius = g.branch_i * g.branch_j / (g.branch_i + g.branch_j);
  g.relative_velocity = vi - vj;
  g.angular_velocity_i = wi;
  g.angular_velocity_j = wj;
  g.contact_point = xi - g.branch_i * g.normal;
}

/// Ig2_Sphere_Sphere_ScGeom: geometry of sphere i and sphere (or periodic image) j.
/// Returns false (and leaves g untouched) if the spheres do not overlap.
/// `rolling_radius` false: g.rolling_radius is left untouched (a division saved; only rolling and
/// torsion resistance read it).
inline bool ig2_sphere_sphere(const Vec3& xi, Real ai, const Vec3& vi, const Vec3& wi, const Vec3& xj,
                              Real aj, const Vec3& vj, const Vec3& wj, ContactGeometry& g,
                              bool rolling_radius = true) {
  const Real d2 = (xi - xj).squaredNorm();
  const Real sum = ai + aj;
  if (d2 >= sum * sum || d2 <= 0) return false;
  sphere_sphere_pair_geometry(xi, ai, vi, wi, xj, aj, vj, wj, g, rolling_radius);
  return true;
}

/// Ig2_Wall_Sphere_ScGeom: sphere i against a smooth wall whose surface point closest to the centre
/// is `surface_point` and whose normal there (pointing into the material) is `wall_normal`.
/// `wall_velocity` is the wall's velocity at that point. `range` > 0: also a sphere apart from the
/// wall by a gap < range (δ > −range; a model with an interaction range).
inline bool ig2_wall_sphere(const Vec3& xi, Real ai, const Vec3& vi, const Vec3& wi, Real signed_distance,
                            const Vec3& wall_normal, const Vec3& wall_velocity, ContactGeometry& g,
                            Real range = 0) {
  if (signed_distance >= ai + range) return false;
  g.normal = wall_normal;
  g.overlap = ai - signed_distance;
  g.contact_radius = 2 * ai;  // a_j → ∞ (docs/PHYSICS.md §2.1)
  g.branch_i = ai - 0.5 * g.overlap;
  g.branch_j = 0;
  g.rolling_radius = g.branch_i;
  g.relative_velocity = vi - wall_velocity;
  g.angular_velocity_i = wi;
  g.angular_velocity_j = Vec3::Zero();
  g.contact_point = xi - g.branch_i * g.normal;
  return true;
}

}  // namespace yade_ext
