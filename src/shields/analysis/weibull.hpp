#pragma once
// Weibull weakest-link statistics of failure Shields numbers (docs/analysis.md):
//   C(Θ) = 1 − exp(−((Θ − Θ_loc)/β)^α),   Θ > Θ_loc.
// Maximum-likelihood fits with Θ_loc given or fitted, bootstrap confidence intervals, the
// empirical CDF with median-rank plotting positions, and the Kolmogorov–Smirnov distance.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "shields/analysis/common.hpp"

namespace shields::analysis {

struct WeibullParams {
  double alpha;     // shape α > 0
  double beta;      // scale β > 0
  double location;  // Θ_loc; the distribution lives on (Θ_loc, ∞)
};

struct WeibullFit {
  WeibullParams estimate;
  double log_likelihood;  // at the estimate
  Interval alpha_ci;      // bootstrap percentile intervals at options.confidence
  Interval beta_ci;
  Interval location_ci;  // [location, location] when the location was given
  bool location_fitted;
  std::size_t n_samples;
  std::size_t n_boot_used;    // replicates that gave an estimate
  std::size_t n_boot_failed;  // replicates without an interior likelihood maximum (3-p fit only)
};

// C(x); 0 for x <= location.
double weibull_cdf(double x, const WeibullParams& p);

// Mean of the distribution: Θ_loc + β Γ(1 + 1/α).
double weibull_mean(const WeibullParams& p);

// Σ ln f(x_i); throws std::invalid_argument if a sample is not above the location.
double weibull_log_likelihood(const std::vector<double>& samples, const WeibullParams& p);

// n independent draws (GSL mt19937 + gsl_ran_weibull; the same on every platform).
std::vector<double> sample_weibull(const WeibullParams& p, std::size_t n, std::uint64_t seed);

// ML fit of α, β with the location given (e.g. Θ_c or Θ_0). Needs >= 3 samples, all above the
// location and not all equal.
WeibullFit fit_weibull_fixed_location(const std::vector<double>& samples, double location,
                                      const BootstrapOptions& options = {});

// ML fit of α, β and the location, constrained to location < min(samples). Uses the largest
// interior local maximum of the profile likelihood in the location (the likelihood is unbounded
// as location -> min(samples) when α < 1); throws std::runtime_error when there is none.
// Needs >= 5 samples.
WeibullFit fit_weibull(const std::vector<double>& samples, const BootstrapOptions& options = {});

// Sorted samples with Benard's median-rank plotting positions F_i = (i − 0.3) / (n + 0.4),
// i = 1..n, for plotting the data against the fitted C(Θ).
struct EmpiricalCdf {
  std::vector<double> x;
  std::vector<double> probability;
};
EmpiricalCdf empirical_cdf(const std::vector<double>& samples);

// Kolmogorov–Smirnov distance sup |F_n(x) − C(x)| between the samples and the fitted CDF.
// (Its classical p-value does not hold when the parameters were fitted to the same samples.)
double ks_statistic(const std::vector<double>& samples, const WeibullParams& p);

}  // namespace shields::analysis
