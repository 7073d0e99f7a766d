#pragma once
// The Weibull collapse of a family (one b and Γ, all sizes; docs/analysis.md §1b): one
// maximum-likelihood fit of the failure Shields numbers of every size with a common shape α and
// location Θ_loc, and the weakest-link scaling of the scale with the effective size,
//   C_s(Θ) = 1 − exp(−M_s ((Θ − Θ_loc)/β_1)^α),   i.e.  β_s = β_1 M_s^(−1/α),
// profile-likelihood intervals, and a likelihood-ratio test of that scaling against a free β per
// size (same α and Θ_loc treatment). The same fit of each run's lowest mobilising Θ gives the
// onset threshold Θ_0 (estimate_onset_threshold).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "shields/analysis/common.hpp"

namespace shields::analysis {

// The samples of one size and its size M_s > 0 (M_eff, or any quantity proportional to it: only
// ratios of sizes enter α, Θ_loc and the test; β_1 is the scale at M = 1).
struct WeibullGroup {
  std::vector<double> samples;
  double size;
};

struct WeibullCollapseFit {
  double alpha;
  Interval alpha_ci;  // profile likelihood: 2 (ℓ_max − ℓ_p(α)) <= χ²_1 quantile at confidence
  double location;
  Interval location_ci;  // [location, location] when given; lo = −inf when open below
  bool location_fitted;
  bool location_open_below;  // the profile stays above the level as Θ_loc → −∞ (grid end)
  double beta_unit;          // β_1
  std::vector<double> group_beta;  // β_s = β_1 M_s^(−1/α) at the estimate, per group
  double log_likelihood;           // the weakest-link model at the estimate
  double free_log_likelihood;      // β free per group, α and Θ_loc common (Θ_loc refitted if fitted)
  double lr_statistic;             // 2 (ℓ_free − ℓ), >= 0
  std::size_t lr_dof;              // groups − 1
  double lr_p_value;               // χ² survival of lr_statistic with lr_dof (NaN for 1 group)
  std::size_t n_samples, n_groups;
  double confidence;
};

// The collapse fit. `location` given (e.g. Θ_c): α and β_1; nullopt: Θ_loc fitted too, as the
// best interior local maximum of the profile likelihood in Θ_loc < min(samples) (as fit_weibull;
// std::runtime_error when there is none). Needs >= 1 group of >= 2 samples, >= 3 samples in
// all (>= 5 with the location fitted), sizes positive, samples above a given location.
WeibullCollapseFit fit_weibull_collapse(const std::vector<WeibullGroup>& groups,
                                        std::optional<double> location,
                                        double confidence = 0.95);

// The collapse with the effective sizes M_s(ξ) = W_s (1 − e^(−W_s/ξ)) H_s (docs/analysis.md §4)
// and ξ profiled jointly with α (and Θ_loc when fitted): ℓ_p(ξ) = the collapse's maximum at those
// sizes, on a grid of ln ξ from 0.01 W_min to 100 W_max, refined. ξ's interval is the profile
// likelihood one; a side where ℓ_p stays within χ²_1(c)/2 of the maximum to the grid's end is
// open (0 or inf, xi_resolved false: ξ is then a bound, and the collapse is at the better limit).
// `groups[s].size` is H_s; widths W_s > 0, at least two distinct.
struct XiCollapseFit {
  double xi;  // NaN unless resolved
  Interval xi_ci;
  bool xi_resolved;
  WeibullCollapseFit fit;  // at ξ̂, or at the grid end that the profile prefers
};
XiCollapseFit fit_weibull_collapse_xi(const std::vector<WeibullGroup>& groups,
                                      const std::vector<double>& widths,
                                      std::optional<double> location, double confidence = 0.95);

// Θ_0 from the lowest mobilising Θ of every run of a family (groups = sizes): the fitted location
// of their Weibull collapse, with its profile interval; consistent as runs are added, unlike the
// minimum, which is kept as `sample_minimum` (a bound: it can only fall with more runs).
struct OnsetThreshold {
  Estimate theta_0;  // value, std_error = half the interval width, ci (lo = −inf if open below)
  double sample_minimum;
  WeibullCollapseFit fit;
};
OnsetThreshold estimate_onset_threshold(const std::vector<WeibullGroup>& groups,
                                        double confidence = 0.95);

}  // namespace shields::analysis
