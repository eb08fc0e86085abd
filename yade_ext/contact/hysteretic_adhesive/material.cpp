#include "yade_ext/contact/hysteretic_adhesive/material.hpp"

#include "yade_ext/contact/noncontact_adhesion.hpp"

namespace yade_ext {

const std::array<ParameterSpec, HystereticAdhesiveMat::kNumFields>& HystereticAdhesiveMat::specs() {
  static const std::array<ParameterSpec, kNumFields> s = {{
      {"density", "rho", "kg/m^3", 2000.0, Range::positive(), "particle material density"},
      {"loading_stiffness", "k1", "N/m", 100.0, Range::positive(),
       "plastic (virgin) loading stiffness; k1 <= kp, k1 = kp is elastic"},
      {"unloading_stiffness_max", "kp", "N/m", 500.0, Range::positive(),
       "maximum un/reloading stiffness, reached for delta_max >= delta* (the paper's k2)"},
      {"adhesion_stiffness", "kc", "N/m", 0.0, Range::non_negative(),
       "slope of the adhesive limit branch f = -kc delta"},
      {"plasticity_depth", "phi_f", "1", 0.05, Range::left_open(0.0, 1.0),
       "maximum plastic overlap in units of a12 (delta* = kp/(kp-k1) phi_f a12)"},
      {"tangential_stiffness", "kt", "N/m", 20.0, Range::positive(), "tangential spring stiffness"},
      {"static_friction", "mu_s", "1", 0.01, Range::non_negative(), "Coulomb friction, sticking"},
      {"dynamic_friction", "mu_d", "1", 0.01, Range::non_negative(), "Coulomb friction, sliding"},
      {"normal_viscosity", "gamma_n", "kg/s", 2e-3, Range::non_negative(),
       "normal damping coefficient, f = gamma_n * approach rate"},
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

HystereticAdhesiveMat::HystereticAdhesiveMat() {
  for (int f = 0; f < kNumFields; ++f) values[f] = specs()[f].default_value;
}

int HystereticAdhesiveMat::field_index(const std::string& name) {
  for (int f = 0; f < kNumFields; ++f) {
    if (name == specs()[f].name) return f;
  }
  return -1;
}

void HystereticAdhesiveMat::set(Field f, double v) {
  const double old = values[f];
  values[f] = v;
  try {
    validate();
  } catch (...) {
    values[f] = old;
    throw;
  }
}

void HystereticAdhesiveMat::validate() const {
  Violations errors("HystereticAdhesiveMat");
  for (int f = 0; f < kNumFields; ++f) errors.check(specs()[f], values[f]);
  if (std::isfinite(values[kLoadingStiffness]) && std::isfinite(values[kUnloadingStiffnessMax]) &&
      values[kLoadingStiffness] > values[kUnloadingStiffnessMax]) {
    errors.add("loading_stiffness", values[kLoadingStiffness],
               "must be <= unloading_stiffness_max = " + num(values[kUnloadingStiffnessMax]) + " (k1 <= kp)");
  }
  errors.throw_if_any();
}

}  // namespace yade_ext
