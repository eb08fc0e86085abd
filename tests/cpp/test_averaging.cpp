// Tests of the toroidal coarse-graining (docs/PHYSICS.md §5, §6.6). Reference values come from
// independent derivations (closed-form integrals, lattice sums, SciPy for I0e), never from the
// kernel's own formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "yade_ext/averaging/fields.hpp"
#include "yade_ext/averaging/kernels.hpp"
#include "yade_ext/averaging/toroidal_averager.hpp"
#include "yade_ext/io/fields_vts.hpp"

using namespace yade_ext;
using namespace yade_ext::averaging;

namespace {

AveragerConfig grid_config(double r0, double r1, long nr, double z0, double z1, long nz, double w,
                           KernelType kernel = KernelType::Gauss, double wedge = M_PI / 2) {
  AveragerConfig c;
  c.r_min = r0;
  c.r_max = r1;
  c.nr = nr;
  c.z_min = z0;
  c.z_max = z1;
  c.nz = nz;
  c.width = w;
  c.kernel = kernel;
  c.wedge = wedge;
  return c;
}

void add_particle(ParticleSnapshot& ps, const Vec3& x, const Vec3& v, double a, double m,
                  BodyKind kind = BodyKind::Free) {
  ps.id.push_back(static_cast<Id>(ps.size()));
  ps.position.push_back(x);
  ps.velocity.push_back(v);
  ps.angular_velocity.push_back(Vec3::Zero());
  ps.radius.push_back(a);
  ps.mass.push_back(m);
  ps.kind.push_back(static_cast<std::uint8_t>(kind));
  ps.phi_unwrapped.push_back(std::atan2(x.y(), x.x()));
}

void add_contact(ContactSnapshot& cs, Id i, Id j, const Vec3& xi, const Vec3& xj, const Vec3& c,
                 const Vec3& n, const Vec3& f, PartnerKind partner) {
  cs.id_i.push_back(i);
  cs.id_j.push_back(j);
  cs.position_i.push_back(xi);
  cs.position_j.push_back(xj);
  cs.point.push_back(c);
  cs.normal.push_back(n);
  cs.force.push_back(f);
  cs.normal_force.push_back(f.dot(n));
  cs.overlap.push_back(0);
  cs.max_overlap.push_back(0);
  cs.partner.push_back(static_cast<std::uint8_t>(partner));
}

const FieldArray& get(const FieldSet& f, const std::string& name) {
  const FieldArray* a = f.find(name);
  if (!a) throw std::runtime_error("missing field " + name);
  return *a;
}

/// Σ_grid X Θ r Δr Δz (the grid's volume integral of a scalar field, or of one component).
double volume_integral(const FieldSet& f, const AveragerConfig& c, const std::string& name, int comp = 0) {
  const FieldArray& a = get(f, name);
  const std::size_t nc = a.n_components();
  double s = 0;
  for (std::size_t i = 0; i < f.nr(); ++i)
    for (std::size_t m = 0; m < f.nz(); ++m)
      s += a.data[(i * f.nz() + m) * nc + comp] * c.wedge * f.r[i] * c.dr() * c.dz();
  return s;
}

/// Simple cubic lattice (spacing d, offset d/2 in x and y) in the quarter ring φ ∈ (0, π/2),
/// r in [r0, r1], z = (k + ½) d for k < layers. The quarter of a lattice symmetric under 90°
/// rotations, so its ring density is exactly a quarter of the full ring's.
ParticleSnapshot quarter_lattice(double d, double r0, double r1, int layers, double a, double m,
                                 double omega = 0.0) {
  ParticleSnapshot ps;
  const int n = static_cast<int>(std::ceil(r1 / d)) + 1;
  for (int k = 0; k < layers; ++k)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const Vec3 x((i + 0.5) * d, (j + 0.5) * d, (k + 0.5) * d);
        const double r = std::hypot(x.x(), x.y());
        if (r < r0 || r > r1) continue;
        add_particle(ps, x, Vec3(-omega * x.y(), omega * x.x(), 0), a, m);
      }
  return ps;
}

}  // namespace

// ---- kernels ------------------------------------------------------------------------------------

TEST(AveragingKernel, BesselI0eMatchesScipy) {
  // scipy.special.i0e 1.10.1 (the reference values; tolerance 1e-14 relative).
  const std::pair<double, double> ref[] = {
      {0.0, 1.0},
      {1e-3, 0.9990007495835156},
      {1.0, 0.46575960759364043},
      {5.0, 0.18354081260932834},
      {10.0, 0.1278333371634286},
      {39.999, 0.06327907594105937},
      {40.0, 0.06327827987523532},
      {40.001, 0.06327748383945717},
      {50.0, 0.056561626647454184},
      {100.0, 0.03994437929909668},
      {1000.0, 0.012617240455891257},
      {1e5, 0.0012615678379767766},
  };
  for (const auto& p : ref) EXPECT_NEAR(bessel_i0e(p.first), p.second, 1e-14 * p.second) << p.first;
}

