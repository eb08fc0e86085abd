// The periodic Lees–Edwards box: neighbour search against brute force over the shifted images,
// contact history across image renames, the relative velocity across the moving boundary, the
// affine lattice, momentum, thread determinism, the box stress on a hand-built configuration.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "yade_ext/contact/hysteretic_adhesive/law2.hpp"
#include "yade_ext/core/box_deformation.hpp"
#include "yade_ext/core/box_stress.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/periodic_box_collider.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;

namespace {

HystereticAdhesiveMat material(double k1, double kp, double kt, double friction, double gamma_n,
                               double gamma_t) {
  HystereticAdhesiveMat m;
  m.values[HystereticAdhesiveMat::kLoadingStiffness] = k1;
  m.values[HystereticAdhesiveMat::kUnloadingStiffnessMax] = kp;
  m.values[HystereticAdhesiveMat::kTangentialStiffness] = kt;
  m.values[HystereticAdhesiveMat::kStaticFriction] = friction;
  m.values[HystereticAdhesiveMat::kDynamicFriction] = friction;
  m.values[HystereticAdhesiveMat::kNormalViscosity] = gamma_n;
  m.values[HystereticAdhesiveMat::kTangentialViscosity] = gamma_t;
  m.validate();
  return m;
}

struct Engines {
  std::shared_ptr<PeriodicBoxCollider> collider = std::make_shared<PeriodicBoxCollider>();
  std::shared_ptr<PeriodicBoxDeformation> deformation = std::make_shared<PeriodicBoxDeformation>();
  std::shared_ptr<NewtonIntegrator> integrator = std::make_shared<NewtonIntegrator>();
};

Engines box_engines(Scene& s, double skin) {
  Engines e;
  e.collider->skin = skin;
  s.engines = {std::make_shared<ForceResetter>(), e.collider, std::make_shared<InteractionLoop>(),
               e.deformation, e.integrator};
  s.gravity.setZero();
  return e;
}

/// Lattice of n^3 sites in the box with radii a (1 ± jitter) and positions jittered by ±j·h.
void lattice(Scene& s, int n, double a, double radius_jitter, double position_jitter, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vec3 h = s.box.size / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        Vec3 x((i + 0.5) * h.x(), (j + 0.5) * h.y(), (k + 0.5) * h.z());
        x += position_jitter * h.minCoeff() * Vec3(u(rng), u(rng), u(rng));
        s.add_sphere(x, a * (1 + radius_jitter * u(rng)), 0, BodyKind::Free);
      }
}

/// A dense, slightly overlapping polydisperse packing with random velocities (zero mean) on top
/// of the mean shear flow.
void dense_sheared(Scene& s, double shear_rate, unsigned seed, double velocity_spread = 0.02) {
  s.add_material(material(100, 500, 20, 0.5, 2e-3, 5e-4));
  enable_periodic_box(s, Vec3(0.016, 0.014, 0.015));
  lattice(s, 6, 0.53 * 0.014 / 6, 0.05, 0.02, seed);
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> g(0, 1);
  Vec3 momentum = Vec3::Zero();
  double mass = 0;
  for (std::size_t p = 0; p < s.size(); ++p) {
    s.vel[p] = velocity_spread * Vec3(g(rng), g(rng), g(rng));
    s.angvel[p] = 10 * velocity_spread * Vec3(g(rng), g(rng), g(rng));
    momentum += s.mass[p] * s.vel[p];
    mass += s.mass[p];
  }
  for (std::size_t p = 0; p < s.size(); ++p) s.vel[p] -= momentum / mass;  // zero total momentum
  s.box.shear_rate = shear_rate;
  add_streaming_velocity(s);
  s.dt = s.critical_dt();
}

/// One force evaluation without moving anything: ForceResetter, collider, interaction loop.
void forces_only(Scene& s) {
  for (int k = 0; k < 3; ++k) s.engines[static_cast<std::size_t>(k)]->action(s);
}

using PairKey = std::tuple<Id, Id, int>;

