// The linear spring–dashpot contact kernel: (constants, history, geometry, dt) → force, torques,
// elastic energy. Normal force f_n = k_n δ + γn δ̇ (Cundall & Strack 1979; no adhesion, no
// plasticity, f_n < 0 possible at the end of a damped unloading); the tangential, rolling and
// torsion parts are the shared ones (friction.hpp; docs/PHYSICS.md §2.6, §2.7) with the Coulomb
// reference F = max(0, f_n) (docs/PHYSICS.md §2.6 with kc = 0). Header-only, no engine includes.
#pragma once
#include <algorithm>

#include "yade_ext/contact/friction.hpp"
#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/linear_spring_dashpot/physics.hpp"
#include "yade_ext/contact/output.hpp"

namespace yade_ext {

/// Elastic energy of the contact's springs [J]: f_s²/(2 k_n) = k_n δ²/2 from the normal spring's
/// force f_s = k_n δ, plus the tangential, rolling and torsion springs.
YADE_EXT_INLINE Real linear_elastic_energy(const LinearSpringDashpotPhys& p, const SpringHistory& h, Real f_s,
                                           Real k_n) {
  return add_friction_energy(p, h, 0.5 * f_s * f_s / k_n);
}

YADE_EXT_INLINE ContactOutput linear_spring_dashpot_force(const LinearSpringDashpotPhys& p, SpringHistory& h,
                                                          const ContactGeometry& g, Real dt) {
  ContactOutput out;
  const Real approach_rate = -g.relative_velocity.dot(g.normal);  // δ̇ = −(v_i − v_j)·n
  if (g.overlap > h.max_overlap) h.max_overlap = g.overlap;       // recorded only (snapshots)
  const Real f_s = p.normal_stiffness * g.overlap;                // the spring, k_n δ
  const Real fn = f_s + p.normal_viscosity * approach_rate;       // + the dashpot, γn δ̇
  out.normal_force = fn;
  out.spring_force = f_s;
  out.normal_stiffness = p.normal_stiffness;
  friction_forces(p, h, g, dt, fn, std::max(Real(0), fn), out);
  out.elastic_energy = linear_elastic_energy(p, h, f_s, p.normal_stiffness);
  return out;
}

}  // namespace yade_ext