TEST(AveragingKernel, GaussNormalisedAwayFromWalls) {
  // Σ Φ Θ r Δr Δz = 1 for one particle away from the grid edges (docs/PHYSICS.md §6.6.3). The hard
  // cut-off at 3w makes the grid sum fluctuate by ~0.5 % at Δ = w; at Δ = w/10 it is < 3e-4.
  const double w = 1e-3, rs = 50.3e-3, zs = 20.7e-3;
  auto cfg = grid_config(rs - 4.03 * w, rs + 3.97 * w, 81, zs - 4.01 * w, zs + 3.99 * w, 81, w);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  const double a = 0.5e-3;
  add_particle(ps, Vec3(rs * std::cos(0.3), rs * std::sin(0.3), zs), Vec3::Zero(), a, 1.0);
  ASSERT_TRUE(core.accumulate(ps, ContactSnapshot(), 0.0));
  const FieldSet f = core.finalize();
  EXPECT_NEAR(volume_integral(f, cfg, "density"), 1.0, 1e-3);
  EXPECT_NEAR(volume_integral(f, cfg, "volume_fraction") / (4.0 / 3.0 * M_PI * a * a * a), 1.0, 1e-3);
}

TEST(AveragingKernel, GaussWidthIsTheStandardDeviation) {
  // The second moment of the kernel in r equals w² (for r_s ≫ w): Σ (r − r_s)² Φ dV = w².
  const double w = 1e-3, rs = 80e-3, zs = 0.0;
  auto cfg = grid_config(rs - 4 * w, rs + 4 * w, 81, zs - 4 * w, zs + 4 * w, 81, w);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  add_particle(ps, Vec3(rs, 0, zs), Vec3::Zero(), 1e-4, 1.0);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  const FieldSet f = core.finalize();
  const auto& rho = get(f, "density");
  double m2 = 0;
  for (std::size_t i = 0; i < f.nr(); ++i)
    for (std::size_t m = 0; m < f.nz(); ++m)
      m2 +=
          rho.data[i * f.nz() + m] * (f.r[i] - rs) * (f.r[i] - rs) * cfg.wedge * f.r[i] * cfg.dr() * cfg.dz();
  // Truncated 2-D Gaussian at 3σ, renormalised: <x²> = σ² (1 − 4.5 e^{−4.5}/(1 − e^{−4.5})).
  const double expected = w * w * (1 - 4.5 * std::exp(-4.5) / (1 - std::exp(-4.5)));
  EXPECT_NEAR(m2 / expected, 1.0, 3e-3);
}

TEST(AveragingKernel, LucyNormalisedAwayFromWalls) {
  const double w = 1e-3, rs = 30.2e-3, zs = 5.55e-3;
  auto cfg = grid_config(rs - 4.1 * w, rs + 3.9 * w, 33, zs - 4.2 * w, zs + 3.8 * w, 33, w, KernelType::Lucy);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  add_particle(ps, Vec3(0, rs, zs), Vec3::Zero(), 1e-4, 2.0);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  EXPECT_NEAR(volume_integral(core.finalize(), cfg, "density"), 2.0, 2e-3);
}

TEST(AveragingKernel, LucyPolynomialIntegratesToOne) {
  // ∫_0^c φ₂D(s) 2π s ds = 1 by Simpson's rule on 2000 intervals.
  const double c = 3.0;
  const int n = 2000;
  double s = 0;
  for (int k = 0; k <= n; ++k) {
    const double x = c * k / n;
    const double wgt = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
    s += wgt * lucy_2d(x, c) * 2 * M_PI * x;
  }
  EXPECT_NEAR(s * c / n / 3.0, 1.0, 1e-10);
}

TEST(AveragingKernel, BinConservesMassExactly) {
  const double w = 1e-3;
  auto cfg = grid_config(10e-3, 20e-3, 11, 0, 10e-3, 11, w, KernelType::Bin);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  add_particle(ps, Vec3(14.4e-3, 1e-3, 3.3e-3), Vec3::Zero(), 1e-4, 3.0);
  add_particle(ps, Vec3(12.0e-3, 5e-3, 7.9e-3), Vec3::Zero(), 1e-4, 1.0);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  const FieldSet f = core.finalize();
  EXPECT_NEAR(volume_integral(f, cfg, "density"), 4.0, 1e-12);
  // Exactly two non-empty bins.
  int nonzero = 0;
  for (double v : get(f, "density").data) nonzero += v != 0;
  EXPECT_EQ(nonzero, 2);
}

// ---- homogeneous lattice, rigid rotation, erf profile -----------------------------------------

