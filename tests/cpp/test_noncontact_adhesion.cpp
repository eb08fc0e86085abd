// The non-contact adhesion part (contact/noncontact_adhesion.hpp, docs/PHYSICS.md §2.11): its force
// against the analytic path, its potential and the work of separation, the mixing, the history of
// a pair that opens within range, and the engine: pairs apart by more than the skin found by the
// neighbour search, the force on every particle equal to a brute-force sum over all pairs within
// range, walls, momentum, and the batch path left to contact-only pairs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <variant>

#include "test_law_helpers.hpp"
#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;

namespace {

constexpr double kForcePerRadius = 2.0;  // c_nc [N/m]: f0 = 2 mN for a12 = 1 mm
constexpr double kRange = 5e-4;          // s_c [m]: wider than the automatic skin 0.2 <a> = 2e-4 m

HystereticAdhesiveMat adhesive_material(double c_nc = kForcePerRadius, double s_c = kRange, double kc = 100) {
  using M = HystereticAdhesiveMat;
  M m;
  m.values[M::kAdhesionStiffness] = kc;
  m.values[M::kNoncontactAdhesion] = c_nc;
  m.values[M::kNoncontactRange] = s_c;
  m.validate();
  return m;
}

/// Geometry of sphere i above j along e_z at overlap δ (negative: a gap), at rest.
ContactGeometry geometry(double overlap, double ai, double aj) {
  return test::normal_geometry(overlap, 0, ai, aj);
}

void engines(Scene& s) {
  s.engines.clear();
  s.engines.push_back(std::make_shared<ForceResetter>());
  s.engines.push_back(std::make_shared<VerletCollider>());
  s.engines.push_back(std::make_shared<InteractionLoop>());
  s.engines.push_back(std::make_shared<NewtonIntegrator>());
}

/// The forces of the present state: the step's engines up to the integrator.
void evaluate_forces(Scene& s) {
  for (std::size_t k = 0; k + 1 < s.engines.size(); ++k) s.engines[k]->action(s);
}

/// Two free spheres of radius a on the z axis at a gap, no gravity, the step's engines set.
void two_spheres_apart(Scene& s, const HystereticAdhesiveMat& m, double a, double gap) {
  s.add_material(m);
  s.gravity = Vec3::Zero();
  s.add_sphere(Vec3(0, 0, 0), a, 0, BodyKind::Free);
  s.add_sphere(Vec3(0, 0, 2 * a + gap), a, 0, BodyKind::Free);
  s.dt = 1e-6;
  engines(s);
}

}  // namespace

TEST(NonContactAdhesion, ForceFollowsTheLinearBranchAndVanishesBeyondTheRange) {
  const NonContactAdhesion a{kForcePerRadius, kRange};
  const double a12 = 1e-3, f0 = kForcePerRadius * a12;
  for (double s = 0; s <= 1.5 * kRange; s += kRange / 16) {
    const double expected = s < kRange ? -f0 * (1 - s / kRange) : 0.0;
    EXPECT_NEAR(noncontact_normal_force(a, a12, -s), expected, 1e-15) << "gap " << s;
  }
  EXPECT_DOUBLE_EQ(noncontact_normal_force(a, a12, 1e-5), -f0);  // in contact: the value at contact
  EXPECT_DOUBLE_EQ(noncontact_normal_force(a, a12, -kRange), 0.0);
  EXPECT_DOUBLE_EQ(noncontact_interaction_range(NonContactAdhesion{}), 0.0);
}

