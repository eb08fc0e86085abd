// Binary collisions integrated with the kernel (docs/PHYSICS.md §2.4, §2.10 test 5; energy tests).
// The test integrates the two-body equations of motion itself, with a small time step, and compares
// with closed forms: the exact piecewise solution of the damped linear oscillator on each straight
// branch of the law, the §2.4 restitution estimate, and energy conservation for k1 = kp.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "test_law_helpers.hpp"

namespace yade_ext {
namespace {

constexpr Real kPi = 3.14159265358979323846;
constexpr Real kRadius = 1.1e-3;  // mean particle radius of the paper [m]
constexpr Real kDensity = 2000;
const Real kMass = 4.0 / 3.0 * kPi * kRadius * kRadius * kRadius * kDensity;  // 1.115e-5 kg

struct Body {
  Vec3 x, v, w;
  Real m, inertia;
};

struct CollisionResult {
  Real restitution = 0;    ///< −(relative normal velocity after)/(before)
  Real max_overlap = 0;    ///< largest δ reached [m]
  Real duration = 0;       ///< contact duration [s]
  Real energy_before = 0;  ///< translational + rotational kinetic energy [J]
  Real energy_after = 0;
  Real worst_energy_drift = 0;  ///< max |E(t) − E0|/E0 with E = kinetic + ½ kp δ² (elastic tests)
  bool separated = false;
};

Real kinetic(const Body& b) { return 0.5 * b.m * b.v.squaredNorm() + 0.5 * b.inertia * b.w.squaredNorm(); }

/// Two spheres of radius kRadius, i above j, touching at t = 0. Velocity Verlet for positions and
/// a kick–drift update of the velocities with the force of the current state (the force depends on
/// the velocity through the dashpots). `elastic_kp` > 0 additionally tracks ½ kp δ².
CollisionResult collide(const HystereticAdhesivePhys& p, Body bi, Body bj, Real dt, Real t_max,
                        Real elastic_kp = 0) {
  CollisionResult r;
  HystereticAdhesiveHistory h;
  const Vec3 n0 = (bi.x - bj.x).normalized();
  const Real v0 = -(bi.v - bj.v).dot(n0);
  r.energy_before = kinetic(bi) + kinetic(bj);
  bool touched = false;
  Real t = 0, t_in = 0;
  auto force = [&](ContactOutput& out) {
    ContactGeometry g;
    if (!ig2_sphere_sphere(bi.x, kRadius, bi.v, bi.w, bj.x, kRadius, bj.v, bj.w, g)) return false;
    out = hysteretic_adhesive_force(p, h, g, dt);
    r.max_overlap = std::max(r.max_overlap, g.overlap);
    return true;
  };
  ContactOutput out;
  bool in = force(out);
  while (t < t_max) {
    // kick–drift–kick with the force evaluated once per step (velocity Verlet for conservative
    // forces; first order in the velocity-dependent dashpot part, hence the small dt).
    const Vec3 fi = in ? out.force : Vec3::Zero();
    const Vec3 ti = in ? out.torque_i : Vec3::Zero(), tj = in ? out.torque_j : Vec3::Zero();
    bi.v += 0.5 * dt * fi / bi.m;
    bj.v -= 0.5 * dt * fi / bj.m;
    bi.w += 0.5 * dt * ti / bi.inertia;
    bj.w += 0.5 * dt * tj / bj.inertia;
    bi.x += dt * bi.v;
    bj.x += dt * bj.v;
    t += dt;
    in = force(out);
    if (!in) h = HystereticAdhesiveHistory{};  // contact breaks: history erased (§2.2)
    const Vec3 fi2 = in ? out.force : Vec3::Zero();
    const Vec3 ti2 = in ? out.torque_i : Vec3::Zero(), tj2 = in ? out.torque_j : Vec3::Zero();
    bi.v += 0.5 * dt * fi2 / bi.m;
    bj.v -= 0.5 * dt * fi2 / bj.m;
    bi.w += 0.5 * dt * ti2 / bi.inertia;
    bj.w += 0.5 * dt * tj2 / bj.inertia;
    if (in && !touched) {
      touched = true;
      t_in = t - dt;
    }
    if (elastic_kp > 0) {
      const Real delta = std::max(Real(0), 2 * kRadius - (bi.x - bj.x).norm());
      const Real e = kinetic(bi) + kinetic(bj) + 0.5 * elastic_kp * delta * delta;
      r.worst_energy_drift = std::max(r.worst_energy_drift, std::abs(e - r.energy_before) / r.energy_before);
    }
    if (touched && !in) {
      r.separated = true;
      r.duration = t - t_in;
      break;
    }
  }
  const Vec3 n1 = (bi.x - bj.x).normalized();
  r.restitution = (bi.v - bj.v).dot(n1) / v0;
  r.energy_after = kinetic(bi) + kinetic(bj);
  return r;
}

CollisionResult head_on(const HystereticAdhesivePhys& p, Real v0, Real dt, Real elastic_kp = 0) {
  const Real inertia = 0.4 * kMass * kRadius * kRadius;
  Body bi{Vec3(0, 0, 2 * kRadius), Vec3(0, 0, -0.5 * v0), Vec3::Zero(), kMass, inertia};
  Body bj{Vec3::Zero(), Vec3(0, 0, 0.5 * v0), Vec3::Zero(), kMass, inertia};
  return collide(p, bi, bj, dt, 0.01, elastic_kp);
}

// ---------------------------------------------------------------------------------------------
// Independent closed form: on each straight branch f = k (δ − δref) + γ δ̇ the relative coordinate
// obeys m12 δ̈ = −k (δ − δref) − γ δ̇, a damped harmonic oscillator with η = γ/(2 m12) and
// ω = √(k/m12 − η²). With x = δ − δref, x(0) = x0, ẋ(0) = u0:
//   x(t) = e^{−ηt} [x0 cos ωt + (u0 + η x0)/ω sin ωt],
//   ẋ(t) = e^{−ηt} [u0 cos ωt − ((ω² + η²) x0 + η u0)/ω sin ωt].
// On the branch f = 0 (kc = 0, δ < δ0) only the dashpot acts: δ̇ decays as e^{−2ηt}, so
// δ̇(δ) = δ̇(δ0) − 2η (δ − δ0) (linear in δ).
struct Oscillator {
  Real eta, omega, x0, u0;
  Real x(Real t) const {
    return std::exp(-eta * t) * (x0 * std::cos(omega * t) + (u0 + eta * x0) / omega * std::sin(omega * t));
  }
  Real xdot(Real t) const {
    return std::exp(-eta * t) * (u0 * std::cos(omega * t) -
                                 ((omega * omega + eta * eta) * x0 + eta * u0) / omega * std::sin(omega * t));
  }
};

/// First t in (0, t_end] with g(t) changing sign (scan, then bisection).
Real first_root(const std::function<Real(Real)>& g, Real t_end) {
  const int n = 20000;
  Real a = 0, ga = g(0);
  for (int k = 1; k <= n; ++k) {
    const Real b = t_end * k / n, gb = g(b);
    if ((ga > 0) != (gb > 0)) {
      Real lo = a, hi = b;
      for (int it = 0; it < 200; ++it) {
        const Real mid = 0.5 * (lo + hi);
        if ((g(mid) > 0) == (ga > 0))
          lo = mid;
        else
          hi = mid;
      }
      return 0.5 * (lo + hi);
    }
    a = b;
    ga = gb;
  }
  return -1;
}

struct Analytic {
  Real restitution, max_overlap;
};

/// Head-on collision of two equal spheres at approach speed v0, kc = 0, piece by piece.
Analytic analytic_head_on(Real k1, Real kp, Real phi_f, Real gamma, Real v0) {
  const Real m12 = 0.5 * kMass, a12 = kRadius;
  const Real eta = gamma / (2 * m12);
  const Real flow = kp / (kp - k1) * phi_f * a12;  // δ* (L08 eq. 7)
  auto osc = [&](Real k, Real x0, Real u0) {
    return Oscillator{eta, std::sqrt(k / m12 - eta * eta), x0, u0};
  };
  // 1. Virgin loading on k1 δ from δ = 0, δ̇ = v0, until δ̇ = 0 or δ = δ*.
  Oscillator a = osc(k1, 0, v0);
  const Real t_turn = std::atan2(a.omega, eta) / a.omega;  // ẋ = 0: tan ωt = ω/η
  Real delta_max = a.x(t_turn);
  if (delta_max > flow) {
    // 2. Limit branch kp (δ − φf a12) from δ*, with the speed reached there.
    const Real ts = first_root([&](Real t) { return a.x(t) - flow; }, t_turn);
    Oscillator b = osc(kp, flow - phi_f * a12, a.xdot(ts));
    const Real tb = first_root([&](Real t) { return b.xdot(t); }, 2 * kPi / b.omega);
    delta_max = b.x(tb) + phi_f * a12;
  }
  // 3. Unloading on k2 (δ − δ0) from δmax at rest until δ = δ0 (force-free overlap).
  const Real capped = std::min(delta_max, flow);
  const Real k2 = k1 + (kp - k1) * capped / flow;  // L08 eq. 8
  const Real delta0 = (1 - k1 / k2) * capped;
  Oscillator c = osc(k2, delta_max - delta0, 0);
  const Real tc = first_root([&](Real t) { return c.x(t); }, 2 * kPi / c.omega);
  const Real u_c = c.xdot(tc);  // < 0
  // 4. Dashpot only, from δ0 to 0: δ̇(0) = u_c + 2η δ0.
  const Real u_exit = u_c + 2 * eta * delta0;
  return {-u_exit / v0, delta_max};
}

/// docs/PHYSICS.md §2.4: e ≈ √(k1/k2) exp[−η(π/(2ω1) + π/(2ω2))], δmax ≈ v0/ω1.
Real spec_estimate(Real k1, Real kp, Real phi_f, Real gamma, Real v0) {
  const Real m12 = 0.5 * kMass, eta = gamma / (2 * m12);
  const Real flow = kp / (kp - k1) * phi_f * kRadius;
  const Real w1 = std::sqrt(k1 / m12 - eta * eta);
  const Real dmax = std::min(v0 / w1, flow);
  const Real k2 = k1 + (kp - k1) * dmax / flow;
  const Real w2 = std::sqrt(k2 / m12 - eta * eta);
  return std::sqrt(k1 / k2) * std::exp(-eta * (kPi / (2 * w1) + kPi / (2 * w2)));
}

TEST(LawCollision, RestitutionAtOneMillimetrePerSecond) {
  const HystereticAdhesivePhys p = test::paper_phys(0, 2e-3);
  const CollisionResult sim = head_on(p, 1e-3, 1e-8);
  const Analytic exact = analytic_head_on(100, 500, 0.05, 2e-3, 1e-3);
  ASSERT_TRUE(sim.separated);
  EXPECT_NEAR(sim.restitution, exact.restitution, 1e-4 * exact.restitution);
  EXPECT_NEAR(sim.max_overlap, exact.max_overlap, 1e-4 * exact.max_overlap);
  // The spec's estimate (docs/PHYSICS.md §2.4: e(v0 → 0) ≈ 0.87) within 2 %.
  const Real estimate = spec_estimate(100, 500, 0.05, 2e-3, 1e-3);
  EXPECT_NEAR(estimate, 0.87, 0.005);
  EXPECT_NEAR(sim.restitution, estimate, 0.02 * estimate);
}

TEST(LawCollision, RestitutionAtOneMetrePerSecond) {
  // At 1 m/s δmax ≈ 0.2 a ≫ δ*: loading crosses onto the limit branch, so the §2.4 estimate (made
  // for δmax ≤ δ*) does not apply; the reference is the exact piecewise solution. Its value (≈
  // 0.87) is much larger than the ≈ 0.41 of δmax ≈ δ*: the plastic loss saturates at ½ k1 δ* φf
  // a12.
  const HystereticAdhesivePhys p = test::paper_phys(0, 2e-3);
  const CollisionResult sim = head_on(p, 1.0, 2e-9);
  const Analytic exact = analytic_head_on(100, 500, 0.05, 2e-3, 1.0);
  ASSERT_TRUE(sim.separated);
  EXPECT_GT(exact.max_overlap, 6.875e-5);
  EXPECT_NEAR(sim.restitution, exact.restitution, 1e-4 * exact.restitution);
  EXPECT_NEAR(sim.max_overlap, exact.max_overlap, 1e-4 * exact.max_overlap);
  // Without viscosity the energy balance is closed form: ½ m12 v0² (1 − e²) = ½ k1 δ* φf a12.
  const HystereticAdhesivePhys p0 = test::paper_phys(0, 0);
  const CollisionResult sim0 = head_on(p0, 1.0, 2e-9);
  const Real m12 = 0.5 * kMass, flow = 1.25 * 0.05 * kRadius;
  const Real e0 = std::sqrt(1 - 100 * flow * 0.05 * kRadius / (m12 * 1.0 * 1.0));
  EXPECT_NEAR(sim0.restitution, e0, 1e-4);
}

TEST(LawCollision, RestitutionAtIntermediateSpeedsMatchesExactSolution) {
  // Between 1 cm/s and δmax ≈ δ* (0.29 m/s) the dashpot-only stretch below δ0 and the phase shift
  // of the damped turning point make the §2.4 estimate drift (≈ 6 % at 0.1 m/s, ≈ 13 % at
  // 0.29 m/s); the simulation must still match the exact piecewise solution to 1e-4.
  const HystereticAdhesivePhys p = test::paper_phys(0, 2e-3);
  for (const Real v0 : {0.01, 0.1, 0.29}) {
    const CollisionResult sim = head_on(p, v0, 2e-9);
    const Analytic exact = analytic_head_on(100, 500, 0.05, 2e-3, v0);
    EXPECT_NEAR(sim.restitution, exact.restitution, 1e-4 * exact.restitution) << "v0 " << v0;
  }
}

TEST(LawCollision, ElasticCollisionConservesEnergy) {
  HystereticAdhesivePhys p = test::paper_phys(0, 0);
  p.loading_stiffness = p.unloading_stiffness_max = 500;  // k1 = kp: linear elastic
  p.tangential_viscosity = 0;
  const Real m12 = 0.5 * kMass;
  const Real t_c = kPi * std::sqrt(m12 / 500);  // half period of the spring
  const Real dt = t_c / 20000;
  const CollisionResult r = head_on(p, 0.5, dt, 500);
  ASSERT_TRUE(r.separated);
  EXPECT_LT(r.worst_energy_drift, 1e-6);
  EXPECT_NEAR(r.energy_after, r.energy_before, 1e-6 * r.energy_before);
  EXPECT_NEAR(r.restitution, 1.0, 1e-6);
  EXPECT_NEAR(r.duration, t_c, 2 * dt);
  EXPECT_NEAR(r.max_overlap, 0.5 * std::sqrt(m12 / 500), 1e-6 * r.max_overlap);  // v0/ω
}

TEST(LawCollision, DissipativeCollisionsNeverGainEnergy) {
  // Oblique impacts with spin, with and without adhesion and damping: the kinetic energy after the
  // collision (or at the end, if adhesion captures the pair) never exceeds the energy before.
  std::mt19937 rng(7);
  std::uniform_real_distribution<Real> u(-1.0, 1.0);
  const Real inertia = 0.4 * kMass * kRadius * kRadius;
  for (int trial = 0; trial < 24; ++trial) {
    HystereticAdhesivePhys p = test::paper_phys(trial % 4 == 0 ? 0 : 125.0 * (trial % 4), 2e-3 * (trial % 2));
    p.static_friction = p.dynamic_friction = 0.3;
    const Real speed = std::pow(10.0, -2 + 2 * 0.5 * (u(rng) + 1));  // 1 cm/s … 1 m/s
    const Vec3 dir = Vec3(0.6 * u(rng), 0.6 * u(rng), -1).normalized();
    Body bi{Vec3(0, 0, 2 * kRadius) + 1e-9 * Vec3::UnitZ(), speed * dir, Vec3(u(rng), u(rng), u(rng)) * 50,
            kMass, inertia};
    Body bj{Vec3::Zero(), Vec3::Zero(), Vec3(u(rng), u(rng), u(rng)) * 50, kMass, inertia};
    const CollisionResult r = collide(p, bi, bj, 2e-9, 2e-3);
    EXPECT_LE(r.energy_after, r.energy_before * (1 + 1e-9)) << "trial " << trial;
  }
}

}  // namespace
}  // namespace yade_ext
