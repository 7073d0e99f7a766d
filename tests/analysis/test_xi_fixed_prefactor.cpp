// ξ with the prefactor fixed from the large systems (fit_xi_fixed_prefactor) on synthetic
// finite-size data drawn from the model: Θ̄_f − Θ_loc = C M_eff^(−1/α) plus Gaussian error of
// the mean of n runs, widths 3.125 … 200 at two fill heights.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "shields/analysis/effective_size.hpp"
#include "shields/analysis/stats.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;
using sa::testing::TestRng;

namespace {

constexpr double kXi = 5.0, kAlpha = 2.5, kLoc = 0.4, kC = 0.25;

std::vector<sa::FiniteSizePoint> sizes(std::size_t runs, unsigned long seed) {
  TestRng rng(seed);
  std::vector<sa::FiniteSizePoint> pts;
  for (double w : {3.125, 6.25, 12.5, 25.0, 50.0, 100.0, 200.0})
    for (double h : {2.5, 4.0}) {
      const double e = kC * std::pow(sa::effective_size(w, h, kXi, 1.0), -1.0 / kAlpha);
      const double se = 0.4 * e / std::sqrt(static_cast<double>(runs));  // spread 0.4 (Θ̄ − Θ_loc)
      pts.push_back({w, h, kLoc + e + rng.gaussian(se), se});
    }
  return pts;
}

}  // namespace

TEST(XiFixedPrefactor, RecoversXiCoversItAndDoesNotDriftWithN) {
  constexpr int kSets = 100;
  for (std::size_t runs : {20u, 80u}) {
    int hit = 0;
    std::vector<double> xi, c;
    for (int s = 0; s < kSets; ++s) {
      const sa::FixedPrefactorXiFit f =
          sa::fit_xi_fixed_prefactor(sizes(runs, 1000 * runs + s), kAlpha, kLoc, 1.0);
      EXPECT_EQ(f.n_prefactor, 2u);
      EXPECT_EQ(f.prefactor_width, 200.0);
      EXPECT_EQ(f.dof, 11u);
      hit += f.xi.ci.contains(kXi);
      xi.push_back(f.xi.value), c.push_back(f.prefactor.value);
    }
    EXPECT_GE(hit, 88) << runs;
    std::printf("%zu runs per size: ξ covered %d of %d, median ξ %.3f, mean C %.4f\n", runs, hit,
                kSets, sa::quantile(xi, 0.5), sa::mean(c));
    EXPECT_NEAR(sa::quantile(xi, 0.5), kXi, 0.1 * kXi) << runs;
    EXPECT_NEAR(sa::mean(c), kC, 0.02 * kC) << runs;
  }
}

// With every width far above ξ D, ζ = 1 everywhere and only an upper bound is left.
TEST(XiFixedPrefactor, WidthsFarAboveXiGiveAnUpperBoundOnly) {
  std::vector<sa::FiniteSizePoint> pts;
  for (double w : {100.0, 200.0, 400.0})
    pts.push_back({w, 3.0, kLoc + kC * std::pow(w * 3.0, -1.0 / kAlpha), 1e-4});
  const sa::FixedPrefactorXiFit f = sa::fit_xi_fixed_prefactor(pts, kAlpha, kLoc, 1.0);
  EXPECT_FALSE(f.xi_resolved);
  EXPECT_EQ(f.xi.ci.lo, 0.0);
  EXPECT_TRUE(std::isfinite(f.xi.ci.hi));
  EXPECT_NE(f.note.find("upper bound only"), std::string::npos) << f.note;
}

TEST(XiFixedPrefactor, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(
      sa::fit_xi_fixed_prefactor({{10, 3, 0.5, 0.01}, {20, 3, 0.45, 0.01}}, kAlpha, kLoc, 1.0),
      "need at least 2 points below the largest width");
  EXPECT_INVALID_ARGUMENT(sa::fit_xi_fixed_prefactor(
                              {{10, 3, 0.3, 0.01}, {20, 3, 0.45, 0.01}, {40, 3, 0.42, 0.01}},
                              kAlpha, kLoc, 1.0),
                          "point 0: the mean 0.3 is not above the location 0.4");
}
