// The contact store: a Verlet pair list (structure of arrays) with the per-contact history of the
// law and the per-pair force slots used for deterministic parallel summation, plus the list of
// particle–wall pairs. History survives rebuilds and particle reordering (carried by ids).
#pragma once
#include <cstdint>
#include <vector>

#include "yade_ext/contact/hysteretic_adhesive/physics.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

struct Interactions {
  // ---- particle pairs: i has the smaller id; j is seen through its periodic image s ----------
  std::vector<Index> pair_i, pair_j;
  std::vector<std::int8_t> pair_image;  ///< s: partner position is R(sΘ) x_j
  std::vector<HystereticAdhesiveHistory> pair_history;
  std::vector<Vec3> pair_force;     ///< force on i (in i's frame) at the last evaluation [N]
  std::vector<Vec3> pair_torque_i;  ///< [N m]
  std::vector<Vec3> pair_torque_j;  ///< in i's frame [N m]
  std::vector<Real> pair_energy;    ///< elastic energy [J]
  /// 0: the pair was open at its last evaluation, so its history and slots above are zero and the
  /// per-particle sums skip it; 1: touching (or not evaluated yet since the build).
  std::vector<std::uint8_t> pair_active;

  // ---- incidence: for each particle, its pairs (index, side) in a fixed order -----------------
  std::vector<std::int32_t> incidence_offset;  ///< size N+1
  std::vector<std::int32_t> incidence;         ///< pair index * 2 + (0: as i, 1: as j)

  // ---- particle–wall pairs --------------------------------------------------------------------
  std::vector<Index> wall_particle;
  std::vector<std::int32_t> wall_index;
  std::vector<HystereticAdhesiveHistory> wall_history;
  std::vector<Vec3> wall_force, wall_torque;
  std::vector<Real> wall_energy;
  std::vector<std::uint8_t> wall_active;  ///< as pair_active
  std::vector<std::int32_t> wall_incidence_offset, wall_incidence;

  std::size_t pairs() const { return pair_i.size(); }
  long rebuilds = 0;
};

/// A contact's history in portable form, keyed by ids (checkpoints, history carry-over).
struct HistoryRecord {
  Id id_i, id_j;  ///< id_j < 0: wall −1 − id_j
  std::int32_t image;
  HystereticAdhesiveHistory history;
};

}  // namespace yade_ext
