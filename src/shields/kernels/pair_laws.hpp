#pragma once
// The registry of optional pair laws: forces between grains beyond the normal contact that the
// model switches on by their parameters (the tangential law, which keeps a contact history, is
// set up by the engine: engine/friction.cpp). One row (one type) per law, each law one kernel file
// with
//   static constexpr std::string_view name, doc;
//   static constexpr unsigned provides;  template <unsigned Need> bool evaluate(...) const;
//                                        (the pair-law contract, kernels/pair.hpp)
//   template <class P> static bool enabled(const P& params);   on for these parameters
//   template <class P> explicit Law(const P& params);          reads its parameters
//   void set_diameters(const double diameter[2]);             its per-pair constants
//   double reach(int p) const;                                 farthest distance it acts at
// The model holds one std::optional per row (Model::pair_laws), and the engine composes the laws
// it holds into its passes' type list (engine/simulation_passes.hpp): a law added here runs in
// every pass (forces, energy, force moments), serial and threaded, with no other change to the
// engine. Its parameters are rows of the table (model/param_rows.cpp).
#include <optional>
#include <tuple>

#include "shields/kernels/cohesion.hpp"

namespace shields::kernels {

template <class... Laws>
struct PairLawList {
  using Set = std::tuple<std::optional<Laws>...>;

  template <class P>
  static Set make(const P& params, const double diameter[2]) {
    Set set;
    ((Laws::enabled(params) ? (void)std::get<std::optional<Laws>>(set).emplace(params) : void()),
     ...);
    std::apply([&](auto&... law) { ((law ? law->set_diameters(diameter) : void()), ...); }, set);
    return set;
  }
};

using OptionalPairLaws = PairLawList<
    LinearCohesion>;  // docs/model.md, "Cohesion"
using PairLawSet = OptionalPairLaws::Set;

}  // namespace shields::kernels
