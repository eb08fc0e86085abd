#include "yade_ext/core/box_deformation.hpp"

#include <cmath>

#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"

namespace yade_ext {

void PeriodicBoxDeformation::action(Scene& s) {
  PeriodicBox& box = s.box;
  if (!box.enabled) {
    throw ParameterError("PeriodicBoxDeformation needs the periodic box: call Scene.set_periodic_box first");
  }
  {
    Violations e("PeriodicBoxDeformation");
    if (!strain_rate.allFinite()) e.add_message("strain_rate must be finite");
    if (servo.mode != StressServo::Mode::None) {
      if (!(servo.gain >= 0) || !std::isfinite(servo.gain))
        e.add("gain", servo.gain, "must be >= 0 [1/(Pa s)]");
      if (!(servo.max_strain_rate >= 0) || !std::isfinite(servo.max_strain_rate))
        e.add("max_strain_rate", servo.max_strain_rate, "must be >= 0 [1/s]");
      if (!std::isfinite(servo.target)) e.add("target_stress", servo.target, "must be finite [Pa]");
    }
    if (!std::isfinite(box.shear_rate)) e.add("shear_rate", box.shear_rate, "must be finite [1/s]");
    e.throw_if_any();
  }
  const bool servo_on = servo.mode != StressServo::Mode::None;
  if (servo_on || measure) {
    last_stress = box_stress(s);
    stress_sum += last_stress.total();
    stress_normal_sum += last_stress.total_normal();
    ++samples;
  }
  const Vec3 rate = servo_on ? servo.strain_rate(last_stress.total(), strain_rate) : strain_rate;
  const Real dt = s.dt;
  const Vec3 L_old = box.size;
  const Vec3 factor = Vec3::Ones() + rate * dt;
  if (!(factor.minCoeff() > 0)) {
    throw SimulationError("PeriodicBoxDeformation: strain rate " + num(rate.minCoeff()) +
                          " 1/s with dt = " + num(dt) + " s would invert the box");
  }
  // Shear offset first, with the old box height: dΔ/dt = ε̇_x Δ + γ̇ L_y (explicit step).
  box.shear_offset = box.shear_offset * factor.x() + box.shear_rate * L_old.y() * dt;
  box.shear_strain += box.shear_rate * dt;
  box.strain_rate = rate;
  if (rate.x() != 0 || rate.y() != 0 || rate.z() != 0) {
    box.size = L_old.cwiseProduct(factor);
    const long n = static_cast<long>(s.size());
    const Real gdot = box.shear_rate;
    const Real half_old = 0.5 * L_old.y(), half_new = 0.5 * box.size.y();
#pragma omp parallel for schedule(static) if (n > s.parallel_min)
    for (long p = 0; p < n; ++p) {
      Vec3& x = s.pos[p];
      const Real y_old = x.y();
      x = x.cwiseProduct(factor);
      // Keep v − u: u_x = γ̇ (y − L_y/2) changes with the affine map of y.
      if (s.kind[p] == BodyKind::Free) s.vel[p].x() += gdot * ((x.y() - half_new) - (y_old - half_old));
    }
  }
}

}  // namespace yade_ext
