#include "yade_ext/core/periodic_box_collider.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "yade_ext/core/cell_pairs.hpp"
#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

namespace yade_ext {
namespace {

/// x − w L with the integer w such that the result lies in [0, L) (w = ⌊x/L⌋, corrected where
/// rounding of x − w L lands on L or below 0).
inline Real wrap_coordinate(Real x, Real L, int& w) {
  w = static_cast<int>(std::floor(x / L));
  Real y = x - w * L;
  while (y >= L) {
    y -= L;
    ++w;
  }
  while (y < 0) {
    y += L;
    --w;
  }
  return y;
}

}  // namespace

Real PeriodicBoxCollider::effective_skin(const Scene& s) const {
  if (skin > 0) return skin;
  Real sum = 0;
  long n = 0;
  for (std::size_t p = 0; p < s.size(); ++p) {
    if (s.kind[p] == BodyKind::Free) {
      sum += s.radius[p];
      ++n;
    }
  }
  return n ? 0.2 * sum / n : 1e-4;
}

void PeriodicBoxCollider::action(Scene& s) {
  if (!(skin >= 0) || !std::isfinite(skin)) {
    throw ParameterError("PeriodicBoxCollider.skin = " + num(skin) +
                         " is invalid: must be >= 0 (0 = automatic)");
  }
  if (!s.box.enabled) {
    throw ParameterError(
        "PeriodicBoxCollider needs the periodic box: call enable_periodic_box (Python: "
        "Scene.set_periodic_box) first");
  }
  if (s.wedge_angle() != 0) {
    throw ParameterError("PeriodicBoxCollider: the periodic box has no wedge (Scene.wedge = " +
                         num(s.wedge_angle()) + " must be 0)");
  }
  if (!s.walls.empty()) {
    throw ParameterError("PeriodicBoxCollider: the periodic box has no walls (found " +
                         std::to_string(s.walls.size()) + ")");
  }
  if (s.force_rebuild || s.interactions.incidence_offset.size() != s.size() + 1) {
    rebuild(s);
    return;
  }
  const long n = static_cast<long>(s.size());
  Real moved2 = 0;
#pragma omp parallel for schedule(static) reduction(max : moved2) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) moved2 = std::max(moved2, (s.pos[p] - s.ref_pos[p]).squaredNorm());
  // |ΔT| ≤ |ΔΔ| + 2|ΔL_x| in x (|n_x| ≤ 2), |ΔL_y| in y, |ΔL_z| in z.
  const Vec3 dL = (s.box.size - size_at_build_).cwiseAbs();
  const Real dTx = std::abs(s.box.shear_offset - offset_at_build_) + 2 * dL.x();
  const Real dT = std::sqrt(dTx * dTx + dL.y() * dL.y() + dL.z() * dL.z());
  if (2 * std::sqrt(moved2) + dT >= effective_skin(s)) rebuild(s);
}

void PeriodicBoxCollider::rebuild(Scene& s) {
  Interactions& I = s.interactions;
  PeriodicBox& box = s.box;
  const std::size_t n = s.size();
  const Real sk = effective_skin(s) + s.max_interaction_range();  // as VerletCollider::rebuild
  const Vec3 L = box.size;

  Real amax = 0;
  for (Real a : s.radius) amax = std::max(amax, a);
  const Real reach = 2 * amax + sk;  // largest pair cut-off a_i + a_j + skin
  if (!(L.minCoeff() > 2 * reach)) {
    throw ParameterError("periodic box " + num(L.x()) + " x " + num(L.y()) + " x " + num(L.z()) +
                         " m is invalid: every length must be > 2 (2 a_max + skin + interaction range) = " +
                         num(2 * reach) + " m (a pair must not reach two images of a particle)");
  }

  // 1. Old active histories, keyed by ids and image codes.
  collect_history(s, records_);

  // 2a. Offset wrap Δ → Δ − k L_x: the same image has n_x + k n_y.
  int k_offset = 0;
  box.shear_offset = wrap_coordinate(box.shear_offset, L.x(), k_offset);
  // 2b. Particle wraps w = (w_x, w_y, w_z): x → x − T(w), v_x → v_x − w_y γ̇ L_y.
  std::vector<int> wx(n), wy(n), wz(n);
  const Real jump = box.shear_rate * L.y();
  bool any_wrap = k_offset != 0;
  for (std::size_t p = 0; p < n; ++p) {
    Vec3& x = s.pos[p];
    x.y() = wrap_coordinate(x.y(), L.y(), wy[p]);
    if (wy[p] != 0) {
      x.x() -= wy[p] * box.shear_offset;
      s.vel[p].x() -= wy[p] * jump;
    }
    x.x() = wrap_coordinate(x.x(), L.x(), wx[p]);
    x.z() = wrap_coordinate(x.z(), L.z(), wz[p]);
    any_wrap |= (wx[p] | wy[p] | wz[p]) != 0;
  }
  if (any_wrap) {
    std::vector<Index> by_id(n);
    for (std::size_t p = 0; p < n; ++p) by_id[static_cast<std::size_t>(s.id[p])] = static_cast<Index>(p);
    for (auto& r : records_) {
      if (r.id_j < 0) continue;  // no walls in the box
      int nx, ny, nz;
      box_image_indices(r.image, nx, ny, nz);
      nx += k_offset * ny;
      const std::size_t pi = static_cast<std::size_t>(by_id[static_cast<std::size_t>(r.id_i)]);
      const std::size_t pj = static_cast<std::size_t>(by_id[static_cast<std::size_t>(r.id_j)]);
      nx += wx[pj] - wx[pi];
      ny += wy[pj] - wy[pi];
      nz += wz[pj] - wz[pi];
      // Out of range: the pair is now farther apart than the reach (no build can find it).
      r.image = box_image_in_range(nx, ny, nz) ? box_image_code(nx, ny, nz)
                                               : std::numeric_limits<std::int32_t>::max();
    }
  }
  sort_history(records_);

  // 3. Cells over the box and its ghost layer [−reach, L + reach); the cell edge is >= reach.
  const Vec3 lo = Vec3::Constant(-reach);
  const Vec3 extent = L + Vec3::Constant(2 * reach);
  Real cell = reach;
  int dims[3];
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = std::max(1, static_cast<int>(std::floor(extent[k] / cell)));
      total *= dims[k];
    }
    if (total <= static_cast<long>(8 * n + 1000)) break;  // bound memory for sparse boxes
    cell *= 1.26;
  }
  Real cell_len[3];
  for (int k = 0; k < 3; ++k) cell_len[k] = extent[k] / dims[k];  // >= cell >= reach
  auto cell_of = [&](const Vec3& x, int c[3]) {
    for (int k = 0; k < 3; ++k)
      c[k] = std::min(dims[k] - 1, std::max(0, static_cast<int>((x[k] - lo[k]) / cell_len[k])));
  };
  auto linear = [&](int cx, int cy, int cz) { return (static_cast<long>(cz) * dims[1] + cy) * dims[0] + cx; };

  // 4. Spatial sort (cache locality), key (cell, id): a forced build always sorts.
  if (s.force_rebuild) rebuilds_since_sort_ = 0;
  if (sort_every > 0 && (rebuilds_since_sort_ % sort_every == 0)) {
    std::vector<long> key(n);
    for (std::size_t p = 0; p < n; ++p) {
      int c[3];
      cell_of(s.pos[p], c);
      key[p] = linear(c[0], c[1], c[2]);
    }
    std::vector<Index> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](Index a, Index b) { return key[a] != key[b] ? key[a] < key[b] : s.id[a] < s.id[b]; });
    reorder_particles(s, order);
  }
  ++rebuilds_since_sort_;

  // 5. Entries: the particles, then their ghost images within `reach` outside the box, in storage
  // order and a fixed order of images. A ghost of p with image n sits at x_p + T(n), as the
  // interaction loop sees it. Images across y first (n_y), whose x (shifted by n_y Δ) is brought
  // back into [0, L_x) by n_x0; then n_x = n_x0 + {−1, 0, 1} and n_z near the x and z faces.
  std::vector<Index> entry_particle(n);
  std::vector<std::int8_t> entry_image(n, 0);
  std::vector<Vec3> entry_pos(s.pos.begin(), s.pos.end());
  std::iota(entry_particle.begin(), entry_particle.end(), 0);
  for (std::size_t p = 0; p < n; ++p) {
    const Vec3& x = s.pos[p];
    int ny_list[3] = {0, 0, 0}, nny = 1;
    if (x.y() < reach) ny_list[nny++] = 1;
    if (x.y() >= L.y() - reach) ny_list[nny++] = -1;
    int nz_list[3] = {0, 0, 0}, nnz = 1;
    if (x.z() < reach) nz_list[nnz++] = 1;
    if (x.z() >= L.z() - reach) nz_list[nnz++] = -1;
    for (int a = 0; a < nny; ++a) {
      const int ny = ny_list[a];
      int nx0 = 0;
      const Real xs = wrap_coordinate(x.x() + ny * box.shear_offset, L.x(), nx0);
      nx0 = -nx0;
      int nx_list[3] = {nx0, nx0, nx0}, nnx = 1;
      if (xs < reach) nx_list[nnx++] = nx0 + 1;
      if (xs >= L.x() - reach) nx_list[nnx++] = nx0 - 1;
      for (int b = 0; b < nnx; ++b) {
        for (int c = 0; c < nnz; ++c) {
          const int nx = nx_list[b], nz = nz_list[c];
          if (nx == 0 && ny == 0 && nz == 0) continue;  // the particle itself
          const int code = box_image_code(nx, ny, nz);
          entry_particle.push_back(static_cast<Index>(p));
          entry_image.push_back(static_cast<std::int8_t>(code));
          entry_pos.push_back(x + box.image_shift(code));
        }
      }
    }
  }

  // 6. Linked cells and the pair list from the entries (cell_pairs.hpp).
  build_pairs_from_entries(s, dims, cell_of, linear, entry_pos, entry_particle, entry_image, sk, records_);

  // 8. No walls; incidence lists for the per-particle sums.
  I.wall_particle.clear();
  I.wall_index.clear();
  I.wall_history.clear();
  I.wall_force.clear();
  I.wall_torque.clear();
  I.wall_spring.clear();
  I.wall_active.clear();
  build_incidence(I, n);

  s.ref_pos = s.pos;
  size_at_build_ = box.size;
  offset_at_build_ = box.shear_offset;
  s.force_rebuild = false;
  ++I.rebuilds;
}

}  // namespace yade_ext
