// ContactOutput: what one evaluation of a contact model returns (every model, every path), and
// LaneOutput, the same on lanes (lanes.hpp) for the four-contact path.
#pragma once
#include "yade_ext/contact/lanes.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

struct ContactOutput {
  Vec3 force = Vec3::Zero();             ///< total force on i [N] (−force acts on j)
  Vec3 torque_i = Vec3::Zero();          ///< torque on i about its centre [N m]
  Vec3 torque_j = Vec3::Zero();          ///< torque on j about its centre [N m]
  Real normal_force = 0;                 ///< f_n, > 0 repulsive, includes viscosity [N]
  Vec3 tangential_force = Vec3::Zero();  ///< f_t on i [N]
  Real elastic_energy = 0;               ///< recoverable energy stored in the springs [J]
  bool sliding = false;                  ///< Coulomb limit active
  /// The normal spring's force without viscosity, f_s [N], and its current stiffness k_s [N/m]:
  /// the engine keeps (f_s, k_s) per contact for the elastic energy f_s²/(2 k_s) on demand.
  Real spring_force = 0;
  Real normal_stiffness = 0;
};

/// ContactOutput on lanes R, without the elastic energy (the engine computes it on demand from
/// spring_force and normal_stiffness). A law writes its results into ContactOutput (R = Real) or this.
template <class R>
struct LaneOutput {
  LaneVec3<R> force, torque_i, torque_j;
  R normal_force;
  LaneVec3<R> tangential_force;
  MaskOf<R> sliding;
  R spring_force, normal_stiffness;
};

}  // namespace yade_ext
