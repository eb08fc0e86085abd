// Pass 1 of the engine's pair loop, independent of the contact model: which pairs of the Verlet
// list touch this step (the test of ig2_sphere_sphere, docs/PHYSICS.md §2.1: δ > 0) and which have
// just opened (their history is erased, docs/PHYSICS.md §2.2). One pair at a time on any CPU, four
// at a time with AVX2 gathers (touching_pairs.cpp) with the same result.
#pragma once
#include <cstddef>
#include <cstdint>

#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// The pair list as pass 1 reads it.
struct PairListView {
  const Vec3* pos;
  const Real* radius;
  const std::int32_t* pair_i;
  const std::int32_t* pair_j;
  const std::int8_t* pair_image;
  const Mat3* image_rotation;  ///< [image + 3]: the rotation of the partner's periodic image
  /// Periodic box (periodic_box.hpp): [image + kBoxImageOffset], the translation of the partner's
  /// image; nullptr for the wedge, whose images are rotations.
  const Vec3* image_shift = nullptr;
};

struct TouchingCounts {
  std::size_t touching, opened;
};

/// The position of pair c's partner j as i sees it: through its periodic image for a seam pair.
inline Vec3 partner_position(const PairListView& v, long c) {
  const std::int32_t j = v.pair_j[c];
  const int img = v.pair_image[c];
  return img == 0        ? v.pos[j]
         : v.image_shift ? Vec3(v.pos[j] + v.image_shift[img + kBoxImageOffset])
                         : Vec3(v.image_rotation[img + 3] * v.pos[j]);
}

/// Pair c touches: the test of ig2_sphere_sphere, !(d² ≥ (a_i + a_j)² or d² ≤ 0), with the
/// partner through its periodic image for a seam pair.
inline bool pair_touching(const PairListView& v, long c) {
  const std::int32_t i = v.pair_i[c], j = v.pair_j[c];
  const Real d2 = (v.pos[i] - partner_position(v, c)).squaredNorm();
  const Real sum = v.radius[i] + v.radius[j];
  return !(d2 >= sum * sum || d2 <= 0);
}

/// Records pass 1's result for pair c: appends it to `touching` if it touches (written without a
/// branch on the test: the list has room for every pair), to `opened` if it touched at its last
/// evaluation but not now; sets active[c].
struct TouchingRecorder {
  std::uint8_t* active;
  std::int32_t* touching;
  std::int32_t* opened;
  TouchingCounts n{0, 0};
  void add(long c, std::uint8_t touch) {
    touching[n.touching] = static_cast<std::int32_t>(c);
    n.touching += touch;
    if (active[c] > touch) opened[n.opened++] = static_cast<std::int32_t>(c);
    active[c] = touch;
  }
};

/// The interaction ranges of the material pairs (Scene::interaction_range_table): for a scene
/// whose model reaches beyond contact.
struct PairRanges {
  const int* material;  ///< [particle]
  const Real* range;    ///< [a * n_materials + b], the gap s ≥ 0 up to which the pair interacts [m]
  int n_materials;
};

/// Pair c interacts: the test of pair_touching with a_i + a_j + s (s the pair's range): a touching
/// pair, or one apart by a gap < s. For s = 0 the test of pair_touching, bit for bit.
inline bool pair_in_range(const PairListView& v, const PairRanges& r, long c) {
  const std::int32_t i = v.pair_i[c], j = v.pair_j[c];
  const Real d2 = (v.pos[i] - partner_position(v, c)).squaredNorm();
  const Real reach = v.radius[i] + v.radius[j] + r.range[r.material[i] * r.n_materials + r.material[j]];
  return !(d2 >= reach * reach || d2 <= 0);
}

/// Pass 1 for a model with interaction ranges: the pairs of [begin, end) that interact
/// (pair_in_range) in `touching`, one at a time.
inline TouchingCounts find_pairs_in_range(const PairListView& v, const PairRanges& ranges, long begin,
                                          long end, std::uint8_t* active, std::int32_t* touching,
                                          std::int32_t* opened) {
  TouchingRecorder r{active, touching, opened};
  for (long c = begin; c < end; ++c) r.add(c, pair_in_range(v, ranges, c));
  return r.n;
}

/// Pass 1 for the pairs [begin, end), one at a time (any CPU).
inline TouchingCounts find_touching_pairs_scalar(const PairListView& v, long begin, long end,
                                                 std::uint8_t* active, std::int32_t* touching,
                                                 std::int32_t* opened) {
  TouchingRecorder r{active, touching, opened};
  for (long c = begin; c < end; ++c) r.add(c, pair_touching(v, c));
  return r.n;
}

/// True where the four-pair pass was compiled in (x86-64 GCC, not a -march=native build) and this
/// CPU has AVX2.
bool touching_batch_available();

/// The same, four pairs at a time with AVX2 gathers and the same bits; seam pairs and the last
/// pairs of the range go through pair_touching. Only where touching_batch_available().
TouchingCounts find_touching_pairs(const PairListView& v, long begin, long end, std::uint8_t* active,
                                   std::int32_t* touching, std::int32_t* opened);

}  // namespace yade_ext
