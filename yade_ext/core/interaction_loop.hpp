// InteractionLoop: Ig2 (contact geometry) → Ip2 (contact physics, per material pair) → Law2
// (forces, history) for every pair of the Verlet list and every particle–wall pair; then each
// particle sums its pairs in a fixed order (deterministic on any number of threads). A template over
// the contact model M (contact/model.hpp); the engine's loop is that of EngineModel
// (contact/models.hpp), instantiated in interaction_loop.cpp.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "yade_ext/contact/models.hpp"
#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

template <class M>
class BasicInteractionLoop : public Engine {
 public:
  void action(Scene& scene) override;  // interaction_loop_impl.hpp
  std::string name() const override {
    return "InteractionLoop([Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom], [" + M::ip2_name() + "], [" +
           M::law2_name() + "])";
  }
  Role role() const override { return Role::InteractionLoop; }

 private:
  std::vector<Real> pair_constant_;       ///< M::pair_constant per material pair, refreshed every step
  std::vector<std::uint8_t> batch_pair_;  ///< per material pair: through the four-contact path
  std::vector<const typename M::BatchPhys*> batch_phys_;  ///< per material pair: its lanes' constants
  /// Pass 1's lists of one thread, sized for one block of pairs.
  struct PairLists {
    std::vector<std::int32_t> touching;  ///< its touching pairs this step
    std::vector<std::int32_t> opened;    ///< its pairs that opened this step
  };
  std::vector<PairLists> lists_;                                   ///< per thread
  Vec3 box_shift_[kBoxImageCodes], box_velocity_[kBoxImageCodes];  ///< periodic box images T, U
};

using InteractionLoop = BasicInteractionLoop<EngineModel>;
extern template class BasicInteractionLoop<EngineModel>;

}  // namespace yade_ext
