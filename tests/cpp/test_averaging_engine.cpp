// The ToroidalAverager as an engine of the loop: when it acts, that it sees exactly the
// scene's snapshots, and a settled bed from the engine satisfying the vertical momentum balance
// (docs/PHYSICS.md §6.6.2) and p > 0 (§6.6.4).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "yade_ext/averaging/toroidal_averager.hpp"
#include "yade_ext/core/engines.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

using namespace yade_ext;
using namespace yade_ext::averaging;

namespace {

void default_engines(Scene& s, double damping = 0) {
  s.engines.clear();
  s.engines.push_back(std::make_shared<ForceResetter>());
  s.engines.push_back(std::make_shared<VerletCollider>());
  s.engines.push_back(std::make_shared<InteractionLoop>());
  s.engines.push_back(std::make_shared<GravityEngine>());
  auto n = std::make_shared<NewtonIntegrator>();
  n->damping = damping;
  s.engines.push_back(n);
  s.engines.push_back(std::make_shared<KinematicMotion>());
}

/// Spheres (radius uniform in [0.8, 1.2] mm) on a loose lattice in the annular wedge
/// r in [r0, r1], 0 <= φ < Θ, with a bottom plane at z = 0 and the two cylinders.
void fill_wedge(Scene& s, double r0, double r1, double theta, int layers, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  s.set_wedge(theta);
  Wall bottom;
  bottom.type = Wall::Type::PlaneZ;
  bottom.position = 0;
  bottom.side = +1;
  s.add_wall(bottom);
  Wall inner;
  inner.type = Wall::Type::Cylinder;
  inner.position = r0;
  inner.side = +1;
  s.add_wall(inner);
  Wall outer = inner;
  outer.position = r1;
  outer.side = -1;
  s.add_wall(outer);
  const double h = 2.6e-3;
  for (int k = 0; k < layers; ++k) {
    for (double r = r0 + h / 2; r < r1 - h / 2; r += h) {
      const int n_phi = static_cast<int>(std::floor(theta * r / h));
      for (int q = 0; q < n_phi; ++q) {
        const double phi = (q + 0.5 + 0.2 * (u(rng) - 0.5)) * theta / n_phi;
        const double z = h / 2 + k * h + 0.2e-3 * u(rng);
        s.add_sphere(Vec3(r * std::cos(phi), r * std::sin(phi), z), 1e-3 * (0.8 + 0.4 * u(rng)), 0,
                     BodyKind::Free);
      }
    }
  }
}

AveragerConfig config(double r0, double r1, long nr, double z0, double z1, long nz, double w) {
  AveragerConfig c;
  c.r_min = r0;
  c.r_max = r1;
  c.nr = nr;
  c.z_min = z0;
  c.z_max = z1;
  c.nz = nz;
  c.width = w;
  return c;
}

}  // namespace

TEST(AveragerEngine, ActsEveryKStepsInsideTheWindowAndTakesTheSceneWedge) {
  Scene s;
  s.add_material(HystereticAdhesiveMat());
  fill_wedge(s, 20e-3, 30e-3, M_PI / 6, 1, 3);
  s.dt = s.critical_dt();
  default_engines(s);
  AveragerConfig c = config(20e-3, 30e-3, 11, 0, 5e-3, 6, 1e-3);
  c.every_steps = 10;
  c.t_start = 25 * s.dt;
  c.t_end = 85.5 * s.dt;
  auto avg = std::make_shared<ToroidalAverager>(c);
  EXPECT_FALSE(avg->core.config().wedge_set());
  s.engines.push_back(avg);
  s.run(200);
  // Steps 30, 40, …, 80 lie in [25 dt, 85.5 dt].
  EXPECT_EQ(avg->core.n_snapshots(), 6);
  EXPECT_DOUBLE_EQ(avg->core.config().wedge, M_PI / 6);
}

