#pragma once
// Power-law divergences near a boundary (docs/analysis.md):
//   side below:  y = A (x_c − x)^(−k),  x < x_c   (stopping time t_s − t_s0 vs Θ below Θ_c)
//   side above:  y = A (x − x_c)^(−k),  x > x_c   (mobilisation time t_m vs Θ above Θ_0)
// Least squares on ln y = ln A − k ln|x − x_c| (multiplicative scatter), x_c given or fitted.
#include <cstddef>
#include <vector>

#include "shields/analysis/common.hpp"

namespace shields::analysis {

enum class PowerLawSide {
  below,  // data at x < x_c
  above,  // data at x > x_c
};

struct PowerLawFit {
  Estimate amplitude;  // A; ci = exp(ln A ± t se(ln A)), std_error = A se(ln A)
  Estimate exponent;   // k; ci = k ± t se(k)
  Estimate critical;   // x_c; std_error 0 and ci [x_c, x_c] when x_c was given
  bool critical_fitted;
  PowerLawSide side;
  double log_residual_rms;  // sqrt(Σ r² / dof), r = residuals of ln y
  std::size_t n_points;
  std::size_t dof;  // n_points − number of fitted parameters
  double confidence;
};

// The model A |x − x_c|^(−k) on the given side; NaN on the wrong side of x_c.
double power_law(double x, double amplitude, double exponent, double critical, PowerLawSide side);
double power_law(const PowerLawFit& fit, double x);

// Fit of A and k with x_c given: linear least squares in log space (gsl_fit_linear), intervals
// from the covariance scaled by the residual variance and Student's t with n − 2 dof.
// Needs >= 3 points, y > 0, and every x strictly on `side` of x_c.
PowerLawFit fit_power_law_fixed(const std::vector<double>& x, const std::vector<double>& y,
                                double critical, PowerLawSide side, double confidence = 0.95);

// Fit of A, k and x_c (constrained beyond the data: x_c > max x for `below`, x_c < min x for
// `above`): grid start, then gsl_multifit_nlinear in log space; intervals from the covariance
// scaled by the residual variance and Student's t with n − 3 dof. Needs >= 4 points, y > 0.
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          PowerLawSide side, double confidence = 0.95);

}  // namespace shields::analysis
