// The collapse fit of a family and the onset threshold Θ_0 (weibull_collapse.hpp) on synthetic
// draws from the model they assume: a weakest-link Weibull family, β_s = β_1 M_s^(−1/α).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "shields/analysis/stats.hpp"
#include "shields/analysis/weibull.hpp"
#include "shields/analysis/weibull_collapse.hpp"
#include "test_helpers.hpp"
#include <gsl/gsl_rng.h>

namespace sa = shields::analysis;

namespace {

// A family like the study's: Θ_loc = 0.4, α = 2.5, sizes M = 25 … 400 (W = 3 … 50 at H_eff 8),
// β_1 chosen so that the largest system fails 0.03 above the location.
constexpr double kAlpha = 2.5, kLoc = 0.4;
const std::vector<double> kSizes{25, 50, 100, 200, 400};
const double kBeta1 = 0.03 * std::pow(400.0, 1.0 / kAlpha);

std::vector<sa::WeibullGroup> family(std::size_t per_size, unsigned long seed,
                                     bool weakest_link = true) {
  std::vector<sa::WeibullGroup> g;
  for (std::size_t s = 0; s < kSizes.size(); ++s) {
    // Without the weakest link every size has the scale of the middle one.
    const double beta = kBeta1 * std::pow(weakest_link ? kSizes[s] : 100.0, -1.0 / kAlpha);
    g.push_back({sa::sample_weibull({kAlpha, beta, kLoc}, per_size, seed * 31 + s), kSizes[s]});
  }
  return g;
}

}  // namespace

// One group at a given location is the two-parameter maximum likelihood of weibull.hpp.
TEST(WeibullCollapse, OneGroupAtAGivenLocationIsTheTwoParameterFit) {
  const std::vector<double> x = sa::sample_weibull({2.0, 0.05, 0.1}, 60, 3);
  const sa::WeibullFit ref = sa::fit_weibull_fixed_location(x, 0.1, {0, 1});
  const sa::WeibullCollapseFit f = sa::fit_weibull_collapse({{x, 1.0}}, 0.1);
  EXPECT_NEAR(f.alpha, ref.estimate.alpha, 1e-9);
  EXPECT_NEAR(f.beta_unit, ref.estimate.beta, 1e-9);
  EXPECT_NEAR(f.log_likelihood, ref.log_likelihood, 1e-8);
  EXPECT_EQ(f.lr_dof, 0u);
  // The profile interval's ends lie where ℓ has fallen by χ²_1(0.95)/2 = 1.9207.
  for (double a : {f.alpha_ci.lo, f.alpha_ci.hi}) {
    const double beta = [&] {
      double s = 0;
      for (double v : x) s += std::pow(v - 0.1, a);
      return std::pow(s / x.size(), 1.0 / a);
    }();
    EXPECT_NEAR(ref.log_likelihood - sa::weibull_log_likelihood(x, {a, beta, 0.1}), 1.9207, 1e-3);
  }
}

// Sizes enter as M_s: scaling every size by one factor changes β_1 only.
TEST(WeibullCollapse, OnlyRatiosOfSizesMatter) {
  std::vector<sa::WeibullGroup> g = family(20, 5), h = g;
  for (auto& s : h) s.size *= 7.0;
  const sa::WeibullCollapseFit a = sa::fit_weibull_collapse(g, std::nullopt);
  const sa::WeibullCollapseFit b = sa::fit_weibull_collapse(h, std::nullopt);
  EXPECT_NEAR(a.alpha, b.alpha, 1e-7 * a.alpha);
  EXPECT_NEAR(a.location, b.location, 1e-8);
  EXPECT_NEAR(b.beta_unit, a.beta_unit * std::pow(7.0, 1.0 / a.alpha), 1e-6 * b.beta_unit);
  EXPECT_NEAR(a.lr_statistic, b.lr_statistic, 1e-6);
}

