#pragma once
// Internal: a thin wrapper over gsl_multifit_nlinear (Levenberg–Marquardt, finite-difference
// Jacobian) shared by the power-law and finite-size fits.
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

namespace shields::analysis::detail {

// Fills r (size n) with the (already weighted) residuals at parameters p.
using Residuals = std::function<void(const std::vector<double>& p, std::vector<double>& r)>;

struct LeastSquaresResult {
  std::vector<double> params;
  std::vector<double> covariance;  // p x p, row-major, (JᵀJ)^-1 at the solution, not rescaled
  double chi2;                     // Σ r_i²
};

// Minimises Σ r_i² from p0; nullopt when the solver fails or the covariance is not finite.
std::optional<LeastSquaresResult> nonlinear_least_squares(const Residuals& residuals,
                                                          std::vector<double> p0, std::size_t n);

// Half-width factors of two-sided intervals: the (1 + confidence)/2 quantile of Student's t with
// dof >= 1 degrees of freedom, and of the standard normal.
double t_quantile(double confidence, std::size_t dof);
double normal_quantile(double confidence);

}  // namespace shields::analysis::detail