TEST(AveragingFields, HomogeneousLatticeGivesExactVolumeFraction) {
  // Simple cubic lattice (spacing d, spheres of radius a): ν = (4/3)πa³/d³, ρ = m/d³ at every
  // grid point farther than the cut-off from the lattice boundary (docs/PHYSICS.md §6.6.1).
  // The Gaussian's hard cut-off at 3w carries e^{−4.5} = 1.1 % of the peak weight; on a lattice
  // it aliases into a ripple of ≤ 0.5 % (w = d). Lucy is smooth at its cut-off: exact to 1e-4
  // for w ≥ 1.25 d. Reference: the lattice sum, no kernel formula.
  const double d = 1e-3, a = 0.4e-3, m = 2e-6;
  const ParticleSnapshot ps = quarter_lattice(d, 10e-3, 70e-3, 20, a, m);
  const double nu_exact = 4.0 / 3.0 * M_PI * a * a * a / (d * d * d);
  const double rho_exact = m / (d * d * d);
  struct Case {
    KernelType kernel;
    double width, tol;
  };
  for (const Case& k : {Case{KernelType::Gauss, d, 5e-3}, Case{KernelType::Lucy, 1.5 * d, 1e-4}}) {
    auto cfg = grid_config(25e-3, 55e-3, 61, 7e-3, 13e-3, 13, k.width, k.kernel);
    ToroidalAveragerCore core(cfg);
    core.accumulate(ps, ContactSnapshot(), 0.0);
    const FieldSet f = core.finalize();
    const auto& nu = get(f, "volume_fraction").data;
    const auto& rho = get(f, "density").data;
    for (std::size_t q = 0; q < nu.size(); ++q) {
      ASSERT_NEAR(nu[q] / nu_exact, 1.0, k.tol) << kernel_name(k.kernel) << " " << q;
      ASSERT_NEAR(rho[q] / rho_exact, 1.0, k.tol) << kernel_name(k.kernel) << " " << q;
    }
  }
  {
    // Bins of 4 d × 4 d with edges between lattice planes in z: each holds 4 layers; the r-edges
    // cut the lattice arbitrarily (count noise ~ 1/sqrt(points per bin)).
    auto cfg = grid_config(26e-3, 54e-3, 8, 6e-3, 14e-3, 3, 4 * d, KernelType::Bin);
    ToroidalAveragerCore core(cfg);
    core.accumulate(ps, ContactSnapshot(), 0.0);
    const FieldSet f = core.finalize();
    for (double v : get(f, "volume_fraction").data) ASSERT_NEAR(v / nu_exact, 1.0, 3e-2);
  }
}

TEST(AveragingFields, RigidRotationHasNoStrainRate) {
  const double d = 1e-3, omega = 0.0628;
  const ParticleSnapshot ps = quarter_lattice(d, 10e-3, 70e-3, 20, 0.4e-3, 2e-6, omega);
  auto cfg = grid_config(25e-3, 55e-3, 31, 7e-3, 13e-3, 7, d);
  ToroidalAveragerCore core(cfg);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  const FieldSet f = core.finalize();
  // The ring average of the local-basis v_φ biases V_φ by Ω w²/(2r), i.e. γ̇ ≈ ½ Ω w²/r² ≤ 1e-3 Ω.
  for (double g : get(f, "strain_rate").data) ASSERT_LT(g, 1e-3 * omega);
  for (double o : get(f, "omega").data) ASSERT_NEAR(o / omega, 1.0, 1e-3);
  for (double v : get(f, "v_r").data) ASSERT_NEAR(v, 0.0, 1e-6 * omega * 55e-3);
  // A shear field in the same grid is clearly non-zero (the test can fail).
  ParticleSnapshot sheared = ps;
  for (auto& v : sheared.velocity) v *= 2.0;
  for (std::size_t p = 0; p < sheared.size(); ++p)
    sheared.velocity[p] = Vec3(-sheared.position[p].y(), sheared.position[p].x(), 0) * omega *
                          (sheared.position[p].norm() / 40e-3);
  ToroidalAveragerCore c2(cfg);
  c2.accumulate(sheared, ContactSnapshot(), 0.0);
  double gmax = 0;
  const FieldSet fin_strain_rate = c2.finalize();
  for (double g : get(fin_strain_rate, "strain_rate").data) gmax = std::max(gmax, g);
  EXPECT_GT(gmax, 0.3 * omega);
}

namespace {
/// ω(r) = Ω/2 (1 + erf((r − R_c)/W)) and its analytic strain rate (docs/PHYSICS.md §5):
/// γ̇ = (r/2) ∂_r ω = (r/2) Ω e^{−ξ²}/(√π W).
double erf_omega(double r, double Om, double Rc, double W) { return 0.5 * Om * (1 + std::erf((r - Rc) / W)); }
double erf_gamma(double r, double Om, double Rc, double W) {
  const double xi = (r - Rc) / W;
  return 0.5 * r * Om * std::exp(-xi * xi) / (std::sqrt(M_PI) * W);
}
}  // namespace

