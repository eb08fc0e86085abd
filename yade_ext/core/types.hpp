// Small vector types used throughout (Eigen, fixed size, no dynamic allocation).
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace yade_ext {
using Real = double;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Index = std::int32_t;  ///< particle index in the current (sorted) storage order
using Id = std::int64_t;     ///< stable particle id (insertion order), survives spatial sorting

/// a, b and c all finite. Same result as a.allFinite() && b.allFinite() && c.allFinite(), cheaper:
/// x − x is +0 for finite x and NaN for ±inf or NaN, and a sum with a NaN term is NaN.
inline bool all_finite(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 z = (a - a) + (b - b) + (c - c);
  return z.x() + z.y() + z.z() == 0;
}

/// Rotation about e_z by angle [rad].
inline Mat3 rotation_z(Real angle) { return Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix(); }
}  // namespace yade_ext
