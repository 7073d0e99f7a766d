// The pooled rescaled shape and the across-size scaling (rescaled_shape.hpp, docs/analysis.md
// §1d) on synthetic truth: weakest-link data give one α by both readings; sizes that share one
// scale (no weakest-link scaling) give the within-size shape, and a scaling left open.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shields/analysis/rescaled_shape.hpp"
#include "test_helpers.hpp"

namespace shields::analysis {
namespace {

using testing::TestRng;

std::vector<WeibullGroup> draw(TestRng& rng, bool scaling, std::size_t runs) {
  std::vector<WeibullGroup> gs;
  for (double m : {31.25, 62.5, 125.0, 250.0, 500.0, 1000.0}) {
    WeibullGroup g{{}, m};
    const double beta = scaling ? std::pow(m, -1 / 2.6) : 0.1;
    for (std::size_t i = 0; i < runs; ++i)
      g.samples.push_back(0.38 + beta * std::pow(-std::log(1 - rng.uniform()), 1 / 2.6));
    gs.push_back(g);
  }
  return gs;
}

TEST(RescaledShape, WeakestLinkDataGiveOneShapeByBothReadings) {
  TestRng rng(41);
  const int sets = 60;
  int pooled = 0, scaling = 0, agree = 0;
  for (int s = 0; s < sets; ++s) {
    const RescaledShapeFit f = fit_rescaled_shape(draw(rng, true, 20), 0.38, 0.95, 200);
    pooled += f.alpha_pooled.ci.contains(2.6);
    scaling += f.alpha_scaling.ci.contains(2.6);
    agree += f.agree;
    EXPECT_EQ(f.n_samples, 120u);
  }
  EXPECT_GE(pooled, 0.88 * sets);
  EXPECT_GE(scaling, 0.88 * sets);
  EXPECT_GE(agree, 0.9 * sets);
}

TEST(RescaledShape, SizesWithoutTheScalingKeepTheShapeAndLeaveTheScalingOpen) {
  TestRng rng(43);
  const int sets = 30;
  int pooled = 0, open = 0;
  for (int s = 0; s < sets; ++s) {
    const RescaledShapeFit f = fit_rescaled_shape(draw(rng, false, 20), 0.38, 0.95, 200);
    pooled += f.alpha_pooled.ci.contains(2.6);
    open += f.scaling_open;
    if (f.scaling_open) EXPECT_TRUE(std::isnan(f.alpha_scaling.value));
  }
  EXPECT_GE(pooled, 0.85 * sets);
  EXPECT_GE(open, 0.85 * sets);
}

TEST(RescaledShape, RefusesBadInput) {
  EXPECT_INVALID_ARGUMENT(fit_rescaled_shape({{{0.5, 0.6, 0.7}, 1.0}}, 0.3), "sizes");
  EXPECT_INVALID_ARGUMENT(fit_rescaled_shape({{{0.5, 0.6, 0.7}, 1.0}, {{0.5, 0.6}, 2.0}}, 0.3),
                          "samples in size 1");
  EXPECT_INVALID_ARGUMENT(fit_rescaled_shape({{{0.5, 0.6, 0.7}, 1.0}, {{0.2, 0.6, 0.7}, 2.0}}, 0.3),
                          "not above the location");
  EXPECT_INVALID_ARGUMENT(fit_rescaled_shape({{{0.5, 0.6, 0.7}, 1.0}, {{0.5, 0.6, 0.8}, 1.0}}, 0.3),
                          "same");
}

}  // namespace
}  // namespace shields::analysis
