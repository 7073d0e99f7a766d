// The censored power law on individual replicas (censored_power_law.hpp, docs/analysis.md §2c) on
// synthetic data of known truth: t = A (x_c − x)^(−k) e^(σ ε), replicas that pass the horizon
// censored there, against the fit on replica means of the same data.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shields/analysis/censored_power_law.hpp"
#include "shields/analysis/replica_power_law.hpp"
#include "shields/analysis/stats.hpp"
#include "test_helpers.hpp"

namespace shields::analysis {
namespace {

using testing::TestRng;

constexpr double kA = 2.0, kK = 2.5, kXc = 0.4, kSigma = 0.5, kHorizon = 1500;

struct Sets {
  std::vector<CensoredReplicas> censored;
  std::vector<ReplicaPoint> means;
};

// Ten replicas at each of eight Θ below x_c; near x_c most replicas pass the horizon.
Sets draw(TestRng& rng) {
  Sets s;
  for (double x = 0.20; x < 0.385; x += 0.025) {
    CensoredReplicas c{x, {}, {}};
    ReplicaPoint m{x, {}, 0, 0};
    for (int i = 0; i < 10; ++i) {
      const double t = kA * std::pow(kXc - x, -kK) * std::exp(kSigma * rng.gaussian(1.0));
      if (t > kHorizon) {
        c.horizons.push_back(kHorizon);
        ++m.censored;
      } else {
        c.y.push_back(t);
        m.y.push_back(t);
      }
    }
    s.censored.push_back(c);
    s.means.push_back(m);
  }
  return s;
}

TEST(CensoredPowerLaw, RecoversTheExponentWithCoverageAndBeatsTheMeansFit) {
  TestRng rng(17);
  const int sets = 100;
  int covered_given = 0, covered_propagated = 0, wider = 0, censored_runs = 0;
  std::vector<double> k_given, k_means;
  for (int s = 0; s < sets; ++s) {
    const Sets d = draw(rng);
    const CensoredPowerLawFit g =
        fit_censored_power_law(d.censored, PowerLawSide::below, Estimate{kXc, 0, {kXc, kXc}});
    covered_given += g.exponent.ci.contains(kK);
    k_given.push_back(g.exponent.value);
    censored_runs += static_cast<int>(g.n_censored);
    // x_c = 0.4 known within [0.39, 0.41] (as Θ_c is): its interval propagated.
    const CensoredPowerLawFit p =
        fit_censored_power_law(d.censored, PowerLawSide::below, Estimate{kXc, 0.01, {0.39, 0.41}});
    covered_propagated += p.exponent.ci.contains(kK);
    wider += p.exponent.ci.hi - p.exponent.ci.lo > g.exponent.ci.hi - g.exponent.ci.lo;
    try {
      k_means.push_back(fit_replica_power_law(d.means, PowerLawSide::below,
                                              Estimate{kXc, 0, {kXc, kXc}})
                            .exponent.value);
    } catch (const std::exception&) {
    }
  }
  EXPECT_GT(censored_runs, 5 * sets);  // the data are censored near x_c
  EXPECT_GE(covered_given, 0.9 * sets);
  EXPECT_GE(covered_propagated, 0.9 * sets);
  EXPECT_EQ(wider, sets);
  EXPECT_NEAR(mean(k_given), kK, 0.05);  // no bias from the censoring
  ASSERT_GE(k_means.size(), 50u);
  EXPECT_LT(standard_deviation(k_given), 0.75 * standard_deviation(k_means))
      << "censored sd " << standard_deviation(k_given) << ", means sd "
      << standard_deviation(k_means);
}

TEST(CensoredPowerLaw, AFittedCriticalPointCoversOrSaysItHasNoMaximum) {
  TestRng rng(29);
  const int sets = 20;
  int fitted = 0, covered = 0;
  for (int s = 0; s < sets; ++s) {
    const Sets d = draw(rng);
    try {
      const CensoredPowerLawFit f =
          fit_censored_power_law(d.censored, PowerLawSide::below, std::nullopt);
      ++fitted;
      EXPECT_TRUE(f.critical_fitted);
      covered += f.exponent.ci.contains(kK) && f.critical.ci.contains(kXc);
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("give x_c"), std::string::npos) << e.what();
    }
  }
  EXPECT_GE(fitted, sets / 2);
  EXPECT_GE(covered, 0.9 * fitted);
}

TEST(CensoredPowerLaw, WithoutCensoringIsTheLeastSquaresLineOfTheLogs) {
  // No censoring: the ML line of ln y on ln(x_c − x) is ordinary least squares.
  std::vector<CensoredReplicas> pts;
  std::vector<double> u, l;
  TestRng rng(3);
  for (double x : {0.1, 0.2, 0.3, 0.35}) {
    CensoredReplicas c{x, {}, {}};
    for (int i = 0; i < 5; ++i) {
      c.y.push_back(std::pow(kXc - x, -1.5) * std::exp(0.3 * rng.gaussian(1.0)));
      u.push_back(std::log(kXc - x)), l.push_back(std::log(c.y.back()));
    }
    pts.push_back(c);
  }
  const double mu = mean(u), ml = mean(l);
  double sul = 0, suu = 0;
  for (std::size_t i = 0; i < u.size(); ++i) sul += (u[i] - mu) * (l[i] - ml), suu += (u[i] - mu) * (u[i] - mu);
  const CensoredPowerLawFit f =
      fit_censored_power_law(pts, PowerLawSide::below, Estimate{kXc, 0, {kXc, kXc}});
  EXPECT_NEAR(f.exponent.value, -sul / suu, 1e-7);
  EXPECT_NEAR(std::log(f.amplitude.value), ml - sul / suu * mu, 1e-7);
  EXPECT_EQ(f.n_censored, 0u);
}

TEST(CensoredPowerLaw, RefusesBadInputAndTooFewPoints) {
  const Estimate xc{0.4, 0, {0.4, 0.4}};
  EXPECT_INVALID_ARGUMENT(fit_censored_power_law({{0.3, {-1.0}, {}}}, PowerLawSide::below, xc),
                          "not positive and finite");
  EXPECT_INVALID_ARGUMENT(fit_censored_power_law({{0.3, {1.0}, {0.0}}}, PowerLawSide::below, xc),
                          "horizon");
  EXPECT_INVALID_ARGUMENT(
      fit_censored_power_law({{0.1, {1.0, 2.0}, {}}, {0.2, {3.0, 4.0}, {}}}, PowerLawSide::below, xc),
      "needs >= 3 values of x");
  // Points on the wrong side of x_c are not used.
  EXPECT_INVALID_ARGUMENT(fit_censored_power_law({{0.5, {1.0, 2.0}, {}}, {0.6, {3.0}, {}},
                                                  {0.7, {1.0}, {}}},
                                                 PowerLawSide::below, xc),
                          "got 0 and 0");
}

}  // namespace
}  // namespace shields::analysis
