// HystereticAdhesiveMat: the material of Luding's adhesive, plastic, hysteretic contact law
// (Luding 2008, Granular Matter 10:235). Parameters are declared once in kSpecs.
#pragma once
#include <array>
#include <string>

#include "yade_ext/core/parameter.hpp"

namespace yade_ext {

/// Which normal force the Coulomb limit refers to (docs/PHYSICS.md §2.6, U5).
enum class CoulombReference : int {
  Shifted = 0,   ///< μ · max(0, f_n + kc δ)   (Luding 2008, as in woo) — default
  Absolute = 1,  ///< μ · |f_n|                 (YADE, MercuryDPM)
};

struct HystereticAdhesiveMat {
  enum Field : int {
    kDensity,
    kLoadingStiffness,
    kUnloadingStiffnessMax,
    kAdhesionStiffness,
    kPlasticityDepth,
    kTangentialStiffness,
    kStaticFriction,
    kDynamicFriction,
    kNormalViscosity,
    kTangentialViscosity,
    kRollingStiffness,
    kRollingFriction,
    kRollingViscosity,
    kTorsionStiffness,
    kTorsionFriction,
    kTorsionViscosity,
    kNoncontactAdhesion,  ///< the non-contact adhesion part (../noncontact_adhesion.hpp)
    kNoncontactRange,
    kNumFields
  };
  /// name, symbol, unit, default (paper values, docs/PHYSICS.md §0.2), range, doc.
  static const std::array<ParameterSpec, kNumFields>& specs();

  std::array<double, kNumFields> values{};
  CoulombReference coulomb_reference = CoulombReference::Shifted;

  /// Paper defaults; throws ParameterError (all violations at once) if any value is invalid.
  HystereticAdhesiveMat();
  double get(Field f) const { return values[f]; }
  void set(Field f, double v);  ///< validates the whole material after the change
  void validate() const;
  static int field_index(const std::string& name);  ///< -1 if unknown

  double density() const { return values[kDensity]; }
  double loading_stiffness() const { return values[kLoadingStiffness]; }
  double unloading_stiffness_max() const { return values[kUnloadingStiffnessMax]; }
  double adhesion_stiffness() const { return values[kAdhesionStiffness]; }
  double plasticity_depth() const { return values[kPlasticityDepth]; }
  double tangential_stiffness() const { return values[kTangentialStiffness]; }
  double static_friction() const { return values[kStaticFriction]; }
  double dynamic_friction() const { return values[kDynamicFriction]; }
  double normal_viscosity() const { return values[kNormalViscosity]; }
  double tangential_viscosity() const { return values[kTangentialViscosity]; }
  bool rolling_enabled() const { return values[kRollingStiffness] > 0.0; }
  bool torsion_enabled() const { return values[kTorsionStiffness] > 0.0; }
};

}  // namespace yade_ext
