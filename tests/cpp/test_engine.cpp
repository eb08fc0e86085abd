// Engine-loop tests: exact kinematics, contact statics, energy and momentum
// conservation, periodic seam, neighbour list against brute force, thread determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>

#include "yade_ext/contact/hysteretic_adhesive/kernel_batch.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;

namespace {

HystereticAdhesiveMat elastic_material(double k = 500) {
  HystereticAdhesiveMat m;
  m.values[HystereticAdhesiveMat::kUnloadingStiffnessMax] = k;
  m.values[HystereticAdhesiveMat::kLoadingStiffness] = k;
  m.values[HystereticAdhesiveMat::kNormalViscosity] = 0;
  m.values[HystereticAdhesiveMat::kTangentialViscosity] = 0;
  m.values[HystereticAdhesiveMat::kStaticFriction] = 0;
  m.values[HystereticAdhesiveMat::kDynamicFriction] = 0;
  m.validate();
  return m;
}

void default_engines(Scene& s, double skin = 0, double damping = 0) {
  s.engines.clear();
  s.engines.push_back(std::make_shared<ForceResetter>());
  auto c = std::make_shared<VerletCollider>();
  c->skin = skin;
  s.engines.push_back(c);
  s.engines.push_back(std::make_shared<InteractionLoop>());
  s.engines.push_back(std::make_shared<GravityEngine>());
  auto n = std::make_shared<NewtonIntegrator>();
  n->damping = damping;
  s.engines.push_back(n);
  s.engines.push_back(std::make_shared<KinematicMotion>());
}

/// Random non-overlapping polydisperse spheres in a box [0, L]^3 (or a wedge if theta > 0).
void random_gas(Scene& s, int n, double L, unsigned seed, double theta = 0, double rmin = 0.8e-3) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  int placed = 0, tries = 0;
  while (placed < n && tries < 200000) {
    ++tries;
    const double a = 1e-3 * (0.8 + 0.4 * u(rng));
    Vec3 x;
    if (theta > 0) {
      const double r = 0.03 + (0.06 - 0.03) * u(rng), phi = theta * u(rng);
      x = Vec3(r * std::cos(phi), r * std::sin(phi), a + (0.02 - 2 * a) * u(rng));
    } else {
      x = Vec3(a + (L - 2 * a) * u(rng), a + (L - 2 * a) * u(rng), a + (L - 2 * a) * u(rng));
    }
    bool ok = true;
    for (std::size_t q = 0; q < s.size() && ok; ++q) {
      for (int img = -1; img <= 1 && ok; ++img) {
        if (img != 0 && theta <= 0) continue;
        ok = (rotation_z(img * theta) * s.pos[q] - x).norm() > a + s.radius[q];
      }
    }
    if (!ok) continue;
    (void)rmin;
    s.add_sphere(x, a, 0, BodyKind::Free);
    ++placed;
  }
}

}  // namespace

TEST(Engine, FreeFallIsExactLeapfrog) {
  Scene s;
  s.add_material(HystereticAdhesiveMat());
  s.add_sphere(Vec3(0, 0, 1), 1e-3, 0, BodyKind::Free);
  s.dt = 1e-4;
  default_engines(s);
  const int n = 1000;
  s.run(n);
  // Leapfrog with constant g: v_n = −g n dt, z_n = z0 − g dt² n(n+1)/2.
  const double g = 9.81, dt = s.dt;
  EXPECT_NEAR(s.vel[0].z(), -g * n * dt, 1e-12);
  EXPECT_NEAR(s.pos[0].z(), 1 - g * dt * dt * n * (n + 1) / 2.0, 1e-12);
  EXPECT_NEAR(s.time, n * dt, 1e-12);
}

TEST(Engine, RestingOnFixedParticleGivesStaticOverlapMgOverK1) {
  Scene s;
  HystereticAdhesiveMat m;  // paper defaults, k1 = 100 N/m (plastic loading)
  // Overdamped normal viscosity (γn > 2 sqrt(k1 m)): monotonic loading, no overshoot, so the
  // resting point lies on the virgin loading branch.
  m.values[HystereticAdhesiveMat::kNormalViscosity] = 0.2;
  s.add_material(m);
  const double a = 1.1e-3;
  s.add_sphere(Vec3(0, 0, 0), a, 0, BodyKind::Fixed);
  s.add_sphere(Vec3(0, 0, 2 * a), a, 0, BodyKind::Free);
  s.dt = s.critical_dt();
  default_engines(s);
  s.run(100000);
  const double mg = s.mass[s.index_of_id[1]] * 9.81;
  const double overlap = 2 * a - (s.pos[s.index_of_id[1]] - s.pos[s.index_of_id[0]]).norm();
  // Settled on the virgin loading branch: δ = m g / k1 (damping removes the oscillation).
  EXPECT_NEAR(overlap, mg / 100.0, 1e-6 * mg / 100.0);
}

