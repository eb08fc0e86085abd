// Tangential, rolling and torsion parts of the law (docs/PHYSICS.md §2.6–2.7, §2.10 test 6) and the
// invariants of the full kernel: i ↔ j swap, frame rotation, objectivity under rigid rotation.
#include <gtest/gtest.h>

#include <random>

#include "test_law_helpers.hpp"

namespace yade_ext {
namespace {
using test::paper_phys;

constexpr Real kA = 1e-3;         // radius of both spheres [m]
constexpr Real kFlow = 6.25e-5;   // δ* for a12 = 1 mm [m]
constexpr Real kPeak = 3.125e-5;  // δa = δ*/2

/// Loads a fresh contact quasi-statically from 0 to `peak` and then to `hold` (along e_z, i above
/// j) and returns its history.
HystereticAdhesiveHistory preload(const HystereticAdhesivePhys& p, Real peak, Real hold) {
  HystereticAdhesiveHistory h;
  for (const Real d : test::overlap_path({0, peak, hold}, peak / 2000)) {
    if (d > 0) hysteretic_adhesive_force(p, h, test::normal_geometry(d), 1e-6);
  }
  return h;
}

/// The held contact with a tangential relative velocity vt (along x).
ContactGeometry sheared(Real overlap, Real vt) {
  ContactGeometry g = test::normal_geometry(overlap);
  g.relative_velocity = Vec3(vt, 0, 0);
  return g;
}

struct SlipRun {
  std::vector<Vec3> force;
  std::vector<bool> sliding;
  std::vector<Vec3> spring;
};

SlipRun shear(const HystereticAdhesivePhys& p, HystereticAdhesiveHistory& h, Real overlap, Real vt, Real dt,
              int steps) {
  SlipRun r;
  for (int k = 0; k < steps; ++k) {
    const ContactOutput out = hysteretic_adhesive_force(p, h, sheared(overlap, vt), dt);
    r.force.push_back(out.tangential_force);
    r.sliding.push_back(out.sliding);
    r.spring.push_back(h.tangential_spring);
  }
  return r;
}

HystereticAdhesivePhys frictional(Real kc, CoulombReference ref) {
  HystereticAdhesivePhys p = paper_phys(kc, 0);
  p.static_friction = p.dynamic_friction = 0.3;
  p.tangential_viscosity = 0;
  p.coulomb_reference = ref;
  return p;
}

TEST(LawTangential, StickThenCoulombSlidingWithShiftedReference) {
  // Held at δa (virgin): f_n = k1 δa = 3.125 mN; Luding's reference f_n + kc δ = 6.25 mN for
  // kc = 100 N/m, so the sliding force is μ · 6.25 mN = 1.875 mN.
  const HystereticAdhesivePhys p = frictional(100, CoulombReference::Shifted);
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  const Real v = 1.0, dt = 1e-6, limit = 0.3 * 6.25e-3;
  const SlipRun r = shear(p, h, kPeak, v, dt, 200);
  // Stick: the spring grows by v dt per step and the force is −kt ξ (step k sees ξ = k v dt).
  const int stick_steps = static_cast<int>(std::floor(limit / (20 * v * dt)));  // 93
  for (int k = 0; k <= stick_steps; ++k) {
    EXPECT_FALSE(r.sliding[k]) << k;
    EXPECT_NEAR(r.force[k].x(), -20 * v * dt * k, 1e-15) << k;
  }
  // Slip: |f_t| = μ F, opposite to the motion, spring reset to μ F/kt. (The trial force uses the
  // spring before this step's increment, §2.6 steps 2–5: right after a reset it sits exactly on the
  // limit and counts as stick, so in steady sliding stick and slip steps alternate, always at μF.)
  int slips = 0;
  for (int k = stick_steps + 1; k < 200; ++k) {
    EXPECT_NEAR(r.force[k].x(), -limit, 1e-15);
    EXPECT_NEAR(r.force[k].norm(), limit, 1e-15);
    if (r.sliding[k]) {
      ++slips;
      EXPECT_NEAR(r.spring[k].x(), limit / 20, 1e-15);
    } else {
      EXPECT_NEAR(r.spring[k].x(), limit / 20 + v * dt, 1e-15);
    }
  }
  EXPECT_GE(slips, (200 - stick_steps - 1) / 2);
}

TEST(LawTangential, StickSlipSpringResetOnReversal) {
  // After sliding, the spring holds exactly μF/kt. Reversing the motion first sticks again; the
  // force runs linearly from −μF to +μF, which takes 2 μF/(kt v dt) steps, then slides.
  const HystereticAdhesivePhys p = frictional(100, CoulombReference::Shifted);
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  const Real v = 1.0, dt = 1e-6, limit = 0.3 * 6.25e-3;
  shear(p, h, kPeak, v, dt, 200);
  shear(p, h, kPeak, 0.0, dt, 1);  // a pause: the spring settles exactly on the limit
  ASSERT_NEAR(h.tangential_spring.x(), limit / 20, 1e-15);
  const SlipRun back = shear(p, h, kPeak, -v, dt, 400);
  // Stick while |−kt (μF/kt − v dt k)| ≤ μF, i.e. for k ≤ 2 μF/(kt v dt) = 187.5.
  const int expected_stick = static_cast<int>(std::floor(2 * limit / (20 * v * dt)));
  int stick = 0;
  while (stick < 400 && !back.sliding[stick]) ++stick;
  EXPECT_EQ(stick, expected_stick + 1);  // steps 0 … expected_stick stick
  for (int k = 0; k < stick; ++k) EXPECT_NEAR(back.force[k].x(), -limit + 20 * v * dt * k, 1e-15);
  for (int k = stick; k < 400; ++k) EXPECT_NEAR(back.force[k].x(), limit, 1e-15);
}

TEST(LawTangential, SlidingWithDashpotResetsSpringConsistently) {
  // With γt > 0 the slip force is still μF; the spring is reset so that −kt ξ − γt v_t = f_t,
  // i.e. ξ = (μF − γt v)/kt along +x (docs/PHYSICS.md §2.6 step 5).
  HystereticAdhesivePhys p = frictional(100, CoulombReference::Shifted);
  p.tangential_viscosity = 1e-3;
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  const Real v = 1.0, limit = 0.3 * 6.25e-3;
  const SlipRun r = shear(p, h, kPeak, v, 1e-6, 300);
  int last_slip = 299;
  while (last_slip > 0 && !r.sliding[last_slip]) --last_slip;
  ASSERT_GT(last_slip, 200);
  EXPECT_NEAR(r.force[last_slip].x(), -limit, 1e-15);
  EXPECT_NEAR(r.spring[last_slip].x(), (limit - 1e-3 * v) / 20, 1e-15);
}

TEST(LawTangential, CoulombReferenceSwitchUnderTension) {
  // Unload from δa to δ = 1.8e-5 m, between δmin and δ0: the net normal force is tensile,
  // f_n = k2 (δ − δ0) = 300 (1.8e-5 − 2.0833e-5) = −0.85 mN, while f_n + kc δ = +0.95 mN.
  const Real delta = 1.8e-5, fn = 300 * (delta - 2.0 / 3.0 * kPeak), v = 1.0;
  for (const auto ref : {CoulombReference::Shifted, CoulombReference::Absolute}) {
    const HystereticAdhesivePhys p = frictional(100, ref);
    HystereticAdhesiveHistory h = preload(p, kPeak, delta);
    const SlipRun r = shear(p, h, delta, v, 1e-6, 400);
    ASSERT_TRUE(r.sliding.back());
    const Real expected = ref == CoulombReference::Shifted ? 0.3 * (fn + 100 * delta) : 0.3 * -fn;
    EXPECT_NEAR(r.force.back().norm(), expected, 1e-15);
  }
  // While opening along the adhesive branch f_n = −kc δ, so f_n + kc δ = 0: the shifted reference
  // allows no friction at all, the absolute one μ kc δ.
  for (const auto ref : {CoulombReference::Shifted, CoulombReference::Absolute}) {
    const HystereticAdhesivePhys p = frictional(100, ref);
    HystereticAdhesiveHistory h = preload(p, kPeak, 1e-5);
    const auto path = test::overlap_path({1e-5, 0.5e-5}, 1e-8);
    for (size_t k = 1; k < path.size(); ++k) {  // k = 0 repeats the preload's last point
      const Real d = path[k];
      const ContactOutput out = hysteretic_adhesive_force(p, h, sheared(d, v), 1e-6);
      ASSERT_NEAR(out.normal_force, -100 * d, 1e-15);
      const Real expected = ref == CoulombReference::Shifted ? 0.0 : 0.3 * 100 * d;
      EXPECT_LE(out.tangential_force.norm(), expected + 1e-15);
      if (k > 50) {  // after the initial stick
        EXPECT_NEAR(out.tangential_force.norm(), expected, 1e-15);
      }
    }
  }
}

// ---- full contacts between two spheres built from positions ----------------------------------

struct PairState {
  Vec3 xi, vi, wi, xj, vj, wj;
};

ContactGeometry geometry(const PairState& s, bool swapped = false) {
  ContactGeometry g;
  const bool ok = swapped ? ig2_sphere_sphere(s.xj, kA, s.vj, s.wj, s.xi, kA, s.vi, s.wi, g)
                          : ig2_sphere_sphere(s.xi, kA, s.vi, s.wi, s.xj, kA, s.vj, s.wj, g);
  EXPECT_TRUE(ok);
  return g;
}

HystereticAdhesivePhys everything_on() {
  HystereticAdhesivePhys p = paper_phys(200, 2e-3);
  p.static_friction = 0.3;
  p.dynamic_friction = 0.25;
  p.rolling_stiffness = 10;
  p.rolling_friction = 0.05;
  p.rolling_viscosity = 1e-4;
  p.torsion_stiffness = 5;
  p.torsion_friction = 0.05;
  p.torsion_viscosity = 1e-4;
  return p;
}

PairState random_state(std::mt19937& rng, Real overlap) {
  std::uniform_real_distribution<Real> u(-1, 1);
  const Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
  PairState s;
  s.xj = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
  s.xi = s.xj + (2 * kA - overlap) * n;
  s.vi = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
  s.vj = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
  s.wi = Vec3(u(rng), u(rng), u(rng));
  s.wj = Vec3(u(rng), u(rng), u(rng));
  return s;
}

TEST(LawInvariants, SwapOfIAndJGivesOppositeForce) {
  std::mt19937 rng(3);
  const HystereticAdhesivePhys p = everything_on();
  for (int trial = 0; trial < 10; ++trial) {
    const PairState s = random_state(rng, 2e-5);
    HystereticAdhesiveHistory hij, hji;
    for (int k = 0; k < 300; ++k) {  // histories evolve through stick and slip
      const ContactOutput a = hysteretic_adhesive_force(p, hij, geometry(s), 1e-5);
      const ContactOutput b = hysteretic_adhesive_force(p, hji, geometry(s, true), 1e-5);
      const Real scale = a.force.norm();
      EXPECT_LT((a.force + b.force).norm(), 1e-12 * scale) << trial << " " << k;
      EXPECT_LT((a.torque_i - b.torque_j).norm(), 1e-12 * scale * kA);
      EXPECT_LT((a.torque_j - b.torque_i).norm(), 1e-12 * scale * kA);
      EXPECT_NEAR(a.normal_force, b.normal_force, 1e-12 * scale);
      EXPECT_NEAR(a.elastic_energy, b.elastic_energy, 1e-12 * a.elastic_energy);
      EXPECT_EQ(a.sliding, b.sliding);
    }
    // The histories are each other's mirror: springs opposite, δmax equal (physics.hpp).
    EXPECT_LT((hij.tangential_spring + hji.tangential_spring).norm(), 1e-12 * hij.tangential_spring.norm());
    EXPECT_EQ(hij.max_overlap, hji.max_overlap);
  }
}

TEST(LawInvariants, FrameRotationRotatesForceAndTorques) {
  std::mt19937 rng(5);
  const HystereticAdhesivePhys p = everything_on();
  for (int trial = 0; trial < 10; ++trial) {
    const PairState s = random_state(rng, 3e-5);
    const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
    const Mat3 R = q.toRotationMatrix();
    PairState r{R * s.xi, R * s.vi, R * s.wi, R * s.xj, R * s.vj, R * s.wj};
    HystereticAdhesiveHistory h, hr;
    for (int k = 0; k < 300; ++k) {
      const ContactOutput a = hysteretic_adhesive_force(p, h, geometry(s), 1e-5);
      const ContactOutput b = hysteretic_adhesive_force(p, hr, geometry(r), 1e-5);
      const Real scale = a.force.norm();
      EXPECT_LT((R * a.force - b.force).norm(), 1e-11 * scale) << trial << " " << k;
      EXPECT_LT((R * a.torque_i - b.torque_i).norm(), 1e-11 * scale * kA);
      EXPECT_LT((R * a.torque_j - b.torque_j).norm(), 1e-11 * scale * kA);
      EXPECT_NEAR(a.elastic_energy, b.elastic_energy, 1e-10 * a.elastic_energy);
    }
  }
}

/// The pair rotating rigidly about the axis e_y through the midpoint at Ω: positions, velocities
/// and spins of both spheres at angle θ.
PairState rigid(Real theta, Real omega, Real overlap) {
  const Mat3 R = Eigen::AngleAxisd(theta, Vec3::UnitY()).toRotationMatrix();
  const Vec3 W = omega * Vec3::UnitY();
  PairState s;
  s.xi = R * Vec3(0, 0, 0.5 * (2 * kA - overlap));
  s.xj = -s.xi;
  s.vi = W.cross(s.xi);
  s.vj = W.cross(s.xj);
  s.wi = s.wj = W;
  return s;
}

TEST(LawInvariants, ObjectivityUnderRigidRotationOfThePair) {
  // A stuck tangential spring is built by shearing, then the pair turns rigidly by 90°. The contact
  // point moves with both bodies, so there is no slip; the tangential force must turn with the pair
  // and never grow (docs/PHYSICS.md §2.10 test 6).
  HystereticAdhesivePhys p = frictional(0, CoulombReference::Shifted);
  p.static_friction = p.dynamic_friction = 1.0;  // stay in stick
  const Real delta = kPeak, dt = 1e-6;
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  PairState s = rigid(0, 0, delta);
  s.vi = Vec3(2e-3, 1e-3, 0);  // shear in both tangent directions
  ContactOutput out;
  for (int k = 0; k < 100; ++k) out = hysteretic_adhesive_force(p, h, geometry(s), dt);
  ASSERT_FALSE(out.sliding);
  const Vec3 before = hysteretic_adhesive_force(p, h, geometry(rigid(0, 0, delta)), dt).tangential_force;
  ASSERT_GT(before.norm(), 1e-6);
  const Real omega = 100;  // rad/s: 90° in 15708 steps
  const int steps = static_cast<int>(std::ceil(0.5 * M_PI / (omega * dt)));
  const Real w = 0.5 * M_PI / (steps * dt);
  Real worst_growth = 0;
  for (int k = 1; k <= steps; ++k) {
    out = hysteretic_adhesive_force(p, h, geometry(rigid(w * dt * k, w, delta)), dt);
    worst_growth = std::max(worst_growth, out.tangential_force.norm() / before.norm() - 1);
    ASSERT_FALSE(out.sliding);
  }
  EXPECT_LT(worst_growth, 1e-12);
  const Vec3 expected = Eigen::AngleAxisd(0.5 * M_PI, Vec3::UnitY()).toRotationMatrix() * before;
  // Projection-only transport loses ∏ cos(Ω dt) ≈ 1 − (π/2)²/(2 · steps) of the length.
  EXPECT_LT((out.tangential_force - expected).norm(), 1e-4 * before.norm());
  EXPECT_NEAR(out.normal_force, 100 * delta, 1e-12);  // the overlap is unchanged

  // Without a stored spring, rigid rotation produces no tangential force at all.
  HystereticAdhesiveHistory fresh = preload(p, kPeak, kPeak);
  for (int k = 1; k <= 1000; ++k) {
    out = hysteretic_adhesive_force(p, fresh, geometry(rigid(w * dt * k, w, delta)), dt);
  }
  EXPECT_LT(out.tangential_force.norm(), 1e-15);
}

TEST(LawRolling, RollingSpringOpposesRelativeRotation) {
  // n = e_z, ω_i = Ω e_y, ω_j = 0. In stick the rolling spring is an angular spring: the torque on
  // i after time t is −kr ar² Ω t e_y, with ar = a'_i a'_j/(a'_i + a'_j) = a'/2.
  HystereticAdhesivePhys p = paper_phys(0, 0);
  p.static_friction = p.dynamic_friction = 0;  // no sliding friction: isolate the rolling spring
  p.tangential_viscosity = 0;
  p.rolling_stiffness = 10;
  p.rolling_friction = 10;  // never slips here
  const Real delta = kPeak, dt = 1e-6, omega = 2;
  const Real ar = 0.5 * (kA - 0.5 * delta);
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  ContactGeometry g = test::normal_geometry(delta);
  g.angular_velocity_i = omega * Vec3::UnitY();
  for (int k = 0; k < 50; ++k) {
    const ContactOutput out = hysteretic_adhesive_force(p, h, g, dt);
    const Vec3 expected_i = -p.rolling_stiffness * ar * ar * omega * dt * k * Vec3::UnitY();
    EXPECT_LT((out.torque_i - expected_i).norm(), 1e-12 * (expected_i.norm() + 1e-12)) << k;
    EXPECT_LT((out.torque_i + out.torque_j).norm(), 1e-20);
    if (k > 0) {
      EXPECT_LT(out.torque_i.dot(g.angular_velocity_i), 0.0);
    }
  }
  // Off by default: the same motion with kr = 0 gives no torque.
  HystereticAdhesivePhys off = p;
  off.rolling_stiffness = 0;
  HystereticAdhesiveHistory h0 = preload(off, kPeak, kPeak);
  ContactOutput out;
  for (int k = 0; k < 50; ++k) out = hysteretic_adhesive_force(off, h0, g, dt);
  EXPECT_EQ(out.torque_i.norm(), 0.0);
}

TEST(LawRolling, RollingTorqueIsCappedByCoulombLimit) {
  // Sliding rolling spring: |torque| = ar μr F with F = f_n (kc = 0) = k1 δ.
  HystereticAdhesivePhys p = paper_phys(0, 0);
  p.static_friction = p.dynamic_friction = 0;
  p.tangential_viscosity = 0;
  p.rolling_stiffness = 10;
  p.rolling_friction = 0.01;
  const Real delta = kPeak, ar = 0.5 * (kA - 0.5 * delta);
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  ContactGeometry g = test::normal_geometry(delta);
  g.angular_velocity_i = 2 * Vec3::UnitX();
  ContactOutput out;
  for (int k = 0; k < 5000; ++k) out = hysteretic_adhesive_force(p, h, g, 1e-6);
  EXPECT_NEAR(out.torque_i.norm(), ar * 0.01 * 100 * delta, 1e-15);
  EXPECT_LT(out.torque_i.dot(g.angular_velocity_i), 0.0);
}

TEST(LawTorsion, TorsionSpringOpposesRelativeSpin) {
  // ω_i = Ω n: torque on i = −ko ar² Ω t n in stick; on j the opposite.
  HystereticAdhesivePhys p = paper_phys(0, 0);
  p.static_friction = p.dynamic_friction = 0;
  p.tangential_viscosity = 0;
  p.torsion_stiffness = 5;
  p.torsion_friction = 10;
  const Real delta = kPeak, dt = 1e-6, omega = -3;
  const Real ar = 0.5 * (kA - 0.5 * delta);
  HystereticAdhesiveHistory h = preload(p, kPeak, kPeak);
  ContactGeometry g = test::normal_geometry(delta);
  g.angular_velocity_i = omega * Vec3::UnitZ();
  for (int k = 0; k < 50; ++k) {
    const ContactOutput out = hysteretic_adhesive_force(p, h, g, dt);
    const Vec3 expected_i = -p.torsion_stiffness * ar * ar * omega * dt * k * Vec3::UnitZ();
    EXPECT_LT((out.torque_i - expected_i).norm(), 1e-12 * (expected_i.norm() + 1e-12)) << k;
    EXPECT_LT((out.torque_i + out.torque_j).norm(), 1e-20);
    if (k > 0) {
      EXPECT_LT(out.torque_i.dot(g.angular_velocity_i), 0.0);
    }
  }
}

TEST(LawTangential, TorquesFromTangentialForceUseCorrectedRadii) {
  // τ_i = (c − r_i) × f_t = −a'_i n × f_t and τ_j = −a'_j n × f_t (docs/PHYSICS.md §2.6 step 6),
  // checked on unequal spheres against the lever arms computed from the contact point.
  HystereticAdhesivePhys p = frictional(0, CoulombReference::Shifted);
  const Real ai = 1e-3, aj = 2e-3, delta = 2e-5;
  const Vec3 xj(0, 0, 0), xi(0, 0, ai + aj - delta);
  ContactGeometry g;
  ASSERT_TRUE(
      ig2_sphere_sphere(xi, ai, Vec3(1e-3, 0, -1e-4), Vec3::Zero(), xj, aj, Vec3::Zero(), Vec3::Zero(), g));
  HystereticAdhesiveHistory h;
  ContactOutput out;
  for (int k = 0; k < 20; ++k) out = hysteretic_adhesive_force(p, h, g, 1e-5);
  const Vec3 c = g.contact_point;
  EXPECT_NEAR((c - xi).norm(), ai - 0.5 * delta, 1e-15);
  EXPECT_NEAR((c - xj).norm(), aj - 0.5 * delta, 1e-15);
  EXPECT_LT(((c - xi).cross(out.tangential_force) - out.torque_i).norm(), 1e-20);
  EXPECT_LT(((c - xj).cross(-out.tangential_force) - out.torque_j).norm(), 1e-20);
  EXPECT_GT(out.tangential_force.norm(), 0.0);
}

}  // namespace
}  // namespace yade_ext