std::set<PairKey> engine_pairs(const Scene& s) {
  std::set<PairKey> out;
  const Interactions& I = s.interactions;
  for (std::size_t c = 0; c < I.pairs(); ++c)
    out.insert({s.id[I.pair_i[c]], s.id[I.pair_j[c]], I.pair_image[c]});
  return out;
}

/// Every (id_i < id_j, image n) closer than a_i + a_j + skin, trying every image of the code range
/// with T(n) written out here (not PeriodicBox::image_shift).
std::set<PairKey> brute_force_pairs(const Scene& s, double skin) {
  std::set<PairKey> out;
  const Vec3 L = s.box.size;
  const double D = s.box.shear_offset;
  for (std::size_t a = 0; a < s.size(); ++a)
    for (std::size_t b = 0; b < s.size(); ++b) {
      if (s.id[a] >= s.id[b]) continue;
      for (int nx = -2; nx <= 2; ++nx)
        for (int ny = -1; ny <= 1; ++ny)
          for (int nz = -1; nz <= 1; ++nz) {
            const Vec3 xb = s.pos[b] + Vec3(nx * L.x() + ny * D, ny * L.y(), nz * L.z());
            const double cut = s.radius[a] + s.radius[b] + skin;
            if ((s.pos[a] - xb).squaredNorm() < cut * cut)
              out.insert({s.id[a], s.id[b], box_image_code(nx, ny, nz)});
          }
    }
  return out;
}

}  // namespace

TEST(PeriodicBox, ImageCodesRoundTrip) {
  std::set<int> codes;
  for (int nx = -2; nx <= 2; ++nx)
    for (int ny = -1; ny <= 1; ++ny)
      for (int nz = -1; nz <= 1; ++nz) {
        const int c = box_image_code(nx, ny, nz);
        int a, b, d;
        box_image_indices(c, a, b, d);
        EXPECT_EQ(std::make_tuple(a, b, d), std::make_tuple(nx, ny, nz));
        EXPECT_LE(std::abs(c), kBoxImageOffset);
        codes.insert(c);
      }
  EXPECT_EQ(codes.size(), static_cast<std::size_t>(kBoxImageCodes));
  EXPECT_EQ(box_image_code(0, 0, 0), 0);
}

TEST(PeriodicBox, NeighbourSearchEqualsBruteForceOverShiftedImages) {
  const double skin = 0.3e-3;
  // Offsets inside [0, Lx), at its ends, and outside (wrapped by the build), positive and negative.
  for (double offset_fraction : {0.0, 0.37, 0.999, 1.7, -0.45}) {
    Scene s;
    s.add_material(material(100, 500, 20, 0.5, 0, 0));
    enable_periodic_box(s, Vec3(0.02, 0.016, 0.018));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (int k = 0; k < 400; ++k) {
      // Some particles start outside the box (up to 2 mm beyond a face): the build wraps them.
      const Vec3 x(-0.002 + 0.024 * u(rng), -0.002 + 0.020 * u(rng), -0.002 + 0.022 * u(rng));
      s.add_sphere(x, 0.5e-3 + 1e-3 * u(rng), 0, BodyKind::Free);
    }
    s.box.shear_offset = offset_fraction * s.box.size.x();
    auto e = box_engines(s, skin);
    e.collider->rebuild(s);
    // Wrapped: every particle in the box, the offset in [0, Lx).
    for (std::size_t p = 0; p < s.size(); ++p) {
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(s.pos[p][k], 0);
        ASSERT_LT(s.pos[p][k], s.box.size[k]);
      }
    }
    EXPECT_GE(s.box.shear_offset, 0);
    EXPECT_LT(s.box.shear_offset, s.box.size.x());
    const auto found = engine_pairs(s), expected = brute_force_pairs(s, skin);
    EXPECT_EQ(found.size(), s.interactions.pairs()) << "a pair listed twice";
    EXPECT_EQ(found, expected) << "offset " << offset_fraction << " Lx";
    // The test covers images across the sheared faces with an x shift of its own.
    int sheared = 0;
    for (const auto& k : expected) {
      int nx, ny, nz;
      box_image_indices(std::get<2>(k), nx, ny, nz);
      sheared += ny != 0 && nx != 0;
    }
    if (offset_fraction != 0.0) {
      EXPECT_GT(sheared, 0);
    }
    EXPECT_GT(expected.size(), 500u);
  }
}

