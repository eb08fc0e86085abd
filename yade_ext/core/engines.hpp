// The basic engines of the loop (YADE names): ForceResetter, GravityEngine, NewtonIntegrator
// (leapfrog, optional Cundall damping), KinematicMotion (prescribed motion of kinematic particles).
#pragma once
#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

class ForceResetter : public Engine {
 public:
  void action(Scene& scene) override;
  std::string name() const override { return "ForceResetter"; }
  Role role() const override { return Role::ForceReset; }
};

/// Adds m g to every free particle (g = scene.gravity).
class GravityEngine : public Engine {
 public:
  void action(Scene& scene) override;
  std::string name() const override { return "GravityEngine"; }
};

/// Leapfrog (YADE's NewtonIntegrator): v(t+dt/2) = v(t−dt/2) + a dt, x(t+dt) = x(t) + v dt, for
/// translation and rotation of free spheres. `damping` is Cundall's non-viscous damping λ
/// (f_k ← f_k − λ |f_k| sign(v_k)), 0 by default; only for preparation. Stops the run with a
/// SimulationError naming the particle if a position or velocity becomes non-finite.
class NewtonIntegrator : public Engine {
 public:
  Real damping = 0;
  void action(Scene& scene) override;
  std::string name() const override { return "NewtonIntegrator"; }
  Role role() const override { return Role::Integrator; }
};

/// Kinematic particles: with Ω ≠ 0, exact rotation about e_z, x(t) = R(Ω t − wrap Θ) x(0),
/// v = Ω e_z × x, ω = Ω e_z; with Ω = 0, translation at their prescribed velocity.
class KinematicMotion : public Engine {
 public:
  void action(Scene& scene) override;
  std::string name() const override { return "KinematicMotion"; }
};

}  // namespace yade_ext