TEST(AveragingFields, ErfVelocityOnTheGridGivesAnalyticStrainRate) {
  const double Om = 0.0628, Rc = 72e-3, W = 10e-3;
  const std::size_t nr = 81, nz = 5;
  std::vector<double> r(nr), z(nz), v(nr * nz);
  for (std::size_t i = 0; i < nr; ++i) r[i] = 40e-3 + i * 1e-3;
  for (std::size_t m = 0; m < nz; ++m) z[m] = m * 1e-3;
  for (std::size_t i = 0; i < nr; ++i)
    for (std::size_t m = 0; m < nz; ++m) v[i * nz + m] = r[i] * erf_omega(r[i], Om, Rc, W);
  const auto g = strain_rate(r, z, v, true);
  const auto g1 = strain_rate(r, z, v, false);
  const double peak = erf_gamma(Rc, Om, Rc, W);
  for (std::size_t i = 0; i < nr; ++i) {
    for (std::size_t m = 0; m < nz; ++m) {
      ASSERT_NEAR(g[i * nz + m], erf_gamma(r[i], Om, Rc, W), 1e-2 * peak) << r[i];
      ASSERT_DOUBLE_EQ(g1[i * nz + m], 2 * g[i * nz + m]);
    }
  }
}

TEST(AveragingFields, ErfVelocityFromParticlesGivesAnalyticStrainRate) {
  // Particles on the lattice move with v = ω(r) r e_φ. Smoothing with w widens the band by
  // √(1 + 2w²/W²) (≈ 0.25 % for W = 20 w); the 1 % tolerance is the issue's.
  const double d = 1e-3, w = 1e-3, Om = 0.0628, Rc = 120e-3, W = 20e-3;
  ParticleSnapshot ps = quarter_lattice(d, 50e-3, 190e-3, 7, 0.4e-3, 2e-6);
  for (std::size_t p = 0; p < ps.size(); ++p) {
    const Vec3& x = ps.position[p];
    const double om = erf_omega(std::hypot(x.x(), x.y()), Om, Rc, W);
    ps.velocity[p] = Vec3(-om * x.y(), om * x.x(), 0);
  }
  auto cfg = grid_config(90e-3, 150e-3, 61, 3.5e-3, 3.5e-3 + 2 * d, 3, w);
  ToroidalAveragerCore core(cfg);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  const FieldSet f = core.finalize();
  const auto& g = get(f, "strain_rate").data;
  const double peak = erf_gamma(Rc, Om, Rc, W);
  for (std::size_t i = 0; i < f.nr(); ++i)
    ASSERT_NEAR(g[i * f.nz() + 1], erf_gamma(f.r[i], Om, Rc, W), 1e-2 * peak) << f.r[i];
}

// ---- contact stress -----------------------------------------------------------------------------

namespace {
/// Two free particles in contact at (r0, 0, z0) with branch b = x_i − x_j; total force f on i.
struct TwoParticles {
  ParticleSnapshot ps;
  ContactSnapshot cs;
  TwoParticles(const Vec3& xi, const Vec3& xj, const Vec3& f) {
    add_particle(ps, xi, Vec3::Zero(), 1e-3, 1e-5);
    add_particle(ps, xj, Vec3::Zero(), 1e-3, 1e-5);
    const Vec3 n = (xi - xj).normalized();
    add_contact(cs, 0, 1, xi, xj, 0.5 * (xi + xj), n, f, PartnerKind::Mobile);
  }
};

/// ∫ σ^c dV as a 3 × 3 matrix in (r, φ, z).
Mat3 integrated_contact_stress(const FieldSet& f, const AveragerConfig& cfg) {
  Mat3 s;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s(a, b) = volume_integral(f, cfg, "sigma_contact", 3 * a + b);
  return s;
}
}  // namespace

TEST(AveragingStress, BinnedPairIntegratesToForceTimesBranch) {
  // Vertical branch at φ = 0: the cylindrical basis is the same along the whole branch, so
  // ∫ σ dV = f ⊗ r_ij exactly (binning integrates the branch exactly).
  const Vec3 xi(50e-3, 0, 10.7e-3), xj(50.4e-3, 0, 8.8e-3);
  const Vec3 n = (xi - xj).normalized();
  const Vec3 f = 2e-3 * n + Vec3(0, 1e-4, 0) + 1e-4 * n.cross(Vec3::UnitY());
  auto cfg = grid_config(40e-3, 60e-3, 21, 0, 20e-3, 21, 1e-3, KernelType::Bin);
  for (auto mode : {StressForces::Normal, StressForces::Full}) {
    cfg.stress_forces = mode;
    ToroidalAveragerCore core(cfg);
    TwoParticles tp(xi, xj, f);
    core.accumulate(tp.ps, tp.cs, 0.0);
    const Mat3 s = integrated_contact_stress(core.finalize(), cfg);
    const Vec3 fe = mode == StressForces::Normal ? Vec3(f.dot(n) * n) : f;
    const Mat3 expected = fe * (xi - xj).transpose();  // (r, φ, z) = (x, y, z) at φ = 0
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) EXPECT_NEAR(s(a, b), expected(a, b), 1e-12 * expected.norm()) << a << b;
  }
}

