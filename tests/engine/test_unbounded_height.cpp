#include <gtest/gtest.h>

#include "../support/support.hpp"

using namespace shields;

// No top boundary: a grain thrown arbitrarily high costs no memory and still interacts correctly.
TEST(UnboundedHeight, GrainsFarAboveTheBedNeedNoMemoryAndStillCollide) {
  const Model m = test::model_with({"system.n=4", "system.width=10", "model.theta=0"});
  // Two touching grains near y = 1e9 and two on the wall.
  Simulation sim(m, test::make_state(10, {{2, 1e9, 0, 0, 0},
                                          {2.9, 1e9, 0, 0, 0},
                                          {5, 0.5, 0, 0, 0},
                                          {8, 0.7, 0, 0, 1}}));
  sim.step();
  const State& s = sim.state();
  int high = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.y[i] > 1e8) {
      ++high;
      EXPECT_GT(std::abs(s.vx[i]), 0.0) << "the high pair pushes apart";
    }
  EXPECT_EQ(high, 2);
  EXPECT_LE(sim.neighbor_list().pair_count(), 6u);
}