TEST(PeriodicBox, NeighbourListStaysCompleteWhileTheOffsetAdvances) {
  // Sheared dense packing: at every step, every touching pair (brute force over images) is in the
  // list (the rebuild criterion accounts for the moving images).
  Scene s;
  dense_sheared(s, 40.0, 3);
  auto e = box_engines(s, 0);
  s.box.shear_offset = 0.9 * s.box.size.x();
  int wraps = 0;
  double last_offset = s.box.shear_offset;
  for (int k = 0; k < 400; ++k) {
    s.run(5);
    if (s.box.shear_offset < last_offset) ++wraps;
    last_offset = s.box.shear_offset;
    const auto found = engine_pairs(s);
    for (const auto& key : brute_force_pairs(s, 0)) ASSERT_TRUE(found.count(key)) << "step " << s.step;
  }
  EXPECT_GE(wraps, 1);
}

TEST(PeriodicBox, PairAcrossTheMovingBoundarySeesTheVelocityJump) {
  // i near the top, j near the bottom: j's image above i (n_y = +1) moves at v_j + γ̇ L_y e_x.
  // And the reverse (i at the bottom, the partner's image below, n_y = −1).
  for (int orientation : {+1, -1}) {
    Scene s;
    s.add_material(material(100, 500, 20, 10.0, 2e-3, 5e-4));  // sticking: spring + dashpot act
    enable_periodic_box(s, Vec3(0.012, 0.010, 0.011));
    s.box.shear_rate = 3.0;
    s.box.shear_offset = 0.004;
    const double a = 1e-3;
    const double D = s.box.shear_offset, Ly = s.box.size.y();
    // id 0 at the top (orientation +1) or the bottom (−1); id 1 on the other side.
    const Vec3 top(0.006, Ly - 0.5e-3, 0.005), bottom(0.006 - D + 0.3e-3, 1.2e-3, 0.0052);
    s.add_sphere(orientation > 0 ? top : bottom, a, 0, BodyKind::Free);
    s.add_sphere(orientation > 0 ? bottom : top, a, 0, BodyKind::Free);
    const Vec3 v0(0.01, 0.0, 0.002), v1(-0.02, 0.001, 0.0), w0(0, 0, 3), w1(1, 0, 0);
    s.vel[0] = v0;
    s.vel[1] = v1;
    s.angvel[0] = w0;
    s.angvel[1] = w1;
    s.dt = 1e-6;
    box_engines(s, 0.2e-3);
    forces_only(s);
    ASSERT_EQ(s.interactions.pairs(), 1u);
    const Index i = s.interactions.pair_i[0], j = s.interactions.pair_j[0];
    ASSERT_EQ(s.id[i], 0);
    int nx, ny, nz;
    box_image_indices(s.interactions.pair_image[0], nx, ny, nz);
    EXPECT_EQ(ny, orientation);
    // By hand: partner at x_j + (n_x L_x + n_y Δ, n_y L_y, n_z L_z), moving at v_j + n_y γ̇ L_y e_x.
    const Vec3 xj = s.pos[j] + Vec3(nx * s.box.size.x() + ny * D, ny * Ly, nz * s.box.size.z());
    const Vec3 vj = s.vel[j] + Vec3(ny * 3.0 * Ly, 0, 0);
    ContactGeometry g;
    ASSERT_TRUE(ig2_sphere_sphere(s.pos[i], a, s.vel[i], s.angvel[i], xj, a, vj, s.angvel[j], g));
    HystereticAdhesiveHistory h;
    const ContactOutput expected = Law2_ScGeom_HystereticAdhesivePhys_Basic::go(
        std::get<HystereticAdhesivePhys>(s.phys(0, 0)), h, g, s.dt);
    const Vec3 f = s.interactions.pair_out[0].force;
    EXPECT_EQ(f.x(), expected.force.x());
    EXPECT_EQ(f.y(), expected.force.y());
    EXPECT_EQ(f.z(), expected.force.z());
    EXPECT_EQ(s.force[i], expected.force);
    EXPECT_EQ(s.force[j], -expected.force);
    EXPECT_EQ(s.interactions.pair_history[0].tangential_spring, h.tangential_spring);
    // Without the jump the tangential force would differ (the test can fail).
    ContactGeometry g0;
    ig2_sphere_sphere(s.pos[i], a, s.vel[i], s.angvel[i], xj, a, s.vel[j], s.angvel[j], g0);
    HystereticAdhesiveHistory h0;
    const ContactOutput no_jump = Law2_ScGeom_HystereticAdhesivePhys_Basic::go(
        std::get<HystereticAdhesivePhys>(s.phys(0, 0)), h0, g0, s.dt);
    // Sticking, fresh spring (the trial force uses the spring before this step's increment):
    // f = (…) − γn v_n n − γt v_t, so the jump U = n_y γ̇ L_y e_x (relative velocity −U) changes
    // the force by γn (U·n) n + γt (I − n n) U.
    const Vec3 nrm = g.normal, U(ny * 3.0 * Ly, 0, 0);
    const Vec3 change = 2e-3 * U.dot(nrm) * nrm + 5e-4 * (U - U.dot(nrm) * nrm);
    EXPECT_LT((expected.force - no_jump.force - change).norm(), 1e-6 * change.norm());
    EXPECT_GT(change.norm(), 1e-5);
  }
}

