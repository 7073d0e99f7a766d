#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "shields/analysis/stats.hpp"
#include "shields/analysis/weibull.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;

TEST(Stats, MeanStandardDeviationAndErrorOfKnownData) {
  const std::vector<double> x{1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(sa::mean(x), 2.5);
  EXPECT_DOUBLE_EQ(sa::standard_deviation(x), std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(sa::standard_error(x), std::sqrt(5.0 / 3.0) / 2.0);
}

TEST(Stats, QuantilesInterpolateLinearlyBetweenOrderStatistics) {
  const std::vector<double> x{4.0, 1.0, 3.0, 2.0};  // unsorted on purpose
  EXPECT_DOUBLE_EQ(sa::quantile(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(sa::quantile(x, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(sa::quantile(x, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(sa::quantile(x, 1.0), 4.0);
  const std::vector<double> q = sa::quantiles(x, {0.5, 0.75});
  ASSERT_EQ(q.size(), 2u);
  EXPECT_DOUBLE_EQ(q[0], 2.5);
  EXPECT_DOUBLE_EQ(q[1], 3.25);
}

TEST(Stats, PercentileIntervalOfUniformGrid) {
  std::vector<double> r(101);
  std::iota(r.begin(), r.end(), 0.0);
  const sa::Interval ci = sa::percentile_interval(r, 0.95);
  EXPECT_NEAR(ci.lo, 2.5, 1e-12);
  EXPECT_NEAR(ci.hi, 97.5, 1e-12);
}

TEST(Stats, HistogramDensityIsNormalisedOnUnequalBins) {
  const std::vector<double> x{0.0, 0.5, 1.0, 1.5, 2.9, 3.0, -1.0, 7.0};
  const std::vector<double> edges{0.0, 1.0, 3.0};
  const sa::Histogram h = sa::histogram_density(x, edges);
  ASSERT_EQ(h.counts.size(), 2u);
  EXPECT_EQ(h.counts[0], 2u);  // 0.0, 0.5 (1.0 belongs to the next bin)
  EXPECT_EQ(h.counts[1], 4u);  // 1.0, 1.5, 2.9 and the right edge 3.0
  EXPECT_EQ(h.n_inside, 6u);
  EXPECT_EQ(h.n_outside, 2u);
  EXPECT_DOUBLE_EQ(h.density[0], 2.0 / (6.0 * 1.0));
  EXPECT_DOUBLE_EQ(h.density[1], 4.0 / (6.0 * 2.0));
  double integral = 0.0;
  for (std::size_t i = 0; i < h.density.size(); ++i)
    integral += h.density[i] * (edges[i + 1] - edges[i]);
  EXPECT_NEAR(integral, 1.0, 1e-14);
}

TEST(Stats, HistogramDensityMatchesKnownPdf) {
  const sa::WeibullParams p{2.0, 1.0, 0.0};
  const std::vector<double> x = sa::sample_weibull(p, 50000, 11);
  std::vector<double> edges;
  for (int i = 0; i <= 12; ++i) edges.push_back(0.25 * i);
  const sa::Histogram h = sa::histogram_density(x, edges);
  double integral = 0.0;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    const double width = edges[i + 1] - edges[i];
    // Expected bin-averaged density, renormalised to the probability mass inside the edges.
    const double mass = sa::weibull_cdf(edges[i + 1], p) - sa::weibull_cdf(edges[i], p);
    const double expected = mass / (sa::weibull_cdf(edges.back(), p) * width);
    EXPECT_NEAR(h.density[i], expected, 0.03 + 0.05 * expected) << "bin " << i;
    integral += h.density[i] * width;
  }
  EXPECT_NEAR(integral, 1.0, 1e-12);
}

TEST(Stats, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::mean({}), "mean: need at least 1 samples, got 0");
  EXPECT_INVALID_ARGUMENT(sa::standard_error({1.0}), "need at least 2 samples");
  EXPECT_INVALID_ARGUMENT(sa::mean({1.0, NAN}), "is not finite");
  EXPECT_INVALID_ARGUMENT(sa::quantile({1.0, 2.0}, 1.5), "must lie in [0, 1]");
  EXPECT_INVALID_ARGUMENT(sa::histogram_density({1.0}, {0.0, 2.0, 1.0}), "strictly increasing");
  EXPECT_INVALID_ARGUMENT(sa::histogram_density({1.0}, {0.0}), "need at least 2 bin edges");
  EXPECT_INVALID_ARGUMENT(sa::percentile_interval({1.0, 2.0, 3.0}, 1.0), "confidence level");
}