TEST(NonContactAdhesion, PotentialIsContinuousItsSlopeIsTheForceAndSeparationCostsF0ScOverTwo) {
  const NonContactAdhesion a{kForcePerRadius, kRange};
  const double a12 = 1.3e-3, f0 = kForcePerRadius * a12, h = 1e-9;
  for (double d = -1.2 * kRange; d < 0.5 * kRange; d += kRange / 7) {
    if (std::abs(d) < 2 * h || std::abs(d + kRange) < 2 * h) continue;
    const double slope =
        (noncontact_potential_energy(a, a12, d + h) - noncontact_potential_energy(a, a12, d - h)) / (2 * h);
    EXPECT_NEAR(slope, noncontact_normal_force(a, a12, d), 1e-9 * f0) << "overlap " << d;
  }
  EXPECT_NEAR(noncontact_potential_energy(a, a12, 1e-15), noncontact_potential_energy(a, a12, 0), 1e-17);
  EXPECT_DOUBLE_EQ(noncontact_potential_energy(a, a12, -kRange), 0.0);
  // Work against the attraction from contact to beyond the range (trapezoid rule, exact for a line).
  double work = 0;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    const double d0 = -kRange * k / n, d1 = -kRange * (k + 1) / n;
    work += -0.5 * (noncontact_normal_force(a, a12, d0) + noncontact_normal_force(a, a12, d1)) * (d0 - d1);
  }
  EXPECT_NEAR(work, 0.5 * f0 * kRange, 1e-12 * f0 * kRange);
}

TEST(NonContactAdhesion, MixingIsTheStiffnessRuleAndAMaterialWithoutItSwitchesItOff) {
  Scene s;
  s.add_material(adhesive_material(2.0, 2e-4));
  s.add_material(adhesive_material(6.0, 6e-4));
  s.add_material(adhesive_material(0.0, 0.0));
  const auto& p01 = std::get<HystereticAdhesivePhys>(s.phys(0, 1));
  EXPECT_DOUBLE_EQ(p01.noncontact.force_per_radius, 2 * 2.0 * 6.0 / 8.0);
  EXPECT_DOUBLE_EQ(p01.noncontact.range, 2 * 2e-4 * 6e-4 / 8e-4);
  EXPECT_DOUBLE_EQ(s.interaction_range(0, 1), p01.noncontact.range);
  EXPECT_DOUBLE_EQ(s.interaction_range(0, 2), 0.0);
  EXPECT_DOUBLE_EQ(s.max_interaction_range(), 6e-4);
  EXPECT_FALSE(batch_eligible(std::get<HystereticAdhesivePhys>(s.phys(0, 0))));  // the scalar path
  EXPECT_TRUE(batch_eligible(std::get<HystereticAdhesivePhys>(s.phys(2, 2))));
}

TEST(NonContactAdhesion, InContactTheLawGainsMinusF0AndApartItsHistoryIsErased) {
  const HystereticAdhesivePhys with = ip2_hysteretic_adhesive(adhesive_material(), adhesive_material());
  const HystereticAdhesivePhys without =
      ip2_hysteretic_adhesive(adhesive_material(0, 0), adhesive_material(0, 0));
  const double a = 1e-3, f0 = kForcePerRadius * a;
  const Real flow = HystereticAdhesiveModel::pair_constant(with);
  SpringHistory h1, h2;
  for (double d : {1e-6, 5e-6, 2e-5, 1e-5, 2e-6}) {  // load and unload
    const ContactGeometry g = geometry(d, a, a);
    const ContactOutput o1 = HystereticAdhesiveModel::force(with, h1, g, 1e-6, flow);
    const ContactOutput o2 = HystereticAdhesiveModel::force(without, h2, g, 1e-6, flow);
    EXPECT_DOUBLE_EQ(o1.normal_force, o2.normal_force - f0) << d;
    EXPECT_DOUBLE_EQ(o1.force.z(), o2.force.z() - f0) << d;
    EXPECT_DOUBLE_EQ(o1.spring_force, o2.spring_force) << d;  // the elastic energy is the law's
    EXPECT_DOUBLE_EQ(h1.max_overlap, h2.max_overlap) << d;
  }
  ASSERT_TRUE(HystereticAdhesiveModel::in_contact(h1));
  const ContactOutput apart =
      HystereticAdhesiveModel::force(with, h1, geometry(-0.5 * kRange, a, a), 1e-6, flow);
  EXPECT_FALSE(HystereticAdhesiveModel::in_contact(h1));  // the contact opened: history erased
  EXPECT_DOUBLE_EQ(apart.normal_force, -0.5 * f0);
  EXPECT_DOUBLE_EQ(apart.force.z(), -0.5 * f0);
  EXPECT_EQ(apart.torque_i, Vec3::Zero());
  EXPECT_DOUBLE_EQ(apart.spring_force, 0.0);
}

