#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shields/analysis/effective_size.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;
using sa::testing::TestRng;

namespace {

struct Profile {
  std::vector<double> depth, force;
};

// f(y) = f0 exp(−y/λ) sampled at y = (i + offset) h, i = 0..n−1.
Profile exponential(double f0, double lambda, double h, int n, double offset) {
  Profile p;
  for (int i = 0; i < n; ++i) {
    const double y = (i + offset) * h;
    p.depth.push_back(y);
    p.force.push_back(f0 * std::exp(-y / lambda));
  }
  return p;
}

}  // namespace

TEST(EffectiveSize, HeffOfExponentialProfileMatchesClosedForm) {
  constexpr double kLambda = 3.0, kH = 0.05;
  constexpr int kN = 400;  // to depth L = 20, where the profile has fallen to e^{−6.7}
  const Profile p = exponential(7.0, kLambda, kH, kN + 1, 0.0);
  const double depth_max = kN * kH;
  const double exact = kLambda * (1.0 - std::exp(-depth_max / kLambda));
  // Trapezoid error: (h²/12) ∫ f'' / f(0) = h² (1 − e^{−L/λ}) / (12 λ).
  const double trapezoid_error =
      kH * kH * (1.0 - std::exp(-depth_max / kLambda)) / (12.0 * kLambda);
  EXPECT_NEAR(sa::effective_height(p.depth, p.force), exact + trapezoid_error, 1e-7);
  EXPECT_DOUBLE_EQ(sa::profile_surface_value(p.depth, p.force), 7.0);
}

TEST(EffectiveSize, HeffFromBinCentresExtrapolatesToSurfaceAndConverges) {
  constexpr double kLambda = 2.0;
  double previous_error = 0.0;
  for (double h : {0.2, 0.1, 0.05}) {
    const int n = static_cast<int>(std::lround(30.0 / h));
    const Profile p = exponential(1.0, kLambda, h, n, 0.5);  // bin centres (i + ½) h
    const double depth_max = p.depth.back();
    const double exact = kLambda * (1.0 - std::exp(-depth_max / kLambda));
    const double error = std::abs(sa::effective_height(p.depth, p.force) - exact);
    // Dominated by the linear extrapolation to the surface: f(0) off by 3h²/(8λ²) relative.
    EXPECT_LT(error, 0.3 * h * h);
    if (previous_error > 0.0) {
      EXPECT_NEAR(previous_error / error, 4.0, 0.5) << "h = " << h;
    }
    previous_error = error;
  }
}

TEST(EffectiveSize, HeffOfLinearProfileIsExactAndIgnoresBinsAboveSurface) {
  // f = 1 − y/4 for y >= 0 (H_eff = 2); the bins above the surface carry no fluid force.
  const std::vector<double> depth{-1.0, -0.5, 0.5, 1.5, 2.5, 3.5, 4.0};
  std::vector<double> force{0.0, 0.0};
  for (std::size_t i = 2; i < depth.size(); ++i) force.push_back(1.0 - depth[i] / 4.0);
  // The surface value comes from the segment that straddles depth 0: (0 + 0.875) / 2.
  EXPECT_DOUBLE_EQ(sa::profile_surface_value(depth, force), 0.4375);
  const std::vector<double> below(depth.begin() + 2, depth.end());
  const std::vector<double> f_below(force.begin() + 2, force.end());
  EXPECT_DOUBLE_EQ(sa::profile_surface_value(below, f_below), 1.0);
  EXPECT_NEAR(sa::effective_height(below, f_below), 2.0, 1e-14);
}

TEST(EffectiveSize, EffectiveWidthAndSize) {
  EXPECT_DOUBLE_EQ(sa::effective_width(4.0, 2.0, 1.0), 4.0 * (1.0 - std::exp(-2.0)));
  EXPECT_NEAR(sa::effective_width(1000.0, 2.0, 1.0), 1000.0, 1e-9);           // W ≫ ξD: W
  EXPECT_NEAR(sa::effective_width(1e-3, 2.0, 1.0), 1e-6 / 2.0, 1e-3 * 5e-7);  // W ≪ ξD: W²/(ξD)
  EXPECT_DOUBLE_EQ(sa::effective_size(4.0, 5.0, 2.0, 0.5),
                   sa::effective_width(4.0, 2.0, 0.5) * 5.0 / 0.25);
}

