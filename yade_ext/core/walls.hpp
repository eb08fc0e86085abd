// Analytic walls (smooth backing walls): a horizontal plane z = z0 and a vertical cylinder r = R
// about e_z. They act through the same Law2 as particles, with wall contact geometry (a12 = 2a,
// infinite partner mass). A wall may rotate about e_z (its surface velocity is Ω e_z × c).
#pragma once
#include <cmath>

#include "yade_ext/core/types.hpp"

namespace yade_ext {

struct Wall {
  enum class Type : int { PlaneZ = 0, Cylinder = 1 };
  Type type = Type::PlaneZ;
  Real position = 0;  ///< z0 of a plane or R of a cylinder [m]
  /// +1: material on the side of increasing z (plane) or r (cylinder: an inner wall);
  /// −1: material below the plane or inside the cylinder (an outer wall).
  int side = +1;
  Real angular_velocity = 0;  ///< Ω about e_z [rad/s]
  int material = 0;

  /// Signed distance of point x from the wall surface, positive on the material side; the unit
  /// normal into the material and the closest surface point are returned too.
  Real distance(const Vec3& x, Vec3& normal) const {
    if (type == Type::PlaneZ) {
      normal = Vec3(0, 0, side);
      return side * (x.z() - position);
    }
    const Real r = std::hypot(x.x(), x.y());
    const Vec3 er = r > 0 ? Vec3(x.x() / r, x.y() / r, 0) : Vec3(1, 0, 0);
    normal = side * er;
    return side * (r - position);
  }
  Vec3 surface_velocity(const Vec3& c) const {
    return Vec3(-angular_velocity * c.y(), angular_velocity * c.x(), 0);
  }
};

}  // namespace yade_ext
