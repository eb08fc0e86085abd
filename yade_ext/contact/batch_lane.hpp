// The interface of a model's four-contact (SIMD) path: one lane per touching sphere–sphere contact,
// and what the engine keeps of the four. A model with such a path provides batch_force (model.hpp).
#pragma once
#include "yade_ext/core/types.hpp"

namespace yade_ext {

constexpr int kContactBatchWidth = 4;

/// One contact of a batch: sphere i and sphere (or periodic image of) j, which must overlap
/// (0 < |x_i − x_j|² < (a_i + a_j)²), the material pair's constants and the contact's history.
template <class Phys, class History>
struct BasicContactBatchLane {
  const Vec3* xi;
  const Vec3* vi;
  const Vec3* wi;
  const Vec3* xj;
  const Vec3* vj;
  const Vec3* wj;
  Real ai, aj;
  Real pair_constant;  ///< the model's constant of the material pair (Model::pair_constant)
  const Phys* phys;
  History* history;  ///< updated
};

/// What the engine keeps of each contact, lane l in element [l].
struct ContactBatchResult {
  alignas(32) Real force[3][kContactBatchWidth];          ///< on i [N]
  alignas(32) Real torque_i[3][kContactBatchWidth];       ///< [N m]
  alignas(32) Real torque_j[3][kContactBatchWidth];       ///< [N m]
  alignas(32) Real spring_force[kContactBatchWidth];      ///< the normal spring's force f_s [N]
  alignas(32) Real normal_stiffness[kContactBatchWidth];  ///< its stiffness k_s [N/m]
  alignas(32) Real overlap[kContactBatchWidth];           ///< δ [m]
  /// Bit l set: lane l trips the engine's blow-up guard (core/blowup_guard_avx2.hpp).
  int flagged;
};

}  // namespace yade_ext
