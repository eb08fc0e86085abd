// PeriodicBoxCollider: the Verlet pair list of a fully periodic box with Lees–Edwards images
// (periodic_box.hpp). Linked cells over the box and a ghost layer of width 2 a_max + skin; the pair
// list is rebuilt when a pair's separation may have changed by the skin since the last build:
//     2 max_p |x_p − x_p(build)| + |ΔT|max ≥ skin,
// where |ΔT|max bounds the change of any image translation T(n) since the build (the shear offset Δ
// and the box lengths). At a build it
//   1. wraps the shear offset into [0, L_x) and every particle into the box (across the top face:
//      x − Δ, y − L_y, v_x − γ̇ L_y; and the reverse), renaming the image of every stored contact
//      so that the same physical image keeps its history: n → n − w_i + w_j for particle wraps w,
//      n_x → n_x + k n_y for an offset wrap Δ → Δ − k L_x;
//   2. sorts particles spatially every `sort_every` builds (key: cell, id — a total order, so that
//      the storage order depends only on the state);
//   3. finds every pair (i, image n of j) closer than a_i + a_j + skin, in a fixed order.
// Deterministic on any number of threads. Box lengths must exceed twice the cut-off 2 a_max + skin
// (then a pair has at most one image within reach).
#pragma once
#include <vector>

#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/interactions.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

class PeriodicBoxCollider : public Engine {
 public:
  Real skin = 0;        ///< [m]; 0 = automatic (0.2 × mean radius of free particles)
  int sort_every = 10;  ///< spatial sort every that many builds (0 = never)
  void action(Scene& scene) override;
  std::string name() const override { return "PeriodicBoxCollider"; }
  Role role() const override { return Role::Collider; }
  void rebuild(Scene& scene);
  Real effective_skin(const Scene& scene) const;

 private:
  std::vector<HistoryRecord> records_;
  long rebuilds_since_sort_ = 0;
  Vec3 size_at_build_ = Vec3::Zero();  ///< box lengths at the last build [m]
  Real offset_at_build_ = 0;           ///< shear offset Δ at the last build (after its wrap) [m]
};

}  // namespace yade_ext
