#pragma once
// Internal: one-dimensional tools behind the profile-likelihood and profile-χ² intervals of
// weibull_collapse.hpp, replica_power_law.hpp and effective_size.hpp (docs/analysis.md).
#include <functional>

namespace shields::analysis::detail {

using Scalar = std::function<double(double)>;

// The t in [a, b] maximising f (golden-section search to the relative width `tolerance`); f may
// be -inf in places, not NaN.
double golden_maximum(const Scalar& f, double a, double b, double tolerance = 1e-12);

// One end of the profile interval {t : f(t) >= level} around a point t0 with f(t0) >= level:
// walks from t0 in steps of `step` (its sign gives the side) until f drops below `level`, then
// bisects. Returns the crossing, or `limit` (the end of the admissible range) when f stays above
// the level up to it; `open` is then set true.
double profile_bound(const Scalar& f, double t0, double level, double step, double limit,
                     bool& open);

}  // namespace shields::analysis::detail