TEST(AveragerEngine, EnginePathEqualsDirectAccumulationOfTheSameState) {
  Scene s;
  s.add_material(HystereticAdhesiveMat());
  fill_wedge(s, 20e-3, 40e-3, M_PI / 6, 3, 5);
  s.dt = s.critical_dt();
  default_engines(s);
  s.run(static_cast<long>(0.03 / s.dt));  // fallen onto the floor: wall and particle contacts
  ASSERT_GT(s.contact_count(), 10u);
  AveragerConfig c = config(20e-3, 40e-3, 21, 0, 10e-3, 11, 1e-3);
  c.wedge = M_PI / 6;
  c.every_steps = 1;
  auto avg = std::make_shared<ToroidalAverager>(c);
  s.engines.push_back(avg);
  const double t = s.time;
  s.run(1);  // the engine acts after the integrator of this step, at scene.time = t
  ASSERT_EQ(avg->core.n_snapshots(), 1);
  ParticleSnapshot ps;
  ContactSnapshot cs;
  s.particle_snapshot(ps);
  s.contact_snapshot(cs);
  ToroidalAveragerCore direct(c);
  direct.accumulate(ps, cs, t);
  const FieldSet a = avg->core.finalize(), b = direct.finalize();
  for (std::size_t f = 0; f < a.arrays.size(); ++f) {
    const auto &x = a.arrays[f].data, &y = b.arrays[f].data;
    for (std::size_t q = 0; q < x.size(); ++q)
      ASSERT_TRUE(x[q] == y[q] || (std::isnan(x[q]) && std::isnan(y[q]))) << a.arrays[f].name;
  }
}

