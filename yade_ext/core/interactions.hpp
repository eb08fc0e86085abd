// The contact store: a Verlet pair list (structure of arrays) with the per-contact history of the
// contact model and the per-pair force slots used for deterministic parallel summation, plus the
// list of particle–wall pairs. History survives rebuilds and particle reordering (carried by ids).
// Generic over the model's History (contact/model.hpp); Interactions is the store of EngineModel
// (contact/models.hpp).
#pragma once
#include <cstdint>
#include <vector>

#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// What one pair evaluation leaves for the per-particle sums: one record per pair, so that the sum
/// over a particle's pairs touches one or two cache lines per pair instead of one per array.
struct PairOutput {
  Vec3 force = Vec3::Zero();     ///< force on i (in i's frame) [N]
  Vec3 torque_i = Vec3::Zero();  ///< [N m]
  Vec3 torque_j = Vec3::Zero();  ///< in i's frame [N m]
};

/// The normal spring at the last evaluation: its force f_s and stiffness k_s (the model's
/// elastic_energy). Zero for an open contact, whose energy is zero.
struct NormalSpringState {
  Real spring_force = 0;  ///< [N]
  Real stiffness = 0;     ///< [N/m]
};

template <class History>
struct BasicInteractions {
  // ---- particle pairs: i has the smaller id; j is seen through its periodic image s ----------
  std::vector<Index> pair_i, pair_j;
  std::vector<std::int8_t> pair_image;  ///< s: partner position is R(sΘ) x_j
  std::vector<History> pair_history;
  std::vector<PairOutput> pair_out;            ///< force and torques at the last evaluation
  std::vector<NormalSpringState> pair_spring;  ///< for the elastic energy on demand
  /// 0: the pair was open at its last evaluation, so its history and slots above are zero and the
  /// per-particle sums skip it; 1: touching (or not evaluated yet since the build).
  std::vector<std::uint8_t> pair_active;

  // ---- incidence: for each particle, its pairs (index, side) in a fixed order -----------------
  std::vector<std::int32_t> incidence_offset;  ///< size N+1
  std::vector<std::int32_t> incidence;         ///< pair index * 2 + (0: as i, 1: as j)

  // ---- particle–wall pairs --------------------------------------------------------------------
  std::vector<Index> wall_particle;
  std::vector<std::int32_t> wall_index;
  std::vector<History> wall_history;
  std::vector<Vec3> wall_force, wall_torque;
  std::vector<NormalSpringState> wall_spring;
  std::vector<std::uint8_t> wall_active;  ///< as pair_active
  std::vector<std::int32_t> wall_incidence_offset, wall_incidence;

  std::size_t pairs() const { return pair_i.size(); }
  long rebuilds = 0;
};

/// A contact's history in portable form, keyed by ids (checkpoints, history carry-over).
template <class History>
struct BasicHistoryRecord {
  Id id_i, id_j;  ///< id_j < 0: wall −1 − id_j
  std::int32_t image;
  History history;
};

using Interactions = BasicInteractions<EngineModel::History>;
using HistoryRecord = BasicHistoryRecord<EngineModel::History>;

}  // namespace yade_ext