TEST(AveragingStress, GaussPairIntegratesToForceTimesBranch) {
  const Vec3 xi(50e-3, 0, 10.7e-3), xj(51.2e-3, 0, 9.1e-3);
  const Vec3 f = 3e-3 * (xi - xj).normalized();
  const double w = 1e-3;
  auto cfg = grid_config(44e-3, 57e-3, 131, 4e-3, 16e-3, 121, w);
  ToroidalAveragerCore core(cfg);
  TwoParticles tp(xi, xj, f);
  core.accumulate(tp.ps, tp.cs, 0.0);
  const FieldSet fs = core.finalize();
  const Mat3 s = integrated_contact_stress(fs, cfg);
  const Mat3 expected = f * (xi - xj).transpose();
  EXPECT_LT((s - expected).norm(), 1e-3 * expected.norm());
  // Compression positive: a repulsive (compressed) contact gives p > 0 wherever it is felt.
  const auto& p = get(fs, "p").data;
  double pmin = 0, pmax = 0;
  for (double v : p) {
    pmin = std::min(pmin, v);
    pmax = std::max(pmax, v);
  }
  EXPECT_GE(pmin, 0.0);
  EXPECT_GT(pmax, 0.0);
  EXPECT_NEAR(volume_integral(fs, cfg, "p"), f.dot(xi - xj) / 3.0, 1e-3 * f.dot(xi - xj));
}

TEST(AveragingStress, TraceIsExactForAnyOrientation) {
  // Off the φ = 0 plane and oblique: the local basis turns along the branch, but the trace
  // f · r_ij is invariant.
  const Vec3 xi(30e-3, 20e-3, 10e-3), xj(31e-3, 21.2e-3, 9.4e-3);
  const Vec3 f = 1e-3 * (xi - xj).normalized() + Vec3(1e-4, -2e-4, 0);
  auto cfg = grid_config(20e-3, 50e-3, 31, 0, 20e-3, 21, 1e-3, KernelType::Bin);
  cfg.stress_forces = StressForces::Full;
  ToroidalAveragerCore core(cfg);
  TwoParticles tp(xi, xj, f);
  core.accumulate(tp.ps, tp.cs, 0.0);
  const Mat3 s = integrated_contact_stress(core.finalize(), cfg);
  EXPECT_NEAR(s.trace(), f.dot(xi - xj), 1e-12 * std::abs(f.dot(xi - xj)));
}

TEST(AveragingStress, TensileContactGivesNegativePressure) {
  const Vec3 xi(50e-3, 0, 10e-3), xj(50e-3, 0, 8e-3);
  const Vec3 f = -1e-3 * Vec3::UnitZ();  // attraction (adhesion) pulls i towards j
  auto cfg = grid_config(40e-3, 60e-3, 21, 0, 20e-3, 21, 1e-3);
  ToroidalAveragerCore core(cfg);
  TwoParticles tp(xi, xj, f);
  core.accumulate(tp.ps, tp.cs, 0.0);
  EXPECT_LT(volume_integral(core.finalize(), cfg, "p"), 0.0);
}

TEST(AveragingStress, WallContactUsesContactPointToCentre) {
  // A particle resting on the plane z = 0: contact point c = (r, 0, 0), b = x_i − c; the stress
  // integrates to f ⊗ b (binning, vertical branch at φ = 0).
  const double a = 1e-3;
  const Vec3 xi(50.2e-3, 0, 0.98e-3), c(50.2e-3, 0, 0);
  const Vec3 f(0, 0, 2e-4);
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3, KernelType::Bin);
  for (auto partner : {PartnerKind::Wall, PartnerKind::WallParticle}) {
    ToroidalAveragerCore core(cfg);
    ParticleSnapshot ps;
    add_particle(ps, xi, Vec3::Zero(), a, 1e-5);
    ContactSnapshot cs;
    const Id j = partner == PartnerKind::Wall ? -1 : 7;
    if (partner == PartnerKind::WallParticle)
      for (int k = 1; k <= 7; ++k)
        add_particle(ps, Vec3(70e-3, 0, k * 1e-3), Vec3::Zero(), a, 1, BodyKind::Fixed);
    add_contact(cs, 0, j, xi, Vec3(50.2e-3, 0, -1e-3), c, Vec3::UnitZ(), f, partner);
    core.accumulate(ps, cs, 0.0);
    const FieldSet fs = core.finalize();
    const Mat3 s = integrated_contact_stress(fs, cfg);
    EXPECT_NEAR(s(2, 2), f.z() * xi.z(), 1e-12 * f.z() * xi.z());
    EXPECT_NEAR(s.norm(), std::abs(s(2, 2)), 1e-15);
    // Fixed wall particles carry no mass.
    EXPECT_NEAR(volume_integral(fs, cfg, "density"), 1e-5, 1e-17);
  }
}

