#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "shields/analysis/weibull.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;

namespace {

// Failure Shields numbers of the order seen in the model: Θ_loc = 0.05, β = 0.03, α = 2.5.
const sa::WeibullParams kTruth{2.5, 0.03, 0.05};
constexpr std::size_t kN = 200;

}  // namespace

TEST(Weibull, CdfMeanAndLogLikelihoodMatchClosedForms) {
  const sa::WeibullParams p{2.0, 0.5, 1.0};
  EXPECT_DOUBLE_EQ(sa::weibull_cdf(1.0, p), 0.0);
  EXPECT_DOUBLE_EQ(sa::weibull_cdf(0.5, p), 0.0);
  EXPECT_NEAR(sa::weibull_cdf(1.5, p), 1.0 - std::exp(-1.0), 1e-15);
  EXPECT_NEAR(sa::weibull_mean(p), 1.0 + 0.5 * std::sqrt(M_PI) / 2.0, 1e-12);  // Γ(3/2) = √π/2
  // ln f(1.5) = ln(α/β) + (α−1) ln(1) − 1 = ln 4 − 1.
  EXPECT_NEAR(sa::weibull_log_likelihood({1.5}, p), std::log(4.0) - 1.0, 1e-14);
}

TEST(Weibull, FixedLocationFitRecoversShapeAndScale) {
  const std::vector<double> x = sa::sample_weibull(kTruth, kN, 42);
  const sa::WeibullFit fit = sa::fit_weibull_fixed_location(x, kTruth.location, {500, 7});
  EXPECT_FALSE(fit.location_fitted);
  EXPECT_EQ(fit.n_samples, kN);
  EXPECT_EQ(fit.n_boot_used, 500u);
  EXPECT_NEAR(fit.estimate.alpha, kTruth.alpha, 0.15 * kTruth.alpha);
  EXPECT_NEAR(fit.estimate.beta, kTruth.beta, 0.08 * kTruth.beta);
  EXPECT_TRUE(fit.alpha_ci.contains(kTruth.alpha)) << fit.alpha_ci.lo << " " << fit.alpha_ci.hi;
  EXPECT_TRUE(fit.beta_ci.contains(kTruth.beta)) << fit.beta_ci.lo << " " << fit.beta_ci.hi;
  EXPECT_TRUE(fit.alpha_ci.contains(fit.estimate.alpha));
  EXPECT_DOUBLE_EQ(fit.location_ci.lo, kTruth.location);
  EXPECT_DOUBLE_EQ(fit.location_ci.hi, kTruth.location);
}

TEST(Weibull, FixedLocationFitIsTheLikelihoodMaximum) {
  const std::vector<double> x = sa::sample_weibull(kTruth, kN, 3);
  const sa::WeibullFit fit = sa::fit_weibull_fixed_location(x, kTruth.location, {0, 1});
  EXPECT_NEAR(fit.log_likelihood, sa::weibull_log_likelihood(x, fit.estimate), 1e-9);
  // Score equation for β: β^α = mean((x − loc)^α).
  double mean_power = 0.0;
  for (double v : x) mean_power += std::pow(v - kTruth.location, fit.estimate.alpha) / kN;
  EXPECT_NEAR(std::pow(fit.estimate.beta, fit.estimate.alpha) / mean_power, 1.0, 1e-9);
  for (double da : {-1e-3, 1e-3}) {
    for (double db : {-1e-3, 1e-3}) {
      sa::WeibullParams q = fit.estimate;
      q.alpha *= 1.0 + da;
      q.beta *= 1.0 + db;
      EXPECT_LT(sa::weibull_log_likelihood(x, q), fit.log_likelihood);
    }
  }
  EXPECT_TRUE(std::isnan(fit.alpha_ci.lo));  // n_boot = 0: no interval
}

TEST(Weibull, NonparametricBootstrapContainsTruth) {
  const std::vector<double> x = sa::sample_weibull(kTruth, kN, 42);
  const sa::WeibullFit fit = sa::fit_weibull_fixed_location(
      x, kTruth.location, {500, 9, sa::BootstrapKind::nonparametric, 0.95});
  EXPECT_TRUE(fit.alpha_ci.contains(kTruth.alpha)) << fit.alpha_ci.lo << " " << fit.alpha_ci.hi;
  EXPECT_TRUE(fit.beta_ci.contains(kTruth.beta)) << fit.beta_ci.lo << " " << fit.beta_ci.hi;
}

// Over many independent data sets the 95% interval must cover the truth about 95% of the time:
// a broken interval (too narrow, or centred wrongly) fails this.
TEST(Weibull, FixedLocationIntervalsHaveNominalCoverage) {
  constexpr int kSets = 60;
  int alpha_hits = 0, beta_hits = 0;
  for (int s = 0; s < kSets; ++s) {
    const std::vector<double> x = sa::sample_weibull(kTruth, 100, 1000 + s);
    const sa::WeibullFit fit = sa::fit_weibull_fixed_location(x, kTruth.location, {200, 5000u + s});
    alpha_hits += fit.alpha_ci.contains(kTruth.alpha);
    beta_hits += fit.beta_ci.contains(kTruth.beta);
  }
  // Binomial(60, 0.95): 51..60 holds with probability > 0.99.
  EXPECT_GE(alpha_hits, 51);
  EXPECT_GE(beta_hits, 51);
}

