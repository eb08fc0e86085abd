#include <algorithm>

#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"

namespace yade_ext {
namespace {
Real series2(Real a, Real b) { return (a + b) > 0 ? 2 * a * b / (a + b) : 0.0; }
}  // namespace

HystereticAdhesivePhys ip2_hysteretic_adhesive(const HystereticAdhesiveMat& a,
                                               const HystereticAdhesiveMat& b) {
  a.validate();
  b.validate();
  if (a.coulomb_reference != b.coulomb_reference) {
    throw ParameterError(
        "Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys: the two materials "
        "use different coulomb_reference settings; they must agree");
  }
  using M = HystereticAdhesiveMat;
  HystereticAdhesivePhys p;
  p.loading_stiffness = series2(a.get(M::kLoadingStiffness), b.get(M::kLoadingStiffness));
  p.unloading_stiffness_max = series2(a.get(M::kUnloadingStiffnessMax), b.get(M::kUnloadingStiffnessMax));
  p.adhesion_stiffness = series2(a.get(M::kAdhesionStiffness), b.get(M::kAdhesionStiffness));
  p.plasticity_depth = 0.5 * (a.get(M::kPlasticityDepth) + b.get(M::kPlasticityDepth));
  p.tangential_stiffness = series2(a.get(M::kTangentialStiffness), b.get(M::kTangentialStiffness));
  p.static_friction = std::min(a.get(M::kStaticFriction), b.get(M::kStaticFriction));
  p.dynamic_friction = std::min(a.get(M::kDynamicFriction), b.get(M::kDynamicFriction));
  p.normal_viscosity = series2(a.get(M::kNormalViscosity), b.get(M::kNormalViscosity));
  p.tangential_viscosity = series2(a.get(M::kTangentialViscosity), b.get(M::kTangentialViscosity));
  p.rolling_stiffness = series2(a.get(M::kRollingStiffness), b.get(M::kRollingStiffness));
  p.rolling_friction = std::min(a.get(M::kRollingFriction), b.get(M::kRollingFriction));
  p.rolling_viscosity = series2(a.get(M::kRollingViscosity), b.get(M::kRollingViscosity));
  p.torsion_stiffness = series2(a.get(M::kTorsionStiffness), b.get(M::kTorsionStiffness));
  p.torsion_friction = std::min(a.get(M::kTorsionFriction), b.get(M::kTorsionFriction));
  p.torsion_viscosity = series2(a.get(M::kTorsionViscosity), b.get(M::kTorsionViscosity));
  p.noncontact = mix_noncontact_adhesion(a.get(M::kNoncontactAdhesion), a.get(M::kNoncontactRange),
                                         b.get(M::kNoncontactAdhesion), b.get(M::kNoncontactRange));
  p.coulomb_reference = a.coulomb_reference;
  return p;
}

}  // namespace yade_ext
