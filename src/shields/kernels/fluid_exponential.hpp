#pragma once
// Fluid-velocity profile of docs/model.md §3: u_x = v0 f(φ), f(φ) = exp(-b (φ - 0.5)).
#include <cmath>
#include <string_view>

namespace shields::kernels {

struct ExponentialProfile {
  static constexpr std::string_view name = "exponential";
  static constexpr std::string_view doc = "f(phi) = exp(-b (phi - 0.5)) (docs/model.md §3)";
  double b = 0;

  template <class P>
  explicit ExponentialProfile(const P& params) : b(params.real("model.b")) {}
  explicit ExponentialProfile(double steepness) : b(steepness) {}
  ExponentialProfile() = default;

  double operator()(double phi) const { return std::exp(-b * (phi - 0.5)); }
  // Whether f depends on φ at all (if not, φ need not be computed every step).
  bool needs_phi() const { return b != 0.0; }
};

}  // namespace shields::kernels
