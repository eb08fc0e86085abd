#include "yade_ext/core/box_stress.hpp"

#include <algorithm>
#include <vector>

#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/parameter.hpp"
#include "yade_ext/core/scene.hpp"

namespace yade_ext {
namespace {
constexpr long kBlock = 2048;  ///< items per partial sum (fixed: the sum does not depend on threads)

void require_box(const Scene& s, const char* what) {
  if (!s.box.enabled) throw ParameterError(std::string(what) + ": the scene has no periodic box");
}
}  // namespace

BoxStress box_stress(const Scene& s) {
  require_box(s, "box_stress");
  const PeriodicBox& box = s.box;
  const Interactions& I = s.interactions;
  const long np = static_cast<long>(I.pairs());
  const long n = static_cast<long>(s.size());
  const long pair_blocks = (np + kBlock - 1) / kBlock, particle_blocks = (n + kBlock - 1) / kBlock;
  std::vector<Mat3> part_c(static_cast<std::size_t>(pair_blocks), Mat3::Zero());
  std::vector<Mat3> part_n(static_cast<std::size_t>(pair_blocks), Mat3::Zero());
  std::vector<Mat3> part_k(static_cast<std::size_t>(particle_blocks), Mat3::Zero());
  Vec3 shift[kBoxImageCodes], vjump[kBoxImageCodes];
  box.image_tables(shift, vjump);
  const bool ranged = s.max_interaction_range() > 0;  // pairs apart can carry a force
#pragma omp parallel for schedule(static) if (np > s.parallel_min)
  for (long b = 0; b < pair_blocks; ++b) {
    Mat3 c = Mat3::Zero(), nn = Mat3::Zero();
    for (long k = b * kBlock; k < std::min(np, (b + 1) * kBlock); ++k) {
      if (!EngineModel::in_contact(I.pair_history[k]) && !(ranged && I.pair_out[k].force != Vec3::Zero()))
        continue;  // open, and no force across the gap: nothing to add
      const Vec3& f = I.pair_out[k].force;
      const Vec3 l = s.pos[I.pair_i[k]] - (s.pos[I.pair_j[k]] + shift[I.pair_image[k] + kBoxImageOffset]);
      c += f * l.transpose();
      nn += (f.dot(l) / l.squaredNorm()) * (l * l.transpose());  // (f·n̂) n̂ ⊗ l
    }
    part_c[static_cast<std::size_t>(b)] = c;
    part_n[static_cast<std::size_t>(b)] = nn;
  }
#pragma omp parallel for schedule(static) if (n > s.parallel_min)
  for (long b = 0; b < particle_blocks; ++b) {
    Mat3 kin = Mat3::Zero();
    for (long p = b * kBlock; p < std::min(n, (b + 1) * kBlock); ++p) {
      if (s.kind[p] != BodyKind::Free) continue;
      const Vec3 v = s.vel[p] - box.streaming_velocity(s.pos[p]);
      kin += s.mass[p] * (v * v.transpose());
    }
    part_k[static_cast<std::size_t>(b)] = kin;
  }
  BoxStress out;
  for (const Mat3& m : part_c) out.contact += m;
  for (const Mat3& m : part_n) out.contact_normal += m;
  for (const Mat3& m : part_k) out.kinetic += m;
  const Real inv_v = 1 / box.volume();
  out.contact *= inv_v;
  out.contact_normal *= inv_v;
  out.kinetic *= inv_v;
  return out;
}

Real box_kinetic_energy(const Scene& s) {
  require_box(s, "box_kinetic_energy");
  Real e = 0;
  for (std::size_t p = 0; p < s.size(); ++p) {
    if (s.kind[p] != BodyKind::Free) continue;
    const Vec3 v = s.vel[p] - s.box.streaming_velocity(s.pos[p]);
    e += 0.5 * s.mass[p] * v.squaredNorm() +
         0.5 * (0.4 * s.mass[p] * s.radius[p] * s.radius[p]) * s.angvel[p].squaredNorm();
  }
  return e;
}

void add_streaming_velocity(Scene& s) {
  require_box(s, "add_streaming_velocity");
  for (std::size_t p = 0; p < s.size(); ++p) {
    if (s.kind[p] == BodyKind::Free) s.vel[p] += s.box.streaming_velocity(s.pos[p]);
  }
}

}  // namespace yade_ext
