#pragma once
// A power-law divergence fitted on the individual replicas with a censored likelihood
// (docs/analysis.md §2c): ln y = ln A − k ln|x − x_c| + σ ε with ε ~ N(0, 1), a replica that did
// not end by its horizon h entering as P(y > h) (a Tobit model), where the fit on replica means
// (replica_power_law.hpp) has to leave out every x at which one replica did not end.
#include <cstddef>
#include <optional>
#include <vector>

#include "shields/analysis/common.hpp"
#include "shields/analysis/power_law.hpp"

namespace shields::analysis {

// The replicas at one x: the values of those that ended and the horizons of those that did not.
struct CensoredReplicas {
  double x;
  std::vector<double> y;
  std::vector<double> horizons;
};

struct CensoredPowerLawFit {
  Estimate amplitude;  // A = exp(ln A) at the estimate; ci from ln A's profile region
  Estimate exponent;   // k: profile-likelihood interval (over x_c when fitted; the hull over
                       // x_c's interval when one is given with an interval)
  Estimate critical;   // x_c: profile interval when fitted; the given value and interval otherwise
  Estimate scatter;    // σ, the scatter of ln y about the law (ci NaN)
  bool critical_fitted = false;
  bool critical_open = false;  // a fitted x_c whose interval is open away from the data
  PowerLawSide side = PowerLawSide::below;
  double log_likelihood = 0;
  std::size_t n_x = 0, n_ended = 0, n_censored = 0;
  double confidence = 0.95;
};

// Maximum likelihood over the replicas beyond x_c (the whole of x_c's interval when it has one);
// with x_c fitted, over the x at which a replica ended (one where none did may lie past x_c).
// `critical`: nullopt = fitted beyond the data; ci.lo == ci.hi = given; ci.lo < ci.hi =
// propagated. Values and horizons must be positive and finite. Needs >= 3 x with an ended
// replica and >= 4 ended replicas (one more x with x_c fitted).
CensoredPowerLawFit fit_censored_power_law(const std::vector<CensoredReplicas>& points,
                                           PowerLawSide side, std::optional<Estimate> critical,
                                           double confidence = 0.95);

}  // namespace shields::analysis