TEST(PeriodicBox, ContactHistorySurvivesOffsetWrapsParticleWrapsAndRebuilds) {
  // One contact through the top face while the image slides past: once with the offset wrapping
  // past L_x during the contact (and the partner's image crossing the x faces), once far from a
  // wrap. The same relative geometry, so the same force history up to round-off; a history lost
  // at an image rename would reset the tangential spring (an O(1) difference).
  auto run = [](double offset0, double shift_x) {
    Scene s;
    HystereticAdhesiveMat heavy = material(100, 500, 200, 0.5, 2e-3, 5e-4);
    heavy.values[HystereticAdhesiveMat::kDensity] = 1e9;  // the free particle barely moves
    s.add_material(heavy);
    enable_periodic_box(s, Vec3(0.010, 0.010, 0.010));
    s.box.shear_rate = 10.0;  // image speed γ̇ L_y = 0.1 m/s
    s.box.shear_offset = offset0;
    const double a = 1e-3;
    const double Lx = 0.010;
    s.add_sphere(Vec3(std::fmod(0.0002 + shift_x + 10 * Lx, Lx), 0.0095, 0.005), a, 0, BodyKind::Free);
    // Partner: its image above starts 0.9 mm behind the top particle (just touching).
    s.add_sphere(Vec3(std::fmod(0.0002 + shift_x - 0.0009 - offset0 + 10 * Lx, Lx), 0.0012, 0.005), a, 0,
                 BodyKind::Fixed);
    s.dt = 2e-6;
    box_engines(s, 0.1e-3);
    std::vector<Vec3> forces;
    for (int k = 0; k < 9000; ++k) {
      s.run(1);
      forces.push_back(s.force[s.index_of_id[0]]);
    }
    return std::make_pair(forces, s.interactions.rebuilds);
  };
  const double Lx = 0.010;
  // Run 1: the offset starts 0.4 mm below L_x (wraps after 4 ms, mid-contact); the particles sit
  // at the x faces, so both also wrap in x.
  const auto [f1, rebuilds1] = run(Lx - 0.0004, -0.0004);
  // Run 2: offset 0.3 L_x, particles in the middle of the box: no wrap at all.
  const auto [f2, rebuilds2] = run(0.3 * Lx, 0.004);
  ASSERT_EQ(f1.size(), f2.size());
  double fmax = 0, tmax = 0, diff = 0;
  for (std::size_t k = 0; k < f1.size(); ++k) {
    fmax = std::max(fmax, f1[k].norm());
    tmax = std::max(tmax, std::abs(f1[k].x()));  // tangential (flow) component
    diff = std::max(diff, (f1[k] - f2[k]).norm());
  }
  EXPECT_GT(rebuilds1, 10);
  EXPECT_GT(rebuilds2, 10);
  EXPECT_GT(tmax, 0.05 * fmax);  // the tangential spring carries a real part of the force
  EXPECT_LT(diff, 1e-7 * fmax);
}