TEST(Engine, ElasticEnergyOfRestingContactsUsesEachPairsMixedStiffness) {
  // Scene::elastic_energy() is computed on demand from each contact's normal spring state (f_hys,
  // k2) and its material pair: a sphere on a fixed sphere (k = 500) and one on a plane wall of
  // another material (k_wall = 300, mixed 2·500·300/800 = 375) store (m g)²/(2 k) each.
  Scene s;
  HystereticAdhesiveMat m = elastic_material(500), w = elastic_material(300);
  m.values[HystereticAdhesiveMat::kNormalViscosity] = 0.2;  // overdamped: settles without overshoot
  w.values[HystereticAdhesiveMat::kNormalViscosity] = 0.2;
  s.add_material(m);
  s.add_material(w);
  const double a = 1.1e-3;
  s.add_sphere(Vec3(0, 0, a), a, 0, BodyKind::Fixed);
  s.add_sphere(Vec3(0, 0, 3 * a), a, 0, BodyKind::Free);
  s.add_sphere(Vec3(0.01, 0, a), a, 0, BodyKind::Free);
  s.add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 1});
  s.dt = s.critical_dt();
  default_engines(s);
  s.run(100000);
  const double mg = s.mass[s.index_of_id[1]] * 9.81;
  const double expected = mg * mg / (2 * 500.0) + mg * mg / (2 * 375.0);
  EXPECT_NEAR(s.elastic_energy(), expected, 1e-6 * expected);
  EXPECT_EQ(s.contact_count(), 2u);
}

TEST(Engine, ElasticGasInClosedBoxConservesEnergy) {
  Scene s;
  s.add_material(elastic_material());
  random_gas(s, 200, 0.03, 7);
  s.gravity = Vec3::Zero();
  s.add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
  s.add_wall(Wall{Wall::Type::PlaneZ, 0.03, -1, 0, 0});
  s.add_wall(Wall{Wall::Type::Cylinder, 0.05, -1, 0, 0});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  for (std::size_t p = 0; p < s.size(); ++p) s.vel[p] = Vec3(g(rng), g(rng), g(rng));
  // Shift into the cylinder.
  for (std::size_t p = 0; p < s.size(); ++p) s.pos[p] -= Vec3(0.015, 0.015, 0);
  s.dt = s.critical_dt();
  default_engines(s);
  s.run(10);
  auto energy = [&] { return s.kinetic_energy() + s.elastic_energy(); };
  const double e0 = energy();
  s.run(100000);
  EXPECT_LT(std::abs(energy() - e0) / e0, 1e-4);
  EXPECT_GT(s.interactions.rebuilds, 2);
}

TEST(Engine, MomentumConservedWithoutWallsAndGravity) {
  Scene s;
  HystereticAdhesiveMat m;
  m.values[HystereticAdhesiveMat::kAdhesionStiffness] = 200;
  m.values[HystereticAdhesiveMat::kStaticFriction] = 0.5;
  m.values[HystereticAdhesiveMat::kDynamicFriction] = 0.5;
  s.add_material(m);
  random_gas(s, 150, 0.015, 11);
  s.gravity = Vec3::Zero();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 0.05);
  for (std::size_t p = 0; p < s.size(); ++p) {
    s.vel[p] = Vec3(g(rng), g(rng), g(rng));
    s.angvel[p] = Vec3(g(rng), g(rng), g(rng)) * 100;
  }
  s.dt = s.critical_dt();
  default_engines(s);
  auto momenta = [&](Vec3& P, Vec3& L) {
    P.setZero();
    L.setZero();
    for (std::size_t p = 0; p < s.size(); ++p) {
      P += s.mass[p] * s.vel[p];
      L += s.mass[p] * s.pos[p].cross(s.vel[p]) + 0.4 * s.mass[p] * s.radius[p] * s.radius[p] * s.angvel[p];
    }
  };
  Vec3 P0, L0, P1, L1;
  momenta(P0, L0);
  s.run(20000);
  momenta(P1, L1);
  EXPECT_GT(s.contact_count(), 0u);
  EXPECT_LT((P1 - P0).norm(), 1e-12 + 1e-9 * P0.norm());
  // Leapfrog: L is exactly conserved by the pair forces up to the half-step offset of x and v.
  EXPECT_LT((L1 - L0).norm(), 1e-6 * L0.norm() + 1e-14);
}

