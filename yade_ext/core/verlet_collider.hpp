// VerletCollider: linked cells + Verlet pair list with a skin, rebuilt when any particle moved more
// than half the skin since the last build. At a rebuild it also applies the periodic-wedge wrap
// (position, velocity and spin rotated by ∓Θ), sorts particles spatially every `sort_every`
// rebuilds, finds pairs across the seam through rotated ghost images, and carries the contact
// history over by particle ids (rotating springs of wrapped particles consistently).
#pragma once
#include <vector>

#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/history_records.hpp"
#include "yade_ext/core/interactions.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

class VerletCollider : public Engine {
 public:
  Real skin = 0;        ///< [m]; 0 = automatic (0.2 × mean radius of free particles)
  int sort_every = 10;  ///< spatial sort every that many rebuilds (0 = never)
  void action(Scene& scene) override;
  std::string name() const override { return "VerletCollider"; }
  Role role() const override { return Role::Collider; }
  void rebuild(Scene& scene);
  Real effective_skin(const Scene& scene) const;

 private:
  std::vector<HistoryRecord> records_;
  std::vector<int> wrap_increment_;
  long rebuilds_since_sort_ = 0;
};

/// All active contact histories of the scene as id-keyed records (history_records.hpp).
void collect_history(const class Scene& scene, std::vector<HistoryRecord>& out);
/// Puts particle order[k] at storage index k (every per-particle array) and refreshes index_of_id.
void reorder_particles(class Scene& scene, const std::vector<Index>& order);
/// Incidence lists of the pair and wall-pair lists (fixed order: pair index) for n particles.
void build_incidence(Interactions& interactions, std::size_t n);

}  // namespace yade_ext