TEST(NonContactAdhesion, LinearModelGainsTheSamePart) {
  using M = LinearSpringDashpotMat;
  M m;
  m.values[M::kNoncontactAdhesion] = kForcePerRadius;
  m.values[M::kNoncontactRange] = kRange;
  const LinearSpringDashpotPhys p = ip2_linear_spring_dashpot(m, m);
  EXPECT_DOUBLE_EQ(LinearSpringDashpotModel::interaction_range(p), kRange);
  SpringHistory h;
  const double a = 1e-3;
  const ContactOutput in = LinearSpringDashpotModel::force(p, h, geometry(1e-5, a, a), 1e-6, 0);
  EXPECT_DOUBLE_EQ(in.normal_force, p.normal_stiffness * 1e-5 - kForcePerRadius * a);
  const ContactOutput out = LinearSpringDashpotModel::force(p, h, geometry(-0.25 * kRange, a, a), 1e-6, 0);
  EXPECT_DOUBLE_EQ(out.normal_force, -0.75 * kForcePerRadius * a);
}

TEST(NonContactAdhesion, EngineFindsAPairApartByMoreThanTheSkinAndConservesMomentum) {
  // Two free spheres at a gap of 0.75 s_c, more than the skin (2e-4 m): the pair list must reach
  // the range. Equal and opposite forces f0 (1 − 0.75) along the line of centres.
  const double a = 1e-3, gap = 0.75 * kRange, f0 = kForcePerRadius * a;
  Scene s;
  two_spheres_apart(s, adhesive_material(), a, gap);
  evaluate_forces(s);
  const Vec3 f0_ = s.force[s.index_of_id[0]], f1 = s.force[s.index_of_id[1]];
  EXPECT_NEAR(f0_.z(), f0 * 0.25, 1e-12 * f0);  // sphere 0 is pulled up, towards sphere 1
  EXPECT_NEAR(f1.z(), -f0 * 0.25, 1e-12 * f0);
  EXPECT_EQ(f0_ + f1, Vec3::Zero());
  EXPECT_EQ(s.contact_count(), 0u);  // apart: no contact
  // Integrated: they approach (1 ms), touch and bounce (later); the momentum stays zero.
  s.run(1000);
  EXPECT_LT((s.pos[s.index_of_id[1]] - s.pos[s.index_of_id[0]]).norm() - 2 * a, 0.9 * gap);
  s.run(3000);
  const Vec3 p = s.mass[0] * s.vel[0] + s.mass[1] * s.vel[1];
  EXPECT_LT(p.norm(), 1e-15);
}

TEST(NonContactAdhesion, ForceOnEveryParticleEqualsABruteForceSumOverAllPairsInRange) {
  // A random cloud, loose enough that many pairs sit in the gap range, two materials: every pair
  // of the lists must be found (the reach) and evaluated as the model says.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Scene s;
  s.add_material(adhesive_material(2.0, 3e-4));
  s.add_material(adhesive_material(5.0, 1e-4));
  s.gravity = Vec3::Zero();
  const double L = 1.2e-2;
  while (s.size() < 300) {
    const Vec3 x(L * u(rng), L * u(rng), L * u(rng));
    const double r = 0.5e-3 * (0.7 + 0.6 * u(rng));
    bool ok = true;
    for (std::size_t q = 0; q < s.size() && ok; ++q) ok = (s.pos[q] - x).norm() > r + s.radius[q] - 2e-5;
    if (ok) s.add_sphere(x, r, static_cast<int>(s.size() % 2), BodyKind::Free);
  }
  s.dt = 1e-7;
  engines(s);
  evaluate_forces(s);
  long apart_pairs = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    Vec3 f = Vec3::Zero();
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (j == i) continue;
      ContactGeometry g;
      sphere_sphere_pair_geometry(s.pos[i], s.radius[i], s.vel[i], s.angvel[i], s.pos[j], s.radius[j],
                                  s.vel[j], s.angvel[j], g);
      const auto& phys = s.phys(s.material[i], s.material[j]);
      if (!(g.overlap > -EngineModel::interaction_range(phys))) continue;
      apart_pairs += g.overlap <= 0;
      EngineModel::History h;  // every pair is new at the first step
      f += EngineModel::force(phys, h, g, s.dt, EngineModel::pair_constant(phys)).force;
    }
    const Vec3 engine = s.force[i];
    EXPECT_LT((engine - f).norm(), 1e-12 * std::max(1e-6, f.norm())) << "particle " << i;
  }
  EXPECT_GT(apart_pairs, 50);  // the test exercises the gap branch
}

