// The linear spring–dashpot contact (kernel.hpp) as a contact model of the engine (the interface
// of contact/model.hpp). No four-contact path: every contact goes through the scalar kernel.
#pragma once
#include <string>

#include "yade_ext/contact/linear_spring_dashpot/kernel.hpp"
#include "yade_ext/contact/model.hpp"
#include "yade_ext/contact/spring_history.hpp"

namespace yade_ext {

struct LinearSpringDashpotModel : SpringHistoryParts {
  using Material = LinearSpringDashpotMat;
  using Phys = LinearSpringDashpotPhys;
  using History = SpringHistory;
  using BatchPhys = LinearSpringDashpotPhys;
  static constexpr const char* kName = "linear";
  static std::string ip2_name() {
    return "Ip2_LinearSpringDashpotMat_LinearSpringDashpotMat_LinearSpringDashpotPhys";
  }
  static std::string law2_name() { return "Law2_ScGeom_LinearSpringDashpotPhys_Basic"; }

  static Real density(const Material& m) { return m.density(); }
  static void validate(const Material& m) { m.validate(); }
  static Phys ip2(const Material& a, const Material& b) { return ip2_linear_spring_dashpot(a, b); }
  static Real critical_stiffness(const Phys& p) { return p.normal_stiffness; }

  static YADE_EXT_INLINE Real pair_constant(const Phys&) { return 0; }
  static YADE_EXT_INLINE bool needs_rolling_radius(const Phys& p) {
    return p.rolling_stiffness > 0 || p.torsion_stiffness > 0;
  }
  /// With the non-contact adhesion part where the pair has one (noncontact_adhesion.hpp).
  static YADE_EXT_INLINE ContactOutput force(const Phys& p, History& h, const ContactGeometry& g, Real dt,
                                             Real) {
    if (p.noncontact.range > 0)
      return with_noncontact_adhesion(p.noncontact, h, g,
                                      [&] { return linear_spring_dashpot_force(p, h, g, dt); });
    return linear_spring_dashpot_force(p, h, g, dt);
  }
  static YADE_EXT_INLINE Real interaction_range(const Phys& p) {
    return noncontact_interaction_range(p.noncontact);
  }
  static Real elastic_energy(const Phys& p, const History& h, Real spring_force, Real stiffness) {
    return linear_elastic_energy(p, h, spring_force, stiffness);
  }

  static bool batch_available() { return false; }
  static bool batch_eligible(const Phys&) { return false; }
  static const BatchPhys* batch_phys(const Phys& p) { return &p; }
  static void batch_force(const BasicContactBatchLane<BatchPhys, History> (&)[kContactBatchWidth], Real, Real,
                          ContactBatchResult&) {}
};

static_assert(is_contact_model<LinearSpringDashpotModel>,
              "the linear spring-dashpot must be a contact model");

}  // namespace yade_ext
