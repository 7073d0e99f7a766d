#pragma once
// Fluid-velocity profile: a smooth step in φ between the flow above the bed (f = 1, u_x = v0) and
// a slower flow inside it (f = f_bed), centred on the packing fraction φ_c with width w:
//   f(φ) = f_bed + (1 - f_bed) (1 - tanh((φ - φ_c) / w)) / 2.
// A two-layer picture of the flow (free stream over a porous bed) with a transition as sharp as
// w; f is monotone in φ for f_bed < 1, and f(φ_c) = (1 + f_bed) / 2.
#include <cmath>
#include <string_view>

namespace shields::kernels {

struct SmoothStepProfile {
  static constexpr std::string_view name = "smooth_step";
  static constexpr std::string_view doc =
      "f(phi) = f_bed + (1 - f_bed) (1 - tanh((phi - phi_c) / w)) / 2 (model.step_*)";
  double f_bed = 0, phi_c = 0.5, inv_w = 1;

  template <class P>
  explicit SmoothStepProfile(const P& params)
      : SmoothStepProfile(params.real("model.step_in_bed"), params.real("model.step_phi"),
                          params.real("model.step_width")) {}
  SmoothStepProfile(double in_bed, double phi_centre, double width)
      : f_bed(in_bed), phi_c(phi_centre), inv_w(1.0 / width) {}

  double operator()(double phi) const {
    return f_bed + (1.0 - f_bed) * 0.5 * (1.0 - std::tanh((phi - phi_c) * inv_w));
  }
  bool needs_phi() const { return f_bed != 1.0; }
};

}  // namespace shields::kernels