TEST(AveragerEngine, SettledBedSatisfiesVerticalMomentumBalance) {
  // A bed of 370 spheres settled by the engine in a 30° wedge (r from 20 to 40 mm) on a floor.
  // Particles have friction 0.5 (they settle fast); the floor and the cylinders are frictionless
  // (min mixing), so the walls carry no weight. In static equilibrium the line-integral stress
  // satisfies
  //   ∂_z σ_zz + (1/r) ∂_r (r σ_zr) = −ρ g     (compression positive, docs/PHYSICS.md §6.6.2)
  // at every point farther than the cut-off from the contact points on the walls (σ from the
  // total contact forces: "full"), and the vertical force through the whole cross-section at
  // height z equals the weight above, ∫ σ_zz dA = g ∫_z ρ dV. What is left is the
  // finite-difference error of the grid derivatives and the residual forces of the settled bed.
  Scene s;
  s.threads = 1;
  HystereticAdhesiveMat grains, walls;
  grains.values[HystereticAdhesiveMat::kStaticFriction] = 0.5;
  grains.values[HystereticAdhesiveMat::kDynamicFriction] = 0.5;
  grains.validate();
  walls.values[HystereticAdhesiveMat::kStaticFriction] = 0;
  walls.values[HystereticAdhesiveMat::kDynamicFriction] = 0;
  walls.validate();
  s.add_material(grains);
  s.add_material(walls);
  fill_wedge(s, 20e-3, 40e-3, M_PI / 6, 10, 11);
  for (auto& w : s.walls) w.material = 1;
  s.dt = s.critical_dt(1.0 / 30);
  default_engines(s, 0.3);  // Cundall damping while settling
  const double g = 9.81;
  double mg = 0, residual = 0;  // scene.force holds the total force, gravity included
  for (int k = 0; k < 40; ++k) {
    s.run(static_cast<long>(0.05 / s.dt));
    mg = 0;
    residual = 0;
    for (std::size_t p = 0; p < s.size(); ++p) {
      mg += s.mass[p] * g;
      residual += s.force[p].norm();
    }
    if (residual < 1e-4 * mg) break;
  }
  ASSERT_LT(residual, 1e-4 * mg) << "bed not settled at t = " << s.time;
  ParticleSnapshot ps;
  ContactSnapshot cs;
  s.particle_snapshot(ps);
  s.contact_snapshot(cs);

  const double w = 1.5e-3;  // 1.5 <a>
  {
    // Pointwise balance in the interior: 5 mm (> cut-off 4.5 mm) from the cylinders.
    AveragerConfig c = config(25e-3, 35e-3, 41, 5e-3, 15e-3, 41, w);  // Δ = w/6
    c.wedge = M_PI / 6;
    c.stress_forces = StressForces::Full;
    ToroidalAveragerCore core(c);
    core.accumulate(ps, cs, s.time);
    const FieldSet f = core.finalize();
    const auto& rho = f.find("density")->data;
    const auto& nu = f.find("volume_fraction")->data;
    const auto& sig = f.find("sigma")->data;
    const auto& p = f.find("p")->data;
    const std::size_t nr = f.nr(), nz = f.nz();
    std::vector<double> szz(nr * nz), rszr(nr * nz);
    for (std::size_t q = 0; q < nr * nz; ++q) {
      szz[q] = sig[9 * q + 8];
      rszr[q] = f.r[q / nz] * sig[9 * q + 6];
    }
    const auto dz = grid_derivative(szz, nr, nz, 1, c.dz());
    const auto dr = grid_derivative(rszr, nr, nz, 0, c.dr());
    double z_top = 0;  // fill height: the highest grid point with ν > 0.3
    for (std::size_t q = 0; q < nu.size(); ++q)
      if (nu[q] > 0.3) z_top = std::max(z_top, f.z[q % nz]);
    ASSERT_GT(z_top, 8e-3);
    double rho_bulk = 0, n_bulk = 0;
    for (std::size_t q = 0; q < rho.size(); ++q)
      if (f.z[q % nz] < z_top - 2 * w) {
        rho_bulk += rho[q];
        ++n_bulk;
      }
    rho_bulk /= n_bulk;
    double sq = 0, n = 0;
    for (std::size_t i = 1; i + 1 < nr; ++i)
      for (std::size_t k = 1; k + 1 < nz; ++k) {
        const std::size_t q = i * nz + k;
        const double res = dz[q] + dr[q] / f.r[i] + rho[q] * g;
        sq += res * res;
        ++n;
      }
    EXPECT_LT(std::sqrt(sq / n) / (rho_bulk * g), 0.02)
        << "relative rms residual of the balance";  // 0.3 % seen
    // The test can fail: without the weight term the residual is of order one.
    double sq0 = 0;
    for (std::size_t i = 1; i + 1 < nr; ++i)
      for (std::size_t k = 1; k + 1 < nz; ++k) {
        const std::size_t q = i * nz + k;
        const double res = dz[q] + dr[q] / f.r[i];
        sq0 += res * res;
      }
    EXPECT_GT(std::sqrt(sq0 / n) / (rho_bulk * g), 0.3);
    // Compression positive: p > 0 wherever there is material below the surface layer.
    for (std::size_t q = 0; q < p.size(); ++q)
      if (nu[q] > 0.3 && f.z[q % nz] < z_top - w) {
        EXPECT_GT(p[q], 0.0) << q;
      }
  }
  {
    // Integral check over the whole cross-section (the grid holds every kernel's mass).
    AveragerConfig c = config(15e-3, 45e-3, 61, -5e-3, 25e-3, 61, w);
    c.wedge = M_PI / 6;
    c.stress_forces = StressForces::Full;
    ToroidalAveragerCore core(c);
    core.accumulate(ps, cs, s.time);
    const FieldSet f = core.finalize();
    const auto& rho = f.find("density")->data;
    const auto& sig = f.find("sigma")->data;
    const std::size_t nr = f.nr(), nz = f.nz();
    const double total_weight = mg;
    for (std::size_t k = 20; k < 45; k += 6) {
      double force = 0, weight = 0;
      for (std::size_t i = 0; i < nr; ++i) {
        const double dA = c.wedge * f.r[i] * c.dr();
        force += sig[9 * (i * nz + k) + 8] * dA;
        double above = 0;  // trapezoid in z
        for (std::size_t kk = k; kk + 1 < nz; ++kk)
          above += 0.5 * (rho[i * nz + kk] + rho[i * nz + kk + 1]) * c.dz();
        weight += g * above * dA;
      }
      EXPECT_NEAR(force, weight, 3e-3 * total_weight) << "z = " << f.z[k];
    }
  }
}
