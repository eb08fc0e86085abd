#include "yade_ext/core/snapshot.hpp"

namespace yade_ext {
void ContactSnapshot::clear() {
  id_i.clear();
  id_j.clear();
  position_i.clear();
  position_j.clear();
  point.clear();
  normal.clear();
  force.clear();
  normal_force.clear();
  overlap.clear();
  max_overlap.clear();
  partner.clear();
}
void ContactSnapshot::reserve(std::size_t n) {
  id_i.reserve(n);
  id_j.reserve(n);
  position_i.reserve(n);
  position_j.reserve(n);
  point.reserve(n);
  normal.reserve(n);
  force.reserve(n);
  normal_force.reserve(n);
  overlap.reserve(n);
  max_overlap.reserve(n);
  partner.reserve(n);
}
}  // namespace yade_ext
