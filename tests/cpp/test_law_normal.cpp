// Normal force of the hysteretic adhesive law (docs/PHYSICS.md §2.2–2.4, §2.10 tests 1–4), driven
// quasi-statically through the kernel. Expected values are worked out by hand from the geometry of
// the three straight branches (loading k1 δ, un/reloading k2(δ − δ0), adhesive −kc δ), never by
// calling the kernel's helpers.
//
// Constants used throughout (a_i = a_j = 1 mm, so a12 = 1 mm):
//   k1 = 100 N/m, kp = 500 N/m, φf = 0.05  →  δ* = kp/(kp − k1) φf a12 = 1.25 · 5e-5 = 6.25e-5 m.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "test_law_helpers.hpp"

namespace yade_ext {
namespace {
using test::drive_normal;
using test::overlap_path;
using test::paper_phys;
using test::work_along;

constexpr Real kFlow = 6.25e-5;   // δ* [m]
constexpr Real kPeak = 3.125e-5;  // δa = δ*/2 [m]
// For δmax = δ*/2: k2 = k1 + (kp − k1)/2 = 300 N/m and δ0 = (1 − 100/300) δa = (2/3) δa.
constexpr Real kK2 = 300;
constexpr Real kDelta0 = 2.0 / 3.0 * kPeak;

/// Index of the overlap closest to `target` within [from, to).
size_t nearest(const std::vector<Real>& d, Real target, size_t from, size_t to) {
  size_t best = from;
  for (size_t k = from; k < to; ++k) {
    if (std::abs(d[k] - target) < std::abs(d[best] - target)) best = k;
  }
  return best;
}

/// Slope between two path points.
Real slope(const std::vector<Real>& d, const std::vector<Real>& f, size_t a, size_t b) {
  return (f[b] - f[a]) / (d[b] - d[a]);
}

TEST(LawNormal, QuasiStaticCycleWithoutAdhesion) {
  const HystereticAdhesivePhys p = paper_phys(/*kc=*/0, /*gamma_n=*/0);
  const auto d = overlap_path({0, kPeak, 0}, kPeak / 1000);
  const auto f = drive_normal(p, d);
  const size_t top = nearest(d, kPeak, 0, d.size());
  ASSERT_DOUBLE_EQ(d[top], kPeak);

  // Loading slope k1, and the loading line passes through the origin.
  const size_t l1 = nearest(d, 0.2 * kPeak, 0, top), l2 = nearest(d, 0.8 * kPeak, 0, top);
  EXPECT_NEAR(slope(d, f, l1, l2), 100.0, 1e-9 * 100);
  EXPECT_NEAR(f[l2], 100.0 * d[l2], 1e-12);

  // Unloading slope k2(δa) = 300 N/m.
  const size_t u1 = nearest(d, 0.95 * kPeak, top, d.size());
  const size_t u2 = nearest(d, 0.75 * kPeak, top, d.size());
  EXPECT_NEAR(slope(d, f, u1, u2), kK2, 1e-9 * kK2);

  // The unloading line crosses zero at δ0 = (1 − k1/k2) δa.
  EXPECT_NEAR(d[u1] - f[u1] / kK2, kDelta0, 1e-9 * kDelta0);

  // Below δ0 the force is exactly zero (no adhesion), above it strictly positive.
  for (size_t k = top; k < d.size(); ++k) {
    if (d[k] < kDelta0 * (1 - 1e-9)) {
      EXPECT_EQ(f[k], 0.0) << "delta = " << d[k];
    } else if (d[k] > kDelta0 * (1 + 1e-9)) {
      EXPECT_GT(f[k], 0.0) << "delta = " << d[k];
    }
  }
}

TEST(LawNormal, AdhesiveCycleMinimumForceAndDissipatedWork) {
  const Real kc = 200;
  const HystereticAdhesivePhys p = paper_phys(kc, 0);
  const auto d = overlap_path({0, kPeak, 0}, kPeak / 20000);
  const auto f = drive_normal(p, d);

  // The unloading line k2 (δ − δ0) meets −kc δ at δmin = k2 δ0/(k2 + kc) = 300·δ0/500.
  const Real delta_min = kK2 * kDelta0 / (kK2 + kc);  // = 1.25e-5 m
  ASSERT_NEAR(delta_min, 1.25e-5, 1e-15);
  const Real f_min = *std::min_element(f.begin(), f.end());
  EXPECT_NEAR(f_min, -kc * delta_min, 1e-3 * kc * delta_min);

  // Below δmin the contact sits on the adhesive limit branch −kc δ, which tends to 0 with δ.
  const size_t top = nearest(d, kPeak, 0, d.size());
  for (size_t k = top; k + 1 < d.size(); ++k) {
    if (d[k] < delta_min * (1 - 1e-3)) {
      EXPECT_NEAR(f[k], -kc * d[k], 1e-12) << "delta " << d[k];
    }
  }
  const size_t last = d.size() - 2;  // the last point with δ > 0
  EXPECT_LE(std::abs(f[last]), kc * d[last] * (1 + 1e-12));
  EXPECT_LT(std::abs(f[last]), 1e-3 * std::abs(f_min));

  // Dissipated work = area of the loop. The loop is the triangle O → (δa, k1 δa) →
  // (δmin, −kc δmin) → O, whose area (shoelace formula) is ½ δa δmin (k1 + kc). It must equal
  // docs/PHYSICS.md §2.4's ½ (k1 δa + kc δmin) δ0.
  const Real triangle = 0.5 * kPeak * delta_min * (100 + kc);
  const Real spec = 0.5 * (100 * kPeak + kc * delta_min) * kDelta0;
  EXPECT_NEAR(triangle, spec, 1e-12 * spec);
  EXPECT_NEAR(work_along(d, f), triangle, 2e-4 * triangle);
}

TEST(LawNormal, DissipatedWorkWithoutAdhesionIsTheLoopTriangle) {
  const HystereticAdhesivePhys p = paper_phys(0, 0);
  const auto d = overlap_path({0, kPeak, 0}, kPeak / 20000);
  const auto f = drive_normal(p, d);
  // Triangle O → (δa, k1 δa) → (δ0, 0): area ½ δ0 k1 δa.
  const Real triangle = 0.5 * kDelta0 * 100 * kPeak;
  EXPECT_NEAR(work_along(d, f), triangle, 1e-6 * triangle);
}

/// Reload after the adhesive branch: the largest overlap that makes the un/reloading line pass
/// through (δb, −kc δb), solved exactly. With k2(δm) = k1 + K δm, K = (kp − k1)/δ*:
///   k2(δm) δb − (k2(δm) − k1) δm = −kc δb  ⇔  K δm² − K δb δm − (k1 + kc) δb = 0.
Real implicit_max_overlap(Real k1, Real kp, Real kc, Real flow, Real delta_b) {
  const Real K = (kp - k1) / flow;
  return 0.5 * (delta_b + std::sqrt(delta_b * delta_b + 4 * (k1 + kc) * delta_b / K));
}

/// Largest deviation of the reload from the line through (δb, −kc δb) with slope k2(δm),
/// relative to kc δb, for a path driven with the given step.
Real reload_error(Real step, Real* delta_m_out = nullptr) {
  const Real kc = 200;
  const HystereticAdhesivePhys p = paper_phys(kc, 0);
  const Real delta_b = 6.25e-6;  // half of δmin: deep in the adhesive branch
  const Real delta_m = implicit_max_overlap(100, 500, kc, kFlow, delta_b);
  const Real k2m = 100 + (500 - 100) / kFlow * delta_m;
  if (delta_m_out) *delta_m_out = delta_m;
  const auto d = overlap_path({0, kPeak, delta_b, 0.999 * delta_m}, step);
  const auto f = drive_normal(p, d);
  const size_t top = nearest(d, kPeak, 0, d.size());
  const size_t bottom = nearest(d, delta_b, top, d.size());
  Real worst = 0;
  for (size_t k = bottom + 1; k < d.size(); ++k) {
    const Real line = -kc * delta_b + k2m * (d[k] - delta_b);
    worst = std::max(worst, std::abs(f[k] - line));
  }
  return worst / (kc * delta_b);
}

TEST(LawNormal, ReloadAfterAdhesiveBranchFollowsLineThroughTurningPoint) {
  Real delta_m = 0;
  const Real coarse = reload_error(kPeak / 2000, &delta_m);
  const Real fine = reload_error(kPeak / 20000);
  // Hand check of the quadratic's root (δb = 6.25e-6 m, K = 6.4e6 N/m²): δm ≈ 2.0525e-5 m.
  EXPECT_NEAR(delta_m, 2.0525e-5, 1e-9);
  // The explicit δmax update (docs/PHYSICS.md §2.2) makes the error O(Δδ): it must be small and shrink
  // about tenfold with a tenfold smaller step.
  EXPECT_LT(fine, 2e-3);
  EXPECT_LT(fine, 0.2 * coarse);
}

TEST(LawNormal, ReloadBeyondNewMaximumReturnsToVirginLoadingLine) {
  const HystereticAdhesivePhys p = paper_phys(200, 0);
  const Real delta_b = 6.25e-6;
  const auto d = overlap_path({0, kPeak, delta_b, 0.9 * kFlow}, kPeak / 20000);
  const auto f = drive_normal(p, d);
  // The adhesive branch reduced δmax to δm ≈ 2.05e-5 m < δa; beyond δm the reload line meets
  // k1 δ and the contact is on virgin loading again.
  for (size_t k = 0; k < d.size(); ++k) {
    if (k > d.size() / 2 && d[k] > 1.05 * kPeak) {
      EXPECT_NEAR(f[k], 100 * d[k], 1e-12);
    }
  }
}

TEST(LawNormal, LimitBranchAboveFlowOverlapOnLoadingAndUnloading) {
  // φf a12 = 5e-5 m. Beyond δ* the law is the elastic line kp (δ − φf a12), both ways.
  const HystereticAdhesivePhys p = paper_phys(0, 0);
  const auto d =
      overlap_path({0, 1.6 * kFlow, 1.2 * kFlow, 1.5 * kFlow, 1.9 * kFlow, 1.1 * kFlow}, kFlow / 1000);
  const auto f = drive_normal(p, d);
  size_t checked = 0;
  bool beyond = false;
  for (size_t k = 0; k < d.size(); ++k) {
    if (d[k] >= kFlow) beyond = true;
    if (!beyond) {
      EXPECT_NEAR(f[k], 100 * d[k], 1e-12);  // first loading below δ*: k1 δ
      continue;
    }
    {
      EXPECT_NEAR(f[k], 500 * (d[k] - 5e-5), 1e-12) << "delta = " << d[k];
      ++checked;
    }
  }
  EXPECT_GT(checked, 2000u);
  // The two lines meet at δ*: k1 δ* = kp (δ* − φf a12) = 6.25e-3 N.
  EXPECT_NEAR(100 * kFlow, 500 * (kFlow - 5e-5), 1e-15);
}

TEST(LawNormal, PlasticOverlapSaturatesAtPlasticityDepth) {
  // After δmax ≥ δ*, the force-free overlap is φf a12 = 5e-5 m; with kc = 0 the force is 0 below.
  const HystereticAdhesivePhys p = paper_phys(0, 0);
  const auto d = overlap_path({0, 1.9 * kFlow, 0}, kFlow / 4000);
  const auto f = drive_normal(p, d);
  for (size_t k = d.size() / 2; k < d.size(); ++k) {
    if (d[k] > 5e-5) {
      EXPECT_NEAR(f[k], 500 * (d[k] - 5e-5), 1e-12);
    } else if (d[k] < 5e-5 * (1 - 1e-9)) {
      EXPECT_EQ(f[k], 0.0);
    }
  }
}

TEST(LawNormal, MaximumPullOffForceSaturates) {
  // docs/PHYSICS.md §2.4: for δmax ≥ δ* the attractive minimum is kc kp φf a12/(kp + kc).
  const Real kc = 500;
  const HystereticAdhesivePhys p = paper_phys(kc, 0);
  const auto d = overlap_path({0, 1.5 * kFlow, 0}, kFlow / 20000);
  const auto f = drive_normal(p, d);
  const Real expected = kc * 500 * 5e-5 / (500 + kc);  // 12.5 mN
  EXPECT_NEAR(*std::min_element(f.begin(), f.end()), -expected, 1e-3 * expected);
}

TEST(LawNormal, ElasticLawHasNoHysteresis) {
  HystereticAdhesivePhys p = paper_phys(200, 0);
  p.loading_stiffness = p.unloading_stiffness_max;  // k1 = kp: linear elastic
  const auto d = overlap_path({0, 2 * kFlow, 0.5 * kFlow, 3 * kFlow, 0}, kFlow / 500);
  const auto f = drive_normal(p, d);
  for (size_t k = 0; k < d.size(); ++k) EXPECT_NEAR(f[k], 500 * d[k], 1e-13);
  EXPECT_NEAR(work_along(d, f), 0.0, 1e-18);
}

TEST(LawNormal, DissipativeLawNeverGainsEnergyOnClosedPaths) {
  // Any closed quasi-static overlap history starting and ending with an open contact does
  // non-negative work on the contact, for any adhesion and any sequence of sub-cycles.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  for (const Real kc : {0.0, 50.0, 200.0, 500.0}) {
    const HystereticAdhesivePhys p = paper_phys(kc, 0);
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<Real> v{0};
      for (int k = 0; k < 8; ++k) v.push_back(2.2 * kFlow * u(rng));
      v.push_back(0);
      const auto d = overlap_path(v, kFlow / 2000);
      const auto f = drive_normal(p, d);
      const Real w = work_along(d, f);
      EXPECT_GE(w, -1e-15) << "kc = " << kc << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace yade_ext
