// Linked cells and the Verlet pair list built from a set of entries (the particles and their ghost
// images): the part of a neighbour-list rebuild that the periodic-wedge collider and the periodic
// box collider share.
#pragma once
#include <cstdint>
#include <vector>

#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/verlet_collider.hpp"

namespace yade_ext {

/// Fills the pair arrays of scene.interactions with every pair (particle i, entry e of particle j)
/// closer than a_i + a_j + skin, with id_i < id_j and not both non-free; each pair takes its
/// history from `records` (sorted, sort_history) by (id_i, id_j, image). Deterministic for any
/// thread count: a counting pass, then a filling pass, over i in storage order. `cell_of(x, c)`
/// puts position x into cell c of the `dims` grid; `linear(cx, cy, cz)` numbers the cells.
template <class CellOf, class Linear>
void build_pairs_from_entries(Scene& s, const int dims[3], const CellOf& cell_of, const Linear& linear,
                              const std::vector<Vec3>& entry_pos, const std::vector<Index>& entry_particle,
                              const std::vector<std::int8_t>& entry_image, Real sk,
                              const std::vector<HistoryRecord>& records) {
  Interactions& I = s.interactions;
  const std::size_t n = s.size();
  const std::size_t ne = entry_pos.size();
  // Linked cells (counting sort, deterministic order: entry index).
  const long ncell = static_cast<long>(dims[0]) * dims[1] * dims[2];
  std::vector<std::int32_t> cell_start(static_cast<std::size_t>(ncell) + 1, 0);
  std::vector<long> entry_cell(ne);
  for (std::size_t e = 0; e < ne; ++e) {
    int c[3];
    cell_of(entry_pos[e], c);
    entry_cell[e] = linear(c[0], c[1], c[2]);
    ++cell_start[static_cast<std::size_t>(entry_cell[e]) + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  std::vector<std::int32_t> cell_entries(ne), fill(cell_start.begin(), cell_start.end() - 1);
  for (std::size_t e = 0; e < ne; ++e) cell_entries[fill[entry_cell[e]]++] = static_cast<std::int32_t>(e);

  // Pairs, two passes (count, fill) so that the parallel build is deterministic.
  const long nl = static_cast<long>(n);
  std::vector<std::int32_t> count(n + 1, 0);
  auto visit = [&](long i, auto&& emit) {
    int c[3];
    cell_of(s.pos[i], c);
    const bool i_free = s.kind[i] == BodyKind::Free;
    const Id idi = s.id[i];
    const Real ai = s.radius[i];
    for (int dz = -1; dz <= 1; ++dz) {
      const int cz = c[2] + dz;
      if (cz < 0 || cz >= dims[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int cy = c[1] + dy;
        if (cy < 0 || cy >= dims[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = c[0] + dx;
          if (cx < 0 || cx >= dims[0]) continue;
          const long cl = linear(cx, cy, cz);
          for (std::int32_t k = cell_start[cl]; k < cell_start[cl + 1]; ++k) {
            const std::int32_t e = cell_entries[k];
            const Index j = entry_particle[e];
            if (j == i || s.id[j] <= idi) continue;
            if (!i_free && s.kind[j] != BodyKind::Free) continue;
            const Real cut = ai + s.radius[j] + sk;
            if ((entry_pos[e] - s.pos[i]).squaredNorm() < cut * cut) emit(j, entry_image[e]);
          }
        }
      }
    }
  };
#pragma omp parallel for schedule(dynamic, 256) if (nl > s.parallel_min)
  for (long i = 0; i < nl; ++i) {
    std::int32_t k = 0;
    visit(i, [&](Index, std::int8_t) { ++k; });
    count[i + 1] = k;
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  const std::size_t np = static_cast<std::size_t>(count[n]);
  I.pair_i.resize(np);
  I.pair_j.resize(np);
  I.pair_image.resize(np);
  I.pair_history.assign(np, EngineModel::History{});
  I.pair_out.assign(np, PairOutput{});
  I.pair_spring.assign(np, NormalSpringState{});
  I.pair_active.assign(np, 1);
#pragma omp parallel for schedule(dynamic, 256) if (nl > s.parallel_min)
  for (long i = 0; i < nl; ++i) {
    std::int32_t k = count[i];
    visit(i, [&](Index j, std::int8_t img) {
      I.pair_i[k] = static_cast<Index>(i);
      I.pair_j[k] = j;
      I.pair_image[k] = img;
      if (const auto* h = find_record(records, s.id[i], s.id[j], img)) I.pair_history[k] = *h;
      ++k;
    });
  }
}

}  // namespace yade_ext
