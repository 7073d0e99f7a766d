#pragma once
// The golden cases against the registries (docs/model.md, "Equivalence of the engine with its
// golden outputs"): every law a registry holds (kernels/pair_laws.hpp, kernels/fluid.hpp,
// kernels/drag.hpp), the tangential law, and every value of a choice parameter of the physics
// sections ([model], [fluid]) must be selected by at least one forces case and one run case of
// golden::cases(). The list of what must be covered is derived from the registries and the
// parameter table, so that a law added to a registry, or a golden case removed, fails
// test_golden_coverage.cpp until the list of cases covers it again.
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include "golden.hpp"

namespace shields::golden {

namespace detail {
template <class... Laws>
std::vector<std::string> pair_law_names(const std::tuple<std::optional<Laws>...>*) {
  return {std::string(Laws::name)...};
}

inline std::string choice_entry(const std::string& parameter, const std::string& value) {
  return parameter + " = " + value;
}

inline bool physics_choice(const ParamSpec& row) {
  return !row.choices.empty() &&
         (row.section == "model" || row.section == "fluid" || row.section == "turbulence");
}
}  // namespace detail

// Everything a golden case must select: "model.drag_law = dallavalle", "pair law cohesion",
// "tangential law", "fluid.mixing_length = van_driest", ...
inline std::set<std::string> registered() {
  std::set<std::string> out;
  for (const auto& name : kernels::FluidProfiles::names())
    out.insert(detail::choice_entry("model.fluid_profile", name));
  for (const auto& name : kernels::DragLaws::names())
    out.insert(detail::choice_entry("model.drag_law", name));
  for (const auto& name : detail::pair_law_names(static_cast<const kernels::PairLawSet*>(nullptr)))
    out.insert("pair law " + name);
  out.insert("tangential law");
  for (const ParamSpec& row : parameter_table())
    if (detail::physics_choice(row))
      for (const auto& value : row.choices) out.insert(detail::choice_entry(row.name(), value));
  return out;
}

// What the parameters `p` select, read back from the model they make (the laws it holds) and from
// the parameters (the choices).
inline std::set<std::string> selected(const ParamSet& p) {
  const Model m = Model::from_params(p);
  std::set<std::string> out;
  out.insert(detail::choice_entry("model.fluid_profile",
                                  std::string(kernels::FluidProfiles::name_of(m.fluid_profile))));
  out.insert(detail::choice_entry("model.drag_law",
                                  std::string(kernels::DragLaws::name_of(m.drag_law))));
  std::apply(
      [&](const auto&... law) {
        ((law ? void(out.insert("pair law " +
                                std::string(std::decay_t<decltype(*law)>::name)))
              : void()),
         ...);
      },
      m.pair_laws);
  if (m.frictional()) out.insert("tangential law");
  for (const ParamSpec& row : parameter_table())
    if (detail::physics_choice(row))
      out.insert(detail::choice_entry(row.name(), p.string(row.name())));
  return out;
}

// The registered entries that `cases` leave without a forces case or without a run case:
// "model.drag_law = dallavalle: no run case", in order; empty when everything is covered.
inline std::vector<std::string> uncovered(const std::vector<Case>& cases) {
  std::set<std::string> by_forces, by_run;
  for (const Case& c : cases) {
    const std::set<std::string> s = selected(c.params);
    (c.kind == Kind::Forces ? by_forces : by_run).insert(s.begin(), s.end());
  }
  std::vector<std::string> out;
  for (const std::string& entry : registered()) {
    if (!by_forces.count(entry)) out.push_back(entry + ": no forces case");
    if (!by_run.count(entry)) out.push_back(entry + ": no run case");
  }
  return out;
}

}  // namespace shields::golden
