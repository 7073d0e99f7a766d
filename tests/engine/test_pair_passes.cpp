// The passes of the one pair loop (engine/pair_loop.hpp) over laws of their own: how the force
// moments compose the contributions of several laws on one pair.
#include <gtest/gtest.h>

#include <array>
#include <tuple>

#include "shields/engine/pair_loop.hpp"

using namespace shields;

namespace {

// A law pushing i by a fixed force at a fixed contact point (arm: kernels/pair.hpp).
struct Push {
  static constexpr unsigned provides = kernels::kForce | kernels::kBranch;
  double fx, fy, arm;
  template <unsigned Need>
  bool evaluate(const kernels::PairGeometry&, kernels::PairTerms& t) const {
    t.fx = fx;
    t.fy = fy;
    t.arm = arm;
    return true;
  }
};

struct NoGrainTerms {
  void add_moment(std::size_t, std::array<double, 4>&) const {}
};

// M of grains 0 and 1 (diameter 1, centres 1 apart along x) under `laws`.
template <class... Laws>
std::array<std::array<double, 4>, 2> moments(Laws... laws) {
  const double diameter[2] = {1.0, 1.0};
  std::array<std::array<double, 4>, 2> m{};
  const NoGrainTerms terms;
  MomentPass<NoGrainTerms, Laws...> pass{terms, std::tuple{laws...}, diameter, m.data()};
  pass.pair(kernels::PairGeometry{0, 1, 0, 0, 0, 0, 1.0, 0.0, 1.0});
  return m;
}

}  // namespace

// Two laws acting at different contact points: each force at its own point, M^i = (1/r_i)
// Σ_laws F ⊗ b (not the sum of the forces at the last law's point).
TEST(MomentPass, EachLawsForceActsAtItsOwnContactPoint) {
  const auto m = moments(Push{0.0, 2.0, 0.25}, Push{0.0, 4.0, 0.75});
  // b_i = -arm (dx, dy) = (-arm, 0); yx = (1/r) Σ f_y b_x with 1/r = 2.
  EXPECT_DOUBLE_EQ(m[0][2], 2.0 * (2.0 * -0.25 + 4.0 * -0.75));
  // b_j = (1 - arm) (dx, dy); j feels -F.
  EXPECT_DOUBLE_EQ(m[1][2], 2.0 * (-2.0 * 0.75 + -4.0 * 0.25));
  for (const auto& mi : m) {
    EXPECT_EQ(mi[0], 0.0);
    EXPECT_EQ(mi[1], 0.0);
    EXPECT_EQ(mi[3], 0.0);
  }
}

// Laws at one contact point: their forces summed, one moment, as one law with the summed force.
TEST(MomentPass, LawsAtOneContactPointActAsTheirSum) {
  const auto two = moments(Push{1.0, 2.0, 0.4}, Push{3.0, -1.0, 0.4});
  const auto one = moments(Push{4.0, 1.0, 0.4});
  EXPECT_EQ(two, one);
}
