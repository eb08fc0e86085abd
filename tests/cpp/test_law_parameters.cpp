// Validation of HystereticAdhesiveMat: each constraint broken once, the message names
// the parameter, its value and the allowed range; all violations reported at once; Ip2 mixing.
#include <gtest/gtest.h>

#include <string>

#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"

namespace yade_ext {
namespace {
using M = HystereticAdhesiveMat;

/// The message of the ParameterError thrown by validate() on a material with one field changed;
/// empty if nothing was thrown.
std::string violation(M::Field f, double v) {
  M m;
  m.values[f] = v;
  try {
    m.validate();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

struct Case {
  M::Field field;
  double value;
  const char* expected;  // the full message
};

TEST(LawParameters, DefaultsAreThePaperValues) {
  const M m;  // docs/PHYSICS.md §0.2
  EXPECT_EQ(m.density(), 2000);
  EXPECT_EQ(m.loading_stiffness(), 100);
  EXPECT_EQ(m.unloading_stiffness_max(), 500);
  EXPECT_EQ(m.adhesion_stiffness(), 0);
  EXPECT_EQ(m.plasticity_depth(), 0.05);
  EXPECT_EQ(m.tangential_stiffness(), 20);
  EXPECT_EQ(m.static_friction(), 0.01);
  EXPECT_EQ(m.dynamic_friction(), 0.01);
  EXPECT_EQ(m.normal_viscosity(), 2e-3);
  EXPECT_EQ(m.tangential_viscosity(), 5e-4);
  EXPECT_FALSE(m.rolling_enabled());
  EXPECT_FALSE(m.torsion_enabled());
  EXPECT_EQ(m.coulomb_reference, CoulombReference::Shifted);
  EXPECT_NO_THROW(m.validate());
}

TEST(LawParameters, EachConstraintBrokenOnceNamesParameterValueAndRange) {
  const Case cases[] = {
      {M::kLoadingStiffness, 600,
       "HystereticAdhesiveMat.loading_stiffness = 600 is invalid: must be <= "
       "unloading_stiffness_max"},
      {M::kAdhesionStiffness, -1, "HystereticAdhesiveMat.adhesion_stiffness = -1 is invalid: must be >= 0"},
      {M::kPlasticityDepth, 0, "HystereticAdhesiveMat.plasticity_depth = 0 is invalid: must be in (0, 1]"},
      {M::kPlasticityDepth, 1.5,
       "HystereticAdhesiveMat.plasticity_depth = 1.5 is invalid: must be in (0, 1]"},
      {M::kLoadingStiffness, 0, "HystereticAdhesiveMat.loading_stiffness = 0 is invalid: must be > 0"},
      {M::kUnloadingStiffnessMax, -5,
       "HystereticAdhesiveMat.unloading_stiffness_max = -5 is invalid: must be > 0"},
      {M::kTangentialStiffness, 0, "HystereticAdhesiveMat.tangential_stiffness = 0 is invalid: must be > 0"},
      {M::kRollingStiffness, -1, "HystereticAdhesiveMat.rolling_stiffness = -1 is invalid: must be >= 0"},
      {M::kTorsionStiffness, -2, "HystereticAdhesiveMat.torsion_stiffness = -2 is invalid: must be >= 0"},
      {M::kNormalViscosity, -0.001,
       "HystereticAdhesiveMat.normal_viscosity = -0.001 is invalid: must be >= 0"},
      {M::kTangentialViscosity, -1,
       "HystereticAdhesiveMat.tangential_viscosity = -1 is invalid: must be >= 0"},
      {M::kRollingViscosity, -1, "HystereticAdhesiveMat.rolling_viscosity = -1 is invalid: must be >= 0"},
      {M::kTorsionViscosity, -1, "HystereticAdhesiveMat.torsion_viscosity = -1 is invalid: must be >= 0"},
      {M::kStaticFriction, -0.1, "HystereticAdhesiveMat.static_friction = -0.1 is invalid: must be >= 0"},
      {M::kDynamicFriction, -0.1, "HystereticAdhesiveMat.dynamic_friction = -0.1 is invalid: must be >= 0"},
      {M::kRollingFriction, -0.1, "HystereticAdhesiveMat.rolling_friction = -0.1 is invalid: must be >= 0"},
      {M::kTorsionFriction, -0.1, "HystereticAdhesiveMat.torsion_friction = -0.1 is invalid: must be >= 0"},
      {M::kDensity, 0, "HystereticAdhesiveMat.density = 0 is invalid: must be > 0"},
      {M::kDensity, -2000, "HystereticAdhesiveMat.density = -2000 is invalid: must be > 0"},
      {M::kDensity, std::nan(""), "HystereticAdhesiveMat.density = nan is invalid: must be > 0"},
      {M::kAdhesionStiffness, std::nan(""),
       "HystereticAdhesiveMat.adhesion_stiffness = nan is invalid: must be >= 0"},
      {M::kNormalViscosity, HUGE_VAL,
       "HystereticAdhesiveMat.normal_viscosity = inf is invalid: must be >= 0"},
  };
  for (const Case& c : cases) {
    const std::string msg = violation(c.field, c.value);
    SCOPED_TRACE(M::specs()[c.field].name);
    EXPECT_EQ(msg.rfind(c.expected, 0), 0u) << "got: " << msg;  // the message starts with it
    EXPECT_NE(msg.find(M::specs()[c.field].name), std::string::npos);
    // A non-positive kp also breaks k1 <= kp, so that case legitimately reports two violations.
    if (c.field != M::kUnloadingStiffnessMax) {
      EXPECT_EQ(msg.find(';'), std::string::npos) << "only one violation expected: " << msg;
    }
  }
}

TEST(LawParameters, BoundaryValuesAreAccepted) {
  EXPECT_EQ(violation(M::kLoadingStiffness, 500), "");  // k1 = kp: elastic
  EXPECT_EQ(violation(M::kPlasticityDepth, 1.0), "");
  EXPECT_EQ(violation(M::kAdhesionStiffness, 0), "");
  EXPECT_EQ(violation(M::kNormalViscosity, 0), "");
  EXPECT_EQ(violation(M::kStaticFriction, 0), "");
  EXPECT_EQ(violation(M::kRollingStiffness, 0), "");
}

TEST(LawParameters, AllViolationsReportedAtOnce) {
  M m;
  m.values[M::kDensity] = -1;
  m.values[M::kPlasticityDepth] = 1.5;
  m.values[M::kAdhesionStiffness] = -3;
  m.values[M::kStaticFriction] = std::nan("");
  m.values[M::kLoadingStiffness] = 900;
  try {
    m.validate();
    FAIL() << "no ParameterError";
  } catch (const ParameterError& e) {
    const std::string msg = e.what();
    for (const char* name : {"density = -1", "plasticity_depth = 1.5", "adhesion_stiffness = -3",
                             "static_friction = nan", "loading_stiffness = 900"}) {
      EXPECT_NE(msg.find(name), std::string::npos) << name << " missing in: " << msg;
    }
    size_t count = 0;
    for (size_t pos = msg.find("is invalid"); pos != std::string::npos;
         pos = msg.find("is invalid", pos + 1)) {
      ++count;
    }
    EXPECT_EQ(count, 5u) << msg;
  }
}

TEST(LawParameters, SetterValidatesAndRollsBack) {
  M m;
  EXPECT_THROW(m.set(M::kPlasticityDepth, 1.5), ParameterError);
  EXPECT_EQ(m.plasticity_depth(), 0.05);
  EXPECT_THROW(m.set(M::kLoadingStiffness, 501), ParameterError);  // k1 > kp
  EXPECT_EQ(m.loading_stiffness(), 100);
  m.set(M::kAdhesionStiffness, 200);
  EXPECT_EQ(m.adhesion_stiffness(), 200);
  // ParameterError is a std::invalid_argument (becomes a ValueError in Python).
  EXPECT_THROW(m.set(M::kDensity, 0), std::invalid_argument);
}

TEST(LawParameters, SpecTableIsComplete) {
  // One declaration per parameter: names are unique, round-trip through field_index, have a unit,
  // a doc line, and a default inside the declared range.
  for (int f = 0; f < M::kNumFields; ++f) {
    const ParameterSpec& s = M::specs()[f];
    EXPECT_EQ(M::field_index(s.name), f) << s.name;
    EXPECT_GT(std::string(s.unit).size(), 0u) << s.name;
    EXPECT_GT(std::string(s.doc).size(), 10u) << s.name;
    EXPECT_TRUE(s.range.contains(s.default_value)) << s.name;
  }
  EXPECT_EQ(M::field_index("no_such_parameter"), -1);
}

TEST(LawIp2, EqualMaterialsGiveTheirOwnValues) {
  M m;
  m.set(M::kAdhesionStiffness, 200);
  const HystereticAdhesivePhys p = ip2_hysteretic_adhesive(m, m);
  EXPECT_DOUBLE_EQ(p.loading_stiffness, 100);
  EXPECT_DOUBLE_EQ(p.unloading_stiffness_max, 500);
  EXPECT_DOUBLE_EQ(p.adhesion_stiffness, 200);
  EXPECT_DOUBLE_EQ(p.plasticity_depth, 0.05);
  EXPECT_DOUBLE_EQ(p.tangential_stiffness, 20);
  EXPECT_DOUBLE_EQ(p.static_friction, 0.01);
  EXPECT_DOUBLE_EQ(p.normal_viscosity, 2e-3);
  EXPECT_DOUBLE_EQ(p.tangential_viscosity, 5e-4);
  EXPECT_EQ(p.rolling_stiffness, 0);
  EXPECT_EQ(p.torsion_stiffness, 0);
}

TEST(LawIp2, MixingRulesOfDifferentMaterials) {
  M a, b;
  a.set(M::kLoadingStiffness, 100);
  b.set(M::kUnloadingStiffnessMax, 1500);
  b.set(M::kLoadingStiffness, 300);
  b.set(M::kAdhesionStiffness, 200);
  a.set(M::kStaticFriction, 0.2);
  b.set(M::kStaticFriction, 0.5);
  b.set(M::kPlasticityDepth, 0.15);
  const HystereticAdhesivePhys p = ip2_hysteretic_adhesive(a, b);
  EXPECT_DOUBLE_EQ(p.loading_stiffness, 2 * 100.0 * 300 / 400);  // springs in series, ×2
  EXPECT_DOUBLE_EQ(p.unloading_stiffness_max, 2 * 500.0 * 1500 / 2000);
  EXPECT_DOUBLE_EQ(p.adhesion_stiffness, 0);  // a non-adhesive partner: no adhesion
  EXPECT_DOUBLE_EQ(p.static_friction, 0.2);   // the smaller one
  EXPECT_DOUBLE_EQ(p.plasticity_depth, 0.1);  // arithmetic mean
  // Symmetric in its arguments.
  const HystereticAdhesivePhys q = ip2_hysteretic_adhesive(b, a);
  EXPECT_EQ(q.loading_stiffness, p.loading_stiffness);
  EXPECT_EQ(q.plasticity_depth, p.plasticity_depth);
  EXPECT_EQ(q.static_friction, p.static_friction);
}

TEST(LawIp2, CoulombReferencesMustAgree) {
  M a, b;
  b.coulomb_reference = CoulombReference::Absolute;
  try {
    ip2_hysteretic_adhesive(a, b);
    FAIL() << "no ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("coulomb_reference"), std::string::npos);
  }
}

TEST(LawIp2, InvalidMaterialIsRejected) {
  M a, b;
  b.values[M::kPlasticityDepth] = 2;  // bypasses the setter
  EXPECT_THROW(ip2_hysteretic_adhesive(a, b), ParameterError);
}

}  // namespace
}  // namespace yade_ext
