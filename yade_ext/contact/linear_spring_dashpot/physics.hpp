// LinearSpringDashpotPhys: the constants of one material pair of the linear spring–dashpot model,
// made by its Ip2 (mixing only). The per-contact history is the shared SpringHistory.
#pragma once
#include "yade_ext/contact/linear_spring_dashpot/material.hpp"
#include "yade_ext/contact/noncontact_adhesion.hpp"
#include "yade_ext/contact/spring_history.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Contact constants of one material pair (symbols in brackets).
struct LinearSpringDashpotPhys {
  Real normal_stiffness = 500;       ///< k_n [N/m]
  Real normal_viscosity = 2e-3;      ///< γn [kg/s]
  Real tangential_stiffness = 20;    ///< kt [N/m]
  Real static_friction = 0.01;       ///< μs [1]
  Real dynamic_friction = 0.01;      ///< μd [1]
  Real tangential_viscosity = 5e-4;  ///< γt [kg/s]
  Real rolling_stiffness = 0;        ///< kr [N/m]
  Real rolling_friction = 0;         ///< μr [1]
  Real rolling_viscosity = 0;        ///< γr [kg/s]
  Real torsion_stiffness = 0;        ///< ko [N/m]
  Real torsion_friction = 0;         ///< μo [1]
  Real torsion_viscosity = 0;        ///< γo [kg/s]
  NonContactAdhesion noncontact;     ///< c_nc, s_c (../noncontact_adhesion.hpp; off by default)
};

/// Ip2_LinearSpringDashpotMat_LinearSpringDashpotMat_LinearSpringDashpotPhys: the mixing rules of
/// the hysteretic law's Ip2 (ip2.cpp there): stiffnesses and viscosities 2ab/(a+b), friction
/// coefficients the smaller one.
LinearSpringDashpotPhys ip2_linear_spring_dashpot(const LinearSpringDashpotMat& a,
                                                  const LinearSpringDashpotMat& b);

}  // namespace yade_ext
