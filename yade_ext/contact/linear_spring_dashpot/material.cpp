#include "yade_ext/contact/linear_spring_dashpot/material.hpp"

#include "yade_ext/contact/noncontact_adhesion.hpp"

namespace yade_ext {

const std::array<ParameterSpec, LinearSpringDashpotMat::kNumFields>& LinearSpringDashpotMat::specs() {
  // Defaults: k_n = the hysteretic law's kp and the same tangential, rolling and torsion values,
  // so that a switch of the normal model changes the normal force only.
  static const std::array<ParameterSpec, kNumFields> s = {{
      {"density", "rho", "kg/m^3", 2000.0, Range::positive(), "particle material density"},
      {"normal_stiffness", "k_n", "N/m", 500.0, Range::positive(),
       "normal spring stiffness, f_n = k_n delta + gamma_n delta_dot"},
      {"normal_viscosity", "gamma_n", "kg/s", 2e-3, Range::non_negative(),
       "normal damping coefficient, f = gamma_n * approach rate"},
      {"tangential_stiffness", "kt", "N/m", 20.0, Range::positive(), "tangential spring stiffness"},
      {"static_friction", "mu_s", "1", 0.01, Range::non_negative(), "Coulomb friction, sticking"},
      {"dynamic_friction", "mu_d", "1", 0.01, Range::non_negative(), "Coulomb friction, sliding"},
      {"tangential_viscosity", "gamma_t", "kg/s", 5e-4, Range::non_negative(),
       "tangential damping coefficient"},
      {"rolling_stiffness", "kr", "N/m", 0.0, Range::non_negative(),
       "rolling spring stiffness (0 = rolling resistance off)"},
      {"rolling_friction", "mu_r", "1", 0.0, Range::non_negative(), "rolling Coulomb coefficient"},
      {"rolling_viscosity", "gamma_r", "kg/s", 0.0, Range::non_negative(), "rolling damping"},
      {"torsion_stiffness", "ko", "N/m", 0.0, Range::non_negative(),
       "torsion spring stiffness (0 = torsion resistance off)"},
      {"torsion_friction", "mu_o", "1", 0.0, Range::non_negative(), "torsion Coulomb coefficient"},
      {"torsion_viscosity", "gamma_o", "kg/s", 0.0, Range::non_negative(), "torsion damping"},
      noncontact_adhesion_spec(),
      noncontact_range_spec(),
  }};
  return s;
}

LinearSpringDashpotMat::LinearSpringDashpotMat() {
  for (int f = 0; f < kNumFields; ++f) values[f] = specs()[f].default_value;
}

int LinearSpringDashpotMat::field_index(const std::string& name) {
  for (int f = 0; f < kNumFields; ++f) {
    if (name == specs()[f].name) return f;
  }
  return -1;
}

void LinearSpringDashpotMat::set(Field f, double v) {
  const double old = values[f];
  values[f] = v;
  try {
    validate();
  } catch (...) {
    values[f] = old;
    throw;
  }
}

void LinearSpringDashpotMat::validate() const {
  Violations errors("LinearSpringDashpotMat");
  for (int f = 0; f < kNumFields; ++f) errors.check(specs()[f], values[f]);
  errors.throw_if_any();
}

}  // namespace yade_ext