namespace {

// Θ̄_f = Θ_loc + C M_eff^(−1/α) (+ Gaussian noise of the given relative size).
std::vector<sa::FiniteSizePoint> finite_size_data(double xi, double c, double alpha, double loc,
                                                  double rel_noise, unsigned long seed) {
  TestRng rng(seed);
  std::vector<sa::FiniteSizePoint> pts;
  for (double w : {1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0}) {
    for (double h_eff : {4.0, 12.0}) {
      const double excess = c * std::pow(sa::effective_size(w, h_eff, xi, 1.0), -1.0 / alpha);
      const double se = rel_noise > 0.0 ? rel_noise * excess : 1e-3 * excess;
      pts.push_back({w, h_eff, loc + excess + (rel_noise > 0.0 ? rng.gaussian(se) : 0.0), se});
    }
  }
  return pts;
}

}  // namespace

TEST(EffectiveSize, FiniteSizeFitIsExactOnNoiseFreeData) {
  const auto pts = finite_size_data(3.0, 0.2, 4.0, 0.05, 0.0, 1);
  const sa::FiniteSizeFit fit = sa::fit_finite_size(pts, 4.0, 0.05, 1.0);
  EXPECT_NEAR(fit.xi.value, 3.0, 1e-6);
  EXPECT_NEAR(fit.prefactor.value, 0.2, 1e-7);
  EXPECT_LT(fit.chi2, 1e-12);
  EXPECT_EQ(fit.dof, 12u);
  EXPECT_DOUBLE_EQ(fit.error_scale, 1.0);
}

TEST(EffectiveSize, FiniteSizeFitRecoversXiFromNoisyData) {
  const auto pts = finite_size_data(3.0, 0.2, 4.0, 0.05, 0.02, 7);
  const sa::FiniteSizeFit fit = sa::fit_finite_size(pts, 4.0, 0.05, 1.0);
  EXPECT_NEAR(fit.xi.value, 3.0, 0.6);
  EXPECT_NEAR(fit.prefactor.value, 0.2, 0.02);
  EXPECT_TRUE(fit.xi.ci.contains(3.0)) << fit.xi.ci.lo << " " << fit.xi.ci.hi;
  EXPECT_TRUE(fit.prefactor.ci.contains(0.2)) << fit.prefactor.ci.lo << " " << fit.prefactor.ci.hi;
  EXPECT_LT(fit.xi.ci.hi - fit.xi.ci.lo, 3.0);  // informative, not a blanket interval
  EXPECT_NEAR(fit.chi2 / fit.dof, 1.0, 0.8);    // errors were generated at the given se
  EXPECT_TRUE(fit.xi_resolved);
  EXPECT_EQ(fit.note, "");
}

TEST(EffectiveSize, XiBelowEveryWidthIsAnUpperBoundNotAValue) {
  // ξ = 0.01 D: W_eff = W at every width from 1 to 64, so any smaller ξ fits as well. The
  // least-squares optimum sits anywhere on that flat profile; the interval must say [0, bound].
  const auto pts = finite_size_data(0.01, 0.2, 4.0, 0.05, 0.0, 1);
  const sa::FiniteSizeFit fit = sa::fit_finite_size(pts, 4.0, 0.05, 1.0);
  EXPECT_FALSE(fit.xi_resolved);
  EXPECT_EQ(fit.xi.ci.lo, 0.0);
  EXPECT_GT(fit.xi.ci.hi, 0.01);
  EXPECT_LT(fit.xi.ci.hi, 1.0);  // ξ ~ D would shrink W_eff of the W = D bed by 37 %
  EXPECT_NE(fit.note.find("upper bound only"), std::string::npos) << fit.note;
  EXPECT_EQ(fit.note.find("least χ²"), std::string::npos) << fit.note;  // flat: no minimum
  // The fit reports the limit ξ → 0 it admits: W_eff = W, and C of that limit (exact here).
  EXPECT_EQ(fit.xi.value, 0.0);
  EXPECT_NEAR(fit.prefactor.value, 0.2, 1e-9);
  EXPECT_TRUE(fit.prefactor.ci.contains(0.2)) << fit.prefactor.ci.lo << " " << fit.prefactor.ci.hi;
}

