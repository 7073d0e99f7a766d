// Power laws on per-x replica means (replica_power_law.hpp) on synthetic replicas drawn from the
// model: y = A (x_c − x)^(−k) times log-normal scatter of mean one, ten replicas per x.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "shields/analysis/replica_power_law.hpp"
#include "shields/analysis/stats.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;
using sa::testing::TestRng;

namespace {

constexpr double kA = 20.0, kK = 1.5, kXc = 0.4, kSigma = 0.3;

// Replicas at x = 0.20, 0.22, … 0.38; an x within `censor_within` of x_c gets `censored`
// replicas that never ended.
std::vector<sa::ReplicaPoint> replicas(std::size_t per_x, unsigned long seed, double k = kK,
                                       std::size_t group = 0, std::size_t censored = 0,
                                       double censor_within = 0.0) {
  TestRng rng(seed);
  std::vector<sa::ReplicaPoint> pts;
  for (int j = 0; j < 10; ++j) {
    sa::ReplicaPoint p{0.2 + 0.02 * j, {}, 0, group};
    for (std::size_t r = 0; r < per_x; ++r)
      p.y.push_back(kA * std::pow(kXc - p.x, -k) *
                    std::exp(rng.gaussian(kSigma) - 0.5 * kSigma * kSigma));
    if (kXc - p.x < censor_within) p.censored = censored;
    pts.push_back(p);
  }
  return pts;
}

}  // namespace

// Recovery and coverage with x_c given and fitted, and no drift with the replicas per x.
TEST(ReplicaPowerLaw, RecoversCoversAndDoesNotDrift) {
  constexpr int kSets = 100;
  for (std::size_t per : {10u, 40u}) {
    int hit_k = 0, hit_kf = 0, hit_xc = 0;
    std::vector<double> k_fixed, k_fitted;
    for (int s = 0; s < kSets; ++s) {
      const auto pts = replicas(per, 100 * per + s);
      const sa::ReplicaPowerLawFit a =
          sa::fit_replica_power_law(pts, sa::PowerLawSide::below, sa::Estimate{kXc, 0, {kXc, kXc}});
      const sa::ReplicaPowerLawFit b =
          sa::fit_replica_power_law(pts, sa::PowerLawSide::below, std::nullopt);
      hit_k += a.exponent.ci.contains(kK);
      hit_kf += b.exponent.ci.contains(kK);
      hit_xc += b.critical.ci.contains(kXc);
      k_fixed.push_back(a.exponent.value), k_fitted.push_back(b.exponent.value);
      EXPECT_EQ(a.n_points, 10u);
    }
    std::printf("%zu replicas: coverage k %d (x_c given), k %d and x_c %d (fitted) of %d; mean k "
                "%.3f, %.3f\n",
                per, hit_k, hit_kf, hit_xc, kSets, sa::mean(k_fixed), sa::mean(k_fitted));
    EXPECT_GE(hit_k, 88) << per;
    EXPECT_GE(hit_kf, 88) << per;
    EXPECT_GE(hit_xc, 88) << per;
    EXPECT_NEAR(sa::mean(k_fixed), kK, 0.03) << per;
    EXPECT_NEAR(sa::mean(k_fitted), kK, 0.1) << per;
  }
}

// The censoring rule: an x with a replica that never ended is left out and counted.
TEST(ReplicaPowerLaw, LeavesOutCensoredMeansAndCountsThem) {
  const auto pts = replicas(10, 3, kK, 0, 2, 0.05);  // x = 0.36, 0.38: two replicas censored
  const sa::ReplicaPowerLawFit f =
      sa::fit_replica_power_law(pts, sa::PowerLawSide::below, std::nullopt);
  EXPECT_EQ(f.n_points, 8u);
  EXPECT_EQ(f.n_excluded_points, 2u);
  EXPECT_EQ(f.n_censored_runs, 4u);
  EXPECT_FALSE(f.means.back().used);
  EXPECT_NE(f.means.back().why.find("2 of 12 replicas did not end"), std::string::npos);
  EXPECT_TRUE(f.exponent.ci.contains(kK));
}

