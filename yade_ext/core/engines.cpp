#include "yade_ext/core/engines.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/scene.hpp"

namespace yade_ext {

void ForceResetter::action(Scene& s) {
  const long n = static_cast<long>(s.size());
#pragma omp parallel for schedule(static) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    s.force[p].setZero();
    s.torque[p].setZero();
  }
}

void GravityEngine::action(Scene& s) {
  const long n = static_cast<long>(s.size());
  const Vec3 g = s.gravity;
  const BodyKind* __restrict kind = s.kind.data();
  const Real* __restrict mass = s.mass.data();
  Vec3* __restrict force = s.force.data();
#pragma omp parallel for schedule(static) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    if (kind[p] == BodyKind::Free) force[p] += mass[p] * g;
  }
}

namespace {
inline Real cundall(Real f, Real v, Real damping) {
  return f - damping * std::abs(f) * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0));
}
}  // namespace

void NewtonIntegrator::action(Scene& s) {
  if (!(damping >= 0 && damping < 1)) {
    throw ParameterError("NewtonIntegrator.damping = " + num(damping) + " is invalid: must be in [0, 1)");
  }
  const long n = static_cast<long>(s.size());
  const Real dt = s.dt;
  long bad = std::numeric_limits<long>::max();
  // Raw pointers: with std::vector the compiler reloads every data pointer after each store.
  const BodyKind* __restrict kind = s.kind.data();
  const Vec3* __restrict force = s.force.data();
  const Vec3* __restrict torque = s.torque.data();
  const Real* __restrict inv_mass = s.inv_mass.data();
  const Real* __restrict inv_inertia = s.inv_inertia.data();
  Vec3* __restrict pos = s.pos.data();
  Vec3* __restrict vel = s.vel.data();
  Vec3* __restrict angvel = s.angvel.data();
  const Real damp = damping;
#pragma omp parallel for schedule(static) reduction(min : bad) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    if (kind[p] != BodyKind::Free) continue;
    Vec3 f = force[p];
    Vec3 t = torque[p];
    if (damp > 0) {
      for (int k = 0; k < 3; ++k) {
        f[k] = cundall(f[k], vel[p][k], damp);
        t[k] = cundall(t[k], angvel[p][k], damp);
      }
    }
    const Vec3 v = vel[p] + f * (inv_mass[p] * dt);
    const Vec3 w = angvel[p] + t * (inv_inertia[p] * dt);
    const Vec3 x = pos[p] + v * dt;
    vel[p] = v;
    angvel[p] = w;
    pos[p] = x;
    if (!all_finite(x, v, w)) bad = std::min(bad, p);
  }
  if (bad != std::numeric_limits<long>::max()) {
    throw SimulationError(
        "blow-up at step " + std::to_string(s.step) + " (t = " + num(s.time) + " s): particle id " +
        std::to_string(s.id[bad]) +
        " has a non-finite position or velocity; reduce dt (critical_dt = " + num(s.critical_dt()) + " s)");
  }
}

void KinematicMotion::action(Scene& s) {
  const long n = static_cast<long>(s.size());
  const Real t = s.time + s.dt;  // positions for the end of this step, like the integrator
  const Real dt = s.dt;
  const Real theta = s.wedge_angle();
  long bad = std::numeric_limits<long>::max();
#pragma omp parallel for schedule(static) reduction(min : bad) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    if (s.kind[p] != BodyKind::Kinematic) continue;
    const Real w = s.kin_omega[p];
    if (w != 0) {
      const Real angle = w * t - s.wrap[p] * theta;
      const Real c = std::cos(angle), sn = std::sin(angle);
      const Vec3& x0 = s.kin_origin[p];
      s.pos[p] = Vec3(c * x0.x() - sn * x0.y(), sn * x0.x() + c * x0.y(), x0.z());
      s.vel[p] = Vec3(-w * s.pos[p].y(), w * s.pos[p].x(), 0);
      s.angvel[p] = Vec3(0, 0, w);
    } else {
      s.pos[p] += s.vel[p] * dt;
    }
    if (!(s.pos[p].allFinite() && s.vel[p].allFinite() && s.angvel[p].allFinite())) bad = std::min(bad, p);
  }
  if (bad != std::numeric_limits<long>::max()) {
    throw SimulationError("blow-up at step " + std::to_string(s.step) + ": kinematic particle id " +
                          std::to_string(s.id[bad]) + " has a non-finite prescribed position or velocity");
  }
}

}  // namespace yade_ext
