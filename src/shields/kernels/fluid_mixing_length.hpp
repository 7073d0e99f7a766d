#pragma once
// The coupled fluid (docs/model.md, "Coupled fluid"): the fluid velocity is not a function of φ_i
// but the solution u(y) of a one-dimensional mixing-length momentum balance driven by the shear
// stress τ = Θ (ρ_g − ρ_f) g D above the bed and by the drag of the grains
// (engine/fluid_column.hpp); the grains feel u at their height. Its parameters are in [fluid].
#include <string_view>

namespace shields::kernels {

struct MixingLengthProfile {
  static constexpr std::string_view name = "mixing_length";
  static constexpr std::string_view doc =
      "u(y) from the two-way coupled mixing-length fluid column ([fluid] parameters)";
  // The engine solves a fluid column for this law instead of evaluating f(φ_i).
  static constexpr bool coupled = true;

  template <class P>
  explicit MixingLengthProfile(const P&) {}
  MixingLengthProfile() = default;

  bool needs_phi() const { return false; }  // the column uses its own layer solid fraction
};

// Whether a fluid law is the coupled column (laws of f(φ) have no `coupled` member).
template <class F>
inline constexpr bool is_coupled_fluid = requires {
  F::coupled;
};

}  // namespace shields::kernels
