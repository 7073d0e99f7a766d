// The onset threshold's estimators and diagnostic (onset.hpp, docs/analysis.md §1c) on synthetic
// data of known truth: the study's narrowing (self-averaging) first mobilisations, with truth
// Θ_∞ = 0.44, and weakest-link draws with truth Θ_loc = 0.38.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "shields/analysis/onset.hpp"
#include "test_helpers.hpp"

namespace shields::analysis {
namespace {

using testing::TestRng;

constexpr double kRamp = 0.01;
const std::vector<double> kWidths = {3.125, 6.25, 12.5, 25, 50, 100};

// A run's reported lowest mobilising Θ: the first ramp value at or above its threshold, on the
// ramp Θ_k = 0.01 (1 + r)^k.
FirstMobile on_ramp(double threshold) {
  const double k = std::ceil(std::log(threshold / 0.01) / std::log1p(kRamp) - 1e-12);
  return {0.01 * std::pow(1 + kRamp, k), kRamp};
}

// The study's medium shape: Θ = 0.44 + 0.85/W + 0.5 W^(−1/2) ε (redrawn where <= 0.01).
std::vector<OnsetGroup> narrowing(TestRng& rng, std::size_t runs) {
  std::vector<OnsetGroup> gs;
  for (double w : kWidths) {
    OnsetGroup g{{}, w, w * 10};
    while (g.runs.size() < runs) {
      const double t = 0.44 + 0.85 / w + 0.5 / std::sqrt(w) * rng.gaussian(1.0);
      if (t > 0.01) g.runs.push_back(on_ramp(t));
    }
    gs.push_back(g);
  }
  return gs;
}

// Weakest link: C_M(Θ) = 1 − exp(−M ((Θ − 0.38)/β_1)^α), α = 2.6, β_1 = 1, M = 10 W.
std::vector<OnsetGroup> weakest_link(TestRng& rng, std::size_t runs) {
  std::vector<OnsetGroup> gs;
  for (double w : kWidths) {
    OnsetGroup g{{}, w, w * 10};
    for (std::size_t i = 0; i < runs; ++i) {
      const double e = -std::log(1 - rng.uniform());
      g.runs.push_back(on_ramp(0.38 + std::pow(e / g.size, 1 / 2.6)));
    }
    gs.push_back(g);
  }
  return gs;
}

TEST(OnsetQuantile, DistributionFreeIntervalCoversTheQuantileOfTheThresholds) {
  // Thresholds 0.3 + Exp(mean 0.1): q_0.2 = 0.3 − 0.1 ln 0.8.
  const double truth = 0.3 - 0.1 * std::log(0.8);
  TestRng rng(11);
  for (std::size_t n : {20, 80}) {
    int covered = 0, sets = 300;
    double sum = 0;
    for (int s = 0; s < sets; ++s) {
      std::vector<FirstMobile> runs;
      for (std::size_t i = 0; i < n; ++i) runs.push_back(on_ramp(0.3 - 0.1 * std::log(rng.uniform())));
      const OnsetQuantile q = onset_quantile(runs, 0.2);
      ASSERT_FALSE(q.open_below);
      covered += q.ci.contains(truth);
      sum += q.value;
      EXPECT_LE(q.minimum, q.ci.lo);
    }
    EXPECT_GE(covered, 0.95 * sets) << n << " runs";
    EXPECT_NEAR(sum / sets, truth, 0.01) << n << " runs";  // no drift with n
  }
}

TEST(OnsetQuantile, TooFewRunsGiveABoundAndNoValue) {
  // (1 − 0.1)^10 = 0.35 > 0.025: no order statistic lies below q_0.1 with 95 % confidence.
  std::vector<FirstMobile> runs;
  for (int i = 1; i <= 10; ++i) runs.push_back({0.3 + 0.01 * i, kRamp});
  const OnsetQuantile q = onset_quantile(runs, 0.1);
  EXPECT_TRUE(q.open_below);
  EXPECT_TRUE(std::isnan(q.value));
  EXPECT_EQ(q.ci.lo, 0.0);
  EXPECT_TRUE(std::isfinite(q.ci.hi));
  EXPECT_EQ(q.lower_rank, 0u);
}

TEST(OnsetQuantile, TheRampStepWidensTheIntervalByOneStep) {
  std::vector<FirstMobile> runs;
  for (int i = 1; i <= 40; ++i) runs.push_back({0.3 + 0.005 * i, 0.02});
  const OnsetQuantile exact_steps = onset_quantile(
      [&] {
        auto r = runs;
        for (auto& x : r) x.ramp_fraction = 0;
        return r;
      }(),
      0.2);
  const OnsetQuantile q = onset_quantile(runs, 0.2);
  EXPECT_EQ(q.upper_rank, exact_steps.upper_rank);
  EXPECT_DOUBLE_EQ(q.ci.hi, exact_steps.ci.hi);
  EXPECT_DOUBLE_EQ(q.ci.lo, exact_steps.ci.lo / 1.02);
  EXPECT_LT(q.value, exact_steps.value);  // the middles of the steps
}

TEST(OnsetQuantile, RefusesBadInput) {
  EXPECT_INVALID_ARGUMENT(onset_quantile({}, 0.1), "runs");
  EXPECT_INVALID_ARGUMENT(onset_quantile({{0.3, kRamp}}, 1.5), "quantile");
  EXPECT_INVALID_ARGUMENT(onset_quantile({{-0.3, kRamp}}, 0.1), "positive finite");
  EXPECT_INVALID_ARGUMENT(onset_quantile({{NAN, kRamp}}, 0.1), "positive finite");
}

TEST(SizeLimit, RecoversAnExactLimitAndRefusesTooFewSizes) {
  std::vector<SizeLimitPoint> pts;
  for (double w : kWidths) pts.push_back({w, 0.44 + 0.85 / w, 0.01});
  const SizeLimitFit f = fit_size_limit(pts);
  EXPECT_NEAR(f.limit.value, 0.44, 1e-6);
  EXPECT_NEAR(f.exponent, 1.0, 1e-4);
  EXPECT_NEAR(f.amplitude, 0.85, 1e-4);
  EXPECT_LT(f.limit.ci.lo, 0.44);
  EXPECT_GT(f.limit.ci.hi, 0.44);
  EXPECT_FALSE(f.open_below || f.open_above);
  pts.resize(3);
  EXPECT_INVALID_ARGUMENT(fit_size_limit(pts), "sizes");
  EXPECT_INVALID_ARGUMENT(fit_size_limit({{1, 0.4, 0}, {2, 0.4, 0.1}, {3, 0.4, 0.1}, {4, 0.4, 0.1}}),
                          "positive se");
}

TEST(OnsetDiagnosis, NarrowingRunsAreSelfAveragingAndGiveTheirLimit) {
  TestRng rng(5);
  for (const auto& [runs, sets] : {std::pair<std::size_t, int>{20, 100}, {100, 30}}) {
    int chosen = 0, covered = 0, limit_covered = 0;
    double sum = 0;
    for (int s = 0; s < sets; ++s) {
      const OnsetDiagnosis d = diagnose_onset(narrowing(rng, runs));
      ASSERT_TRUE(d.limit.has_value()) << d.limit_note;
      limit_covered += d.limit->limit.ci.contains(0.44);  // the estimator alone
      if (d.model != OnsetModel::self_averaging) continue;
      ++chosen;
      ASSERT_TRUE(d.resolved) << d.reason;
      EXPECT_EQ(d.method, "size_limit_of_means");
      EXPECT_GE(d.theta_0.value, 0.0);
      covered += d.theta_0.ci.contains(0.44);
      sum += d.theta_0.value;
    }
    EXPECT_GE(chosen, 0.9 * sets) << runs << " runs per size";
    EXPECT_GE(covered, 0.9 * chosen) << runs << " runs per size";
    EXPECT_GE(limit_covered, 0.9 * sets) << runs << " runs per size";
    EXPECT_NEAR(sum / chosen, 0.44, runs == 20 ? 0.02 : 0.01) << runs << " runs per size";
  }
}

TEST(OnsetDiagnosis, WeakestLinkRunsGiveTheCollapseLocation) {
  TestRng rng(9);
  const int sets = 100;
  int chosen = 0, covered = 0, location_covered = 0;
  for (int s = 0; s < sets; ++s) {
    const OnsetDiagnosis d = diagnose_onset(weakest_link(rng, 20));
    ASSERT_TRUE(d.collapse.has_value()) << d.collapse_note;
    location_covered += d.collapse->location_ci.contains(0.38);
    if (d.model != OnsetModel::weakest_link) continue;
    ++chosen;
    ASSERT_TRUE(d.resolved) << d.reason;
    EXPECT_EQ(d.method, "weakest_link_location");
    covered += d.theta_0.ci.contains(0.38);
  }
  EXPECT_GE(chosen, 0.9 * sets);
  EXPECT_GE(covered, 0.9 * chosen);
  EXPECT_GE(location_covered, 0.9 * sets);
}

// The study's old estimator on the narrowing data: the collapse location is far from the truth,
// which is why the diagnostic exists.
TEST(OnsetDiagnosis, TheCollapseLocationMissesSelfAveragingRuns) {
  TestRng rng(21);
  int covered = 0;
  const int sets = 20;
  for (int s = 0; s < sets; ++s) {
    const OnsetDiagnosis d = diagnose_onset(narrowing(rng, 20));
    if (d.collapse && !d.collapse->location_open_below)
      covered += d.collapse->location_ci.contains(0.44);
  }
  EXPECT_LE(covered, sets / 4);
}

// Θ_0 >= 0 is physics, not data: a limit whose interval reaches below 0 is a bound (Θ_0 <= the
// interval's upper end), never a value, whatever its point estimate.
TEST(OnsetDiagnosis, AnIntervalReachingBelowZeroGivesABoundNotAValue) {
  TestRng rng(17);
  int reaching = 0, resolved = 0;
  for (int s = 0; s < 60; ++s) {
    std::vector<OnsetGroup> gs;  // narrowing runs near Θ = 0, few per size: wide limits
    for (double w : kWidths) {
      OnsetGroup g{{}, w, w * 10};
      while (g.runs.size() < 6) {
        const double t = 0.1 + 0.85 / w + 0.5 / std::sqrt(w) * rng.gaussian(1.0);
        if (t > 0.01) g.runs.push_back(on_ramp(t));
      }
      gs.push_back(g);
    }
    const OnsetDiagnosis d = diagnose_onset(gs);
    if (d.resolved) {
      ++resolved;
      EXPECT_GT(d.theta_0.ci.lo, 0.0) << d.reason;
    }
    if (d.model != OnsetModel::self_averaging || !d.limit || d.limit->limit.ci.lo > 0) continue;
    ++reaching;
    EXPECT_FALSE(d.resolved) << d.reason;
    EXPECT_TRUE(std::isnan(d.theta_0.value)) << d.reason;
    EXPECT_NE(d.reason.find("bound only"), std::string::npos) << d.reason;
    if (!d.limit->open_above) {
      EXPECT_DOUBLE_EQ(d.theta_0.ci.hi, d.limit->limit.ci.hi);
    }
  }
  EXPECT_GE(reaching, 5);  // the case this test is about occurs
  std::printf("%d of 60 sets self-averaging with a limit reaching below 0; %d resolved\n",
              reaching, resolved);
}

TEST(OnsetDiagnosis, AnUnresolvedChoiceNeverGivesAValue) {
  // Three sizes of identical, flat samples: the test cannot reject, the limit needs 4 sizes.
  std::vector<OnsetGroup> gs;
  TestRng rng(3);
  for (double w : {10.0, 20.0, 40.0}) {
    OnsetGroup g{{}, w, w};
    for (int i = 0; i < 6; ++i) g.runs.push_back({0.2 + 0.3 * rng.uniform(), kRamp});
    gs.push_back(g);
  }
  const OnsetDiagnosis d = diagnose_onset(gs);
  if (!d.resolved) {
    EXPECT_TRUE(std::isnan(d.theta_0.value)) << d.reason;
  }
  EXPECT_FALSE(d.reason.empty());
  // Data of no model: every size the same distribution (no narrowing, no fall) is undecided.
  int undecided = 0;
  for (int s = 0; s < 50; ++s) {
    std::vector<OnsetGroup> flat;
    for (double w : kWidths) {
      OnsetGroup g{{}, w, 10 * w};
      for (int i = 0; i < 30; ++i) g.runs.push_back(on_ramp(0.3 + 0.2 * rng.uniform()));
      flat.push_back(g);
    }
    const OnsetDiagnosis f = diagnose_onset(flat);
    undecided += f.model == OnsetModel::undecided;
    if (f.model == OnsetModel::undecided) {
      EXPECT_TRUE(std::isnan(f.theta_0.value));
    }
  }
  EXPECT_GE(undecided, 40);
  // Two sizes: no decision at all.
  gs.pop_back();
  const OnsetDiagnosis two = diagnose_onset(gs);
  EXPECT_EQ(two.model, OnsetModel::undecided);
  EXPECT_FALSE(two.resolved);
  EXPECT_TRUE(std::isnan(two.theta_0.value));
}

}  // namespace
}  // namespace shields::analysis
