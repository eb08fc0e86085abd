// Law2_ScGeom_HystereticAdhesivePhys_Basic: plumbing only. Reads the geometry, calls the kernel,
// returns what the InteractionLoop stores. The compile-time functor the loop is instantiated with.
#pragma once
#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"

namespace yade_ext {

struct Law2_ScGeom_HystereticAdhesivePhys_Basic {
  using Phys = HystereticAdhesivePhys;
  using History = HystereticAdhesiveHistory;
  static YADE_EXT_INLINE ContactOutput go(const Phys& phys, History& history, const ContactGeometry& geom,
                                          Real dt) {
    return hysteretic_adhesive_force(phys, history, geom, dt);
  }
  /// With δ*/a12 of the material pair precomputed (the engine's loop).
  static YADE_EXT_INLINE ContactOutput go(const Phys& phys, History& history, const ContactGeometry& geom,
                                          Real dt, Real flow_overlap_per_radius) {
    return hysteretic_adhesive_force(phys, history, geom, dt, flow_overlap_per_radius * geom.contact_radius);
  }
};

}  // namespace yade_ext
