// The tangential, rolling and torsion parts shared by the contact models: spring–dashpot–sliders
// with a Coulomb limit (docs/PHYSICS.md §2.6, §2.7; Luding 2008 eqs. 15, 16, 19), given the
// model's Coulomb reference force F. Templates over the model's Phys, which names the parameters
// tangential_stiffness kt, tangential_viscosity γt, static_friction μs, dynamic_friction μd,
// rolling_stiffness kr, rolling_viscosity γr, rolling_friction μr, torsion_stiffness ko,
// torsion_viscosity γo, torsion_friction μo. History: SpringHistory (spring_history.hpp).
// spring_slider and the tangential part are written on lanes (lanes.hpp), for the scalar and the
// four-contact paths; rolling and torsion are scalar only.
#pragma once
#include <cmath>

#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/output.hpp"
#include "yade_ext/contact/spring_history.hpp"

namespace yade_ext {

/// One spring–dashpot–slider (tangential, rolling): projects the spring into the tangent plane,
/// forms the trial force, applies the Coulomb limit, updates the spring. Returns the force. On lanes
/// R with vectors V (lanes.hpp); `sliding` is set where the Coulomb limit is active.
template <class R, class V, class M>
YADE_EXT_INLINE V spring_slider(V& spring, const V& n, const V& slip_velocity, const R& stiffness,
                                const R& viscosity, const R& mu_s, const R& mu_d, const R& reference_force,
                                const R& dt, M& sliding) {
  spring -= spring.dot(n) * n;                                      // objectivity: project (§2.6 step 1)
  const V trial = -stiffness * spring - viscosity * slip_velocity;  // step 2
  const R limit_s = mu_s * reference_force;
  const R trial_norm = trial.norm();
  const auto stick = trial_norm <= limit_s;
  sliding = !stick;
  if (all_lanes(stick)) {  // stick (step 4)
    spring += slip_velocity * dt;
    return trial;
  }
  // Slip (step 5), in some lane: f = μd F f_t0/|f_t0|, and 0 where |f_t0| = 0 (or NaN).
  const auto positive = trial_norm > 0;
  V f_slip = mu_d * reference_force / trial_norm * trial;
  if (!all_lanes(positive)) f_slip = select(positive, f_slip, V(V::Zero()));
  const V spring_slip = -(f_slip + viscosity * slip_velocity) / stiffness;
  spring = select(stick, V(spring + slip_velocity * dt), spring_slip);
  return select(stick, trial, f_slip);
}

/// Rolling and torsion resistance (§2.7; L08 eqs. 15, 16), off unless kr > 0 or ko > 0: adds their
/// torques to out and updates their springs (the scalar path of friction_forces).
template <class Phys>
YADE_EXT_INLINE void rolling_torsion_forces(const Phys& p, SpringHistory& h, const ContactGeometry& g,
                                            Real dt, Real reference, ContactOutput& out) {
  const Vec3& n = g.normal;
  if (p.rolling_stiffness > 0 || p.torsion_stiffness > 0) {
    // One block for both, so that a'_i a'_j/(a'_i + a'_j) is not computed when both are off.
    const Real ar = g.rolling_radius;
    // Rolling resistance (L08 eq. 15), off unless kr > 0.
    if (p.rolling_stiffness > 0) {
      const Vec3 vr = -ar * (n.cross(g.angular_velocity_i) - n.cross(g.angular_velocity_j));
      bool rs = false;
      const Vec3 fr = spring_slider(h.rolling_spring, n, vr, p.rolling_stiffness, p.rolling_viscosity,
                                    p.rolling_friction, p.rolling_friction, reference, dt, rs);
      const Vec3 tr = ar * n.cross(fr);
      out.torque_i += tr;
      out.torque_j -= tr;
    }
    // Torsion resistance (L08 eq. 16), off unless ko > 0. 1-D spring along n.
    if (p.torsion_stiffness > 0) {
      const Real vo = ar * n.dot(g.angular_velocity_i - g.angular_velocity_j);
      Real fo = -p.torsion_stiffness * h.torsion_spring - p.torsion_viscosity * vo;
      const Real limit = p.torsion_friction * reference;
      if (std::abs(fo) <= limit) {
        h.torsion_spring += vo * dt;
      } else {
        fo = std::copysign(limit, fo);
        h.torsion_spring = -(fo + p.torsion_viscosity * vo) / p.torsion_stiffness;
      }
      out.torque_i += ar * fo * n;
      out.torque_j -= ar * fo * n;
    }
  }
}

/// Tangential force (§2.6), then rolling and torsion resistance (§2.7, off unless kr > 0 or ko > 0,
/// scalar path only: a four-contact path takes no such material pair), for a contact whose normal
/// force fn is known: sets out.force = fn n + f_t, the torques, the tangential force and the
/// sliding flag; updates the springs of h. On lanes R: P, H, G, Out are the model's Phys,
/// SpringHistory, ContactGeometry, ContactOutput for R = Real, and their lane versions otherwise.
template <class R, class P, class H, class G, class Out>
YADE_EXT_INLINE void friction_forces(const P& p, H& h, const G& g, const R& dt, const R& fn,
                                     const R& reference, Out& out) {
  using V = Vec3Of<R>;
  const V& n = g.normal;
  // Tangential spring (§2.6). v_c = v_i − v_j + n × (a'_i ω_i + a'_j ω_j).
  const V vc =
      g.relative_velocity + n.cross(g.branch_i * g.angular_velocity_i + g.branch_j * g.angular_velocity_j);
  const V vt = vc - vc.dot(n) * n;
  const V ft = spring_slider(h.tangential_spring, n, vt, p.tangential_stiffness, p.tangential_viscosity,
                             p.static_friction, p.dynamic_friction, reference, dt, out.sliding);
  out.tangential_force = ft;
  out.force = fn * n + ft;
  const V nxft = n.cross(ft);
  out.torque_i = -g.branch_i * nxft;  // (c − r_i) × f_t
  out.torque_j = -g.branch_j * nxft;  // (c − r_j) × (−f_t)
  if constexpr (kScalarLane<R>) rolling_torsion_forces(p, h, g, dt, reference, out);
}

/// Adds the energy of the tangential, rolling and torsion springs, kt ξ²/2 (+ kr ξr²/2, ko ξo²/2),
/// to e (the normal spring's energy) [J].
template <class Phys>
YADE_EXT_INLINE Real add_friction_energy(const Phys& p, const SpringHistory& h, Real e) {
  e += 0.5 * p.tangential_stiffness * h.tangential_spring.squaredNorm();
  if (p.rolling_stiffness > 0) e += 0.5 * p.rolling_stiffness * h.rolling_spring.squaredNorm();
  if (p.torsion_stiffness > 0) e += 0.5 * p.torsion_stiffness * h.torsion_spring * h.torsion_spring;
  return e;
}

}  // namespace yade_ext
