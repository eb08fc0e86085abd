// Non-contact adhesion: an optional part of a contact model (docs/PHYSICS.md §2.11). An attraction
// that acts across a gap s = −δ > 0 up to a cut-off s_c and keeps its value at contact while the
// spheres touch, a van der Waals-like force of the paper's outlook ("the long range (non-contact)
// term") in the linear form of Luding's reversible adhesion (Luding, Granular Matter 10:235 (2008),
// §2.3; MercuryDPM's reversible adhesive species):
//     f_nc(δ) = −f0                        δ > 0   (in contact, added to the contact law's f_n)
//     f_nc(δ) = −f0 (1 + δ/s_c)       −s_c < δ ≤ 0 (apart, within range: the only force)
//     f_nc(δ) = 0                          δ ≤ −s_c
// with f0 = c_nc a12 (a12 = 2 a_i a_j/(a_i + a_j), 2 a_i against a wall): the force at contact grows
// with the pair's reduced radius, as van der Waals' A a12/(12 s0²) does. It is conservative, a
// function of δ only: the potential is U(δ) = −f0 (s_c + δ)²/(2 s_c) apart and −f0 (s_c/2 + δ) in
// contact, so the work to pull a pair from contact beyond s_c is f0 s_c/2. Reversible: any two
// spheres closer than s_c attract, whether or not they touched before. The part carries no history;
// a pair that is apart has no contact history (the contact law's history is erased, §2.2).
// Header-only, no engine includes.
#pragma once
#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/output.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// The part's constants of one material pair.
struct NonContactAdhesion {
  Real force_per_radius = 0;  ///< c_nc [N/m]: f0 = c_nc a12; 0 = off
  Real range = 0;             ///< s_c [m]: the gap beyond which it vanishes; 0 = off
};

/// The part's two material parameters, declared once; each model's material table lists them.
inline ParameterSpec noncontact_adhesion_spec() {
  return {"noncontact_adhesion",
          "c_nc",
          "N/m",
          0.0,
          Range::non_negative(),
          "non-contact adhesion: attraction f0 = c_nc a12 at contact, falling linearly to 0 at the gap "
          "noncontact_range (0 = off)"};
}
inline ParameterSpec noncontact_range_spec() {
  return {"noncontact_range",
          "s_c",
          "m",
          0.0,
          Range::non_negative(),
          "gap up to which the non-contact adhesion acts (0 = off)"};
}

/// Ip2: both constants mixed as the stiffnesses, 2ab/(a+b) (0 if either material has none).
inline NonContactAdhesion mix_noncontact_adhesion(Real force_per_radius_a, Real range_a,
                                                  Real force_per_radius_b, Real range_b) {
  auto series2 = [](Real a, Real b) { return (a + b) > 0 ? 2 * a * b / (a + b) : Real(0); };
  NonContactAdhesion p;
  p.force_per_radius = series2(force_per_radius_a, force_per_radius_b);
  p.range = series2(range_a, range_b);
  if (!(p.force_per_radius > 0) || !(p.range > 0)) p = NonContactAdhesion{};  // off unless both are set
  return p;
}

/// The largest gap at which the pair interacts [m]: s_c, or 0 when the part is off.
YADE_EXT_INLINE Real noncontact_interaction_range(const NonContactAdhesion& a) { return a.range; }

/// f_nc(δ) for the pair's f0 = c_nc a12 [N] (> 0 repulsive: f_nc ≤ 0).
YADE_EXT_INLINE Real noncontact_normal_force(const NonContactAdhesion& a, Real contact_radius, Real overlap) {
  const Real f0 = a.force_per_radius * contact_radius;
  if (overlap > 0) return -f0;
  if (!(overlap > -a.range)) return 0;
  return -f0 * (1 + overlap / a.range);
}

/// U(δ) [J], zero beyond the cut-off, continuous at contact: f_nc(δ) = dU/dδ (repulsive positive, as
/// k δ = d(k δ²/2)/dδ).
YADE_EXT_INLINE Real noncontact_potential_energy(const NonContactAdhesion& a, Real contact_radius,
                                                 Real overlap) {
  const Real f0 = a.force_per_radius * contact_radius;
  if (overlap > 0) return -f0 * (0.5 * a.range + overlap);
  if (!(overlap > -a.range)) return 0;
  const Real x = a.range + overlap;
  return -f0 * x * x / (2 * a.range);
}

/// The contact model M's force with the part added (the model calls it where a.range > 0): in
/// contact the law's output with −f0 n added to the force (the law's own Coulomb reference, so the
/// attraction does not change its friction limit); apart, the law's history erased (the contact is
/// open, §2.2) and the attraction alone. `law()` evaluates the contact law.
template <class History, class Law>
YADE_EXT_INLINE ContactOutput with_noncontact_adhesion(const NonContactAdhesion& a, History& h,
                                                       const ContactGeometry& g, Law&& law) {
  const Real fn = noncontact_normal_force(a, g.contact_radius, g.overlap);
  if (!(g.overlap > 0)) {
    h = History{};
    ContactOutput out;
    out.normal_force = fn;
    out.force = fn * g.normal;
    return out;
  }
  ContactOutput out = law();
  out.normal_force += fn;
  out.force += fn * g.normal;
  return out;
}

}  // namespace yade_ext
