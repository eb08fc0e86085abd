// The hysteretic adhesive law (Luding 2008; docs/PHYSICS.md §2) as a contact model of the engine
// (the interface of contact/model.hpp): material, Ip2 mixing, the kernel, its history as the
// checkpoint stores it, and the four-contact AVX2 path.
#pragma once
#include <string>

#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#include "yade_ext/contact/hysteretic_adhesive/kernel_batch.hpp"
#include "yade_ext/contact/model.hpp"
#include "yade_ext/contact/spring_history.hpp"

namespace yade_ext {

/// History: the shared SpringHistory (δmax, ξ, ξr, ξo) and its functions (SpringHistoryParts).
struct HystereticAdhesiveModel : SpringHistoryParts {
  using Material = HystereticAdhesiveMat;
  using Phys = HystereticAdhesivePhys;
  using History = HystereticAdhesiveHistory;
  using BatchPhys = HystereticAdhesivePhys;
  static constexpr const char* kName = "hysteretic";
  static std::string ip2_name() {
    return "Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys";
  }
  static std::string law2_name() { return "Law2_ScGeom_HystereticAdhesivePhys_Basic"; }

  static Real density(const Material& m) { return m.density(); }
  static void validate(const Material& m) { m.validate(); }
  static Phys ip2(const Material& a, const Material& b) { return ip2_hysteretic_adhesive(a, b); }
  /// kp, the stiffest branch (docs/PHYSICS.md §3.4).
  static Real critical_stiffness(const Phys& p) { return p.unloading_stiffness_max; }

  /// δ*/a12 (L08 eq. 7).
  static YADE_EXT_INLINE Real pair_constant(const Phys& p) { return plastic_flow_overlap_per_radius(p); }
  static YADE_EXT_INLINE bool needs_rolling_radius(const Phys& p) {
    return p.rolling_stiffness > 0 || p.torsion_stiffness > 0;
  }
  /// docs/PHYSICS.md §2.3–2.7 with δ* = (δ*/a12) a12.
  /// With the non-contact adhesion part where the pair has one (noncontact_adhesion.hpp).
  static YADE_EXT_INLINE ContactOutput force(const Phys& p, History& h, const ContactGeometry& g, Real dt,
                                             Real flow_per_radius) {
    if (p.noncontact.range > 0) {
      return with_noncontact_adhesion(p.noncontact, h, g, [&] {
        return hysteretic_adhesive_force(p, h, g, dt, flow_per_radius * g.contact_radius);
      });
    }
    return hysteretic_adhesive_force(p, h, g, dt, flow_per_radius * g.contact_radius);
  }
  /// The gap up to which the pair interacts (the non-contact adhesion's s_c; 0 = contact only).
  static YADE_EXT_INLINE Real interaction_range(const Phys& p) {
    return noncontact_interaction_range(p.noncontact);
  }
  static Real elastic_energy(const Phys& p, const History& h, Real spring_force, Real stiffness) {
    return contact_elastic_energy(p, h, spring_force, stiffness);
  }

  // ---- four-contact path (kernel_batch.hpp) --------------------------------------------------
  static bool batch_available() { return contact_batch_available(); }
  static bool batch_eligible(const Phys& p) { return yade_ext::batch_eligible(p); }
  static const BatchPhys* batch_phys(const Phys& p) { return &p; }
  static void batch_force(const ContactBatchLane (&lanes)[kContactBatchWidth], Real dt,
                          Real max_overlap_fraction, ContactBatchResult& result) {
    hysteretic_adhesive_batch(lanes, dt, max_overlap_fraction, result);
  }
};

static_assert(is_contact_model<HystereticAdhesiveModel>,
              "the hysteretic adhesive law must be a contact model");

}  // namespace yade_ext
