// The contact-model interface: what the engine (core/) needs of a contact law, as a compile-time
// contract. The interaction loop, the contact store and the checkpoint code are templates over a
// model M; models.hpp names the one model the engine is built with. A model is a struct of types
// and static functions (no virtual call in the inner loop: every call inlines):
//
//   types
//     M::Material   the material (its parameter table, validation); M::density(mat), M::validate(mat)
//     M::Phys       the constants of one material pair, made once per pair by M::ip2(mat_a, mat_b)
//                   (the Ip2 step); throws ParameterError for a pair the model refuses
//     M::History    the per-contact history: plain data, value-initialised = a fresh contact, reset
//                   to History{} when the contact opens
//   force
//     M::pair_constant(phys) -> Real      a constant of the pair the engine caches per step and
//                                         passes back to force (a division per contact saved)
//     M::force(phys, history, geometry, dt, pair_constant) -> ContactOutput   (updates history)
//     M::needs_rolling_radius(phys) -> bool   whether force reads geometry.rolling_radius
//     M::interaction_range(phys) -> Real      the gap s ≥ 0 up to which the pair interacts [m]; 0 =
//                                         contact only. With s > 0 force is also called for pairs
//                                         apart by less than s (overlap ≤ 0): the model then keeps
//                                         or erases its own history (the engine erases it only
//                                         when the pair leaves the range)
//     M::critical_stiffness(phys) -> Real     the stiffest spring, for the time step (§3.4)
//     M::elastic_energy(phys, history, spring_force, stiffness) -> Real   from the stored (f_s, k_s)
//   history (contact store, neighbour-list carry-over, checkpoints)
//     M::in_contact(history) -> bool      touching at its last evaluation (false for History{})
//     M::max_overlap(history) -> Real     the largest overlap of this contact [m] (snapshots)
//     M::rotate_history(history, R)       the history's vectors under a rigid rotation R of the
//                                         pair (periodic-wedge wrap): v → R v
//     M::history_fields() -> array of HistoryField   what a checkpoint stores, kHistorySlots Reals
//     M::save_history(history, Real* slots), M::load_history(history, const Real* slots)
//   four-contact path (batch_lane.hpp); a model without one returns false from batch_available
//     M::BatchPhys, M::batch_available(), M::batch_eligible(phys), M::batch_phys(phys) -> const BatchPhys*
//     M::batch_force(const BasicContactBatchLane<BatchPhys, History> (&)[4], dt, max_overlap_fraction,
//                    ContactBatchResult&)    with the same bits as force, blow-up bits included
//   names (engine listing): M::ip2_name(), M::law2_name() -> std::string
//
// is_contact_model<M> checks the declarations; the engine static_asserts it.
#pragma once
#include <string>
#include <type_traits>
#include <utility>

#include "yade_ext/contact/batch_lane.hpp"
#include "yade_ext/contact/geometry.hpp"
#include "yade_ext/contact/output.hpp"
#include "yade_ext/core/types.hpp"

namespace yade_ext {

/// One named part of a checkpointed history: `width` Reals (1: a scalar, 3: a vector).
struct HistoryField {
  const char* name;
  int width;
};

namespace model_detail {
template <class...>
using void_t = void;

template <class M, class = void>
struct has_interface : std::false_type {};

template <class M>
struct has_interface<
    M, void_t<typename M::Material, typename M::Phys, typename M::History, typename M::BatchPhys,
              decltype(M::ip2_name()), decltype(M::law2_name()), decltype(M::kHistorySlots),
              decltype(M::density(std::declval<const typename M::Material&>())),
              decltype(M::validate(std::declval<const typename M::Material&>())),
              decltype(M::ip2(std::declval<const typename M::Material&>(),
                              std::declval<const typename M::Material&>())),
              decltype(M::pair_constant(std::declval<const typename M::Phys&>())),
              decltype(M::force(std::declval<const typename M::Phys&>(), std::declval<typename M::History&>(),
                                std::declval<const ContactGeometry&>(), Real(), Real())),
              decltype(M::needs_rolling_radius(std::declval<const typename M::Phys&>())),
              decltype(M::interaction_range(std::declval<const typename M::Phys&>())),
              decltype(M::critical_stiffness(std::declval<const typename M::Phys&>())),
              decltype(M::elastic_energy(std::declval<const typename M::Phys&>(),
                                         std::declval<const typename M::History&>(), Real(), Real())),
              decltype(M::in_contact(std::declval<const typename M::History&>())),
              decltype(M::max_overlap(std::declval<const typename M::History&>())),
              decltype(M::rotate_history(std::declval<typename M::History&>(), std::declval<const Mat3&>())),
              decltype(M::history_fields()),
              decltype(M::save_history(std::declval<const typename M::History&>(), std::declval<Real*>())),
              decltype(M::load_history(std::declval<typename M::History&>(), std::declval<const Real*>())),
              decltype(M::batch_available()),
              decltype(M::batch_eligible(std::declval<const typename M::Phys&>())),
              decltype(M::batch_phys(std::declval<const typename M::Phys&>()))>> : std::true_type {};
}  // namespace model_detail

/// M declares everything the engine calls (the list above).
template <class M>
constexpr bool is_contact_model = model_detail::has_interface<M>::value&& std::is_same<
    decltype(M::force(std::declval<const typename M::Phys&>(), std::declval<typename M::History&>(),
                      std::declval<const ContactGeometry&>(), Real(), Real())),
    ContactOutput>::value;

/// The model's four-contact lane type.
template <class M>
using ContactBatchLaneOf = BasicContactBatchLane<typename M::BatchPhys, typename M::History>;

}  // namespace yade_ext