// Recovery, 95 % coverage of the profile intervals and no drift of the estimate with the number
// of runs per size (20, 40, 80), location given and fitted.
TEST(WeibullCollapse, RecoversTruthCoversItAndDoesNotDriftWithN) {
  constexpr int kSets = 100;
  for (std::size_t per : {20u, 40u, 80u}) {
    int hit_a = 0, hit_af = 0, hit_l = 0;
    std::vector<double> alpha, alpha_f, loc;
    for (int s = 0; s < kSets; ++s) {
      const auto g = family(per, 1000 * per + s);
      const sa::WeibullCollapseFit fixed = sa::fit_weibull_collapse(g, kLoc);
      const sa::WeibullCollapseFit fit = sa::fit_weibull_collapse(g, std::nullopt);
      hit_a += fixed.alpha_ci.contains(kAlpha);
      hit_af += fit.alpha_ci.contains(kAlpha);
      hit_l += fit.location_ci.contains(kLoc);
      alpha.push_back(fixed.alpha), alpha_f.push_back(fit.alpha), loc.push_back(fit.location);
    }
    std::printf("%zu runs per size: coverage α %d, α (Θ_loc fitted) %d, Θ_loc %d of %d; mean α %.3f, "
                "%.3f, mean Θ_loc %.4f\n",
                per, hit_a, hit_af, hit_l, kSets, sa::mean(alpha), sa::mean(alpha_f), sa::mean(loc));
    // Binomial(100, 0.95): 88 or more with probability 0.998.
    EXPECT_GE(hit_a, 88) << per;
    EXPECT_GE(hit_af, 88) << per;
    EXPECT_GE(hit_l, 88) << per;
    EXPECT_LE(hit_a, 100);
    // The mean estimate within a few of its own standard errors of the truth at every n.
    EXPECT_NEAR(sa::mean(alpha), kAlpha, 0.05 * kAlpha) << per;
    EXPECT_NEAR(sa::mean(alpha_f), kAlpha, 0.1 * kAlpha) << per;
    EXPECT_NEAR(sa::mean(loc), kLoc, 0.004) << per;
  }
}

// The likelihood-ratio test of β_s = β_1 M_s^(−1/α) against a free β per size: it rejects at its
// level under the null, and rejects a family whose scale does not shrink with size.
TEST(WeibullCollapse, LikelihoodRatioTestHasItsLevelAndPower) {
  constexpr int kSets = 200;
  int rejected_null = 0, rejected_alt = 0;
  for (int s = 0; s < kSets; ++s) {
    const sa::WeibullCollapseFit f = sa::fit_weibull_collapse(family(20, 7000 + s), kLoc);
    EXPECT_EQ(f.lr_dof, 4u);
    EXPECT_GE(f.free_log_likelihood, f.log_likelihood);
    rejected_null += f.lr_p_value < 0.05;
    const sa::WeibullCollapseFit g =
        sa::fit_weibull_collapse(family(20, 9000 + s, false), kLoc);
    rejected_alt += g.lr_p_value < 0.05;
  }
  std::printf("LR test: rejected %d of %d under the null, %d of %d without the scaling\n",
              rejected_null, kSets, rejected_alt, kSets);
  // Binomial(200, 0.05): 3 … 19 with probability 0.99.
  EXPECT_GE(rejected_null, 3);
  EXPECT_LE(rejected_null, 19);
  EXPECT_GE(rejected_alt, 190);
}