TEST(Weibull, ThreeParameterFitRecoversShapeScaleAndLocation) {
  const std::vector<double> x = sa::sample_weibull(kTruth, kN, 1);
  const sa::WeibullFit fit = sa::fit_weibull(x, {300, 7});
  EXPECT_TRUE(fit.location_fitted);
  EXPECT_LT(fit.estimate.location, *std::min_element(x.begin(), x.end()));
  EXPECT_NEAR(fit.estimate.alpha, kTruth.alpha, 0.25 * kTruth.alpha);
  EXPECT_NEAR(fit.estimate.beta, kTruth.beta, 0.2 * kTruth.beta);
  EXPECT_NEAR(fit.estimate.location, kTruth.location, 0.2 * kTruth.beta);
  EXPECT_TRUE(fit.alpha_ci.contains(kTruth.alpha)) << fit.alpha_ci.lo << " " << fit.alpha_ci.hi;
  EXPECT_TRUE(fit.beta_ci.contains(kTruth.beta)) << fit.beta_ci.lo << " " << fit.beta_ci.hi;
  EXPECT_TRUE(fit.location_ci.contains(kTruth.location))
      << fit.location_ci.lo << " " << fit.location_ci.hi;
  EXPECT_GE(fit.n_boot_used, 270u);
  // Freeing the location can only raise the maximum likelihood.
  const sa::WeibullFit fixed = sa::fit_weibull_fixed_location(x, kTruth.location, {0, 1});
  EXPECT_GE(fit.log_likelihood, fixed.log_likelihood);
  const sa::WeibullFit at_fitted = sa::fit_weibull_fixed_location(x, fit.estimate.location, {0, 1});
  EXPECT_NEAR(at_fitted.log_likelihood, fit.log_likelihood, 1e-9);
}

TEST(Weibull, BootstrapIsDeterministicGivenSeed) {
  const std::vector<double> x = sa::sample_weibull(kTruth, 50, 5);
  const sa::WeibullFit a = sa::fit_weibull_fixed_location(x, kTruth.location, {100, 17});
  const sa::WeibullFit b = sa::fit_weibull_fixed_location(x, kTruth.location, {100, 17});
  const sa::WeibullFit c = sa::fit_weibull_fixed_location(x, kTruth.location, {100, 18});
  EXPECT_EQ(a.alpha_ci.lo, b.alpha_ci.lo);
  EXPECT_EQ(a.alpha_ci.hi, b.alpha_ci.hi);
  EXPECT_NE(a.alpha_ci.lo, c.alpha_ci.lo);
  EXPECT_EQ(sa::sample_weibull(kTruth, 3, 9), sa::sample_weibull(kTruth, 3, 9));
}

TEST(Weibull, EmpiricalCdfUsesMedianRanks) {
  const sa::EmpiricalCdf cdf = sa::empirical_cdf({0.3, 0.1, 0.2, 0.4});
  ASSERT_EQ(cdf.x.size(), 4u);
  EXPECT_EQ(cdf.x, (std::vector<double>{0.1, 0.2, 0.3, 0.4}));
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(cdf.probability[i], (static_cast<double>(i + 1) - 0.3) / 4.4);
  }
}

TEST(Weibull, KolmogorovSmirnovStatistic) {
  // Exponential (α = 1, β = 1): D = max over i of max(C(x_i) − (i−1)/n, i/n − C(x_i)).
  const sa::WeibullParams exp1{1.0, 1.0, 0.0};
  const std::vector<double> x{0.5, 1.0, 2.0};
  double d = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double c = 1.0 - std::exp(-x[i]);
    d = std::max({d, c - i / 3.0, (i + 1) / 3.0 - c});
  }
  EXPECT_NEAR(sa::ks_statistic(x, exp1), d, 1e-15);
  // A fitted sample is close to its fit; a wrong model is far from it.
  const std::vector<double> s = sa::sample_weibull(kTruth, kN, 42);
  const sa::WeibullFit fit = sa::fit_weibull_fixed_location(s, kTruth.location, {0, 1});
  EXPECT_LT(sa::ks_statistic(s, fit.estimate), 1.36 / std::sqrt(static_cast<double>(kN)));
  EXPECT_GT(sa::ks_statistic(s, {2.5, 0.06, 0.05}), 0.3);
}

TEST(Weibull, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_fixed_location({0.1, 0.2}, 0.0),
                          "fit_weibull_fixed_location: need at least 3 samples, got 2");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_fixed_location({0.1, 0.2, 0.05, 0.3}, 0.05),
                          "sample x[2] = 0.05 is not above the location 0.05");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_fixed_location({0.1, 0.1, 0.1}, 0.0),
                          "all samples are equal");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull({0.1, 0.2, 0.3, 0.4}),
                          "fit_weibull: need at least 5 samples");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_fixed_location({0.1, 0.2, 0.3}, 0.0, {5, 1}),
                          "n_boot = 5");
  EXPECT_INVALID_ARGUMENT(sa::weibull_log_likelihood({0.1}, {1.0, 1.0, 0.2}),
                          "not above the location");
  EXPECT_INVALID_ARGUMENT(sa::weibull_cdf(1.0, {-1.0, 1.0, 0.0}),
                          "alpha and beta must be positive");
  EXPECT_INVALID_ARGUMENT(sa::empirical_cdf({}), "need at least 1 samples");
}