TEST(NonContactAdhesion, SphereAboveAWallWithinRangeIsPulledTowardsIt) {
  const double a = 1e-3, gap = 0.4 * kRange;
  Scene s;
  s.add_material(adhesive_material());
  s.gravity = Vec3::Zero();
  s.add_sphere(Vec3(0, 0, a + gap), a, 0, BodyKind::Free);
  s.add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
  s.dt = 1e-6;
  engines(s);
  evaluate_forces(s);
  EXPECT_NEAR(s.force[0].z(), -kForcePerRadius * 2 * a * (1 - 0.4), 1e-12);  // a12 = 2a for a wall
  s.pos[0].z() = a + 1.01 * kRange;                                          // beyond the range: nothing
  evaluate_forces(s);
  EXPECT_EQ(s.force[0], Vec3::Zero());
}

TEST(NonContactAdhesion, ForceIsCentralObjectiveAndAntisymmetric) {
  // Apart within range: the force lies along the normal, turns with a rigid rotation of the pair,
  // and reverses when i and j swap (the normal reverses); no torque on either sphere.
  const HystereticAdhesivePhys p = ip2_hysteretic_adhesive(adhesive_material(), adhesive_material());
  const Real flow = HystereticAdhesiveModel::pair_constant(p);
  const Vec3 xi(1e-4, -2e-4, 3e-4), xj = xi + Vec3(0.3, -0.5, 0.8).normalized() * (2.1e-3 + 0.3 * kRange);
  const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, 2, -0.5).normalized()).toRotationMatrix();
  const Vec3 v(0.01, -0.02, 0.005), w(3, -1, 2);
  auto force = [&](const Vec3& a, const Vec3& b, const Vec3& va, const Vec3& wa) {
    ContactGeometry g;
    sphere_sphere_pair_geometry(a, 1.1e-3, va, wa, b, 1.0e-3, Vec3::Zero(), Vec3::Zero(), g);
    SpringHistory h;
    const ContactOutput o = HystereticAdhesiveModel::force(p, h, g, 1e-6, flow);
    EXPECT_EQ(o.torque_i, Vec3::Zero());
    EXPECT_EQ(o.torque_j, Vec3::Zero());
    EXPECT_NEAR(o.force.cross(g.normal).norm(), 0.0, 1e-18);
    return o.force;
  };
  const Vec3 f = force(xi, xj, v, w);
  EXPECT_GT(f.dot(xj - xi), 0.0);  // attraction: i is pulled towards j
  EXPECT_LT((force(R * xi, R * xj, R * v, R * w) - R * f).norm(), 1e-13 * f.norm());
  // i ↔ j with the radii swapped: the force on the former j is −f
  ContactGeometry g;
  sphere_sphere_pair_geometry(xj, 1.0e-3, Vec3::Zero(), Vec3::Zero(), xi, 1.1e-3, v, w, g);
  SpringHistory h;
  EXPECT_LT((HystereticAdhesiveModel::force(p, h, g, 1e-6, flow).force + f).norm(), 1e-13 * f.norm());
}

TEST(NonContactAdhesion, SwitchingThePartOnLaterRebuildsThePairListsToItsReach) {
  // The split-bottom protocol switches the material after settling (set_material): pairs apart by
  // more than the skin must be in the lists at the next step.
  const double a = 1e-3, gap = 0.75 * kRange;
  Scene s;
  two_spheres_apart(s, adhesive_material(0.0, 0.0), a, gap);
  evaluate_forces(s);
  ASSERT_EQ(s.interactions.pairs(), 0u);  // beyond the skin: not listed
  EXPECT_FALSE(s.force_rebuild);
  s.set_material(0, adhesive_material());
  EXPECT_TRUE(s.force_rebuild);
  evaluate_forces(s);
  EXPECT_EQ(s.interactions.pairs(), 1u);
  EXPECT_NEAR(s.force[s.index_of_id[0]].z(), 0.25 * kForcePerRadius * a, 1e-15);
}
