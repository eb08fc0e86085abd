// BasicInteractionLoop<M>::action: the pair loop written against the contact-model interface
// (contact/model.hpp). Pass 1 (touching_pairs.hpp) finds the touching pairs of a block (or, for a
// model that reaches beyond contact, the pairs within its interaction range), pass 2 evaluates M
// for them, four at a time through M's batch path where the material pair allows it; the blow-up
// guard (blowup_guard.hpp) checks every evaluated contact.
#pragma once
#include <algorithm>
#include <limits>
#include <string>
#include <type_traits>

#include "yade_ext/core/blowup_guard.hpp"
#include "yade_ext/core/interaction_loop.hpp"
#include "yade_ext/core/parallel.hpp"
#include "yade_ext/core/scene.hpp"
#include "yade_ext/core/touching_pairs.hpp"

namespace yade_ext {

namespace interaction_loop_detail {
constexpr long kPairBlock = 256;  ///< pairs per block of the two-pass pair loop
}  // namespace interaction_loop_detail

template <class M>
void BasicInteractionLoop<M>::action(Scene& s) {
  static_assert(is_contact_model<M>, "M must declare the interface of contact/model.hpp");
  static_assert(std::is_same<typename M::Phys, Scene::Phys>::value, "the scene's model is EngineModel");
  using History = typename M::History;
  using Lane = ContactBatchLaneOf<M>;
  constexpr long kPairBlock = interaction_loop_detail::kPairBlock;
  Interactions& I = s.interactions;
  const long np = static_cast<long>(I.pairs());
  const Real dt = s.dt;
  const Real frac = s.max_overlap_fraction;
  long bad = std::numeric_limits<long>::max();

  // Raw pointers: the pair slots are written in the loop, and with std::vector the compiler cannot
  // prove that they do not alias the particle arrays, so it would reload every data pointer.
  const Vec3* __restrict pos = s.pos.data();
  const Vec3* __restrict vel = s.vel.data();
  const Vec3* __restrict angvel = s.angvel.data();
  const Real* __restrict radius = s.radius.data();
  const int* __restrict material = s.material.data();
  const Index* __restrict pair_i = I.pair_i.data();
  const Index* __restrict pair_j = I.pair_j.data();
  const std::int8_t* __restrict pair_image = I.pair_image.data();
  History* __restrict history = I.pair_history.data();
  PairOutput* __restrict pair_out = I.pair_out.data();
  NormalSpringState* __restrict pair_spring = I.pair_spring.data();
  // The model's constant per material pair (e.g. a division per contact saved; the same bits as
  // the model's own).
  const int nmat = s.n_materials();
  pair_constant_.resize(static_cast<std::size_t>(nmat) * nmat);
  for (int a = 0; a < nmat; ++a)
    for (int b = 0; b < nmat; ++b) pair_constant_[a * nmat + b] = M::pair_constant(s.phys(a, b));
  const Real* __restrict pair_constant = pair_constant_.data();
  // Only pairs that were touching at their last evaluation have non-zero history and slots: an
  // open pair's slots are zeroed once, when it opens, so the sums below can add every pair without
  // a branch (a zeroed slot adds +0, which changes no bit of a sum but the sign of a zero).
  if (I.pair_active.size() != I.pairs()) I.pair_active.assign(I.pairs(), 1);
  if (I.wall_active.size() != I.wall_particle.size()) I.wall_active.assign(I.wall_particle.size(), 1);
  std::uint8_t* __restrict pair_active = I.pair_active.data();

  // Which material pairs go through the model's four-contact path (batch_lane.hpp; same bits), and
  // pass 1 four pairs at a time (touching_pairs.hpp; same result).
  const bool simd = s.batch_kernel && touching_batch_available();
  const bool batch = simd && M::batch_available();
  // A model that interacts across a gap (M::interaction_range > 0 for some material pair): pass 1
  // tests each pair against a_i + a_j + its range, and those pairs go through the scalar path.
  const bool ranged = s.max_interaction_range() > 0;
  const PairRanges ranges{material, s.interaction_range_table(), nmat};
  batch_pair_.resize(static_cast<std::size_t>(nmat) * nmat);
  batch_phys_.assign(static_cast<std::size_t>(nmat) * nmat, nullptr);
  for (int a = 0; a < nmat; ++a)
    for (int b = 0; b < nmat; ++b) {
      batch_pair_[a * nmat + b] =
          batch && M::batch_eligible(s.phys(a, b)) && !(s.interaction_range(a, b) > 0);
      if (batch_pair_[a * nmat + b]) batch_phys_[a * nmat + b] = M::batch_phys(s.phys(a, b));
    }
  const std::uint8_t* __restrict batch_pair = batch_pair_.data();
  // The scene's tables as local pointers: the lane stores below could otherwise alias the scene,
  // and the compiler would reload its members for every pair.
  const typename M::BatchPhys* const* __restrict batch_phys = batch_phys_.data();  // [a * nmat + b]
  const Mat3* __restrict image_rot = &s.image_rotation(-3);                        // [image + 3]
#ifdef _OPENMP
  const int nthreads = omp_get_max_threads();
#else
  const int nthreads = 1;
#endif
  if (static_cast<int>(lists_.size()) < nthreads) lists_.resize(static_cast<std::size_t>(nthreads));
  // Periodic box: images are translations T(n) moving at U(n) (Lees–Edwards, periodic_box.hpp).
  const bool box = s.box.enabled;
  if (box) s.box.image_tables(box_shift_, box_velocity_);
  const Vec3* __restrict box_shift = box_shift_;
  const Vec3* __restrict box_velocity = box_velocity_;
  const PairListView view{pos, radius, pair_i, pair_j, pair_image, image_rot, box ? box_shift : nullptr};

#pragma omp parallel reduction(min : bad) if (np > s.parallel_min)
  {
#ifdef _OPENMP
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
#else
    const int thread = 0, team = 1;
#endif
    // This thread's share of the pairs (contiguous, as schedule(static); no arithmetic depends on it).
    const long begin = np * thread / team, end = np * (thread + 1) / team;
    PairLists& own = lists_[static_cast<std::size_t>(thread)];
    // Room for every pair of a block: the lists are written without a branch on the
    // (unpredictable) touching test.
    if (own.touching.size() < static_cast<std::size_t>(kPairBlock)) {
      own.touching.resize(static_cast<std::size_t>(kPairBlock));
      own.opened.resize(static_cast<std::size_t>(kPairBlock));
    }
    std::int32_t* __restrict list = own.touching.data();
    const std::int32_t* __restrict opened = own.opened.data();

    // Pass 2: the law for the touching pairs, four at a time where the material pair allows it.
    // Every pair's result is independent of the others and of the path, so the split between
    // threads and lanes changes no bit.
    auto scalar_pair = [&](long c) {
      const Index i = pair_i[c], j = pair_j[c];
      const int img = pair_image[c];
      // Partner j as seen by i: through its periodic image for a seam pair.
      Vec3 xj = pos[j], vj = vel[j], wj = angvel[j];
      if (img != 0 && box) {
        xj = pos[j] + box_shift[img + kBoxImageOffset];
        vj = vel[j] + box_velocity[img + kBoxImageOffset];
      } else if (img != 0) {
        const Mat3& R = s.image_rotation(img);
        xj = R * pos[j];
        vj = R * vel[j];
        wj = R * angvel[j];
      }
      const typename M::Phys& phys = s.phys(material[i], material[j]);
      ContactGeometry g;  // touching or within the pair's range (pass 1)
      sphere_sphere_pair_geometry(pos[i], radius[i], vel[i], angvel[i], xj, radius[j], vj, wj, g,
                                  M::needs_rolling_radius(phys));
      const ContactOutput out =
          M::force(phys, history[c], g, dt, pair_constant[material[i] * nmat + material[j]]);
      if (contact_blown_up(g.overlap, frac, radius[i], radius[j], out.force, out.torque_i, out.torque_j))
        bad = std::min(bad, c);
      pair_out[c].force = out.force;
      pair_out[c].torque_i = out.torque_i;
      pair_out[c].torque_j = out.torque_j;
      pair_spring[c] = {out.spring_force, out.normal_stiffness};
    };
    Lane lanes[kContactBatchWidth];
    Vec3 image[kContactBatchWidth][3];  // a seam partner's rotated x, v, ω
    std::int32_t lane_pair[kContactBatchWidth];
    ContactBatchResult result;
    int filled = 0;  // lanes carry over from block to block (a lane's result depends on its pair only)
    // The share in blocks, pass 1 then pass 2 for each: the partners' data that pass 1 loaded is
    // still in the first-level cache when pass 2 needs it.
    for (long block = begin; block < end; block += kPairBlock) {
      // Pass 1: which pairs of this block touch (the test of ig2_sphere_sphere) and which have just
      // opened.
      const long block_end = std::min(end, block + kPairBlock);
      const TouchingCounts counts =
          ranged ? find_pairs_in_range(view, ranges, block, block_end, pair_active, list, own.opened.data())
          : simd ? find_touching_pairs(view, block, block_end, pair_active, list, own.opened.data())
                 : find_touching_pairs_scalar(view, block, block_end, pair_active, list, own.opened.data());
      // A contact that opened forgets all its history (docs/PHYSICS.md §2.2, "contact breaks").
      for (std::size_t q = 0; q < counts.opened; ++q) {
        const std::int32_t c = opened[q];
        history[c] = History{};
        pair_out[c] = PairOutput{};
        pair_spring[c] = NormalSpringState{};
      }
      for (std::size_t q = 0; q < counts.touching; ++q) {
        const std::int32_t c = list[q];
        const Index i = pair_i[c], j = pair_j[c];
        const int mp = material[i] * nmat + material[j];
        if (!batch_pair[mp]) {
          scalar_pair(c);
          continue;
        }
        Lane& lane = lanes[filled];
        lane.xi = &pos[i];
        lane.vi = &vel[i];
        lane.wi = &angvel[i];
        const int img = pair_image[c];
        if (img != 0 && box) {
          image[filled][0] = pos[j] + box_shift[img + kBoxImageOffset];
          image[filled][1] = vel[j] + box_velocity[img + kBoxImageOffset];
          lane.xj = &image[filled][0];
          lane.vj = &image[filled][1];
          lane.wj = &angvel[j];
        } else if (img != 0) {
          const Mat3& R = image_rot[img + 3];
          image[filled][0] = R * pos[j];
          image[filled][1] = R * vel[j];
          image[filled][2] = R * angvel[j];
          lane.xj = &image[filled][0];
          lane.vj = &image[filled][1];
          lane.wj = &image[filled][2];
        } else {
          lane.xj = &pos[j];
          lane.vj = &vel[j];
          lane.wj = &angvel[j];
        }
        lane.ai = radius[i];
        lane.aj = radius[j];
        lane.pair_constant = pair_constant[mp];
        lane.phys = batch_phys[mp];
        lane.history = &history[c];
        lane_pair[filled] = c;
        if (++filled < kContactBatchWidth) continue;
        filled = 0;
        M::batch_force(lanes, dt, frac, result);
        for (int k = 0; k < kContactBatchWidth; ++k) {
          const long p = lane_pair[k];
          PairOutput& o = pair_out[p];
          o.force = Vec3(result.force[0][k], result.force[1][k], result.force[2][k]);
          o.torque_i = Vec3(result.torque_i[0][k], result.torque_i[1][k], result.torque_i[2][k]);
          o.torque_j = Vec3(result.torque_j[0][k], result.torque_j[1][k], result.torque_j[2][k]);
          pair_spring[p] = {result.spring_force[k], result.normal_stiffness[k]};
          if ((result.flagged >> k) & 1) bad = std::min(bad, p);  // too deep or not finite
        }
      }
    }
    for (int k = 0; k < filled; ++k) scalar_pair(lane_pair[k]);  // fewer than four left
  }

  const long nw = static_cast<long>(I.wall_particle.size());
  long bad_wall = std::numeric_limits<long>::max();
#pragma omp parallel for schedule(static) reduction(min : bad_wall) if (nw > s.parallel_min)
  for (long c = 0; c < nw; ++c) {
    const Index i = I.wall_particle[c];
    const Wall& w = s.walls[static_cast<std::size_t>(I.wall_index[c])];
    Vec3 nrm;
    const Real dist = w.distance(s.pos[i], nrm);
    ContactGeometry g;
    const Vec3 surface = s.pos[i] - dist * nrm;
    if (!ig2_wall_sphere(s.pos[i], s.radius[i], s.vel[i], s.angvel[i], dist, nrm, w.surface_velocity(surface),
                         g, s.interaction_range(s.material[i], w.material))) {
      if (I.wall_active[c]) {
        I.wall_history[c] = History{};
        I.wall_force[c].setZero();
        I.wall_torque[c].setZero();
        I.wall_spring[c] = NormalSpringState{};
        I.wall_active[c] = 0;
      }
      continue;
    }
    I.wall_active[c] = 1;
    const ContactOutput out = M::force(s.phys(s.material[i], w.material), I.wall_history[c], g, dt,
                                       pair_constant[s.material[i] * nmat + w.material]);
    if (contact_blown_up(g.overlap, frac, s.radius[i], s.radius[i], out.force, out.torque_i, out.torque_i))
      bad_wall = std::min(bad_wall, c);
    I.wall_force[c] = out.force;
    I.wall_torque[c] = out.torque_i;
    I.wall_spring[c] = {out.spring_force, out.normal_stiffness};
  }

  if (bad != std::numeric_limits<long>::max() || bad_wall != std::numeric_limits<long>::max()) {
    std::string what;
    if (bad != std::numeric_limits<long>::max()) {
      const Index i = I.pair_i[bad], j = I.pair_j[bad];
      what = "contact between particle ids " + std::to_string(s.id[i]) + " and " + std::to_string(s.id[j]);
    } else {
      what = "contact of particle id " + std::to_string(s.id[I.wall_particle[bad_wall]]) + " with wall " +
             std::to_string(I.wall_index[bad_wall]);
    }
    throw SimulationError("blow-up at step " + std::to_string(s.step) + ": " + what +
                          " overlaps by more than max_overlap_fraction = " + num(frac) +
                          " of the radius or has a non-finite force; reduce dt (critical_dt = " +
                          num(s.critical_dt()) + " s) or check the stiffness");
  }

  // Per-particle sums in the fixed incidence order.
  const long n = static_cast<long>(s.size());
  const std::int32_t* __restrict inc_off = I.incidence_offset.data();
  const std::int32_t* __restrict inc = I.incidence.data();
  const std::int32_t* __restrict winc_off = I.wall_incidence_offset.data();
  const std::int32_t* __restrict winc = I.wall_incidence.data();
  const Vec3* __restrict wall_force = I.wall_force.data();
  const Vec3* __restrict wall_torque = I.wall_torque.data();
  const std::uint8_t* __restrict wall_active = I.wall_active.data();
  Vec3* __restrict force = s.force.data();
  Vec3* __restrict torque = s.torque.data();
#pragma omp parallel for schedule(static) if (n > s.parallel_min)
  for (long p = 0; p < n; ++p) {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    for (std::int32_t k = inc_off[p]; k < inc_off[p + 1]; ++k) {
      const std::int32_t e = inc[k];
      const std::int32_t c = e >> 1;
      const PairOutput& o = pair_out[c];
      const bool as_j = (e & 1) != 0;
      // One branch, taken only for a seam pair seen from j (rare), not one on the side (random).
      // (A box image is a translation: no frame change.)
      if (as_j & (pair_image[c] != 0) & !box) {  // back to j's frame
        const Mat3 Rt = s.image_rotation(pair_image[c]).transpose();
        f -= Rt * o.force;
        t += Rt * o.torque_j;
        continue;
      }
      // Without branches on the side: f ± F as f + (±1)·F (the same bits: the product is exact).
      const Real sign = as_j ? Real(-1) : Real(1);
      f += sign * o.force;
      t += as_j ? o.torque_j : o.torque_i;
    }
    for (std::int32_t k = winc_off[p]; k < winc_off[p + 1]; ++k) {
      if (!wall_active[winc[k]]) continue;
      f += wall_force[winc[k]];
      t += wall_torque[winc[k]];
    }
    force[p] += f;
    torque[p] += t;
  }
}

}  // namespace yade_ext
