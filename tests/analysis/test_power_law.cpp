#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shields/analysis/power_law.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;
using sa::testing::TestRng;

namespace {

struct Data {
  std::vector<double> x, y;
};

// y = A |x − x_c|^(−k) · exp(ε), ε ~ N(0, sigma): multiplicative scatter, as for run times.
Data synthetic(double a, double k, double xc, sa::PowerLawSide side, double sigma,
               unsigned long seed, int n = 25) {
  TestRng rng(seed);
  Data d;
  for (int i = 0; i < n; ++i) {
    // Distances from 0.002 to 0.06 on a log grid: two decades towards the divergence.
    const double dist = 0.002 * std::pow(30.0, static_cast<double>(i) / (n - 1));
    const double x = side == sa::PowerLawSide::below ? xc - dist : xc + dist;
    d.x.push_back(x);
    d.y.push_back(a * std::pow(dist, -k) * std::exp(rng.gaussian(sigma)));
  }
  return d;
}

}  // namespace

TEST(PowerLaw, ModelEvaluatesOnItsSideOnly) {
  EXPECT_NEAR(sa::power_law(0.09, 2.0, 1.0, 0.1, sa::PowerLawSide::below), 200.0, 1e-10);
  EXPECT_TRUE(std::isnan(sa::power_law(0.11, 2.0, 1.0, 0.1, sa::PowerLawSide::below)));
  EXPECT_NEAR(sa::power_law(0.11, 2.0, 1.0, 0.1, sa::PowerLawSide::above), 200.0, 1e-10);
}

TEST(PowerLaw, FixedCriticalIsExactOnNoiseFreeData) {
  const Data d = synthetic(3.0, 1.7, 0.1, sa::PowerLawSide::below, 0.0, 1);
  const sa::PowerLawFit fit = sa::fit_power_law_fixed(d.x, d.y, 0.1, sa::PowerLawSide::below);
  EXPECT_NEAR(fit.exponent.value, 1.7, 1e-10);
  EXPECT_NEAR(fit.amplitude.value, 3.0, 1e-9);
  EXPECT_LT(fit.exponent.std_error, 1e-9);
  EXPECT_FALSE(fit.critical_fitted);
  EXPECT_EQ(fit.dof, 23u);
}

TEST(PowerLaw, FixedCriticalRecoversExponentFromNoisyStoppingTimes) {
  const Data d = synthetic(3.0, 1.7, 0.1, sa::PowerLawSide::below, 0.1, 2);
  const sa::PowerLawFit fit = sa::fit_power_law_fixed(d.x, d.y, 0.1, sa::PowerLawSide::below);
  EXPECT_NEAR(fit.exponent.value, 1.7, 0.1);
  EXPECT_TRUE(fit.exponent.ci.contains(1.7)) << fit.exponent.ci.lo << " " << fit.exponent.ci.hi;
  EXPECT_TRUE(fit.amplitude.ci.contains(3.0)) << fit.amplitude.ci.lo << " " << fit.amplitude.ci.hi;
  EXPECT_NEAR(fit.log_residual_rms, 0.1, 0.04);  // recovers the scatter it was given
}

// The covariance-based 95% interval must cover the true exponent in about 95% of data sets.
TEST(PowerLaw, FixedCriticalIntervalHasNominalCoverage) {
  constexpr int kSets = 200;
  int hits = 0;
  for (int s = 0; s < kSets; ++s) {
    const Data d = synthetic(3.0, 1.7, 0.1, sa::PowerLawSide::below, 0.2, 100 + s, 8);
    hits +=
        sa::fit_power_law_fixed(d.x, d.y, 0.1, sa::PowerLawSide::below).exponent.ci.contains(1.7);
  }
  EXPECT_GE(hits, 181);  // Binomial(200, 0.95): 181..200 with probability > 0.99
  EXPECT_LE(hits, 198);  // an interval that always covers is too wide
}

