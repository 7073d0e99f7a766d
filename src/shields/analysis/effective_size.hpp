#pragma once
// Effective system size (docs/analysis.md):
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

// ξ as the study measures it (docs/analysis.md §4): the prefactor C of
// Θ̄_f − Θ_loc = C M_eff^(−1/α) fixed from the large systems, then ξ from
//   ζ(W) = (C / (Θ̄_f − Θ_loc))^α D² / (H_eff W) = W_eff / W = 1 − exp(−W / (ξ D)).
// Rule for C: the points at the largest width, where W_eff = W is taken: C by weighted least
// squares on M = W H_eff / D², its interval C ± q se. Those points set C and are left out of the
// ζ fit. ξ by weighted least squares on ζ (se(ζ) = ζ α se / (Θ̄_f − Θ_loc)) at that C; its
// interval the profile one with C as a nuisance parameter: min over C of χ²_ζ(ξ, C) +
// ((C − Ĉ)/se_C)² within (q · error_scale)² of its least (error_scale = sqrt(max(1, χ²/dof)),
// dof = points − 1), so that C's uncertainty is carried into ξ's.
// A side that stays within the level to the grid's end is open (0 or ∞, xi_resolved false).
// Needs >= 2 widths besides the largest and every Θ̄_f above Θ_loc.
struct FixedPrefactorXiFit {
  Estimate prefactor;
  double prefactor_width;     // the width that set C
  std::size_t n_prefactor;    // points at it
  Estimate xi;                // value at Ĉ; ci the profile over C
  bool xi_resolved;
  double chi2;
  std::size_t dof;
  double error_scale;
  double confidence;
  std::vector<double> zeta, zeta_se;  // per point; NaN for the points that set C
  std::string note;
};
FixedPrefactorXiFit fit_xi_fixed_prefactor(const std::vector<FiniteSizePoint>& points,
                                           double alpha, double location, double diameter,
                                           double confidence = 0.95);

}  // namespace shields::analysis