TEST(PeriodicBox, AffineLatticeKeepsItsLinearVelocityProfile) {
  // No contacts: a lattice moving with the mean shear flow stays on it while the offset wraps many
  // times, particles wrap in x and the box height changes (affine map of y and of u_x).
  Scene s;
  s.add_material(material(100, 500, 20, 0.5, 2e-3, 5e-4));
  enable_periodic_box(s, Vec3(0.012, 0.012, 0.012));
  lattice(s, 4, 0.5e-3, 0, 0, 1);
  const double gdot = 20.0;
  s.box.shear_rate = gdot;
  add_streaming_velocity(s);
  s.dt = 1e-5;
  auto e = box_engines(s, 0.2e-3);
  std::vector<double> y_over_L(s.size());
  for (std::size_t p = 0; p < s.size(); ++p)
    y_over_L[static_cast<std::size_t>(s.id[p])] = s.pos[p].y() / s.box.size.y();
  int offset_wraps = 0;
  double last = s.box.shear_offset;
  for (int phase = 0; phase < 3; ++phase) {
    e.deformation->strain_rate = Vec3(0, phase == 0 ? -2.0 : (phase == 1 ? 3.0 : 0.0), 0);
    for (int k = 0; k < 100; ++k) {
      s.run(100);
      if (s.box.shear_offset < last) ++offset_wraps;
      last = s.box.shear_offset;
    }
  }
  EXPECT_GT(offset_wraps, 3);
  EXPECT_NE(s.box.size.y(), 0.012);
  EXPECT_EQ(s.contact_count(), 0u);
  const double u_top = gdot * s.box.size.y();
  for (std::size_t p = 0; p < s.size(); ++p) {
    EXPECT_NEAR(s.vel[p].x(), gdot * (s.pos[p].y() - 0.5 * s.box.size.y()), 1e-10 * u_top);
    EXPECT_EQ(s.vel[p].y(), 0);
    EXPECT_EQ(s.vel[p].z(), 0);
    EXPECT_NEAR(s.pos[p].y() / s.box.size.y(), y_over_L[static_cast<std::size_t>(s.id[p])], 1e-10);
  }
}

TEST(PeriodicBox, CrossingTheTopFaceShiftsPositionAndVelocity) {
  Scene s;
  s.add_material(material(100, 500, 20, 0.5, 2e-3, 5e-4));
  enable_periodic_box(s, Vec3(0.012, 0.010, 0.011));
  s.box.shear_rate = 2.0;
  s.box.shear_offset = 0.003;
  s.add_sphere(Vec3(0.005, 0.010 + 0.0001, 0.005), 1e-3, 0, BodyKind::Free);  // just above the top
  s.vel[0] = Vec3(0.01, 0.02, 0);
  s.dt = 1e-6;
  auto e = box_engines(s, 0.2e-3);
  e.collider->rebuild(s);
  EXPECT_NEAR(s.pos[0].y(), 0.0001, 1e-15);
  EXPECT_NEAR(s.pos[0].x(), 0.005 - 0.003, 1e-15);
  EXPECT_NEAR(s.vel[0].x(), 0.01 - 2.0 * 0.010, 1e-15);
  EXPECT_EQ(s.vel[0].y(), 0.02);
}

