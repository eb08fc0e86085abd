#include "yade_ext/core/periodic_box.hpp"

#include <cmath>

#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"

namespace yade_ext {

void enable_periodic_box(Scene& s, const Vec3& size) {
  Violations errors("periodic box");
  for (int k = 0; k < 3; ++k) {
    if (!(size[k] > 0) || !std::isfinite(size[k])) {
      errors.add(std::string("size[") + std::to_string(k) + "]", size[k], "must be > 0 [m]");
    }
  }
  if (s.wedge_angle() != 0) errors.add("wedge", s.wedge_angle(), "must be 0 (no periodic wedge in a box)");
  if (!s.walls.empty()) errors.add_message("the scene has walls: a periodic box has none");
  errors.throw_if_any();
  s.box.enabled = true;
  s.box.size = size;
  s.force_rebuild = true;
}

}  // namespace yade_ext
