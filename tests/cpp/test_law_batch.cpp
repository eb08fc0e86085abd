// The four-contact AVX2 kernel (kernel_batch.hpp) against the scalar kernel, bit for bit: random
// contacts driven through loading, unloading, the adhesive limit, stick and slip, with four kinds
// of material pair mixed across the lanes (and all lanes alike), both Coulomb references and an
// elastic pair (kp = k1, δ* = ∞). Forces, torques, f_hys, k2 and the history after every step must
// have the same bits, so that a run does not depend on which path evaluated a contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "test_law_helpers.hpp"
#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#include "yade_ext/contact/hysteretic_adhesive/kernel_batch.hpp"

namespace yade_ext {
namespace {

bool same_bits(Real a, Real b) { return std::memcmp(&a, &b, sizeof(Real)) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}

std::vector<HystereticAdhesivePhys> material_pairs() {
  std::vector<HystereticAdhesivePhys> p(4);
  p[0] = test::paper_phys(0);
  p[1] = test::paper_phys(250);  // kc/kp = 0.5
  p[1].static_friction = p[1].dynamic_friction = 0.5;
  p[2] = test::paper_phys(500);  // kc/kp = 1, |fn| reference
  p[2].coulomb_reference = CoulombReference::Absolute;
  p[2].static_friction = 0.3;
  p[2].dynamic_friction = 0.2;
  p[3] = test::paper_phys(50);  // elastic: kp = k1
  p[3].unloading_stiffness_max = p[3].loading_stiffness;
  return p;
}

/// One contact of the test: its fixed parts, and two copies of its history (scalar, batch).
struct Contact {
  Vec3 xi, vi, wi, vj, wj, axis;
  Real ai, aj, amplitude, phase;
  int pair;
  HystereticAdhesiveHistory scalar, batch;
  Vec3 xj;  // this step
};

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<Real> g(0, 1);
  Vec3 v(g(rng), g(rng), g(rng));
  return v / v.norm();
}

void run_batches(bool mixed_lanes, std::uint64_t seed) {
  const std::vector<HystereticAdhesivePhys> phys = material_pairs();
  std::vector<Real> flow_per_radius;
  for (const auto& p : phys) flow_per_radius.push_back(plastic_flow_overlap_per_radius(p));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<Real> u(0, 1);
  const int n = 400, steps = 120;
  const Real dt = 1e-5;
  std::vector<Contact> contacts(n);
  for (int c = 0; c < n; ++c) {
    Contact& k = contacts[c];
    k.ai = 0.8e-3 + 0.4e-3 * u(rng);
    k.aj = 0.8e-3 + 0.4e-3 * u(rng);
    k.xi = Vec3(u(rng), u(rng), u(rng)) * 0.1;
    const Real speed = c % 3 == 0 ? 1e-4 : 1e-2;  // slow ones stick, fast ones slide
    k.vi = speed * random_unit(rng);
    k.vj = speed * random_unit(rng);
    k.wi = 10 * speed / k.ai * random_unit(rng);
    k.wj = 10 * speed / k.aj * random_unit(rng);
    k.axis = random_unit(rng);
    k.amplitude = (0.005 + 0.1 * u(rng)) * std::min(k.ai, k.aj);
    k.phase = 6.283 * u(rng);
    k.pair = mixed_lanes ? static_cast<int>(rng() % phys.size()) : (c / 4) % static_cast<int>(phys.size());
  }
  long adhesive_steps = 0, sliding_steps = 0, checked = 0;
  for (int step = 0; step < steps; ++step) {
    for (Contact& k : contacts) {
      // Overlap loads, unloads to small values and reloads (|sin|, never 0), with a wobbling axis.
      const Real overlap = k.amplitude * (0.02 + std::abs(std::sin(0.11 * step + k.phase)));
      const Vec3 axis = (k.axis + 0.05 * std::sin(0.07 * step) * Vec3::UnitX()).normalized();
      k.xj = k.xi - (k.ai + k.aj - overlap) * axis;
    }
    for (int b = 0; b < n; b += kContactBatchWidth) {
      ContactBatchLane lanes[kContactBatchWidth];
      for (int l = 0; l < kContactBatchWidth; ++l) {
        Contact& k = contacts[b + l];
        lanes[l] = ContactBatchLane{
            &k.xi,         &k.vi,   &k.wi, &k.xj, &k.vj, &k.wj, k.ai, k.aj, flow_per_radius[k.pair],
            &phys[k.pair], &k.batch};
      }
      ContactBatchResult r;
      hysteretic_adhesive_batch(lanes, dt, 0.5, r);
      ASSERT_EQ(r.flagged, 0);  // overlaps ≤ 0.1 a, finite
      for (int l = 0; l < kContactBatchWidth; ++l) {
        Contact& k = contacts[b + l];
        ContactGeometry g;
        ASSERT_TRUE(ig2_sphere_sphere(k.xi, k.ai, k.vi, k.wi, k.xj, k.aj, k.vj, k.wj, g, false));
        const ContactOutput o = hysteretic_adhesive_force(phys[k.pair], k.scalar, g, dt,
                                                          flow_per_radius[k.pair] * g.contact_radius);
        const Vec3 force(r.force[0][l], r.force[1][l], r.force[2][l]);
        const Vec3 ti(r.torque_i[0][l], r.torque_i[1][l], r.torque_i[2][l]);
        const Vec3 tj(r.torque_j[0][l], r.torque_j[1][l], r.torque_j[2][l]);
        const std::string where = "step " + std::to_string(step) + ", contact " + std::to_string(b + l) +
                                  ", material pair " + std::to_string(k.pair);
        ASSERT_TRUE(same_bits(force, o.force))
            << where << ": " << force.transpose() << " vs " << o.force.transpose();
        ASSERT_TRUE(same_bits(ti, o.torque_i)) << where;
        ASSERT_TRUE(same_bits(tj, o.torque_j)) << where;
        ASSERT_TRUE(same_bits(r.spring_force[l], o.spring_force)) << where;
        ASSERT_TRUE(same_bits(r.normal_stiffness[l], o.normal_stiffness)) << where;
        ASSERT_TRUE(same_bits(r.overlap[l], g.overlap)) << where;
        ASSERT_TRUE(same_bits(k.batch.max_overlap, k.scalar.max_overlap)) << where;
        ASSERT_TRUE(same_bits(k.batch.tangential_spring, k.scalar.tangential_spring)) << where;
        adhesive_steps += o.spring_force < 0;
        sliding_steps += o.sliding;
        ++checked;
      }
    }
  }
  // The drive reaches the branches it is meant to test.
  EXPECT_GT(adhesive_steps, checked / 50);
  EXPECT_GT(sliding_steps, checked / 20);
  EXPECT_LT(sliding_steps, checked - checked / 20);
}

TEST(LawBatch, SameBitsAsScalarKernelMixedMaterialPairs) {
  if (!contact_batch_available()) GTEST_SKIP() << "no AVX2 batch kernel in this build or CPU";
  run_batches(true, 7);
}

TEST(LawBatch, SameBitsAsScalarKernelOneMaterialPairPerBatch) {
  if (!contact_batch_available()) GTEST_SKIP() << "no AVX2 batch kernel in this build or CPU";
  run_batches(false, 11);
}

TEST(LawBatch, FlagsTooDeepAndNonFiniteLanes) {
  if (!contact_batch_available()) GTEST_SKIP() << "no AVX2 batch kernel in this build or CPU";
  const HystereticAdhesivePhys p = test::paper_phys(0);
  const Real flow = plastic_flow_overlap_per_radius(p), a = 1e-3;
  // Overlaps 0.1 a, 0.3 a, 0.1 a with a NaN velocity, 0.25 a (fraction 0.25 of the smaller radius).
  const Real overlaps[4] = {0.1 * a, 0.3 * a, 0.1 * a, 0.2501 * a};
  Vec3 xi[4], xj[4], v0 = Vec3::Zero(), vnan(std::nan(""), 0, 0);
  HystereticAdhesiveHistory h[4];
  ContactBatchLane lanes[kContactBatchWidth];
  for (int l = 0; l < 4; ++l) {
    xi[l] = Vec3(0.01 * l, 0, 0);
    xj[l] = xi[l] - Vec3(0, 0, 2 * a - overlaps[l]);
    lanes[l] = ContactBatchLane{&xi[l], l == 2 ? &vnan : &v0, &v0, &xj[l], &v0, &v0, a, a, flow, &p, &h[l]};
  }
  ContactBatchResult r;
  hysteretic_adhesive_batch(lanes, 1e-6, 0.25, r);
  EXPECT_EQ(r.flagged, 0b1110);
}

TEST(LawBatch, EligibleOnlyWithoutRollingAndTorsion) {
  HystereticAdhesivePhys p = test::paper_phys(0);
  EXPECT_TRUE(batch_eligible(p));
  p.rolling_stiffness = 1;
  EXPECT_FALSE(batch_eligible(p));
  p.rolling_stiffness = 0;
  p.torsion_stiffness = 1;
  EXPECT_FALSE(batch_eligible(p));
}

}  // namespace
}  // namespace yade_ext