// Θ_0 from the lowest mobilising Θ: the fitted location converges to the truth and its interval
// covers it, while the sample minimum, kept as a bound, falls as runs are added.
TEST(OnsetThreshold, ConvergesWhereTheMinimumFalls) {
  constexpr int kSets = 100;
  std::vector<double> mean_est, mean_min;
  for (std::size_t per : {10u, 40u, 120u}) {
    int hit = 0;
    std::vector<double> est, mins;
    for (int s = 0; s < kSets; ++s) {
      const sa::OnsetThreshold t = sa::estimate_onset_threshold(family(per, 50000 + 1000 * per + s));
      hit += t.theta_0.ci.contains(kLoc);
      EXPECT_LE(t.theta_0.ci.hi, t.sample_minimum);
      est.push_back(t.theta_0.value), mins.push_back(t.sample_minimum);
    }
    std::printf("%zu runs per size: Θ_0 covered %d of %d, mean Θ_0 %.4f, mean minimum %.4f\n", per,
                hit, kSets, sa::mean(est), sa::mean(mins));
    EXPECT_GE(hit, 88) << per;
    mean_est.push_back(sa::mean(est)), mean_min.push_back(sa::mean(mins));
  }
  for (double m : mean_est) EXPECT_NEAR(m, kLoc, 0.004);
  // The minimum of 5 × n draws sits above the location and falls toward it with n.
  EXPECT_GT(mean_min[0], mean_min[1]);
  EXPECT_GT(mean_min[1], mean_min[2]);
  EXPECT_GT(mean_min[0] - kLoc, 2.0 * std::abs(mean_est[0] - kLoc));
}

TEST(WeibullCollapse, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_collapse({}, 0.0), "need at least 1 groups");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_collapse({{{0.5}, 1.0}}, 0.0),
                          "need at least 2 samples in group 0");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_collapse({{{0.5, 0.6, 0.7}, -1.0}}, 0.0),
                          "group 0 has size -1: sizes must be positive");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_collapse({{{0.5, 0.6, 0.7}, 1.0}}, 0.55),
                          "sample 0.5 of group 0 is not above the location 0.55");
  EXPECT_INVALID_ARGUMENT(sa::fit_weibull_collapse({{{0.5, 0.6, 0.7, 0.8}, 1.0}}, std::nullopt),
                          "need at least 5 samples");
}

namespace shields::analysis {
namespace {

// ξ profiled jointly with the collapse: draws of the weakest-link law with M_s = W_eff H, W_eff =
// W (1 − e^(−W/ξ)), ξ = 5, over the study's widths.
TEST(WeibullCollapseXi, ProfilesXiJointlyAndCoversIt) {
  const std::vector<double> widths = {3.125, 6.25, 12.5, 25, 50, 100};
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 77);
  const int sets = 30;
  int covered = 0, resolved = 0;
  for (int s = 0; s < sets; ++s) {
    std::vector<WeibullGroup> g;
    for (double w : widths) {
      const double m = -std::expm1(-w / 5.0) * w * 4.0;
      WeibullGroup gr{{}, 4.0};
      for (int i = 0; i < 40; ++i)
        gr.samples.push_back(0.38 + std::pow(-std::log(1 - gsl_rng_uniform(r)) / m, 1 / 2.6));
      g.push_back(gr);
    }
    const XiCollapseFit f = fit_weibull_collapse_xi(g, widths, 0.38);
    covered += f.xi_ci.contains(5.0);
    resolved += f.xi_resolved;
    if (!f.xi_resolved) EXPECT_TRUE(std::isnan(f.xi));
    EXPECT_NEAR(f.fit.alpha, 2.6, 0.8);
  }
  gsl_rng_free(r);
  EXPECT_GE(covered, 0.85 * sets);
  EXPECT_GE(resolved, sets / 2);
}

TEST(WeibullCollapseXi, RefusesOneWidth) {
  std::vector<WeibullGroup> g = {{{0.5, 0.6, 0.7}, 1.0}, {{0.5, 0.6, 0.8}, 1.0}};
  EXPECT_THROW(fit_weibull_collapse_xi(g, {10.0, 10.0}, 0.3), std::invalid_argument);
  EXPECT_THROW(fit_weibull_collapse_xi(g, {10.0}, 0.3), std::invalid_argument);
}

}  // namespace
}  // namespace shields::analysis
