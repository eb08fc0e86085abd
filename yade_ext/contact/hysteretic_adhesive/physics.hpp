// HystereticAdhesivePhys: the per-material-pair constants made by Ip2 (mixing only) and the
// per-contact history (the shared SpringHistory).
#pragma once
#include "yade_ext/contact/hysteretic_adhesive/material.hpp"
#include "yade_ext/contact/noncontact_adhesion.hpp"
#include "yade_ext/contact/spring_history.hpp"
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
  NonContactAdhesion noncontact;  ///< c_nc, s_c (../noncontact_adhesion.hpp; off by default)
};

/// Per-contact history: δmax and the tangential, rolling and torsion springs, the history shared
/// by the engine's contact models (contact/spring_history.hpp).
using HystereticAdhesiveHistory = SpringHistory;

/// Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys: mixing rules.
/// - stiffnesses and viscosities: 2ab/(a+b) (two springs in series, times 2; = a for equal
///   materials, the "reduced" rule of YADE's Ip2_LudingMat_LudingMat_LudingPhys);
/// - friction coefficients: the smaller one (the weaker surface slides);
/// - plasticity depth: arithmetic mean;
/// - Coulomb reference: must agree (ParameterError otherwise);
/// - non-contact adhesion: mix_noncontact_adhesion (both constants 2ab/(a+b)).
/// Walls and fixed particles use their own material through the same rule.
HystereticAdhesivePhys ip2_hysteretic_adhesive(const HystereticAdhesiveMat& a,
                                               const HystereticAdhesiveMat& b);

}  // namespace yade_ext
