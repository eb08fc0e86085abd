// StressServo: the strain rates of the periodic box that hold a normal stress at a target, as in
// the stress-controlled periodic shear box of Shi et al., Granular Matter 22:14 (2020), where the
// box height follows σ_yy. Here the rate is proportional to the error (a first-order servo, no
// overshoot):
//     ε̇ = clamp(g (σ − σ_target), −ε̇_max, ε̇_max),
// σ compression positive, so the box expands (ε̇ > 0) while it is too compressed. With a bulk
// modulus K of the packing the stress relaxes as exp(−K g t): choose g ≈ 1/(K τ) for a relaxation
// time τ long against the contact time and short against the shear time 1/γ̇. In a steady state
// (mean ε̇ = 0) the mean stress equals the target.
//   - NormalStress: ε̇_y from σ_yy (x and z keep their prescribed rates): stress-controlled shear.
//   - MeanStress: ε̇_x = ε̇_y = ε̇_z from p = tr σ/3: isotropic compression to p.
//   - None: the prescribed rates (all zero: constant volume).
#pragma once
#include <algorithm>

#include "yade_ext/core/types.hpp"

namespace yade_ext {

struct StressServo {
  enum class Mode { None, NormalStress, MeanStress };
  Mode mode = Mode::None;
  Real target = 0;           ///< σ_target [Pa]
  Real gain = 0;             ///< g [1/(Pa s)]
  Real max_strain_rate = 0;  ///< ε̇_max [1/s]; the rate is clamped to ±ε̇_max

  /// Strain rates for the measured stress σ; `prescribed` for the axes the servo leaves alone.
  Vec3 strain_rate(const Mat3& stress, const Vec3& prescribed) const {
    auto law = [&](Real measured) {
      return std::clamp(gain * (measured - target), -max_strain_rate, max_strain_rate);
    };
    switch (mode) {
      case Mode::NormalStress: return Vec3(prescribed.x(), law(stress(1, 1)), prescribed.z());
      case Mode::MeanStress: {
        const Real rate = law(stress.trace() / 3);
        return Vec3(rate, rate, rate);
      }
      case Mode::None: break;
    }
    return prescribed;
  }
};

}  // namespace yade_ext
