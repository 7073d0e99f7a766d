#pragma once
// Quadratic drag with a Reynolds-dependent coefficient, Dallavalle's C_D = (0.63 + 4.8/sqrt(Re))²
// (as YADE's HydroForceEngine uses). With Re = |u - v| D_i / ν the drag (π/8) ρ_f D_i² C_D |w| w,
// w = u - v, is (π/8) ρ_f ν D_i (0.63 sqrt(Re) + 4.8)² w; identifying its Re -> 0 limit with the
// model's B_i (u - v) (B_i ∝ D_i, as in docs/model.md §2):
//   F_i = B_i (u - v) (0.63 sqrt(Re) + 4.8)² / 23.04,   Re = model.drag_reynolds |u - v| D_i,
// with |u - v| in V_s = sqrt(g' D_s) and D_i in D_s: model.drag_reynolds = V_s D_s / ν is the
// Reynolds number of a small grain moving at V_s through the fluid. The linear law is the limit
// drag_reynolds -> 0; at Re = 1 the drag is 1.28 times the linear one, at Re = 100 4.2 times.
// With the coupled fluid (fluid_profile = mixing_length) the Reynolds scale is the fluid's,
// 1/ν, and an optional Richardson-Zaki hindrance multiplies the drag of a grain in a layer of
// solid fraction φ by (1 - φ)^(-n), n = model.drag_hindrance (0: none); 1 - φ is kept >= 0.05
// (a layer of touching disks can reach the maximal packing).
#include <algorithm>
#include <cmath>
#include <string_view>

namespace shields::kernels {

struct DallavalleDrag {
  static constexpr std::string_view name = "dallavalle";
  static constexpr std::string_view doc =
      "F = B_i (u - v) (0.63 sqrt(Re) + 4.8)^2 / 23.04, Re = drag_reynolds |u - v| D_i";
  static constexpr bool linear = false;
  double re_per_speed[2] = {};  // Re / |u - v| for each species: drag_reynolds D_i
  double hindrance_exponent = 0;  // n of (1 - φ)^(-n)

  template <class P>
  explicit DallavalleDrag(const P& params)
      : DallavalleDrag(params.real("model.drag_reynolds"), params.real("system.size_ratio"),
                       params.real("model.drag_hindrance")) {}
  DallavalleDrag(double reynolds, double size_ratio, double hindrance_n = 0)
      : re_per_speed{reynolds, reynolds * size_ratio}, hindrance_exponent(hindrance_n) {}

  // Reynolds number of species s at relative speed |w| (w2 = |w|²).
  double reynolds(int s, double w2) const { return re_per_speed[s] * std::sqrt(w2); }
  // F = B_i (u - v) factor(s, |u - v|²).
  double factor(int s, double w2) const {
    const double q = 0.63 * std::sqrt(reynolds(s, w2)) + 4.8;
    return q * q / (4.8 * 4.8);  // exactly 1 at Re = 0
  }
  // Richardson-Zaki factor in a layer of solid fraction φ.
  double hindrance(double phi) const {
    if (hindrance_exponent == 0) return 1.0;
    return std::pow(std::max(1.0 - phi, 0.05), -hindrance_exponent);
  }
};

}  // namespace shields::kernels
