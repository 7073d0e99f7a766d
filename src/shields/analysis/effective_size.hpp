#pragma once
// Effective system size (MODEL.md §8):
//   H_eff = ∫_0^{y_max} f(y) dy / f(0)          (depth integral of the fluid-force profile)
//   W_eff = W (1 − exp(−W / (ξ D)))
//   M_eff = W_eff H_eff / D²
// and the fit of ξ and C in the finite-size scaling Θ̄_f − Θ_loc = C · M_eff^(−1/α).
#include <cstddef>
#include <string>
#include <vector>

#include "shields/analysis/common.hpp"

namespace shields::analysis {

// The profile value at depth 0, linearly interpolated between bins (or extrapolated from the
// first two bins when all depths are > 0). `depth` strictly increasing, >= 2 bins.
double profile_surface_value(const std::vector<double>& depth, const std::vector<double>& force);

// H_eff: trapezoid integral of the piecewise-linear profile from depth 0 (value from
// profile_surface_value) to the deepest bin, divided by the surface value. Bins at depth < 0
// (above the surface) are ignored. Throws std::invalid_argument unless the surface value is > 0.
double effective_height(const std::vector<double>& depth, const std::vector<double>& force);

double effective_width(double width, double xi, double diameter);
double effective_size(double width, double effective_height, double xi, double diameter);

// One system size: its width W, H_eff, the mean failure Shields number and its standard error.
struct FiniteSizePoint {
  double width;
  double effective_height;
  double mean_failure;
  double std_error;
};

struct FiniteSizeFit {
  Estimate xi;         // value, se: least squares in ln ξ; ci: the χ² profile (see below)
  Estimate prefactor;  // C; ci = exp(ln C ± q se(ln C))
  double chi2;         // Σ ((Θ̄_f − Θ_loc − model) / se)²
  std::size_t dof;     // n − 2
  double error_scale;  // sqrt(max(1, chi2 / dof)): factor applied to the standard errors
  double confidence;
  bool xi_resolved;    // the profile interval is bounded on both sides
  std::string note;    // empty when resolved; else which side is unbounded and what that means
};

// Weighted least squares (weights 1 / se²) of Θ̄_f − location = C · M_eff(ξ)^(−1/alpha) over
// ln ξ and ln C: grid start over ξ with C in closed form, then gsl_multifit_nlinear. The
// covariance is scaled by max(1, chi2/dof); q is the normal quantile when it is not rescaled
// and Student's t with dof degrees of freedom when it is. ξ's interval is the profile one:
// the ξ whose least χ² over C lies within (q · error_scale)² of the minimum; a side where the
// profile stays flat to the grid's end is open (ci.lo = 0 or ci.hi = ∞, xi_resolved false, a
// note saying so). When the lower side is open the fit reports the limit ξ → 0: xi.value = 0
// (no standard error) and C fitted with W_eff = W. Needs >= 3 points.
FiniteSizeFit fit_finite_size(const std::vector<FiniteSizePoint>& points, double alpha,
                              double location, double diameter, double confidence = 0.95);

}  // namespace shields::analysis
