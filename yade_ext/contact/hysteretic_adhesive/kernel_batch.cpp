// Four contacts per call, AVX2 (kernel_batch.hpp): the law's own templates (kernel.hpp,
// ../friction.hpp, ../geometry.hpp) instantiated for the lane type avx2::Lanes4
// (../lanes_avx2.hpp), with the shared plumbing of ../batch_avx2.hpp. Nothing of the law is
// written here: only which constants of the material pair it reads.
//
// Where YADE_EXT_BATCH_AVX2 is defined (CMake: GCC on x86-64, not -march=native) the functions
// below are compiled for AVX2 through #pragma GCC target, and the file with -ffp-contract=off. Not
// the whole file with -mavx2: the inline functions it shares with other files (Eigen's, the
// law's) would be emitted with AVX2 instructions too, and the linker may keep that copy for every
// caller, which would break the scalar path on a CPU without AVX2. The law's templates are parsed
// outside the AVX2 region (for the default target) and inlined into the AVX2 function, which gives
// them its instructions.
#include "yade_ext/contact/hysteretic_adhesive/kernel_batch.hpp"

#include <stdexcept>

#if defined(YADE_EXT_BATCH_AVX2)
#include <immintrin.h>

#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#endif

namespace yade_ext {

#if defined(YADE_EXT_BATCH_AVX2)

bool contact_batch_available() {
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  return has_avx2;
}

#pragma GCC push_options
#pragma GCC target("avx2")

}  // namespace yade_ext

#include "yade_ext/contact/batch_avx2.hpp"

namespace yade_ext {
namespace {

using avx2::Lanes4;

/// The constants of the four lanes' material pairs that the law reads (HystereticAdhesivePhys's
/// names, a lane each).
struct PhysLanes {
  Lanes4 loading_stiffness, unloading_stiffness_max, adhesion_stiffness, normal_viscosity;
  Lanes4 tangential_stiffness, tangential_viscosity, static_friction, dynamic_friction;
  avx2::Mask4 shifted;  ///< coulomb_reference == Shifted
};

avx2::Mask4 shifted_reference(const PhysLanes& p) { return p.shifted; }

PhysLanes phys_lanes(const ContactBatchLane (&l)[kContactBatchWidth]) {
  using P = HystereticAdhesivePhys;
  const bool same = avx2::same_phys(l);
  auto lanes = [&](Real P::*member) { return avx2::phys_lanes(l, same, member); };
  auto shifted = [&](int k) { return shifted_reference(*l[k].phys) ? 1.0 : 0.0; };
  const Lanes4 shifted_lanes =
      same ? Lanes4(shifted(0)) : Lanes4::set(shifted(0), shifted(1), shifted(2), shifted(3));
  return {lanes(&P::loading_stiffness), lanes(&P::unloading_stiffness_max), lanes(&P::adhesion_stiffness),
          lanes(&P::normal_viscosity),  lanes(&P::tangential_stiffness),    lanes(&P::tangential_viscosity),
          lanes(&P::static_friction),   lanes(&P::dynamic_friction),        Lanes4(0.0) < shifted_lanes};
}

}  // namespace

// flatten: every call inlined, so that the lane operations the law's templates call end up in
// this AVX2 function (../lanes_avx2.hpp).
__attribute__((flatten)) void hysteretic_adhesive_batch(const ContactBatchLane (&l)[kContactBatchWidth],
                                                        Real dt, Real max_overlap_fraction,
                                                        ContactBatchResult& r) {
  const PhysLanes p = phys_lanes(l);
  Lanes4 ai, aj;
  LaneGeometry<Lanes4> g;
  avx2::sphere_lanes_geometry(l, ai, aj, g);
  LaneHistory<Lanes4> h = avx2::load_history(l);
  // δ* = (δ*/a12) a12 (L08 eq. 7), as the model's force.
  const Lanes4 flow = avx2::lanes_of(l, &ContactBatchLane::pair_constant) * g.contact_radius;
  LaneOutput<Lanes4> out;
  hysteretic_adhesive_contact(p, h, g, Lanes4(dt), flow, out);
  avx2::store_result(out, g.overlap, ai, aj, max_overlap_fraction, r);
  avx2::store_history(h, l);
}

#pragma GCC pop_options

#else  // no AVX2 batch kernel in this build

bool contact_batch_available() { return false; }

void hysteretic_adhesive_batch(const ContactBatchLane (&)[kContactBatchWidth], Real, Real,
                               ContactBatchResult&) {
  throw std::logic_error("hysteretic_adhesive_batch: not compiled in (contact_batch_available() is false)");
}

#endif

}  // namespace yade_ext
