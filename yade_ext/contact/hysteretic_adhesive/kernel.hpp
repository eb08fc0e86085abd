// The Luding (2008) adhesive, plastic, hysteretic contact kernel: (constants, history, geometry, dt)
// → force, torques, elastic energy; the tangential, rolling and torsion parts are the shared ones
// (contact/friction.hpp). Header-only, no engine includes: unit tests call it directly and
// the engine's InteractionLoop inlines it. Equations: docs/PHYSICS.md §2.3 (normal), §2.6 (tangential),
// §2.7 (rolling, torsion); references Luding, Granular Matter 10:235 (2008), eqs. 6–8, 15, 16, 19.
// The law is written once on lanes R (contact/lanes.hpp): R = Real is the scalar kernel
// (hysteretic_adhesive_force), the four-contact path (kernel_batch.cpp) instantiates the same
// templates for four contacts, so both give the same bits.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>

#include "yade_ext/contact/friction.hpp"
#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"
#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/output.hpp"

namespace yade_ext {

/// Force-free plastic overlap and current unloading stiffness for a given δmax (L08 eqs. 7–8).
template <class R>
struct HystereticBranch {
  R stiffness;        ///< k2(δmax) [N/m]
  R plastic_overlap;  ///< δ0 [m]
};

/// δ*/a12 = kp/(kp − k1) · φf (L08 eq. 7); ∞ for kp ≤ k1 (elastic). A constant of the material
/// pair: the engine computes it once per step and material pair, not per contact.
YADE_EXT_INLINE Real plastic_flow_overlap_per_radius(const HystereticAdhesivePhys& p) {
  const Real dk = p.unloading_stiffness_max - p.loading_stiffness;
  if (dk <= 0) return std::numeric_limits<Real>::infinity();
  return p.unloading_stiffness_max / dk * p.plasticity_depth;
}

YADE_EXT_INLINE Real plastic_flow_overlap(const HystereticAdhesivePhys& p, Real contact_radius) {
  // δ* = kp/(kp − k1) · φf · a12 (L08 eq. 7). For kp = k1 (elastic) δ* = ∞.
  return plastic_flow_overlap_per_radius(p) * contact_radius;
}

/// Step 3 of §2.3: k2 and δ0 from δmax and δ* (P: HystereticAdhesivePhys, or its lanes).
template <class P, class R>
YADE_EXT_INLINE HystereticBranch<R> hysteretic_branch(const P& p, const R& max_overlap,
                                                      const R& flow_overlap) {
  const R k1 = p.loading_stiffness, kp = p.unloading_stiffness_max;
  const auto plastic = flow_overlap < std::numeric_limits<Real>::infinity();
  if (!any_lane(plastic)) return {kp, R(0)};              // elastic
  const R capped = lane_min(max_overlap, flow_overlap);   // δ̂ = min(δmax, δ*)
  const R k2 = k1 + (kp - k1) * (capped / flow_overlap);  // L08 eq. 8
  const R delta0 = capped - k1 * capped / k2;             // (1 − k1/k2) δ̂, "eq. over Fig. 1"
  return {select(plastic, k2, kp), select(plastic, delta0, R(0))};
}

/// Pull-off force of a contact compressed to δmax (docs/PHYSICS.md §2.4): the largest attractive
/// force on its un/reloading branch, where k2 (δ − δ0) meets the adhesive limit −kc δ, i.e.
/// f_adh = kc k2 δ0 / (k2 + kc) [N] (> 0 for attraction; 0 without adhesion or plasticity). At
/// δmax ≥ δ* it is the cap kc kp φf a12 / (kp + kc). The branch is the kernel's own (step 3).
YADE_EXT_INLINE Real hysteretic_pull_off_force(const HystereticAdhesivePhys& p, Real max_overlap,
                                               Real contact_radius) {
  const Real kc = p.adhesion_stiffness;
  if (!(kc > 0) || !(max_overlap > 0)) return 0;
  const HystereticBranch<Real> b = hysteretic_branch(p, max_overlap, plastic_flow_overlap(p, contact_radius));
  return kc * b.stiffness * b.plastic_overlap / (b.stiffness + kc);
}

/// Normal force of §2.3 steps 2–6; updates max_overlap (δmax of the history). Returns f_n
/// (repulsive > 0) and writes the hysteretic (non-viscous) part to f_hys, k2 to k2_out.
/// `flow` is δ* of this contact (plastic_flow_overlap).
template <class P, class R>
YADE_EXT_INLINE R hysteretic_normal_force(const P& p, R& max_overlap, const R& overlap,
                                          const R& approach_rate, const R& flow, R& f_hys, R& k2_out) {
  const R k1 = p.loading_stiffness, kc = p.adhesion_stiffness;
  max_overlap = select(overlap > max_overlap, overlap, max_overlap);      // step 2
  const HystereticBranch<R> b = hysteretic_branch(p, max_overlap, flow);  // step 3
  f_hys = b.stiffness * (overlap - b.plastic_overlap);                    // step 4
  const R adhesive_limit = -kc * overlap;
  const auto adhesive = f_hys < adhesive_limit;  // step 5: adhesive limit
  f_hys = select(adhesive, adhesive_limit, f_hys);
  // Move δmax so that the un/reloading line passes through (δ, −kc δ); explicit in k2 as in
  // MercuryDPM and YADE (docs/PHYSICS.md §2.2, U6). Skipped for k2 ≈ k1 (no plastic branch).
  const auto move = adhesive && (b.stiffness - k1 > 1e-12 * p.unloading_stiffness_max);
  if (any_lane(move))
    max_overlap = select(move, (b.stiffness + kc) / (b.stiffness - k1) * overlap, max_overlap);
  k2_out = b.stiffness;
  return f_hys + p.normal_viscosity * approach_rate;  // step 6, L08 after eq. 8
}

/// The Coulomb reference force F (§2.6 step 3, U5): max(0, f_n + kc δ) ("shifted") or |f_n|.
YADE_EXT_INLINE bool shifted_reference(const HystereticAdhesivePhys& p) {
  return p.coulomb_reference == CoulombReference::Shifted;
}
template <class P, class R>
YADE_EXT_INLINE R coulomb_reference_force(const P& p, const R& fn, const R& overlap) {
  const auto shifted = shifted_reference(p);
  if (all_lanes(shifted)) return lane_max(R(0), fn + p.adhesion_stiffness * overlap);
  if (!any_lane(shifted)) return lane_abs(fn);
  return select(shifted, lane_max(R(0), fn + p.adhesion_stiffness * overlap), lane_abs(fn));
}

/// The full contact on lanes R (§2.3 steps 1–8, §2.6; rolling and torsion §2.7 in the scalar path
/// only), with δ* given: P, H, G, Out are HystereticAdhesivePhys, SpringHistory, ContactGeometry,
/// ContactOutput for R = Real, or their lane versions (kernel_batch.cpp).
template <class R, class P, class H, class G, class Out>
YADE_EXT_INLINE void hysteretic_adhesive_contact(const P& p, H& h, const G& g, const R& dt, const R& flow,
                                                 Out& out) {
  const R approach_rate = -g.relative_velocity.dot(g.normal);  // δ̇ = −(v_i − v_j)·n
  R f_hys = R(0), k2 = p.unloading_stiffness_max;
  const R fn = hysteretic_normal_force(p, h.max_overlap, g.overlap, approach_rate, flow, f_hys, k2);
  out.normal_force = fn;
  out.spring_force = f_hys;
  out.normal_stiffness = k2;
  // Tangential spring (§2.6), rolling and torsion resistance (§2.7): the shared parts.
  friction_forces(p, h, g, dt, fn, coulomb_reference_force(p, fn, g.overlap), out);
}

/// Elastic energy stored in a contact's springs [J], from the normal spring's force f_hys and
/// stiffness k2 and the history after the evaluation: f_hys²/(2 k2) + kt ξ²/2 (+ rolling, torsion).
/// The engine stores (f_hys, k2) per contact and calls this on demand, so that the division is not
/// paid at every step; the kernel's own elastic_energy is the same expression, bit for bit.
YADE_EXT_INLINE Real contact_elastic_energy(const HystereticAdhesivePhys& p,
                                            const HystereticAdhesiveHistory& h, Real f_hys, Real k2) {
  return add_friction_energy(p, h, 0.5 * f_hys * f_hys / k2);  // the un/reloading spring, then the others
}

/// The full contact: normal, tangential, rolling and torsion (§2.3 steps 1–8), with δ* given
/// (`flow` = plastic_flow_overlap(p, g.contact_radius), precomputed by the engine).
YADE_EXT_INLINE ContactOutput hysteretic_adhesive_force(const HystereticAdhesivePhys& p,
                                                        HystereticAdhesiveHistory& h,
                                                        const ContactGeometry& g, Real dt, Real flow) {
  ContactOutput out;
  hysteretic_adhesive_contact(p, h, g, dt, flow, out);
  // Dead code where unused (engine).
  out.elastic_energy = contact_elastic_energy(p, h, out.spring_force, out.normal_stiffness);
  return out;
}

/// The full contact, δ* from the contact radius.
YADE_EXT_INLINE ContactOutput hysteretic_adhesive_force(const HystereticAdhesivePhys& p,
                                                        HystereticAdhesiveHistory& h,
                                                        const ContactGeometry& g, Real dt) {
  return hysteretic_adhesive_force(p, h, g, dt, plastic_flow_overlap(p, g.contact_radius));
}

}  // namespace yade_ext
