#include <gtest/gtest.h>

#include <numbers>

#include "../support/support.hpp"
#include "shields/kernels/lens.hpp"

using namespace shields;
using shields::test::make_state;
using shields::test::model_with;

TEST(Phi, IsolatedGrainsMatchModelSanityValues) {
  const Model m = model_with({"system.n=2", "system.width=20"});
  // Far apart, far from the wall.
  Simulation sim(m, make_state(20, {{1, 50, 0, 0, 0}, {11, 50, 0, 0, 1}}));
  const auto& phi = sim.phi();
  const State& s = sim.state();
  // A lone grain covers its own φ circle of radius D_i/2 + D_l: φ = (D_i/2)² / (D_i/2 + D_l)².
  const double r = m.size_ratio;  // the table's default
  for (std::size_t i = 0; i < 2; ++i) {
    if (s.species[i] == 0) EXPECT_NEAR(phi[i], 1.0 / ((1 + 2 * r) * (1 + 2 * r)), 1e-15);
    else EXPECT_NEAR(phi[i], r * r / ((3 * r) * (3 * r)), 1e-15);
  }
  // docs/model.md §4's sanity values at its size ratio: 0.069 (small) and 1/9 (large).
  EXPECT_NEAR(phi[s.species[0] == 0 ? 0 : 1], 0.069, 5e-4);
  EXPECT_NEAR(phi[s.species[0] == 0 ? 1 : 0], 1.0 / 9.0, 1e-12);
}

TEST(Phi, PeriodicImageCounts) {
  const double W = 20;
  const Model m = model_with({"system.n=2", "system.width=20"});
  // Grain near x = 0 sees its neighbour near x = W through the boundary: distance 0.9.
  Simulation sim(m, make_state(W, {{0.4, 30, 0, 0, 0}, {W - 0.5, 30, 0, 0, 0}}));
  const double R = 0.5 + m.size_ratio;  // φ radius of a small grain: D_s/2 + D_l
  const double expected =
      (0.25 * std::numbers::pi + kernels::lens_area(R, 0.5, 0.9)) / (std::numbers::pi * R * R);
  for (double p : sim.phi()) EXPECT_NEAR(p, expected, 1e-14);
  // The same pair in the middle of the box gives the same value.
  Simulation mid(m, make_state(W, {{10.0, 30, 0, 0, 0}, {10.9, 30, 0, 0, 0}}));
  EXPECT_NEAR(mid.phi()[0], expected, 1e-14);
}

TEST(Phi, WallRules) {
  const double y = 0.5;  // resting on the wall
  const double R = 0.5 + test::default_size_ratio(), own = 0.25 * std::numbers::pi;
  const Model empty = model_with({"system.n=2", "model.phi_wall=\"empty\""});
  const Model excl = model_with({"system.n=2", "model.phi_wall=\"exclude\""});
  auto state = make_state(20, {{2, y, 0, 0, 0}, {12, 40, 0, 0, 0}});
  Simulation se(empty, state), sx(excl, state);
  const std::size_t i = se.state().y[0] < 1 ? 0 : 1;
  EXPECT_NEAR(se.phi()[i], own / (std::numbers::pi * R * R), 1e-15);
  EXPECT_NEAR(sx.phi()[i], own / kernels::circle_area_above_wall(R, y), 1e-15);
  EXPECT_GT(sx.phi()[i], se.phi()[i]);
  // Far from the wall the two rules agree.
  EXPECT_DOUBLE_EQ(se.phi()[1 - i], sx.phi()[1 - i]);
}

TEST(Phi, OnDemandEqualsEveryStepComputation) {
  // b = 0 computes φ on demand through a separate list: same values as the b != 0 path.
  const Model with_b = model_with({"system.n=150", "system.width=15", "model.b=4"});
  const Model no_b = model_with({"system.n=150", "system.width=15", "model.b=0"});
  const State bed = test::settled_bed(with_b, 3000);
  Simulation a(with_b, bed), b(no_b, bed);
  const State sa = a.state(), sb = b.state();
  ASSERT_EQ(sa.size(), sb.size());
  std::vector<double> pa(sa.size()), pb(sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) pa[sa.id[i]] = a.phi()[i];
  for (std::size_t i = 0; i < sb.size(); ++i) pb[sb.id[i]] = b.phi()[i];
  for (std::size_t k = 0; k < pa.size(); ++k) EXPECT_NEAR(pa[k], pb[k], 1e-13);
}
