#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "shields/kernels/lens.hpp"
#include "shields/kernels/lens_table.hpp"
#include "lens_table_check.hpp"

using namespace shields::kernels;

// A spread of size ratios over system.size_ratio's range [1, 10] (the model's own:
// tests/model/test_model.cpp).
TEST(LensTable, MatchesClosedFormForEverySpeciesPair) {
  for (const double ratio : {1.0, 1.2, 2.0, 3.0}) test::expect_tables_match_closed_form(ratio);
}

TEST(LensTable, ExactAtAndBeyondTheEnds) {
  const double R = 1.9, r = 0.7;
  const LensTable t(R, r);
  EXPECT_EQ(t((R + r) * (R + r)), 0.0);
  EXPECT_EQ(t(9.0), 0.0);
  EXPECT_EQ(t(0.0), std::numbers::pi * r * r);
  EXPECT_EQ(t((R - r) * (R - r)), std::numbers::pi * r * r);
  // Near tangency from outside the sliver area (4 sqrt(2)/3) sqrt(R r/(R+r)) h^{3/2}.
  for (double h : {1e-3, 1e-6}) {
    const double d = R + r - h;
    const double sliver = 4 * std::sqrt(2.0) / 3 * std::sqrt(R * r / (R + r)) * std::pow(h, 1.5);
    EXPECT_NEAR(t(d * d), sliver, 2e-3 * sliver) << "h=" << h;
  }
}

TEST(LensTable, LongDoubleClosedFormAgreesWithDouble) {
  for (double d = 0.0; d < 3.0; d += 0.0137)
    EXPECT_NEAR(static_cast<double>(lens_area_long(1.9, 0.5, d)), lens_area(1.9, 0.5, d), 4e-16);
}
