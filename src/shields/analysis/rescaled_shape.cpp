#include "shields/analysis/rescaled_shape.hpp"

#include <fmt/format.h>
#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "shields/analysis/detail/support.hpp"
#include "shields/analysis/stats.hpp"
#include "shields/analysis/weibull.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Statistics {
  double alpha_pooled, slope;
};

// Both statistics of one data set (NaN where a fit fails).
Statistics statistics(const std::vector<std::vector<double>>& samples,
                      const std::vector<double>& log_m, double location) {
  std::vector<double> pooled, lm, lexcess;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const double excess = mean(samples[s]) - location;
    for (double v : samples[s]) pooled.push_back((v - location) / excess);
    lm.push_back(log_m[s]), lexcess.push_back(std::log(excess));
  }
  Statistics st{kNaN, kNaN};
  try {
    BootstrapOptions none;
    none.n_boot = 0;
    st.alpha_pooled = fit_weibull_fixed_location(pooled, 0.0, none).estimate.alpha;
  } catch (const std::exception&) {
  }
  const double mx = mean(lm), my = mean(lexcess);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < lm.size(); ++i)
    sxy += (lm[i] - mx) * (lexcess[i] - my), sxx += (lm[i] - mx) * (lm[i] - mx);
  st.slope = sxy / sxx;
  return st;
}

}  // namespace

RescaledShapeFit fit_rescaled_shape(const std::vector<WeibullGroup>& groups, double location,
                                    double confidence, std::size_t n_boot, std::uint64_t seed) {
  constexpr std::string_view where = "fit_rescaled_shape";
  detail::require_confidence(where, confidence);
  detail::require_min_size(where, groups.size(), 2, "sizes");
  if (!std::isfinite(location)) detail::fail(where, "the location must be finite");
  std::vector<std::vector<double>> samples;
  std::vector<double> log_m;
  RescaledShapeFit f;
  for (std::size_t s = 0; s < groups.size(); ++s) {
    const WeibullGroup& g = groups[s];
    detail::require_min_size(where, g.samples.size(), 3, fmt::format("samples in size {}", s));
    detail::require_finite(where, g.samples, fmt::format("samples of size {}", s));
    if (!(g.size > 0 && std::isfinite(g.size)))
      detail::fail(where, fmt::format("size {} is {}: sizes must be positive", s, g.size));
    for (double v : g.samples)
      if (!(v > location))
        detail::fail(where, fmt::format("sample {} of size {} is not above the location {}", v, s,
                                        location));
    samples.push_back(g.samples);
    log_m.push_back(std::log(g.size));
    f.n_samples += g.samples.size();
  }
  if (*std::max_element(log_m.begin(), log_m.end()) == *std::min_element(log_m.begin(), log_m.end()))
    detail::fail(where, "every size is the same: no across-size scaling");
  f.n_sizes = groups.size();
  const Statistics st = statistics(samples, log_m, location);
  f.slope = st.slope;
  std::vector<double> alphas, slopes;
  {
    detail::Rng rng(seed);
    std::vector<std::vector<double>> b = samples;
    for (std::size_t r = 0; r < n_boot; ++r) {
      for (std::size_t s = 0; s < samples.size(); ++s)
        for (double& v : b[s]) v = samples[s][gsl_rng_uniform_int(rng.get(), samples[s].size())];
      const Statistics sb = statistics(b, log_m, location);
      if (!std::isfinite(sb.alpha_pooled)) continue;
      alphas.push_back(sb.alpha_pooled), slopes.push_back(sb.slope);
    }
  }
  f.n_boot_used = alphas.size();
  // The basic (pivotal) bootstrap interval [2 α̂ − q_hi, 2 α̂ − q_lo]: rescaling by each size's
  // own mean biases α̂ upward at small samples, and the replicates carry the same bias, so the
  // pivot corrects it where the percentile interval would not.
  const Interval q = alphas.size() >= 2 ? percentile_interval(alphas, confidence) : Interval{kNaN, kNaN};
  const Interval a{2 * st.alpha_pooled - q.hi, 2 * st.alpha_pooled - q.lo};
  f.alpha_pooled = {st.alpha_pooled, 0.5 * (a.hi - a.lo), a};
  f.slope_ci = slopes.size() >= 2 ? percentile_interval(slopes, confidence) : Interval{kNaN, kNaN};
  // α = −1/slope for slope < 0; a slope interval that reaches 0 leaves α open above.
  f.scaling_open = !(f.slope_ci.hi < 0);
  if (f.scaling_open) {
    f.alpha_scaling = {kNaN, kNaN, {f.slope_ci.lo < 0 ? -1 / f.slope_ci.lo : kInf, kInf}};
  } else {
    const Interval s{-1 / f.slope_ci.hi, -1 / f.slope_ci.lo};
    f.alpha_scaling = {-1 / f.slope, 0.5 * (s.hi - s.lo), {std::min(s.lo, s.hi), std::max(s.lo, s.hi)}};
  }
  f.agree = f.alpha_pooled.ci.lo <= f.alpha_scaling.ci.hi && f.alpha_scaling.ci.lo <= f.alpha_pooled.ci.hi;
  return f;
}

}  // namespace shields::analysis
