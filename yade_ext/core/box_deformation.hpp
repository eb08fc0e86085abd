// PeriodicBoxDeformation: advances the periodic box (periodic_box.hpp) by one step — the shear
// offset, dΔ/dt = ε̇_x Δ + γ̇ L_y, and the box lengths, L_k → (1 + ε̇_k dt) L_k, with the affine map
// of every particle, x_k → (1 + ε̇_k dt) x_k (the lattice of images maps onto itself). The
// particle's velocity relative to the mean shear flow is kept: v_x changes by γ̇ times the change
// of y − L_y/2. The strain rates come from the StressServo (stress_servo.hpp) with the box stress
// of this step, or are prescribed (`strain_rate`; zero: constant volume).
// Place it after the InteractionLoop and before the NewtonIntegrator: the stress is then measured
// with the positions at which the forces were computed. It also accumulates the box stress of
// every step (when the servo is on, or `measure` is true) for time averages.
#pragma once
#include "yade_ext/core/box_stress.hpp"
#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/stress_servo.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

class PeriodicBoxDeformation : public Engine {
 public:
  StressServo servo;
  Vec3 strain_rate = Vec3::Zero();  ///< prescribed ε̇ for the axes the servo leaves alone [1/s]
  bool measure = false;             ///< accumulate the box stress of every step even without a servo

  BoxStress last_stress;  ///< measured at the last step (servo on or measure)
  // Sums for time averages (reset by the caller): Σ σ, Σ σ_normal-only, number of steps.
  Mat3 stress_sum = Mat3::Zero();
  Mat3 stress_normal_sum = Mat3::Zero();
  long samples = 0;

  void action(Scene& scene) override;
  std::string name() const override { return "PeriodicBoxDeformation"; }
};

}  // namespace yade_ext
