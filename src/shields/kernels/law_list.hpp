#pragma once
// A registry of laws as a list of types: one row (one type) per law. Each law type has
//   static constexpr std::string_view name, doc;   its value of the choice parameter, one line
//   template <class P> explicit Law(const P& params); reads its own parameters (ParamSet::real)
// The model holds the chosen law as a std::variant of the list's types (made by name, an unknown
// name is an error), and the engine instantiates its passes for each type (std::visit), so a law
// added to the list runs on the same fused fast path as the others.
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace shields::kernels {

template <class... Laws>
struct LawList {
  using Variant = std::variant<Laws...>;

  static std::vector<std::string> names() { return {std::string(Laws::name)...}; }
  // Each law's doc, in the order of names(): the documentation of the choice parameter.
  static std::vector<std::string> docs() { return {std::string(Laws::doc)...}; }

  // The law called `name`, built from `params`; throws std::invalid_argument for an unknown name.
  template <class P>
  static Variant make(std::string_view name, const P& params) {
    Variant out;
    bool found = false;
    ((name == Laws::name ? (out.template emplace<Laws>(params), found = true) : false), ...);
    if (!found) throw std::invalid_argument(std::string(name));
    return out;
  }

  static std::string_view name_of(const Variant& v) {
    return std::visit([](const auto& law) { return std::decay_t<decltype(law)>::name; }, v);
  }
};

}  // namespace shields::kernels
