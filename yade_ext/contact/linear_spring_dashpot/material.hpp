// LinearSpringDashpotMat: the material of the linear spring–dashpot contact (Cundall & Strack
// 1979; docs/PHYSICS.md §2 for the shared tangential, rolling and torsion parts). Parameters are
// declared once in specs().
#pragma once
#include <array>
#include <string>

#include "yade_ext/core/parameter.hpp"

namespace yade_ext {

struct LinearSpringDashpotMat {
  enum Field : int {
    kDensity,
    kNormalStiffness,
    kNormalViscosity,
    kTangentialStiffness,
    kStaticFriction,
    kDynamicFriction,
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
  /// name, symbol, unit, default, range, doc.
  static const std::array<ParameterSpec, kNumFields>& specs();

  std::array<double, kNumFields> values{};

  /// Defaults; throws ParameterError (all violations at once) if any value is invalid.
  LinearSpringDashpotMat();
  double get(Field f) const { return values[f]; }
  void set(Field f, double v);  ///< validates the whole material after the change
  void validate() const;
  static int field_index(const std::string& name);  ///< -1 if unknown

  double density() const { return values[kDensity]; }
};

}  // namespace yade_ext
