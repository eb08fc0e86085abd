// The hysteretic adhesive kernel (kernel.hpp) for four touching sphere–sphere contacts at once,
// one per lane of a 256-bit vector (AVX2). The scalar kernel is latency-bound (two square roots and
// four divisions in one dependency chain per contact); four independent chains in one instruction
// stream hide that latency. It is the scalar kernel's source: the templates behind ig2_sphere_sphere
// and hysteretic_adhesive_force (sphere_sphere_geometry, hysteretic_adhesive_contact) instantiated
// for four lanes (contact/lanes.hpp), each lane the same IEEE operations in the same order (no FMA
// contraction: the file is compiled with -ffp-contract=off; only its AVX2 function is compiled for
// AVX2, through #pragma GCC target, so that no inline function shared with other files is), so the
// results are bit for bit those of the scalar kernel (tests/cpp/test_law_batch.cpp), and runs do
// not depend on which path evaluated a contact.
//
// The blow-up guard's bits (ContactBatchResult::flagged) come from core/blowup_guard_avx2.hpp.
//
// Covered: normal (L08 eqs. 6–8, adhesive limit), tangential spring–dashpot–slider, both Coulomb
// references. Not covered: rolling and torsion resistance; contacts of a material pair with kr > 0
// or ko > 0 go through the scalar kernel (batch_eligible).
#pragma once
#include "yade_ext/contact/batch_lane.hpp"
#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// A lane of this law's batch: pair_constant is δ*/a12 of the material pair
/// (plastic_flow_overlap_per_radius); the history's max_overlap and tangential_spring are updated.
using ContactBatchLane = BasicContactBatchLane<HystereticAdhesivePhys, HystereticAdhesiveHistory>;

/// True where the batch kernel was compiled in (x86-64 with AVX2 support in the compiler, not a
/// -march=native build) and this CPU has AVX2.
bool contact_batch_available();

/// Contacts of this material pair can go through the batch kernel (rolling, torsion and the
/// non-contact adhesion off).
inline bool batch_eligible(const HystereticAdhesivePhys& p) {
  return !(p.rolling_stiffness > 0) && !(p.torsion_stiffness > 0) && !(p.noncontact.range > 0);
}

/// Evaluates four contacts (all lanes must be valid and touching, phys batch_eligible). Only to
/// be called where contact_batch_available() is true.
void hysteretic_adhesive_batch(const ContactBatchLane (&lanes)[kContactBatchWidth], Real dt,
                               Real max_overlap_fraction, ContactBatchResult& result);

}  // namespace yade_ext