TEST(AveragingStress, ContactsBetweenWallParticlesAreSkipped) {
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3, KernelType::Bin);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  add_particle(ps, Vec3(50e-3, 0, 2e-3), Vec3::Zero(), 1e-3, 1, BodyKind::Fixed);
  add_particle(ps, Vec3(50e-3, 0, 4e-3), Vec3::Zero(), 1e-3, 1, BodyKind::Kinematic);
  ContactSnapshot cs;
  add_contact(cs, 0, 1, ps.position[0], ps.position[1], Vec3(50e-3, 0, 3e-3), -Vec3::UnitZ(), Vec3(0, 0, -1),
              PartnerKind::WallParticle);
  core.accumulate(ps, cs, 0.0);
  const FieldSet fin_sigma_contact = core.finalize();
  for (double v : get(fin_sigma_contact, "sigma_contact").data) ASSERT_EQ(v, 0.0);
  // An unknown id is an error that names the contact.
  ContactSnapshot bad = cs;
  bad.id_i[0] = 42;
  try {
    core.accumulate(ps, bad, 0.0);
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("id_i = 42"), std::string::npos) << e.what();
  }
}

// ---- kinetic stress and time averaging ----------------------------------------------------------

TEST(AveragingTime, KineticStressFromVelocityFluctuations) {
  // Two equal particles at the same point with v_z = ±u: V = 0, σ^k_zz = ρ u².
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot ps;
  const double u = 0.3;
  add_particle(ps, Vec3(50e-3, 0, 5e-3), Vec3(0, 0, u), 1e-4, 1e-5);
  add_particle(ps, Vec3(50e-3, 0, 5e-3), Vec3(0, 0, -u), 1e-4, 1e-5);
  core.accumulate(ps, ContactSnapshot(), 0.0);
  const FieldSet f = core.finalize();
  const auto& rho = get(f, "density").data;
  const auto& sk = get(f, "sigma_kinetic").data;
  const auto& p = get(f, "p").data;
  for (std::size_t q = 0; q < rho.size(); ++q) {
    EXPECT_NEAR(sk[9 * q + 8], rho[q] * u * u, 1e-12 * rho[q] * u * u + 1e-300);
    EXPECT_NEAR(p[q], rho[q] * u * u / 3, 1e-12 * rho[q] * u * u + 1e-300);
    EXPECT_EQ(sk[9 * q + 0], 0.0);
  }
}

TEST(AveragingTime, VelocityIsRatioOfTimeAverages) {
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3, KernelType::Bin);
  ToroidalAveragerCore core(cfg);
  ParticleSnapshot a, b;
  add_particle(a, Vec3(50e-3, 0, 5e-3), Vec3(0, 1.0, 0), 1e-4, 1.0);  // v_φ = 1, m = 1
  add_particle(b, Vec3(50e-3, 0, 5e-3), Vec3(0, 4.0, 0), 1e-4, 3.0);  // v_φ = 4, m = 3
  core.accumulate(a, ContactSnapshot(), 0.0);
  core.accumulate(b, ContactSnapshot(), 1.0);
  const FieldSet f = core.finalize();
  const std::size_t q = 5 * 11 + 5;
  EXPECT_DOUBLE_EQ(get(f, "v_phi").data[q], (1.0 * 1 + 3.0 * 4) / (1.0 + 3.0));  // not (1+4)/2
  EXPECT_NEAR(get(f, "omega").data[q], 13.0 / 4 / 50e-3, 1e-12);
  EXPECT_TRUE(std::isnan(get(f, "v_phi").data[0]));  // no mass there
}

TEST(AveragingTime, BlockStandardErrors) {
  // Four snapshots in four equal blocks of [0, 4] s with masses 1, 2, 3, 6 in one bin:
  // mean 3, SE = std(ddof=1)/√4 = √(14/3)/2.
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3, KernelType::Bin);
  cfg.t_end = 4.0;
  ToroidalAveragerCore core(cfg);
  const double masses[] = {1, 2, 3, 6};
  for (int k = 0; k < 4; ++k) {
    ParticleSnapshot ps;
    add_particle(ps, Vec3(50e-3, 0, 5e-3), Vec3::Zero(), 1e-4, masses[k]);
    ASSERT_TRUE(core.accumulate(ps, ContactSnapshot(), 0.5 + k));
  }
  EXPECT_FALSE(core.accumulate(ParticleSnapshot(), ContactSnapshot(), 4.5));  // after the window
  const FieldSet f = core.finalize();
  const std::size_t q = 5 * 11 + 5;
  const double V = bin_volume(50e-3, 1e-3, 1e-3, M_PI / 2);
  EXPECT_NEAR(get(f, "density").data[q] * V, 3.0, 1e-12);
  EXPECT_NEAR(get(f, "density_err").data[q] * V, std::sqrt(14.0 / 3.0) / 2.0, 1e-12);
  EXPECT_EQ(get(f, "density_err").data[0], 0.0);
  EXPECT_EQ(core.n_snapshots(), 4);
}