TEST(PeriodicBox, MomentumIsConservedAcrossTheMovingImages) {
  // Contacts across all faces and particles crossing the sheared faces: P_y and P_z are constant,
  // and so is P'_x = Σ m (v_x − γ̇ (y − L_y/2)) (P_x itself jumps by m γ̇ L_y at each crossing).
  Scene s;
  dense_sheared(s, 30.0, 11);
  box_engines(s, 0);
  auto momentum = [&](Vec3& lab, double& peculiar_x, double& scale) {
    lab.setZero();
    peculiar_x = 0;
    scale = 0;
    for (std::size_t p = 0; p < s.size(); ++p) {
      lab += s.mass[p] * s.vel[p];
      peculiar_x += s.mass[p] * (s.vel[p].x() - s.box.shear_rate * (s.pos[p].y() - 0.5 * s.box.size.y()));
      scale += s.mass[p] * s.vel[p].norm();
    }
  };
  Vec3 P0, P1;
  double px0, px1, scale0, scale1;
  momentum(P0, px0, scale0);
  s.run(3000);
  momentum(P1, px1, scale1);
  EXPECT_GT(s.contact_count(), s.size() / 3);  // an overlapping packing
  const double tol = 1e-11 * scale0;
  EXPECT_NEAR(P1.y(), P0.y(), tol);
  EXPECT_NEAR(P1.z(), P0.z(), tol);
  EXPECT_NEAR(px1, px0, tol);
  // Particles crossed the sheared faces: P_x moved by multiples of m γ̇ L_y.
  EXPECT_GT(std::abs(P1.x() - P0.x()), 1e6 * tol);
}

TEST(PeriodicBox, OneAndTwoThreadsAreBitwiseIdentical) {
  auto run = [](int threads) {
    Scene s;
    dense_sheared(s, 30.0, 5);
    auto e = box_engines(s, 0);
    e.deformation->servo.mode = StressServo::Mode::NormalStress;
    e.deformation->servo.target = 50.0;
    e.deformation->servo.gain = 1e-3;
    e.deformation->servo.max_strain_rate = 30.0;
    s.parallel_min = 0;  // every loop parallel
    s.threads = threads;
    s.run(1500);
    return s;
  };
  const Scene a = run(1), b = run(2);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.pos.data(), b.pos.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.vel.data(), b.vel.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.angvel.data(), b.angvel.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.box.size, b.box.size);
  EXPECT_EQ(a.box.shear_offset, b.box.shear_offset);
  EXPECT_NE(a.box.size.y(), 0.014);  // the servo moved the box
  const Mat3 sa = box_stress(a).total(), sb = box_stress(b).total();
  EXPECT_EQ(std::memcmp(sa.data(), sb.data(), sizeof(Mat3)), 0);
}

TEST(PeriodicBox, FourContactKernelGivesTheScalarKernelsBitsThroughTheImages) {
  // Pairs through translated images go four at a time through the AVX2 kernel where the CPU has
  // it: the same bits as the scalar kernel.
  auto run = [](bool batch) {
    Scene s;
    dense_sheared(s, 30.0, 8);
    box_engines(s, 0);
    s.batch_kernel = batch;
    s.run(1000);
    return s;
  };
  const Scene a = run(true), b = run(false);
  EXPECT_EQ(std::memcmp(a.pos.data(), b.pos.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.vel.data(), b.vel.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.angvel.data(), b.angvel.data(), a.size() * sizeof(Vec3)), 0);
  int images = 0;
  for (std::size_t c = 0; c < a.interactions.pairs(); ++c)
    images += a.interactions.pair_image[c] != 0 && a.interactions.pair_history[c].max_overlap > 0;
  EXPECT_GT(images, 20);  // many touching pairs through the faces
}

