// Engine: one element of the ordered engine list that a script assembles (YADE's vocabulary).
// Engines are called once per step (never per particle or contact from Python).
#pragma once
#include <memory>
#include <string>

namespace yade_ext {

class Scene;

class Engine {
 public:
  virtual ~Engine() = default;
  /// Do this engine's work for the current step.
  virtual void action(Scene& scene) = 0;
  /// YADE-style class name, used in messages and in the engine-list check.
  virtual std::string name() const = 0;
  /// Role in the list check (exactly one integrator, one collider, one interaction loop).
  enum class Role { Other, ForceReset, Collider, InteractionLoop, Integrator };
  virtual Role role() const { return Role::Other; }
  bool dead = false;   ///< skipped when true (YADE's Engine.dead)
  double seconds = 0;  ///< wall time spent in action() (for the per-engine profile)
};

/// An engine that acts every `every_steps` steps (step counter after the step's integration).
class PeriodicEngine : public Engine {
 public:
  long every_steps = 1;
  bool due(long step) const { return every_steps > 0 && step % every_steps == 0; }
};

using EnginePtr = std::shared_ptr<Engine>;

}  // namespace yade_ext
