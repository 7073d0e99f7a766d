#pragma once
// Drag law of docs/model.md §3: Stokes-like, F_i = B_i (u_i - v_i) with B_i = B D_i / D.
#include <string_view>

namespace shields::kernels {

struct LinearDrag {
  static constexpr std::string_view name = "linear";
  static constexpr std::string_view doc = "F = B_i (u - v) (docs/model.md §3)";
  // The integrator relaxes v toward u exactly (v <- u + (v - u) e^{-(B_i/m_i) h}) for a linear law.
  static constexpr bool linear = true;

  template <class P>
  explicit LinearDrag(const P&) {}
  LinearDrag() = default;

  // F = B_i (u - v) factor(s, |u - v|²).
  double factor(int, double) const { return 1.0; }
  double hindrance(double) const { return 1.0; }
};

}  // namespace shields::kernels