// x_c from a boundary with an interval: the exponent's interval grows to hold every x_c in it.
TEST(ReplicaPowerLaw, PropagatesTheIntervalOfAGivenCritical) {
  const auto pts = replicas(10, 11);
  const sa::ReplicaPowerLawFit fixed = sa::fit_replica_power_law(
      pts, sa::PowerLawSide::below, sa::Estimate{kXc, 0, {kXc, kXc}});
  const sa::ReplicaPowerLawFit wide = sa::fit_replica_power_law(
      pts, sa::PowerLawSide::below, sa::Estimate{kXc, 0.01, {0.39, 0.41}});
  EXPECT_NEAR(wide.exponent.value, fixed.exponent.value, 1e-12);
  EXPECT_LT(wide.exponent.ci.lo, fixed.exponent.ci.lo - 0.05);
  EXPECT_GT(wide.exponent.ci.hi, fixed.exponent.ci.hi + 0.05);
  // Points within the interval (x = 0.38 < 0.39 stays, none above) are beyond it.
  const sa::ReplicaPowerLawFit cut = sa::fit_replica_power_law(
      pts, sa::PowerLawSide::below, sa::Estimate{0.375, 0.01, {0.37, 0.38}});
  EXPECT_EQ(cut.n_points, 9u);
}

// Beds fitted together: the F test keeps its level when the curves are the same and rejects
// beds whose exponents differ.
TEST(ReplicaPowerLaw, SamenessTestHasItsLevelAndPower) {
  constexpr int kSets = 200;
  int rej_same = 0, rej_diff = 0;
  for (int s = 0; s < kSets; ++s) {
    auto same = replicas(10, 5000 + s, kK, 0);
    for (auto p : replicas(10, 7000 + s, kK, 1)) same.push_back(p);
    auto diff = replicas(10, 9000 + s, kK, 0);
    for (auto p : replicas(10, 11000 + s, 2.2, 1)) diff.push_back(p);
    const sa::Estimate xc{kXc, 0, {kXc, kXc}};
    const auto a = sa::fit_replica_power_law(same, sa::PowerLawSide::below, xc);
    const auto b = sa::fit_replica_power_law(diff, sa::PowerLawSide::below, xc);
    EXPECT_EQ(a.n_groups, 2u);
    EXPECT_EQ(a.same_dof1, 2u);
    rej_same += a.same_p < 0.05;
    rej_diff += b.same_p < 0.05;
  }
  std::printf("sameness test: rejected %d of %d alike, %d of %d different\n", rej_same, kSets,
              rej_diff, kSets);
  EXPECT_GE(rej_same, 3);
  EXPECT_LE(rej_same, 19);
  EXPECT_GE(rej_diff, 195);
}

// y = y_0 + A (x − x_c)^(−k) with y_0 fitted: recovery and coverage of k and y_0.
TEST(OffsetPowerLaw, RecoversOffsetAndExponent) {
  constexpr int kSets = 100;
  int hit_k = 0, hit_0 = 0;
  std::vector<double> ks;
  for (int s = 0; s < kSets; ++s) {
    TestRng rng(300 + s);
    std::vector<double> x, y, se;
    for (int j = 0; j < 8; ++j) {
      const double xv = 0.42 + 0.02 * j, truth = 30.0 + 2.0 * std::pow(xv - 0.4, -1.2);
      x.push_back(xv), se.push_back(0.05 * truth), y.push_back(truth + rng.gaussian(0.05 * truth));
    }
    const sa::OffsetPowerLawFit f = sa::fit_offset_power_law(x, y, se, 0.4, sa::PowerLawSide::above);
    hit_k += f.exponent.ci.contains(1.2);
    hit_0 += f.offset.ci.contains(30.0);
    ks.push_back(f.exponent.value);
  }
  std::printf("offset fit: coverage k %d, y_0 %d of %d\n", hit_k, hit_0, kSets);
  EXPECT_GE(hit_k, 88);
  EXPECT_GE(hit_0, 88);
  EXPECT_NEAR(sa::quantile(ks, 0.5), 1.2, 0.1);
}

TEST(ReplicaPowerLaw, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::fit_replica_power_law({{0.1, {1, 2}}, {0.2, {2, 3}}},
                                                    sa::PowerLawSide::below, std::nullopt),
                          "need at least 4 usable means");
  EXPECT_INVALID_ARGUMENT(
      sa::fit_replica_power_law({}, sa::PowerLawSide::below, sa::Estimate{0.4, 0, {0.5, 0.3}}),
      "x_c and its interval must be finite");
  EXPECT_INVALID_ARGUMENT(sa::fit_offset_power_law({0.1, 0.2, 0.3, 0.5}, {1, 2, 3, 4},
                                                   {1, 1, 1, 1}, 0.4, sa::PowerLawSide::below),
                          "x[3] = 0.5 is not strictly on the data side");
}
