// HystereticAdhesivePhys: the per-material-pair constants made by Ip2 (mixing only) and the
// per-contact history (plain data, 64 bytes, no heap object per contact).
#pragma once
#include "yade_ext/contact/hysteretic_adhesive/material.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Contact constants of one material pair (docs/PHYSICS.md §2, symbols in brackets).
struct HystereticAdhesivePhys {
  Real loading_stiffness = 100;        ///< k1 [N/m]
  Real unloading_stiffness_max = 500;  ///< kp [N/m]
  Real adhesion_stiffness = 0;         ///< kc [N/m]
  Real plasticity_depth = 0.05;        ///< φf [1]
  Real tangential_stiffness = 20;      ///< kt [N/m]
  Real static_friction = 0.01;         ///< μs [1]
  Real dynamic_friction = 0.01;        ///< μd [1]
  Real normal_viscosity = 2e-3;        ///< γn [kg/s]
  Real tangential_viscosity = 5e-4;    ///< γt [kg/s]
  Real rolling_stiffness = 0;          ///< kr [N/m]
  Real rolling_friction = 0;           ///< μr [1]
  Real rolling_viscosity = 0;          ///< γr [kg/s]
  Real torsion_stiffness = 0;          ///< ko [N/m]
  Real torsion_friction = 0;           ///< μo [1]
  Real torsion_viscosity = 0;          ///< γo [kg/s]
  CoulombReference coulomb_reference = CoulombReference::Shifted;
};

/// Per-contact history. Created zero when a contact forms, erased when it opens (δ ≤ 0).
/// Frame: vectors are Cartesian in the frame of body i (for a seam contact: i's real copy);
/// under a rigid rotation R of the pair they transform as v → R v. Under the swap i ↔ j the
/// springs change sign (they measure the displacement of i relative to j) and max_overlap is kept.
struct HystereticAdhesiveHistory {
  Real max_overlap = 0;                         ///< δmax [m]
  Vec3 tangential_spring = Vec3::Zero();        ///< ξ [m]
  Vec3 rolling_spring = Vec3::Zero();           ///< ξr [m]
  Real torsion_spring = 0;                      ///< ξo [m] (along n)
};

/// Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys: mixing rules.
/// - stiffnesses and viscosities: 2ab/(a+b) (two springs in series, times 2; = a for equal
///   materials, the "reduced" rule of YADE's Ip2_LudingMat_LudingMat_LudingPhys);
/// - friction coefficients: the smaller one (the weaker surface slides);
/// - plasticity depth: arithmetic mean;
/// - Coulomb reference: must agree (ParameterError otherwise).
/// Walls and fixed particles use their own material through the same rule.
HystereticAdhesivePhys ip2_hysteretic_adhesive(const HystereticAdhesiveMat& a,
                                               const HystereticAdhesiveMat& b);

}  // namespace yade_ext
