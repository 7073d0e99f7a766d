// The custom force of Python's operations (docs/python.md, "Custom forces") in the engine: added
// to each grain's force in the serial and in the threaded back end alike.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../support/model_support.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"

using namespace shields;

// 4000 grains (the threaded back end's size) pushed by a constant force: two threads are
// reproducible bit for bit and follow one thread to the pair sums' round-off, and the force moves
// the bed (its mean velocity differs from the unforced bed's).
TEST(CustomForce, ThreadedBackEndAddsItAsTheSerialOneDoes) {
  const Model m = test::model_with({"system.n=4000", "system.width=250", "model.theta=0.3"});
  const State start = random_placement(m);
  auto run = [&](int threads, bool forced) {
    Simulation sim(m, start);
    sim.set_threads(threads);
    if (forced)
      sim.set_custom_force(std::vector<double>(start.size(), 0.3),
                           std::vector<double>(start.size(), 0.0));
    for (int k = 0; k < 200; ++k) sim.step();
    return sim;
  };
  const Simulation one = run(1, true), a = run(2, true), b = run(2, true), free = run(2, false);
  if (a.threads() < 2) GTEST_SKIP() << "built without OpenMP";
  EXPECT_EQ(a.state().vx, b.state().vx);
  ASSERT_EQ(one.state().id, a.state().id);
  for (std::size_t i = 0; i < a.state().size(); ++i)
    ASSERT_NEAR(one.state().vx[i], a.state().vx[i], 1e-8) << i;
  EXPECT_GT(a.observables().mean_vx - free.observables().mean_vx, 1e-3);
}
