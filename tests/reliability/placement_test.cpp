// engine/placement.cpp: the placement grid stays bounded whatever the width.
#include <gtest/gtest.h>

#include "reliability.hpp"
#include "shields/engine/placement.hpp"

using namespace shields;

TEST(ReliabilityPlacement, HugeFiniteWidthPlacesEveryGrainInsideTheBox) {
  // The grid once had W / D_l columns: 1e12 of them here.
  // Wider than a configuration may ask for (Model::from_params stops at 1e6): the placement
  // alone.
  Model m = test::model_with({"system.n=30"});
  m.width = 1e12;
  const State s = random_placement(m);
  ASSERT_EQ(s.size(), 30u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_GE(s.x[i], 0.0);
    EXPECT_LT(s.x[i], 1e12);
    EXPECT_GT(s.y[i], 0.0);
  }
}

TEST(ReliabilityPlacement, OrdinaryBoxesStillPlaceWithoutOverlap) {
  // The cap leaves ordinary boxes on cells of one large diameter; no two grains overlap.
  const Model m = test::model_with({"system.n=200", "system.width=20", "system.seed=4"});
  const State s = random_placement(m);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      double dx = s.x[i] - s.x[j];
      dx -= s.width * std::nearbyint(dx / s.width);
      const double dy = s.y[i] - s.y[j];
      const double d = 0.5 * (m.species[s.species[i]].diameter + m.species[s.species[j]].diameter);
      EXPECT_GE(dx * dx + dy * dy, d * d * (1 - 1e-12)) << i << " " << j;
    }
}
