#include <algorithm>

#include "yade_ext/contact/linear_spring_dashpot/physics.hpp"

namespace yade_ext {
namespace {
Real series2(Real a, Real b) { return (a + b) > 0 ? 2 * a * b / (a + b) : 0.0; }
}  // namespace

LinearSpringDashpotPhys ip2_linear_spring_dashpot(const LinearSpringDashpotMat& a,
                                                  const LinearSpringDashpotMat& b) {
  a.validate();
  b.validate();
  using M = LinearSpringDashpotMat;
  LinearSpringDashpotPhys p;
  p.normal_stiffness = series2(a.get(M::kNormalStiffness), b.get(M::kNormalStiffness));
  p.normal_viscosity = series2(a.get(M::kNormalViscosity), b.get(M::kNormalViscosity));
  p.tangential_stiffness = series2(a.get(M::kTangentialStiffness), b.get(M::kTangentialStiffness));
  p.static_friction = std::min(a.get(M::kStaticFriction), b.get(M::kStaticFriction));
  p.dynamic_friction = std::min(a.get(M::kDynamicFriction), b.get(M::kDynamicFriction));
  p.tangential_viscosity = series2(a.get(M::kTangentialViscosity), b.get(M::kTangentialViscosity));
  p.rolling_stiffness = series2(a.get(M::kRollingStiffness), b.get(M::kRollingStiffness));
  p.rolling_friction = std::min(a.get(M::kRollingFriction), b.get(M::kRollingFriction));
  p.rolling_viscosity = series2(a.get(M::kRollingViscosity), b.get(M::kRollingViscosity));
  p.torsion_stiffness = series2(a.get(M::kTorsionStiffness), b.get(M::kTorsionStiffness));
  p.torsion_friction = std::min(a.get(M::kTorsionFriction), b.get(M::kTorsionFriction));
  p.torsion_viscosity = series2(a.get(M::kTorsionViscosity), b.get(M::kTorsionViscosity));
  p.noncontact = mix_noncontact_adhesion(a.get(M::kNoncontactAdhesion), a.get(M::kNoncontactRange),
                                         b.get(M::kNoncontactAdhesion), b.get(M::kNoncontactRange));
  return p;
}

}  // namespace yade_ext
