#include "yade_ext/core/verlet_collider.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "yade_ext/core/cell_pairs.hpp"
#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/scene.hpp"

namespace yade_ext {
namespace {

/// Distance from x to the half-plane {y = 0, x >= 0} (the seam φ = 0), infinite in z.
inline Real seam_distance(const Vec3& x) { return x.x() >= 0 ? std::abs(x.y()) : std::hypot(x.x(), x.y()); }

template <class T>
void permute(std::vector<T>& v, const std::vector<Index>& order) {
  std::vector<T> tmp(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) tmp[k] = v[static_cast<std::size_t>(order[k])];
  v.swap(tmp);
}

}  // namespace

void reorder_particles(Scene& s, const std::vector<Index>& order) {
  permute(s.pos, order);
  permute(s.vel, order);
  permute(s.angvel, order);
  permute(s.force, order);
  permute(s.torque, order);
  permute(s.radius, order);
  permute(s.mass, order);
  permute(s.inv_mass, order);
  permute(s.inv_inertia, order);
  permute(s.material, order);
  permute(s.kind, order);
  permute(s.kin_omega, order);
  permute(s.kin_origin, order);
  permute(s.wrap, order);
  permute(s.id, order);
  s.rebuild_index_of_id();
}

void build_incidence(Interactions& I, std::size_t n) {
  const std::size_t np = I.pairs(), nw = I.wall_particle.size();
  I.incidence_offset.assign(n + 1, 0);
  for (std::size_t c = 0; c < np; ++c) {
    ++I.incidence_offset[static_cast<std::size_t>(I.pair_i[c]) + 1];
    ++I.incidence_offset[static_cast<std::size_t>(I.pair_j[c]) + 1];
  }
  for (std::size_t p = 0; p < n; ++p) I.incidence_offset[p + 1] += I.incidence_offset[p];
  I.incidence.resize(2 * np);
  {
    std::vector<std::int32_t> pos(I.incidence_offset.begin(), I.incidence_offset.end() - 1);
    for (std::size_t c = 0; c < np; ++c) {
      I.incidence[pos[I.pair_i[c]]++] = static_cast<std::int32_t>(2 * c);
      I.incidence[pos[I.pair_j[c]]++] = static_cast<std::int32_t>(2 * c + 1);
    }
  }
  I.wall_incidence_offset.assign(n + 1, 0);
  for (std::size_t c = 0; c < nw; ++c)
    ++I.wall_incidence_offset[static_cast<std::size_t>(I.wall_particle[c]) + 1];
  for (std::size_t p = 0; p < n; ++p) I.wall_incidence_offset[p + 1] += I.wall_incidence_offset[p];
  I.wall_incidence.resize(nw);
  {
    std::vector<std::int32_t> pos(I.wall_incidence_offset.begin(), I.wall_incidence_offset.end() - 1);
    for (std::size_t c = 0; c < nw; ++c)
      I.wall_incidence[pos[I.wall_particle[c]]++] = static_cast<std::int32_t>(c);
  }
}

void collect_history(const Scene& s, std::vector<HistoryRecord>& out) {
  collect_history<EngineModel>(s.interactions, s.id, out);
}

Real VerletCollider::effective_skin(const Scene& s) const {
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

void VerletCollider::action(Scene& s) {
  if (!(skin >= 0) || !std::isfinite(skin)) {
    throw ParameterError("VerletCollider.skin = " + num(skin) + " is invalid: must be >= 0 (0 = automatic)");
  }
  if (s.box.enabled) {
    throw ParameterError(
        "VerletCollider does not handle the periodic box (Scene.box): use PeriodicBoxCollider");
  }
  if (s.force_rebuild || s.interactions.incidence_offset.size() != s.size() + 1) {
    rebuild(s);
    return;
  }
  const Real half = 0.5 * effective_skin(s);
  const Real limit2 = half * half;
  const long n = static_cast<long>(s.size());
  int moved = 0;
#pragma omp parallel for schedule(static) reduction(max : moved) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    if ((s.pos[p] - s.ref_pos[p]).squaredNorm() > limit2) moved = 1;
  }
  if (moved) rebuild(s);
}

void VerletCollider::rebuild(Scene& s) {
  Interactions& I = s.interactions;
  const std::size_t n = s.size();
  const Real theta = s.wedge_angle();
  const bool periodic = theta > 0 && theta < 2 * M_PI - 1e-12;
  // The lists reach the skin beyond the largest interaction range of a material pair (0 for a
  // contact-only model): the pairs a step can need until the next rebuild (half the skin moved).
  const Real sk = effective_skin(s) + s.max_interaction_range();

  // 1. Old active histories, keyed by ids.
  collect_history(s, records_);

  // 2. Periodic wedge wrap: a particle with φ outside [0, Θ) is rotated by ∓Θ.
  wrap_increment_.assign(n, 0);
  if (periodic) {
    const Mat3 minus = s.image_rotation(-1), plus = s.image_rotation(1);
    for (std::size_t p = 0; p < n; ++p) {
      Real phi = std::atan2(s.pos[p].y(), s.pos[p].x());
      if (phi < 0) phi += 2 * M_PI;
      if (phi < theta) continue;
      const int w = (phi - theta < 2 * M_PI - phi) ? +1 : -1;  // beyond Θ, or below 0
      const Mat3& R = w > 0 ? minus : plus;
      s.pos[p] = R * s.pos[p];
      s.vel[p] = R * s.vel[p];
      s.angvel[p] = R * s.angvel[p];
      s.wrap[p] += w;
      wrap_increment_[p] = w;
    }
    bool any = false;
    for (int w : wrap_increment_) any |= (w != 0);
    if (any) {
      // Springs are stored in the frame of body i: rotate with i's wrap; the image index of the
      // pair follows s' = s − w_i + w_j (docs/PHYSICS.md §3.2).
      std::vector<int> inc_by_id(n);
      for (std::size_t p = 0; p < n; ++p) inc_by_id[static_cast<std::size_t>(s.id[p])] = wrap_increment_[p];
      for (auto& r : records_) {
        const int wi = inc_by_id[static_cast<std::size_t>(r.id_i)];
        const int wj = r.id_j >= 0 ? inc_by_id[static_cast<std::size_t>(r.id_j)] : 0;
        if (wi != 0) {
          const Mat3& R = s.image_rotation(-wi);
          EngineModel::rotate_history(r.history, R);
        }
        if (r.id_j >= 0) r.image = r.image - wi + wj;
      }
    }
  }
  sort_history(records_);

  // 3. Cell geometry: the cell edge is at least the largest pair cut-off 2 a_max + skin.
  Real amax = 0;
  for (Real a : s.radius) amax = std::max(amax, a);
  const Real reach = 2 * amax + sk;

  // Entries: real particles, then ghost images across the seam, both in storage order. They are
  // generated again after the spatial sort, so that their order (and hence the pair order and
  // every force sum) depends only on the state, not on the storage order before the sort.
  std::vector<Index> entry_particle;
  std::vector<std::int8_t> entry_image;
  std::vector<Vec3> entry_pos;
  auto make_entries = [&]() {
    entry_particle.resize(n);
    entry_image.assign(n, 0);
    entry_pos.assign(s.pos.begin(), s.pos.end());
    std::iota(entry_particle.begin(), entry_particle.end(), 0);
    if (!periodic) return;
    const Mat3 plus = s.image_rotation(1), minus = s.image_rotation(-1);
    for (std::size_t p = 0; p < n; ++p) {
      if (seam_distance(s.pos[p]) < reach) {  // near φ = 0: its image at φ + Θ
        entry_particle.push_back(static_cast<Index>(p));
        entry_image.push_back(1);
        entry_pos.push_back(plus * s.pos[p]);
      }
      if (seam_distance(minus * s.pos[p]) < reach) {  // near φ = Θ: its image at φ − Θ
        entry_particle.push_back(static_cast<Index>(p));
        entry_image.push_back(-1);
        entry_pos.push_back(minus * s.pos[p]);
      }
    }
  };
  make_entries();
  const std::size_t ne = entry_pos.size();
  Vec3 lo = Vec3::Constant(std::numeric_limits<Real>::infinity()), hi = -lo;
  for (const Vec3& x : entry_pos) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  if (ne == 0) {
    lo.setZero();
    hi.setZero();
  }
  Real cell = std::max(reach, Real(1e-12));
  int dims[3];
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = std::max(1, static_cast<int>(std::floor((hi[k] - lo[k]) / cell)) + 1);
      total *= dims[k];
    }
    if (total <= static_cast<long>(8 * ne + 1000)) break;  // bound memory for sparse domains
    cell *= 1.26;
  }
  auto cell_of = [&](const Vec3& x, int c[3]) {
    for (int k = 0; k < 3; ++k)
      c[k] = std::min(dims[k] - 1, std::max(0, static_cast<int>((x[k] - lo[k]) / cell)));
  };
  auto linear = [&](int cx, int cy, int cz) { return (static_cast<long>(cz) * dims[1] + cy) * dims[0] + cx; };

  // 4. Spatial sort of the particles (cache locality), by cell index, stable.
  // A forced rebuild (start, checkpoint, restart) always sorts, and the key (cell, id) is a total
  // order, so an interrupted and an uninterrupted run end up with the same storage order.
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
    make_entries();  // same set of entries, now in the new storage order
  }
  ++rebuilds_since_sort_;

  // 5. Linked cells and the pair list from the entries (cell_pairs.hpp).
  build_pairs_from_entries(s, dims, cell_of, linear, entry_pos, entry_particle, entry_image, sk, records_);

  // 7. Particle–wall pairs (free particles only).
  I.wall_particle.clear();
  I.wall_index.clear();
  I.wall_history.clear();
  for (std::size_t p = 0; p < n; ++p) {
    if (s.kind[p] != BodyKind::Free) continue;
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
      Vec3 nrm;
      if (s.walls[w].distance(s.pos[p], nrm) < s.radius[p] + sk) {
        I.wall_particle.push_back(static_cast<Index>(p));
        I.wall_index.push_back(static_cast<std::int32_t>(w));
        const auto* h = find_record(records_, s.id[p], -1 - static_cast<Id>(w), 0);
        I.wall_history.push_back(h ? *h : EngineModel::History{});
      }
    }
  }
  const std::size_t nw = I.wall_particle.size();
  I.wall_force.assign(nw, Vec3::Zero());
  I.wall_torque.assign(nw, Vec3::Zero());
  I.wall_spring.assign(nw, NormalSpringState{});
  I.wall_active.assign(nw, 1);

  // 8. Incidence lists (fixed order: pair index) for the per-particle force sums.
  build_incidence(I, n);

  s.ref_pos = s.pos;
  s.force_rebuild = false;
  ++I.rebuilds;
}

}  // namespace yade_ext
