// ModelSet<M0, M1, ...>: several contact models as one model of the interface (contact/model.hpp),
// chosen at run time per material pair. A material is one of the models' materials
// (std::variant); the Ip2 step of a pair of the same kind makes that model's constants, a pair of
// two kinds is refused (ParameterError); each call of the interface dispatches on the pair's kind
// (one predictable branch per contact, then the model's own inlined code). The models share one
// History type (the store holds one record per contact); the four-contact path is M0's.
#pragma once
#include <cstddef>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>

#include "yade_ext/contact/inline.hpp"
#include "yade_ext/contact/model.hpp"
#include "yade_ext/core/parameter.hpp"

namespace yade_ext {

template <class M0, class... Ms>
struct ModelSet {
  static_assert((std::is_same<typename M0::History, typename Ms::History>::value && ...),
                "the models of a set share one History type");
  using Models = std::tuple<M0, Ms...>;
  static constexpr std::size_t kModels = 1 + sizeof...(Ms);
  template <std::size_t I>
  using ModelAt = std::tuple_element_t<I, Models>;

  using Material = std::variant<typename M0::Material, typename Ms::Material...>;
  using Phys = std::variant<typename M0::Phys, typename Ms::Phys...>;
  using History = typename M0::History;
  using BatchPhys = typename M0::BatchPhys;
  static constexpr int kHistorySlots = M0::kHistorySlots;

  /// f(std::integral_constant<std::size_t, I>) for I = index (a chain of ifs the compiler folds).
  template <std::size_t I = 0, class F>
  static YADE_EXT_INLINE decltype(auto) with_model(std::size_t index, F&& f) {
    if constexpr (I + 1 < kModels) {
      if (index != I) return with_model<I + 1>(index, std::forward<F>(f));
    }
    return f(std::integral_constant<std::size_t, I>{});
  }

  /// The kind (kName) of a material's model.
  static std::string kind(const Material& m) {
    return with_model(m.index(), [](auto I) { return std::string(ModelAt<I>::kName); });
  }
  static std::string ip2_name() {
    return join([](auto I) { return ModelAt<I>::ip2_name(); });
  }
  static std::string law2_name() {
    return join([](auto I) { return ModelAt<I>::law2_name(); });
  }

  static Real density(const Material& m) {
    return with_model(m.index(), [&](auto I) { return ModelAt<I>::density(std::get<I>(m)); });
  }
  static void validate(const Material& m) {
    with_model(m.index(), [&](auto I) { ModelAt<I>::validate(std::get<I>(m)); });
  }
  /// The Ip2 step: both materials of one kind, or a ParameterError naming the two kinds.
  static Phys ip2(const Material& a, const Material& b) {
    if (a.index() != b.index()) {
      throw ParameterError("Ip2: a material pair of two contact models ('" + kind(a) + "' and '" + kind(b) +
                           "') has no contact law; every material of a scene that can touch another "
                           "must use the same model");
    }
    return with_model(a.index(), [&](auto I) {
      return Phys(std::in_place_index<I>, ModelAt<I>::ip2(std::get<I>(a), std::get<I>(b)));
    });
  }
  static Real critical_stiffness(const Phys& p) {
    return with_model(p.index(), [&](auto I) { return ModelAt<I>::critical_stiffness(*std::get_if<I>(&p)); });
  }

  static YADE_EXT_INLINE Real pair_constant(const Phys& p) {
    return with_model(p.index(), [&](auto I) { return ModelAt<I>::pair_constant(*std::get_if<I>(&p)); });
  }
  static YADE_EXT_INLINE Real interaction_range(const Phys& p) {
    return with_model(p.index(), [&](auto I) { return ModelAt<I>::interaction_range(*std::get_if<I>(&p)); });
  }
  static YADE_EXT_INLINE bool needs_rolling_radius(const Phys& p) {
    return with_model(p.index(),
                      [&](auto I) { return ModelAt<I>::needs_rolling_radius(*std::get_if<I>(&p)); });
  }
  static YADE_EXT_INLINE ContactOutput force(const Phys& p, History& h, const ContactGeometry& g, Real dt,
                                             Real pair_constant) {
    return with_model(p.index(), [&](auto I) YADE_EXT_LAMBDA_INLINE {
      return ModelAt<I>::force(*std::get_if<I>(&p), h, g, dt, pair_constant);
    });
  }
  static Real elastic_energy(const Phys& p, const History& h, Real spring_force, Real stiffness) {
    return with_model(p.index(), [&](auto I) {
      return ModelAt<I>::elastic_energy(*std::get_if<I>(&p), h, spring_force, stiffness);
    });
  }

  // ---- history: one type for all, M0's functions --------------------------------------------
  static bool in_contact(const History& h) { return M0::in_contact(h); }
  static Real max_overlap(const History& h) { return M0::max_overlap(h); }
  static void rotate_history(History& h, const Mat3& R) { M0::rotate_history(h, R); }
  static decltype(auto) history_fields() { return M0::history_fields(); }
  static void save_history(const History& h, Real* s) { M0::save_history(h, s); }
  static void load_history(History& h, const Real* s) { M0::load_history(h, s); }

  // ---- four-contact path: M0's, for the pairs of M0 -------------------------------------------
  static bool batch_available() { return M0::batch_available(); }
  static bool batch_eligible(const Phys& p) {
    return p.index() == 0 && M0::batch_eligible(*std::get_if<0>(&p));
  }
  static const BatchPhys* batch_phys(const Phys& p) { return M0::batch_phys(*std::get_if<0>(&p)); }
  static void batch_force(const BasicContactBatchLane<BatchPhys, History> (&lanes)[kContactBatchWidth],
                          Real dt, Real max_overlap_fraction, ContactBatchResult& result) {
    M0::batch_force(lanes, dt, max_overlap_fraction, result);
  }

 private:
  template <class F, std::size_t... I>
  static std::string join_impl(F&& f, std::index_sequence<I...>) {
    std::string s;
    ((s += (I ? ", " : "") + f(std::integral_constant<std::size_t, I>{})), ...);
    return s;
  }
  template <class F>
  static std::string join(F&& f) {
    return join_impl(std::forward<F>(f), std::make_index_sequence<kModels>{});
  }
};

}  // namespace yade_ext