TEST(Engine, AngularMomentumAboutZConservedAcrossPeriodicSeam) {
  Scene s;
  HystereticAdhesiveMat m;
  m.values[HystereticAdhesiveMat::kStaticFriction] = 0.3;
  m.values[HystereticAdhesiveMat::kDynamicFriction] = 0.3;
  s.add_material(m);
  const double theta = M_PI / 6;
  s.set_wedge(theta);
  random_gas(s, 300, 0, 13, theta);
  s.gravity = Vec3::Zero();
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0, 0.05);
  for (std::size_t p = 0; p < s.size(); ++p) {
    const Vec3& x = s.pos[p];
    s.vel[p] = Vec3(-x.y(), x.x(), 0) * 3.0 + Vec3(g(rng), g(rng), 0);  // rotating gas: crosses the seam
  }
  s.dt = s.critical_dt();
  default_engines(s);
  auto Lz = [&] {
    double L = 0;
    for (std::size_t p = 0; p < s.size(); ++p) {
      L += s.mass[p] * (s.pos[p].x() * s.vel[p].y() - s.pos[p].y() * s.vel[p].x()) +
           0.4 * s.mass[p] * s.radius[p] * s.radius[p] * s.angvel[p].z();
    }
    return L;
  };
  const double L0 = Lz();
  s.run(20000);
  int wrapped = 0;
  for (int w : s.wrap) wrapped += w != 0;
  EXPECT_GT(wrapped, 10);
  EXPECT_GT(s.contact_count(), 0u);
  EXPECT_LT(std::abs(Lz() - L0), 1e-6 * std::abs(L0));
  for (std::size_t p = 0; p < s.size(); ++p) {
    double phi = std::atan2(s.pos[p].y(), s.pos[p].x());
    EXPECT_GT(phi, -0.05);
    EXPECT_LT(phi, theta + 0.05);
  }
}

TEST(Engine, NeighbourListEqualsBruteForceAcrossSeam) {
  Scene s;
  s.add_material(HystereticAdhesiveMat());
  const double theta = M_PI / 6;
  s.set_wedge(theta);
  random_gas(s, 400, 0, 17, theta);
  VerletCollider col;
  col.skin = 3e-4;
  col.rebuild(s);
  std::set<std::tuple<Id, Id, int>> found, brute;
  const auto& I = s.interactions;
  for (std::size_t c = 0; c < I.pairs(); ++c)
    found.insert({s.id[I.pair_i[c]], s.id[I.pair_j[c]], I.pair_image[c]});
  for (std::size_t a = 0; a < s.size(); ++a)
    for (std::size_t b = 0; b < s.size(); ++b) {
      if (s.id[a] >= s.id[b]) continue;
      for (int img = -1; img <= 1; ++img) {
        const Vec3 xb = s.image_rotation(img) * s.pos[b];
        const double cut = s.radius[a] + s.radius[b] + col.skin;
        if ((s.pos[a] - xb).squaredNorm() < cut * cut) brute.insert({s.id[a], s.id[b], img});
      }
    }
  EXPECT_EQ(found, brute);
  int seam = 0;
  for (const auto& t : brute) seam += std::get<2>(t) != 0;
  EXPECT_GT(seam, 0);
}

TEST(Engine, OneAndTwoThreadsAreBitwiseEqual) {
  auto run = [](int threads) {
    Scene s;
    HystereticAdhesiveMat m;
    m.values[HystereticAdhesiveMat::kAdhesionStiffness] = 100;
    s.add_material(m);
    s.set_wedge(M_PI / 6);
    random_gas(s, 300, 0, 21, M_PI / 6);
    s.add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
    s.dt = s.critical_dt();
    s.threads = threads;
    s.parallel_min = 0;  // parallel loops even for this small scene
    default_engines(s);
    s.run(5000);
    return s;
  };
  Scene a = run(1), b = run(2);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.pos.data(), b.pos.data(), a.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.vel.data(), b.vel.data(), a.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.angvel.data(), b.angvel.data(), a.size() * sizeof(Vec3)));
}