TEST(PeriodicBox, BoxStressIsTheSumOfForceTimesBranchOverVolume) {
  // Hand-built: A–B overlap inside the box along a slanted line; B–C through the top face (C near
  // the bottom, its image above shifted by Δ); linear elastic frictionless law (k1 = kp = k), so
  // f = k δ n̂ on first loading. D alone, moving: the kinetic term.
  const double k = 300;
  Scene s;
  s.add_material(material(k, k, 20, 0.0, 0, 0));
  enable_periodic_box(s, Vec3(0.012, 0.010, 0.011));
  s.box.shear_offset = 0.0035;
  s.box.shear_rate = 1.5;
  const double a = 1e-3;
  const Vec3 xA(0.004, 0.0070, 0.005), xB(0.0050, 0.0087, 0.0052),
      xC(0.0050 - 0.0035 + 0.0004, 0.0006, 0.0049);
  const Vec3 xD(0.010, 0.003, 0.009);
  s.add_sphere(xA, a, 0, BodyKind::Free);
  s.add_sphere(xB, 1.1 * a, 0, BodyKind::Free);
  s.add_sphere(xC, 0.9 * a, 0, BodyKind::Free);
  s.add_sphere(xD, a, 0, BodyKind::Free);
  const Vec3 vD(0.02, -0.01, 0.005);
  s.vel[3] = vD;
  s.dt = 1e-6;
  box_engines(s, 0.1e-3);
  forces_only(s);
  ASSERT_EQ(s.contact_count(), 2u);
  const double V = 0.012 * 0.010 * 0.011;
  // By hand.
  const Vec3 lAB = xA - xB;  // from B to A (A has the smaller id)
  const Vec3 lBC = xB - (xC + Vec3(0.0035, 0.010, 0));
  auto term = [&](const Vec3& l, double ai, double aj) {
    const double d = l.norm();
    const Vec3 f = k * (ai + aj - d) * (l / d);
    return Mat3(f * l.transpose());
  };
  const Mat3 contact = (term(lAB, a, 1.1 * a) + term(lBC, 1.1 * a, 0.9 * a)) / V;
  // Every particle: those at rest in the lab frame move at −u(y) relative to the mean flow.
  Mat3 kinetic = Mat3::Zero();
  const Vec3 xs[4] = {xA, xB, xC, xD}, vs[4] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), vD};
  for (int q = 0; q < 4; ++q) {
    const Vec3 vp = vs[q] - Vec3(1.5 * (xs[q].y() - 0.005), 0, 0);
    kinetic += s.mass[s.index_of_id[q]] * vp * vp.transpose() / V;
  }
  const BoxStress st = box_stress(s);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(st.contact(r, c), contact(r, c), 1e-12 * contact.norm()) << r << c;
      EXPECT_NEAR(st.contact_normal(r, c), contact(r, c), 1e-12 * contact.norm()) << r << c;
      EXPECT_NEAR(st.kinetic(r, c), kinetic(r, c), 1e-12 * kinetic.norm()) << r << c;
    }
  EXPECT_GT(contact(1, 1), 0);  // compression positive
  EXPECT_GT(std::abs(contact(0, 1)), 0.05 * contact(1, 1));
}