TEST(AveragingTime, OpenWindowUsesDoublingBlocks) {
  // t_end = ∞: 2 n_blocks buckets, pairwise merged when full. 11 snapshots with n_blocks = 2:
  // buckets of 2, 2, 4 (merged) ... the totals are exact whatever the grouping.
  auto cfg = grid_config(45e-3, 55e-3, 11, 0, 10e-3, 11, 1e-3, KernelType::Bin);
  cfg.n_blocks = 2;
  ToroidalAveragerCore core(cfg);
  double sum = 0;
  for (int k = 0; k < 11; ++k) {
    ParticleSnapshot ps;
    add_particle(ps, Vec3(50e-3, 0, 5e-3), Vec3::Zero(), 1e-4, 1.0 + k);
    core.accumulate(ps, ContactSnapshot(), k);
    sum += 1.0 + k;
  }
  const AveragerState s = core.state();
  long total = 0;
  for (long c : s.counts) total += c;
  EXPECT_EQ(total, 11);
  EXPECT_EQ(s.counts.size(), 4u);
  const FieldSet f = core.finalize();
  const double V = bin_volume(50e-3, 1e-3, 1e-3, M_PI / 2);
  EXPECT_NEAR(get(f, "density").data[5 * 11 + 5] * V, sum / 11, 1e-12);
  EXPECT_GT(get(f, "density_err").data[5 * 11 + 5], 0.0);
}

// ---- determinism, restart, validation, output ---------------------------------------------------

namespace {
void random_packing(ParticleSnapshot& ps, ContactSnapshot& cs, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < n; ++k) {
    const double r = 20e-3 + 30e-3 * u(rng), phi = 0.5 * M_PI * u(rng), z = 20e-3 * u(rng);
    add_particle(ps, Vec3(r * std::cos(phi), r * std::sin(phi), z),
                 Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 1e-2, 1e-3 * (0.5 + u(rng)), 1e-5);
  }
  for (int k = 0; k < 3 * n; ++k) {
    const Id i = static_cast<Id>(rng() % n), j = static_cast<Id>(rng() % n);
    const Vec3 xi = ps.position[i];
    const Vec3 xj = xi + Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * 4e-3;
    const Vec3 nrm = (xi - xj).normalized();
    add_contact(cs, i, j, xi, xj, 0.5 * (xi + xj), nrm, 1e-3 * u(rng) * nrm + Vec3(1e-5, 0, 0),
                k % 5 == 0 ? PartnerKind::Wall : PartnerKind::Mobile);
  }
}
}  // namespace

TEST(AveragingDeterminism, SameBitsForAnyThreadCount) {
#ifdef _OPENMP
  ParticleSnapshot ps;
  ContactSnapshot cs;
  random_packing(ps, cs, 3000, 7);
  auto cfg = grid_config(15e-3, 55e-3, 41, 0, 20e-3, 21, 1e-3);
  for (auto kernel : {KernelType::Gauss, KernelType::Lucy}) {
    cfg.kernel = kernel;
    std::vector<std::vector<double>> results;
    for (int threads : {1, 2, 3}) {
      omp_set_num_threads(threads);
      ToroidalAveragerCore core(cfg);
      results.push_back(core.snapshot_primary(ps, cs));
    }
    omp_set_num_threads(2);
    EXPECT_TRUE(results[0] == results[1]);
    EXPECT_TRUE(results[0] == results[2]);
  }
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

TEST(AveragingState, RestoreContinuesBitwise) {
  ParticleSnapshot ps[3];
  ContactSnapshot cs[3];
  for (int k = 0; k < 3; ++k) random_packing(ps[k], cs[k], 500, 11 + k);
  for (double t_end : {3.0, std::numeric_limits<double>::infinity()}) {
    auto cfg = grid_config(15e-3, 55e-3, 21, 0, 20e-3, 11, 2e-3);
    cfg.t_end = t_end;
    cfg.n_blocks = 2;
    ToroidalAveragerCore straight(cfg);
    for (int k = 0; k < 3; ++k) straight.accumulate(ps[k], cs[k], k);
    ToroidalAveragerCore first(cfg);
    first.accumulate(ps[0], cs[0], 0);
    const AveragerState saved = first.state();
    ToroidalAveragerCore resumed(cfg);
    resumed.set_state(saved);
    for (int k = 1; k < 3; ++k) resumed.accumulate(ps[k], cs[k], k);
    const FieldSet a = straight.finalize(), b = resumed.finalize();
    ASSERT_EQ(a.arrays.size(), b.arrays.size());
    for (std::size_t f = 0; f < a.arrays.size(); ++f) {
      const auto &x = a.arrays[f].data, &y = b.arrays[f].data;
      ASSERT_EQ(x.size(), y.size());
      for (std::size_t t = 0; t < x.size(); ++t)
        ASSERT_TRUE(x[t] == y[t] || (std::isnan(x[t]) && std::isnan(y[t]))) << a.arrays[f].name;
    }
  }
  // A state from another configuration is refused, naming the parameter.
  auto cfg = grid_config(15e-3, 55e-3, 21, 0, 20e-3, 11, 2e-3);
  ToroidalAveragerCore one(cfg);
  cfg.width = 1e-3;
  ToroidalAveragerCore other(cfg);
  try {
    other.set_state(one.state());
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("ToroidalAverager.width = 0.001 is invalid"), std::string::npos)
        << e.what();
  }
}

