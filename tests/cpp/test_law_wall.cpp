// Sphere–wall contacts (docs/PHYSICS.md §2.1: a wall is partner j with a_j → ∞, so a12 = 2 a_i; full
// plasticity and adhesion, no NaN).
#include <gtest/gtest.h>

#include <algorithm>

#include "test_law_helpers.hpp"

namespace yade_ext {
namespace {

constexpr Real kA = 1e-3;

/// Sphere of radius kA above the plane z = 0 (normal +z into the material) with overlap δ.
bool wall_geometry(Real overlap, ContactGeometry& g, const Vec3& v = Vec3::Zero(),
                   const Vec3& w = Vec3::Zero(), const Vec3& wall_v = Vec3::Zero()) {
  const Vec3 x(0.3e-3, -0.2e-3, kA - overlap);
  return ig2_wall_sphere(x, kA, v, w, /*signed_distance=*/x.z(), Vec3::UnitZ(), wall_v, g);
}

TEST(LawWall, GeometryHasDoubleContactRadiusAndNoPartnerArm) {
  ContactGeometry g;
  ASSERT_TRUE(wall_geometry(2e-5, g));
  EXPECT_DOUBLE_EQ(g.contact_radius, 2 * kA);
  EXPECT_NEAR(g.overlap, 2e-5, 1e-18);
  EXPECT_NEAR(g.branch_i, kA - 1e-5, 1e-18);
  EXPECT_EQ(g.branch_j, 0.0);
  EXPECT_NEAR(g.rolling_radius, kA - 1e-5, 1e-18);
  EXPECT_NEAR(g.contact_point.z(), -1e-5, 1e-18);  // c = r_i − a'_i n, inside the wall by δ/2
  EXPECT_FALSE(wall_geometry(0.0, g));             // touching is not a contact
  EXPECT_FALSE(wall_geometry(-1e-6, g));           // gap
}

TEST(LawWall, FullPlasticityAndAdhesionAreFinite) {
  // δ* = kp/(kp − k1) φf (2a) = 1.25e-4 m; beyond it δ0 = φf 2a = 1e-4 m and the pull-off force
  // is kc kp φf 2a/(kp + kc) = 200 · 500 · 1e-4/700.
  const HystereticAdhesivePhys p = test::paper_phys(200, 0);
  const Real flow = 1.25e-4;
  HystereticAdhesiveHistory h;
  Real f_min = 0;
  bool beyond = false;
  for (const Real d : test::overlap_path({0, 1.5 * flow, 0}, flow / 20000)) {
    ContactGeometry g;
    if (!wall_geometry(d, g)) {
      h = HystereticAdhesiveHistory{};
      continue;
    }
    const ContactOutput out = hysteretic_adhesive_force(p, h, g, 1e-6);
    ASSERT_TRUE(out.force.allFinite() && out.torque_i.allFinite() && out.torque_j.allFinite());
    ASSERT_TRUE(std::isfinite(out.elastic_energy));
    if (d >= 1.5 * flow) beyond = true;
    if (!beyond && d < flow) {
      EXPECT_NEAR(out.normal_force, 100 * d, 1e-12);
    } else if (beyond && d > 1e-4) {
      EXPECT_NEAR(out.normal_force, 500 * (d - 1e-4), 1e-12);
    }
    f_min = std::min(f_min, out.normal_force);
  }
  const Real pull_off = 200.0 * 500 * 1e-4 / 700;
  EXPECT_NEAR(f_min, -pull_off, 1e-3 * pull_off);
}

TEST(LawWall, MovingWallDragsTheSphere) {
  // A wall moving along +x under a resting sphere: the slip is v_i − v_wall = −v x̂, so the
  // tangential force on the sphere points along +x, with torque τ = −a'_i n × f_t = −a'_i f_t ŷ.
  HystereticAdhesivePhys p = test::paper_phys(0, 0);
  p.static_friction = p.dynamic_friction = 0.5;
  HystereticAdhesiveHistory h;
  ContactOutput out;
  for (const Real d : test::overlap_path({0, 2e-5}, 1e-8)) {
    ContactGeometry g;
    if (wall_geometry(d, g, Vec3::Zero(), Vec3::Zero(), Vec3(1e-2, 0, 0))) {
      out = hysteretic_adhesive_force(p, h, g, 1e-6);
    }
  }
  EXPECT_GT(out.tangential_force.x(), 0.0);
  EXPECT_NEAR(out.tangential_force.y(), 0.0, 1e-18);
  EXPECT_NEAR(out.torque_i.y(), -(kA - 1e-5) * out.tangential_force.x(), 1e-18);
  EXPECT_EQ(out.torque_j.norm(), 0.0);  // no lever arm on the wall side
}

}  // namespace
}  // namespace yade_ext