TEST(PeriodicBox, StressServoCompressesToPressureThenHoldsTheNormalStressUnderShear) {
  // A loose lattice of polydisperse spheres: isotropic compression (mean-stress servo) to p0, then
  // shear with the box height following σ_yy = p0.
  Scene s;
  s.add_material(material(100, 500, 20, 0.5, 2e-3, 5e-4));
  enable_periodic_box(s, Vec3(0.016, 0.016, 0.016));
  lattice(s, 6, 0.4 * 0.016 / 6, 0.3, 0.02, 4);
  s.dt = s.critical_dt();
  auto e = box_engines(s, 0);
  e.integrator->damping = 0.2;
  const double p0 = 40.0;
  auto& servo = e.deformation->servo;
  servo.mode = StressServo::Mode::MeanStress;
  servo.target = p0;
  servo.gain = 1.0 / (4e4 * 1e-3);  // relaxation time ≈ 1 ms for K ≈ 4e4 Pa
  servo.max_strain_rate = 1.0;
  auto mean_of_last = [&](long steps) {
    e.deformation->stress_sum.setZero();
    e.deformation->samples = 0;
    s.run(steps);
    return Mat3(e.deformation->stress_sum / static_cast<double>(e.deformation->samples));
  };
  // Compression at a prescribed rate until p0 is reached, then the servo.
  servo.mode = StressServo::Mode::None;
  e.deformation->strain_rate = Vec3::Constant(-1.0);
  int chunks = 0;
  while (box_stress(s).total().trace() / 3 < p0 && chunks++ < 1000) s.run(100);
  ASSERT_LT(chunks, 1000);
  e.deformation->strain_rate.setZero();
  servo.mode = StressServo::Mode::MeanStress;
  s.run(40000);
  const Mat3 compressed = mean_of_last(10000);
  EXPECT_NEAR(compressed.trace() / 3, p0, 0.1 * p0);
  const Vec3 L_compressed = s.box.size;
  EXPECT_LT(L_compressed.x(), 0.016 * 0.97);
  EXPECT_EQ(L_compressed.x(), L_compressed.y());
  // Shear at constant σ_yy.
  e.integrator->damping = 0;
  servo.mode = StressServo::Mode::NormalStress;
  s.box.shear_rate = 5.0;
  add_streaming_velocity(s);
  s.run(20000);
  const Mat3 sheared = mean_of_last(40000);
  EXPECT_NEAR(sheared(1, 1), p0, 0.1 * p0);
  EXPECT_EQ(s.box.size.x(), L_compressed.x());  // only the height moves
  EXPECT_EQ(s.box.size.z(), L_compressed.z());
  EXPECT_NE(s.box.size.y(), L_compressed.y());
  EXPECT_LT(sheared(0, 1), 0);  // shear stress opposes γ̇ > 0 (compression-positive convention)
}

TEST(PeriodicBox, RefusesBadInput) {
  Scene s;
  s.add_material(material(100, 500, 20, 0.5, 0, 0));
  EXPECT_THROW(enable_periodic_box(s, Vec3(0.01, -1, 0.01)), ParameterError);
  EXPECT_THROW(enable_periodic_box(s, Vec3(0.01, std::nan(""), 0.01)), ParameterError);
  enable_periodic_box(s, Vec3(0.004, 0.01, 0.01));  // too narrow for two 1 mm particles
  s.add_sphere(Vec3(0.001, 0.001, 0.001), 1e-3, 0, BodyKind::Free);
  s.dt = 1e-6;
  box_engines(s, 0.1e-3);
  EXPECT_THROW(s.run(1), ParameterError);
  Scene w;
  w.add_material(material(100, 500, 20, 0.5, 0, 0));
  w.add_sphere(Vec3(0.001, 0.001, 0.001), 1e-3, 0, BodyKind::Free);
  w.dt = 1e-6;
  box_engines(w, 0.1e-3);
  EXPECT_THROW(w.run(1), ParameterError);  // no box enabled
  Scene v;
  v.add_material(material(100, 500, 20, 0.5, 0, 0));
  enable_periodic_box(v, Vec3(0.01, 0.01, 0.01));
  v.add_sphere(Vec3(0.005, 0.005, 0.005), 1e-3, 0, BodyKind::Free);
  v.set_wedge(0.5);  // a wedge set after the box
  v.dt = 1e-6;
  box_engines(v, 0.1e-3);
  EXPECT_THROW(v.run(1), ParameterError);
  Scene u;
  u.add_material(material(100, 500, 20, 0.5, 0, 0));
  enable_periodic_box(u, Vec3(0.01, 0.01, 0.01));
  u.add_sphere(Vec3(0.005, 0.005, 0.005), 1e-3, 0, BodyKind::Free);
  u.dt = 1e-6;
  u.engines = {std::make_shared<ForceResetter>(), std::make_shared<VerletCollider>(),
               std::make_shared<InteractionLoop>(), std::make_shared<NewtonIntegrator>()};
  EXPECT_THROW(u.run(1), ParameterError);  // the wedge collider refuses the box
}
