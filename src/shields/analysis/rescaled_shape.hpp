#pragma once
// The literature's reading of the Weibull shape of a family (docs/analysis.md §1d), beside the
// joint collapse of weibull_collapse.hpp: α as the shape of the pooled rescaled failure Shields
// numbers (Θ − Θ_loc)/(Θ̄_s − Θ_loc) over every size s, and, checked apart, the across-size
// scaling Θ̄_s − Θ_loc ∝ M_s^(−1/α) that weakest-link statistics predict with the same α.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "shields/analysis/common.hpp"
#include "shields/analysis/weibull_collapse.hpp"

namespace shields::analysis {

struct RescaledShapeFit {
  // The pooled rescaled samples' two-parameter Weibull shape (location 0), with a bootstrap
  // percentile interval (runs resampled within each size, the sizes' means recomputed).
  Estimate alpha_pooled{};
  // −1 / the least-squares slope of ln(Θ̄_s − Θ_loc) on ln M_s, with the bootstrap's percentile
  // interval of the slope mapped; an interval of the slope that reaches 0 leaves α_scaling open
  // above (ci.hi = inf) and the value NaN: a bound only.
  Estimate alpha_scaling{};
  double slope = 0;
  Interval slope_ci{};
  bool scaling_open = false;
  bool agree = false;  // the two α intervals overlap
  std::size_t n_samples = 0, n_sizes = 0, n_boot_used = 0;
};

// Needs >= 2 sizes with >= 3 samples each above `location`, distinct sizes.
RescaledShapeFit fit_rescaled_shape(const std::vector<WeibullGroup>& groups, double location,
                                    double confidence = 0.95, std::size_t n_boot = 400,
                                    std::uint64_t seed = 1);

}  // namespace shields::analysis
