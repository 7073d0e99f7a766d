#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shields/analysis/phase_boundary.hpp"
#include "test_helpers.hpp"

namespace sa = shields::analysis;
using sa::testing::TestRng;

TEST(PhaseBoundary, SeparatedClassesGiveGapMidpoint) {
  // Θ of protocol-A runs: stopped (false) below, never stopped (true) above; order is irrelevant.
  const std::vector<double> theta{0.3, 0.1, 0.5, 0.2, 0.4};
  const std::vector<bool> never_stopped{false, false, true, false, true};
  const sa::PhaseBoundary b = sa::estimate_phase_boundary(theta, never_stopped);
  EXPECT_EQ(b.method, sa::BoundaryMethod::gap_midpoint);
  EXPECT_STREQ(sa::to_string(b.method), "gap_midpoint");
  EXPECT_DOUBLE_EQ(b.location, 0.35);
  EXPECT_DOUBLE_EQ(b.std_error, 0.05);
  EXPECT_DOUBLE_EQ(b.low_side_max, 0.3);
  EXPECT_DOUBLE_EQ(b.high_side_min, 0.4);
  EXPECT_EQ(b.n_low, 3u);
  EXPECT_EQ(b.n_high, 2u);
  EXPECT_TRUE(std::isnan(b.logistic_width));
}

TEST(PhaseBoundary, BothOutcomesAtOneValueGiveTie) {
  const std::vector<double> x{0.1, 0.2, 0.3, 0.3, 0.4};
  const std::vector<bool> high{false, false, false, true, true};
  const sa::PhaseBoundary b = sa::estimate_phase_boundary(x, high);
  EXPECT_EQ(b.method, sa::BoundaryMethod::tie);
  EXPECT_DOUBLE_EQ(b.location, 0.3);
  EXPECT_NEAR(b.std_error, 0.1, 1e-15);  // half of 0.4 − 0.2
}

// Symmetric under x -> 7 − x with the outcomes swapped, so the 50% point is exactly 3.5.
TEST(PhaseBoundary, SymmetricOverlapGivesCentreByLogistic) {
  const std::vector<double> x{1, 2, 3, 4, 5, 6};
  const std::vector<bool> high{false, false, true, false, true, true};
  const sa::PhaseBoundary b = sa::estimate_phase_boundary(x, high);
  EXPECT_EQ(b.method, sa::BoundaryMethod::logistic);
  EXPECT_NEAR(b.location, 3.5, 1e-6);
  EXPECT_GT(b.std_error, 0.0);
  EXPECT_GT(b.logistic_width, 0.0);
}

TEST(PhaseBoundary, LogisticFitRecoversBoundaryAndSolvesScoreEquations) {
  constexpr double kBoundary = 0.6, kWidth = 0.05;
  TestRng rng(2024);
  std::vector<double> x;
  std::vector<bool> high;
  for (int i = 0; i < 400; ++i) {
    const double xi = rng.uniform();
    x.push_back(xi);
    high.push_back(rng.uniform() < 1.0 / (1.0 + std::exp(-(xi - kBoundary) / kWidth)));
  }
  const sa::PhaseBoundary b = sa::estimate_phase_boundary(x, high);
  ASSERT_EQ(b.method, sa::BoundaryMethod::logistic);
  EXPECT_LT(std::abs(b.location - kBoundary), 2.5 * b.std_error);
  EXPECT_LT(b.std_error, 0.02);
  EXPECT_GT(b.std_error, 0.002);
  EXPECT_NEAR(b.logistic_width, kWidth, 3.0 * b.logistic_width_se);
  // Maximum likelihood: Σ (p_i − y_i) = 0 and Σ (p_i − y_i) x_i = 0.
  double s0 = 0.0, s1 = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double p = 1.0 / (1.0 + std::exp(-(x[i] - b.location) / b.logistic_width));
    s0 += p - (high[i] ? 1.0 : 0.0);
    s1 += (p - (high[i] ? 1.0 : 0.0)) * x[i];
  }
  EXPECT_NEAR(s0, 0.0, 1e-5);
  EXPECT_NEAR(s1, 0.0, 1e-5);
}

TEST(PhaseBoundary, BadInputThrowsInvalidArgument) {
  EXPECT_INVALID_ARGUMENT(sa::estimate_phase_boundary({0.1, 0.2}, {false, false}),
                          "need runs with both outcomes (got 2 false, 0 true)");
  EXPECT_INVALID_ARGUMENT(sa::estimate_phase_boundary({0.1, 0.2}, {false}), "differ in length");
  EXPECT_INVALID_ARGUMENT(sa::estimate_phase_boundary({0.1}, {false}), "need at least 2 runs");
  EXPECT_INVALID_ARGUMENT(sa::estimate_phase_boundary({0.1, 0.2, 0.3}, {true, false, false}),
                          "the outcomes decrease with x");
  EXPECT_INVALID_ARGUMENT(sa::estimate_phase_boundary({0.2, 0.2}, {true, false}), "same x");
}
