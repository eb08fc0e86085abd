// The hysteretic adhesive kernel (kernel.hpp) for four touching sphere–sphere contacts at once,
// one per lane of a 256-bit vector (AVX2). The scalar kernel is latency-bound (two square roots and
// four divisions in one dependency chain per contact); four independent chains in one instruction
// stream hide that latency. Every lane does the same IEEE operations in the same order as
// ig2_sphere_sphere + hysteretic_adhesive_force (no FMA contraction: the file is compiled with
// -ffp-contract=off; only its AVX2 functions are compiled for AVX2, through #pragma GCC target, so
// that no inline function shared with other files is), so the results are bit for bit those of the scalar kernel
// (tests/cpp/test_law_batch.cpp), and runs do not depend on which path evaluated a contact.
//
// Covered: normal (L08 eqs. 6–8, adhesive limit), tangential spring–dashpot–slider, both Coulomb
// references. Not covered: rolling and torsion resistance; contacts of a material pair with kr > 0
// or ko > 0 go through the scalar kernel (batch_eligible).
#pragma once
#include <cstddef>
#include <cstdint>

#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

constexpr int kContactBatchWidth = 4;

/// One contact of a batch: sphere i and sphere (or periodic image of) j, which must overlap
/// (0 < |x_i − x_j|² < (a_i + a_j)²), and the material pair's constants and the contact's history.
struct ContactBatchLane {
  const Vec3* xi;
  const Vec3* vi;
  const Vec3* wi;
  const Vec3* xj;
  const Vec3* vj;
  const Vec3* wj;
  Real ai, aj;
  Real flow_per_radius;  ///< δ*/a12 of the material pair (plastic_flow_overlap_per_radius)
  const HystereticAdhesivePhys* phys;
  HystereticAdhesiveHistory* history;  ///< updated: max_overlap, tangential_spring
};

/// What the engine keeps of each contact, lane l in element [l].
struct ContactBatchResult {
  alignas(32) Real force[3][kContactBatchWidth];     ///< on i [N]
  alignas(32) Real torque_i[3][kContactBatchWidth];  ///< [N m]
  alignas(32) Real torque_j[3][kContactBatchWidth];  ///< [N m]
  alignas(32) Real hysteretic_force[kContactBatchWidth];  ///< f_hys [N]
  alignas(32) Real normal_stiffness[kContactBatchWidth];  ///< k2 [N/m]
  alignas(32) Real overlap[kContactBatchWidth];           ///< δ [m]
  /// Bit l set: lane l overlaps by more than max_overlap_fraction of its smaller radius, or its
  /// force or torques are not finite (the engine's blow-up guard).
  int flagged;
};

/// True where the batch kernel was compiled in (x86-64 with AVX2 support in the compiler, not a
/// -march=native build) and this CPU has AVX2.
bool contact_batch_available();

/// Contacts of this material pair can go through the batch kernel (rolling and torsion off).
inline bool batch_eligible(const HystereticAdhesivePhys& p) {
  return !(p.rolling_stiffness > 0) && !(p.torsion_stiffness > 0);
}

/// Evaluates four contacts (all lanes must be valid and touching, phys batch_eligible). Only to
/// be called where contact_batch_available() is true.
void hysteretic_adhesive_batch(const ContactBatchLane (&lanes)[kContactBatchWidth], Real dt,
                               Real max_overlap_fraction, ContactBatchResult& result);

/// The pair list as pass 1 of the engine's pair loop reads it.
struct PairListView {
  const Vec3* pos;
  const Real* radius;
  const std::int32_t* pair_i;
  const std::int32_t* pair_j;
  const std::int8_t* pair_image;
  const Mat3* image_rotation;  ///< [image + 3]: the rotation of the partner's periodic image
  /// Periodic box (periodic_box.hpp): [image + kBoxImageOffset], the translation of the partner's
  /// image; nullptr for the wedge, whose images are rotations.
  const Vec3* image_shift = nullptr;
};

struct TouchingCounts {
  std::size_t touching, opened;
};

/// Pair c touches: the test of ig2_sphere_sphere, !(d² ≥ (a_i + a_j)² or d² ≤ 0), with the
/// partner through its periodic image for a seam pair.
inline bool pair_touching(const PairListView& v, long c) {
  const std::int32_t i = v.pair_i[c], j = v.pair_j[c];
  const int img = v.pair_image[c];
  const Vec3 xj = img == 0 ? v.pos[j]
                  : v.image_shift ? Vec3(v.pos[j] + v.image_shift[img + kBoxImageOffset])
                                  : Vec3(v.image_rotation[img + 3] * v.pos[j]);
  const Real d2 = (v.pos[i] - xj).squaredNorm();
  const Real sum = v.radius[i] + v.radius[j];
  return !(d2 >= sum * sum || d2 <= 0);
}

/// Records pass 1's result for pair c: appends it to `touching` if it touches (written without a
/// branch on the test: the list has room for every pair), to `opened` if it touched at its last
/// evaluation but not now; sets active[c].
struct TouchingRecorder {
  std::uint8_t* active;
  std::int32_t* touching;
  std::int32_t* opened;
  TouchingCounts n{0, 0};
  void add(long c, std::uint8_t touch) {
    touching[n.touching] = static_cast<std::int32_t>(c);
    n.touching += touch;
    if (active[c] > touch) opened[n.opened++] = static_cast<std::int32_t>(c);
    active[c] = touch;
  }
};

/// Pass 1 of the pair loop for the pairs [begin, end), one at a time (any CPU).
inline TouchingCounts find_touching_pairs_scalar(const PairListView& v, long begin, long end,
                                                 std::uint8_t* active, std::int32_t* touching,
                                                 std::int32_t* opened) {
  TouchingRecorder r{active, touching, opened};
  for (long c = begin; c < end; ++c) r.add(c, pair_touching(v, c));
  return r.n;
}

/// The same, four pairs at a time with AVX2 gathers and the same bits; seam pairs and the last
/// pairs of the range go through pair_touching. Only where contact_batch_available().
TouchingCounts find_touching_pairs(const PairListView& v, long begin, long end, std::uint8_t* active,
                                   std::int32_t* touching, std::int32_t* opened);

}  // namespace yade_ext
