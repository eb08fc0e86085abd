// InteractionLoop: Ig2 (contact geometry) → Ip2 (contact physics, per material pair) → Law2
// (forces, history) for every pair of the Verlet list and every particle–wall pair; then each
// particle sums its pairs in a fixed order (deterministic on any number of threads).
#pragma once
#include <cstdint>
#include <vector>

#include "yade_ext/core/engine.hpp"
#include "yade_ext/core/periodic_box.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

class InteractionLoop : public Engine {
public:
  void action(Scene& scene) override;
  std::string name() const override {
    return "InteractionLoop([Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom], "
           "[Ip2_HystereticAdhesiveMat_HystereticAdhesiveMat_HystereticAdhesivePhys], "
           "[Law2_ScGeom_HystereticAdhesivePhys_Basic])";
  }
  Role role() const override { return Role::InteractionLoop; }

private:
  std::vector<Real> flow_per_radius_;  ///< δ*/a12 per material pair, refreshed at every step
  std::vector<std::uint8_t> batch_pair_;  ///< per material pair: through the four-contact kernel
  /// Pass 1's lists of one thread, sized for one block of pairs.
  struct PairLists {
    std::vector<std::int32_t> touching;  ///< its touching pairs this step
    std::vector<std::int32_t> opened;    ///< its pairs that opened this step
  };
  std::vector<PairLists> lists_;  ///< per thread
  Vec3 box_shift_[kBoxImageCodes], box_velocity_[kBoxImageCodes];  ///< periodic box images T, U
};

}  // namespace yade_ext
