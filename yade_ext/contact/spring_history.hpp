// SpringHistory: the per-contact history shared by the contact models of this engine (plain data,
// 64 bytes, no heap object per contact): the largest overlap and the springs of the tangential,
// rolling and torsion parts (friction.hpp). SpringHistoryParts: the history functions of the model
// interface (contact/model.hpp) for it. LaneHistory: its part a four-contact path updates.
#pragma once
#include <array>

#include "yade_ext/contact/lanes.hpp"
#include "yade_ext/contact/model.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// Created zero when a contact forms, erased when it opens (δ ≤ 0, docs/PHYSICS.md §2.2).
/// Frame: vectors are Cartesian in the frame of body i (for a seam contact: i's real copy);
/// under a rigid rotation R of the pair they transform as v → R v. Under the swap i ↔ j the
/// springs change sign (they measure the displacement of i relative to j) and max_overlap is kept.
struct SpringHistory {
  Real max_overlap = 0;                   ///< δmax [m]; > 0 while the contact touches
  Vec3 tangential_spring = Vec3::Zero();  ///< ξ [m]
  Vec3 rolling_spring = Vec3::Zero();     ///< ξr [m]
  Real torsion_spring = 0;                ///< ξo [m] (along n)
};

/// The part of SpringHistory a law updates on lanes R (the four-contact path; the scalar path updates
/// SpringHistory itself): δmax and ξ, the rolling and torsion springs being scalar only.
template <class R>
struct LaneHistory {
  R max_overlap;
  LaneVec3<R> tangential_spring;
};

struct SpringHistoryParts {
  static bool in_contact(const SpringHistory& h) { return h.max_overlap > 0; }
  static Real max_overlap(const SpringHistory& h) { return h.max_overlap; }
  static void rotate_history(SpringHistory& h, const Mat3& R) {
    h.tangential_spring = R * h.tangential_spring;
    h.rolling_spring = R * h.rolling_spring;  // ξo lies along n: a scalar
  }
  static constexpr int kHistorySlots = 8;
  /// The checkpoint's arrays history_<name>, in this order.
  static const std::array<HistoryField, 4>& history_fields() {
    static const std::array<HistoryField, 4> f = {
        {{"max_overlap", 1}, {"tangential_spring", 3}, {"rolling_spring", 3}, {"torsion_spring", 1}}};
    return f;
  }
  static void save_history(const SpringHistory& h, Real* s) {
    s[0] = h.max_overlap;
    for (int k = 0; k < 3; ++k) s[1 + k] = h.tangential_spring[k];
    for (int k = 0; k < 3; ++k) s[4 + k] = h.rolling_spring[k];
    s[7] = h.torsion_spring;
  }
  static void load_history(SpringHistory& h, const Real* s) {
    h.max_overlap = s[0];
    h.tangential_spring = Vec3(s[1], s[2], s[3]);
    h.rolling_spring = Vec3(s[4], s[5], s[6]);
    h.torsion_spring = s[7];
  }
};

}  // namespace yade_ext