TEST(AveragingConfig, EachConstraintBrokenOnce) {
  const AveragerConfig good = grid_config(10e-3, 50e-3, 11, 0, 20e-3, 11, 1e-3);
  EXPECT_NO_THROW(good.validate());
  struct Case {
    std::function<void(AveragerConfig&)> change;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](AveragerConfig& c) { c.width = -1; }, "ToroidalAverager.width = -1 is invalid: must be > 0"},
      {[](AveragerConfig& c) { c.width = 0; }, "ToroidalAverager.width = 0 is invalid: must be > 0"},
      {[](AveragerConfig& c) { c.r_min = -1e-3; },
       "ToroidalAverager.r_min = -0.001 is invalid: must be >= 0"},
      {[](AveragerConfig& c) { c.r_max = 5e-3; },
       "ToroidalAverager.r_max = 0.005 is invalid: must be > r_min = 0.01"},
      {[](AveragerConfig& c) { c.z_max = -1; },
       "ToroidalAverager.z_max = -1 is invalid: must be > z_min = 0"},
      {[](AveragerConfig& c) { c.nr = 2; }, "ToroidalAverager.nr = 2 is invalid: must be >= 3"},
      {[](AveragerConfig& c) { c.nz = 0; }, "ToroidalAverager.nz = 0 is invalid: must be >= 3"},
      {[](AveragerConfig& c) { c.wedge = 7; },
       "ToroidalAverager.wedge = 7 is invalid: must be in [0, 6.28318530718]"},
      {[](AveragerConfig& c) { c.t_end = -1; },
       "ToroidalAverager.t_end = -1 is invalid: must be > t_start = 0"},
      {[](AveragerConfig& c) { c.n_blocks = 1; }, "ToroidalAverager.n_blocks = 1 is invalid: must be >= 2"},
      {[](AveragerConfig& c) { c.every_steps = 0; },
       "ToroidalAverager.every_steps = 0 is invalid: must be >= 1"},
      {[](AveragerConfig& c) { c.width = std::nan(""); }, "ToroidalAverager.width = nan is invalid"},
      {[](AveragerConfig& c) {
         c.kernel = KernelType::Lucy;
         c.r_min = 0;
       },
       "ToroidalAverager.r_min = 0 is invalid: must be > 0 for kernel \"lucy\""},
  };
  for (const auto& k : cases) {
    AveragerConfig c = good;
    k.change(c);
    try {
      c.validate();
      ADD_FAILURE() << "no error for: " << k.message;
    } catch (const ParameterError& e) {
      EXPECT_NE(std::string(e.what()).find(k.message), std::string::npos) << e.what();
    }
  }
  // All violations at once.
  AveragerConfig c = good;
  c.width = -1;
  c.nr = 1;
  try {
    c.validate();
    FAIL();
  } catch (const ParameterError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("width"), std::string::npos);
    EXPECT_NE(m.find("nr"), std::string::npos);
  }
  // A wedge left unset is fine until the first snapshot, which then fails clearly.
  c = good;
  c.wedge = std::nan("");
  ToroidalAveragerCore core(c);
  EXPECT_THROW(core.accumulate(ParticleSnapshot(), ContactSnapshot(), 0.0), ParameterError);
  core.set_wedge(0.0);
  EXPECT_DOUBLE_EQ(core.config().wedge, 2 * M_PI);
}

TEST(AveragingOutput, FinalizeHasTheDocumentedKeys) {
  auto cfg = grid_config(15e-3, 55e-3, 5, 0, 20e-3, 4, 2e-3);
  ToroidalAveragerCore core(cfg);
  const FieldSet f = core.finalize();
  for (const char* k : {"volume_fraction", "density", "momentum", "v_r", "v_phi", "v_z", "omega",
                        "strain_rate", "sigma", "sigma_contact", "sigma_kinetic", "p", "tau"}) {
    ASSERT_NE(f.find(k), nullptr) << k;
    ASSERT_NE(f.find(std::string(k) + "_err"), nullptr) << k;
    EXPECT_FALSE(f.find(k)->unit.empty()) << k;
  }
  EXPECT_EQ(f.find("sigma")->data.size(), 5u * 4u * 9u);
  EXPECT_EQ(f.find("momentum")->data.size(), 5u * 4u * 3u);
  EXPECT_EQ(f.find("p")->unit, "Pa");
  for (double v : f.find("p")->data) EXPECT_TRUE(std::isnan(v));  // no snapshot yet
  // VTS: a readable XML file with the unit-named arrays, written atomically.
  const std::string path = ::testing::TempDir() + "/fields_test.vts";
  write_fields_vts(path, f);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("StructuredGrid"), std::string::npos);
  EXPECT_NE(text.find("Name=\"p [Pa]\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"sigma [Pa]\""), std::string::npos);
  EXPECT_NE(text.find("format=\"appended\""), std::string::npos);
  std::remove(path.c_str());
}
