// Shared helpers of the contact-law tests (tests/cpp/test_law_*.cpp). Deliberately dumb: they only
// build inputs and drive the kernel; no physics of the law is reproduced here, so that the expected
// values in the tests stay independent of the kernel (STYLE.md, "Tests").
#pragma once
#include <cmath>
#include <vector>

#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/hysteretic_adhesive/kernel.hpp"
#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"

namespace yade_ext {
namespace test {

/// The paper's contact constants (docs/PHYSICS.md §0.2) with kc and γn overridable.
inline HystereticAdhesivePhys paper_phys(Real kc = 0, Real gamma_n = 2e-3) {
  HystereticAdhesivePhys p;
  p.loading_stiffness = 100;
  p.unloading_stiffness_max = 500;
  p.adhesion_stiffness = kc;
  p.plasticity_depth = 0.05;
  p.tangential_stiffness = 20;
  p.static_friction = 0.01;
  p.dynamic_friction = 0.01;
  p.normal_viscosity = gamma_n;
  p.tangential_viscosity = 5e-4;
  return p;
}

/// A purely normal contact along e_z: sphere i above sphere j, overlap δ, approach rate δ̇.
/// Built field by field (not from positions) so that any δ > 0, however small, is represented
/// exactly; docs/PHYSICS.md §2.1 conventions.
inline ContactGeometry normal_geometry(Real overlap, Real approach_rate = 0, Real ai = 1e-3, Real aj = 1e-3) {
  ContactGeometry g;
  g.normal = Vec3::UnitZ();
  g.overlap = overlap;
  g.contact_radius = 2 * ai * aj / (ai + aj);
  g.branch_i = ai - 0.5 * overlap;
  g.branch_j = aj - 0.5 * overlap;
  g.rolling_radius = g.branch_i * g.branch_j / (g.branch_i + g.branch_j);
  g.relative_velocity = Vec3(0, 0, -approach_rate);
  g.contact_point = Vec3(0, 0, aj - 0.5 * overlap);
  return g;
}

/// Overlaps along a piecewise-linear path through `vertices` with steps of at most `step` [m]
/// (each segment gets at least one step); the vertices themselves are hit exactly.
inline std::vector<Real> overlap_path(const std::vector<Real>& vertices, Real step) {
  std::vector<Real> out{vertices.front()};
  for (size_t k = 1; k < vertices.size(); ++k) {
    const Real a = vertices[k - 1], b = vertices[k];
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(b - a) / step)));
    for (int s = 1; s <= n; ++s) out.push_back(a + (b - a) * s / n);
  }
  return out;
}

/// Drives one contact quasi-statically (δ̇ = 0) through the overlaps; the history is erased when
/// δ ≤ 0 (docs/PHYSICS.md §2.2 "contact breaks"), where the force is 0. Returns f_n per point.
inline std::vector<Real> drive_normal(const HystereticAdhesivePhys& p, const std::vector<Real>& d,
                                      std::vector<Real>* max_overlap = nullptr, Real ai = 1e-3,
                                      Real aj = 1e-3) {
  std::vector<Real> f(d.size(), 0.0);
  HystereticAdhesiveHistory h;
  for (size_t k = 0; k < d.size(); ++k) {
    if (d[k] <= 0) {
      h = HystereticAdhesiveHistory{};
    } else {
      f[k] = hysteretic_adhesive_force(p, h, normal_geometry(d[k], 0, ai, aj), 1e-6).normal_force;
    }
    if (max_overlap) max_overlap->push_back(h.max_overlap);
  }
  return f;
}

/// ∫ f dδ along the path (trapezoidal rule): the work done on the contact [J].
inline Real work_along(const std::vector<Real>& d, const std::vector<Real>& f) {
  Real w = 0;
  for (size_t k = 1; k < d.size(); ++k) w += 0.5 * (f[k] + f[k - 1]) * (d[k] - d[k - 1]);
  return w;
}

}  // namespace test
}  // namespace yade_ext