// The four-contact AVX2 kernel (kernel_batch.hpp) and the scalar kernel give the same run, bit for
// bit: adhesive material, seam pairs (rotated partners), and a second material with rolling and
// torsion resistance whose pairs among themselves take the scalar path inside the same step.
TEST(Engine, BatchAndScalarKernelRunsAreBitwiseEqual) {
  if (!contact_batch_available()) GTEST_SKIP() << "no AVX2 batch kernel in this build or CPU";
  auto run = [](bool batch) {
    Scene s;
    HystereticAdhesiveMat m;
    m.values[HystereticAdhesiveMat::kAdhesionStiffness] = 250;
    m.values[HystereticAdhesiveMat::kStaticFriction] = m.values[HystereticAdhesiveMat::kDynamicFriction] =
        0.3;
    s.add_material(m);
    HystereticAdhesiveMat rolling = m;
    rolling.values[HystereticAdhesiveMat::kRollingStiffness] = 10;
    rolling.values[HystereticAdhesiveMat::kRollingFriction] = 0.1;
    rolling.values[HystereticAdhesiveMat::kTorsionStiffness] = 10;
    rolling.values[HystereticAdhesiveMat::kTorsionFriction] = 0.1;
    rolling.validate();
    s.add_material(rolling);
    s.set_wedge(M_PI / 6);
    random_gas(s, 300, 0, 21, M_PI / 6);
    for (std::size_t q = 0; q < s.size(); q += 2) s.material[q] = 1;
    s.add_wall(Wall{Wall::Type::PlaneZ, 0.0, +1, 0, 0});
    s.dt = s.critical_dt();
    s.threads = 2;
    s.parallel_min = 0;
    s.batch_kernel = batch;
    default_engines(s);
    s.run(6000);
    return s;
  };
  Scene a = run(true), b = run(false);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.contact_count(), 40u);  // the pile has formed: many contacts went through both paths
  EXPECT_EQ(0, std::memcmp(a.pos.data(), b.pos.data(), a.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.vel.data(), b.vel.data(), a.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.angvel.data(), b.angvel.data(), a.size() * sizeof(Vec3)));
  EXPECT_EQ(0, std::memcmp(a.force.data(), b.force.data(), a.size() * sizeof(Vec3)));
}

TEST(Engine, KinematicParticlesFollowExactRotationAndWrap) {
  Scene s;
  s.add_material(HystereticAdhesiveMat());
  s.set_wedge(M_PI / 6);
  const double omega = 2.0;
  s.add_sphere(Vec3(0.05, 0.01, 0.001), 1e-3, 0, BodyKind::Kinematic, omega);
  s.dt = 1e-4;
  default_engines(s);
  s.run(5000);  // 0.5 s: 1 rad, more than one wedge
  const double phi0 = std::atan2(0.01, 0.05);
  const double phi = phi0 + omega * s.time;
  EXPECT_NEAR(std::fmod(phi, M_PI / 6), std::atan2(s.pos[0].y(), s.pos[0].x()), 1e-12);
  EXPECT_GE(s.wrap[0], 1);
  EXPECT_NEAR(std::hypot(s.pos[0].x(), s.pos[0].y()), std::hypot(0.05, 0.01), 1e-15);
}

TEST(Engine, CheckListsEverythingMissing) {
  Scene s;
  try {
    s.check();
    FAIL() << "expected ParameterError";
  } catch (const ParameterError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("collider"), std::string::npos);
    EXPECT_NE(msg.find("InteractionLoop"), std::string::npos);
    EXPECT_NE(msg.find("integrator"), std::string::npos);
    EXPECT_NE(msg.find("dt"), std::string::npos);
    EXPECT_NE(msg.find("material"), std::string::npos);
  }
}

// Regression: after a forced rebuild the storage order and the pair list must depend only on the
// state, not on the storage order before (ghost entries across the seam used to keep the old
// order, so a restarted run summed forces in another order and lost bitwise identity).
TEST(Engine, ForcedRebuildIsIndependentOfPreviousStorageOrder) {
  auto make = [] {
    Scene s;
    s.add_material(HystereticAdhesiveMat());
    s.set_wedge(M_PI / 6);
    random_gas(s, 400, 0, 31, M_PI / 6);
    return s;
  };
  Scene a = make(), b = make();
  // Reverse b's storage order (what a restart in id order does relative to a sorted run).
  std::vector<Index> order(b.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<Index>(order.size() - 1 - k);
  auto rev = [&](auto& v) { std::reverse(v.begin(), v.end()); };
  rev(b.pos);
  rev(b.vel);
  rev(b.angvel);
  rev(b.force);
  rev(b.torque);
  rev(b.radius);
  rev(b.mass);
  rev(b.inv_mass);
  rev(b.inv_inertia);
  rev(b.material);
  rev(b.kind);
  rev(b.kin_omega);
  rev(b.kin_origin);
  rev(b.wrap);
  rev(b.id);
  rev(b.ref_pos);
  b.rebuild_index_of_id();
  VerletCollider ca, cb;
  ca.skin = cb.skin = 4e-3;  // many partners per particle, several ghosts per cell
  a.force_rebuild = b.force_rebuild = true;
  ca.rebuild(a);
  cb.rebuild(b);
  ASSERT_EQ(a.id, b.id);
  ASSERT_EQ(a.interactions.pairs(), b.interactions.pairs());
  for (std::size_t c = 0; c < a.interactions.pairs(); ++c) {
    EXPECT_EQ(a.id[a.interactions.pair_i[c]], b.id[b.interactions.pair_i[c]]);
    EXPECT_EQ(a.id[a.interactions.pair_j[c]], b.id[b.interactions.pair_j[c]]);
    EXPECT_EQ(a.interactions.pair_image[c], b.interactions.pair_image[c]);
  }
  EXPECT_EQ(a.interactions.incidence, b.interactions.incidence);
}