TEST(PowerLaw, FittedCriticalRecoversAllParametersBelow) {
  const Data d = synthetic(3.0, 1.7, 0.1, sa::PowerLawSide::below, 0.05, 3, 30);
  const sa::PowerLawFit fit = sa::fit_power_law(d.x, d.y, sa::PowerLawSide::below);
  EXPECT_TRUE(fit.critical_fitted);
  EXPECT_EQ(fit.dof, 27u);
  EXPECT_GT(fit.critical.value, d.x.back());
  EXPECT_NEAR(fit.critical.value, 0.1, 0.001);
  EXPECT_NEAR(fit.exponent.value, 1.7, 0.2);
  EXPECT_TRUE(fit.critical.ci.contains(0.1)) << fit.critical.ci.lo << " " << fit.critical.ci.hi;
  EXPECT_TRUE(fit.exponent.ci.contains(1.7)) << fit.exponent.ci.lo << " " << fit.exponent.ci.hi;
  EXPECT_TRUE(fit.amplitude.ci.contains(3.0)) << fit.amplitude.ci.lo << " " << fit.amplitude.ci.hi;
  EXPECT_GT(fit.critical.std_error, 0.0);
}

TEST(PowerLaw, FittedCriticalRecoversMobilisationTimeAbove) {
  const Data d = synthetic(0.5, 1.2, 0.04, sa::PowerLawSide::above, 0.05, 4, 30);
  const sa::PowerLawFit fit = sa::fit_power_law(d.x, d.y, sa::PowerLawSide::above);
  EXPECT_LT(fit.critical.value, d.x.front());
  EXPECT_NEAR(fit.critical.value, 0.04, 0.001);
  EXPECT_NEAR(fit.exponent.value, 1.2, 0.15);
  EXPECT_TRUE(fit.critical.ci.contains(0.04)) << fit.critical.ci.lo << " " << fit.critical.ci.hi;
  EXPECT_TRUE(fit.exponent.ci.contains(1.2)) << fit.exponent.ci.lo << " " << fit.exponent.ci.hi;
  // The fitted curve goes through the data (within the scatter).
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    EXPECT_NEAR(std::log(sa::power_law(fit, d.x[i]) / d.y[i]), 0.0, 0.2);
  }
}

TEST(PowerLaw, NoiseFreeFittedCriticalIsExact) {
  const Data d = synthetic(0.5, 1.2, 0.04, sa::PowerLawSide::above, 0.0, 5);
  const sa::PowerLawFit fit = sa::fit_power_law(d.x, d.y, sa::PowerLawSide::above);
  EXPECT_NEAR(fit.critical.value, 0.04, 1e-7);
  EXPECT_NEAR(fit.exponent.value, 1.2, 1e-5);
  EXPECT_NEAR(fit.amplitude.value, 0.5, 1e-4);
}

TEST(PowerLaw, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law_fixed({0.05, 0.06}, {1.0, 2.0}, 0.1, sa::PowerLawSide::below),
      "fit_power_law_fixed: need at least 3 points, got 2");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law_fixed({0.05, 0.06, 0.07}, {1.0, 0.0, 2.0}, 0.1, sa::PowerLawSide::below),
      "y[1] = 0 must be positive");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law_fixed({0.05, 0.06, 0.12}, {1.0, 2.0, 3.0}, 0.1, sa::PowerLawSide::below),
      "x[2] = 0.12 is not strictly below x_c = 0.1");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law_fixed({0.05, 0.06, 0.07}, {1.0, 2.0, 3.0}, 0.06, sa::PowerLawSide::above),
      "not strictly above x_c");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law({0.05, 0.06, 0.07}, {1.0, 2.0, 3.0}, sa::PowerLawSide::below),
      "fit_power_law: need at least 4 points, got 3");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law({0.05, 0.06, 0.07, 0.08}, {1.0, 2.0, 3.0}, sa::PowerLawSide::below),
      "differ in length");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_power_law({0.05, 0.05, 0.05, 0.05}, {1.0, 2.0, 3.0, 4.0}, sa::PowerLawSide::below),
      "all x are equal");
}