TEST(EffectiveSize, XiUnconstrainedByNoisyDataIsOpenOnBothSides) {
  // Three widths far above ξ with errors as large as the signal: nothing bounds ξ.
  std::vector<sa::FiniteSizePoint> pts;
  for (double w : {20.0, 40.0, 80.0}) pts.push_back({w, 4.0, 0.3 + 0.01 * (w == 40.0), 0.1});
  const sa::FiniteSizeFit fit = sa::fit_finite_size(pts, 2.0, 0.1, 1.0);
  EXPECT_FALSE(fit.xi_resolved);
  EXPECT_EQ(fit.xi.ci.lo, 0.0);
  EXPECT_TRUE(std::isinf(fit.xi.ci.hi));
  EXPECT_NE(fit.note.find("from 0 to ∞"), std::string::npos) << fit.note;
}

TEST(EffectiveSize, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::effective_height({0.0}, {1.0}), "need at least 2 bins");
  EXPECT_INVALID_ARGUMENT(sa::effective_height({0.0, 1.0}, {1.0}), "differ in length");
  EXPECT_INVALID_ARGUMENT(sa::effective_height({1.0, 0.5}, {1.0, 1.0}), "strictly increasing");
  EXPECT_INVALID_ARGUMENT(sa::effective_height({-2.0, -1.0}, {1.0, 1.0}), "below the surface");
  EXPECT_INVALID_ARGUMENT(sa::effective_height({0.0, 1.0}, {0.0, 1.0}), "surface value");
  EXPECT_INVALID_ARGUMENT(sa::effective_width(0.0, 1.0, 1.0), "W = 0 must be positive");
  EXPECT_INVALID_ARGUMENT(sa::effective_width(1.0, -1.0, 1.0), "xi = -1 must be positive");
  const auto pts = finite_size_data(3.0, 0.2, 4.0, 0.05, 0.0, 1);
  EXPECT_INVALID_ARGUMENT(sa::fit_finite_size({pts[0], pts[1]}, 4.0, 0.05, 1.0),
                          "fit_finite_size: need at least 3 points, got 2");
  auto bad = pts;
  bad[3].std_error = 0.0;
  EXPECT_INVALID_ARGUMENT(sa::fit_finite_size(bad, 4.0, 0.05, 1.0), "point 3");
  EXPECT_INVALID_ARGUMENT(sa::fit_finite_size(pts, 0.0, 0.05, 1.0), "alpha = 0 must be positive");
}

// The medium scale's Γ = 0.25 family (docs/reproduction.md): five widths, a poor fit (χ² ≈ 9.7
// for 3 dof) whose minimum lies near ξ = 5 D, yet ξ → 0 stays within the scaled 95 % interval.
// Reference values from an independent scan of χ²(ξ) with C at its weighted least squares.
TEST(EffectiveSize, AnUnresolvedXiStillNamesWhereTheLeastChiSquareLies) {
  const double w[] = {3.125, 6.25, 12.5, 25, 50}, h[] = {3.708, 3.911, 3.866, 3.844, 3.768};
  const double mean[] = {0.93354, 0.63387, 0.55955, 0.48942, 0.48175};
  const double se[] = {0.0651, 0.0323, 0.0291, 0.0164, 0.0110};
  std::vector<sa::FiniteSizePoint> pts;
  for (int i = 0; i < 5; ++i) pts.push_back({w[i], h[i], mean[i], se[i]});
  const sa::FiniteSizeFit fit = sa::fit_finite_size(pts, 4.415, 0.157681, 1.0);
  EXPECT_FALSE(fit.xi_resolved);
  EXPECT_EQ(fit.xi.ci.lo, 0.0);
  EXPECT_NEAR(fit.xi.ci.hi, 31.4, 1.0);  // χ² ≤ 9.7 + t(0.975, 3)² × 9.7 / 3
  EXPECT_NEAR(fit.chi2, 9.7, 0.3);       // the scan: 9.84 at ξ = 5, 10.4 at 3, 15.7 at 10
  EXPECT_NE(fit.note.find("upper bound only"), std::string::npos) << fit.note;
  const auto at = fit.note.find("lies at ξ = ");
  ASSERT_NE(at, std::string::npos) << fit.note;
  const double best = std::stod(fit.note.substr(at + std::string("lies at ξ = ").size()));
  EXPECT_GT(best, 3.0) << fit.note;
  EXPECT_LT(best, 7.0) << fit.note;
}
