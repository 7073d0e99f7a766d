// The passes of the one pair loop (engine/pair_loop.hpp) over laws of their own: how the force
// moments compose the contributions of several laws on one pair, and how the passes run grain laws
// (kernels/grain.hpp) at the end of a row.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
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

// M of grains 0 and 1 (diameter 1, centres 1 apart along x) under `laws`.
template <class... Laws>
std::array<std::array<double, 4>, 2> moments(Laws... laws) {
  const double diameter[2] = {1.0, 1.0};
  std::array<std::array<double, 4>, 2> m{};
  MomentPass<Laws...> pass{std::tuple{laws...}, diameter, m.data()};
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

namespace {

// A grain law pushing grain i by fixed force components at a fixed branch vector (kernels/grain.hpp);
// Provides picks which of them it declares.
template <unsigned Provides>
struct GrainPush {
  static constexpr unsigned provides = Provides;
  double fx = 0, fy = 0, torque = 0, energy = 0, bx = 0, by = 0;
  template <unsigned Need>
  bool evaluate(const kernels::GrainGeometry&, kernels::GrainTerms& t) const {
    t = {fx, fy, torque, energy, bx, by};
    return true;
  }
};
using Lift = GrainPush<kernels::kForceY | kernels::kBranch | kernels::kContact>;
using Shear = GrainPush<kernels::kForceX | kernels::kTorque>;

// A pair law with an energy alone.
struct PairEnergy {
  static constexpr unsigned provides = kernels::kEnergy;
  double energy;
  template <unsigned Need>
  bool evaluate(const kernels::PairGeometry&, kernels::PairTerms& t) const {
    t.energy = energy;
    return true;
  }
};
using GrainEnergy = GrainPush<kernels::kEnergy>;

}  // namespace

// The grain operator of the force pass runs the grain laws as declared: each adds the components it
// provides (a vertical law leaves fx as it was, even a -0.0), its torque, and counts a contact when
// it provides kContact.
TEST(GrainLaws, TheForcePassAddsWhatEachGrainLawProvides) {
  double fx[1] = {-0.0}, fy[1] = {1.0}, tq[1] = {0.5};
  const double y[1] = {0.3};
  const std::uint8_t species[1] = {0};
  const GrainFinish<NoPhi, Lift, Shear> finish{
      {Lift{9.0, 2.0}, Shear{3.0, 7.0, -0.25}}, NoPhi{}, y, species, {fx, fy, nullptr, tq}};
  EXPECT_EQ(finish(0), 1);                      // the lift counts a contact, the shear none
  EXPECT_EQ(fx[0], 3.0);                        // the shear's fx alone (the lift's 9 is not declared)
  EXPECT_EQ(fy[0], 3.0);                        // 1 + the lift's 2 (the shear's 7 is not declared)
  EXPECT_EQ(tq[0], 0.25);
  const GrainFinish<NoPhi, Lift> lift{{Lift{9.0, 2.0}}, NoPhi{}, y, species, {fx, fy, nullptr, tq}};
  fx[0] = -0.0;
  lift(0);
  EXPECT_TRUE(std::signbit(fx[0]));  // no add of a zero: a vertical law costs no horizontal add
}

// A grain law's force acts at its own contact point r_i + (bx, by): M^i = (1/r_i) F ⊗ b; a grain
// law without kBranch (gravity) acts at the centre and adds no moment.
TEST(MomentPass, AGrainLawsForceActsAtItsContactPoint) {
  const double diameter[2] = {1.0, 1.0};
  const double y[1] = {0.3};
  const std::uint8_t species[1] = {0};
  std::array<std::array<double, 4>, 1> m{};
  Lift wall;
  wall.fy = 5.0;
  wall.by = -0.3;
  GrainPush<kernels::kForceY> weight;
  weight.fy = -2.0;
  MomentPass<Lift, GrainPush<kernels::kForceY>> pass{{wall, weight}, diameter, m.data(), y, species};
  pass.end_row(0);
  EXPECT_EQ(m[0][3], 2.0 * 5.0 * -0.3);
  EXPECT_EQ(m[0][0], 0.0);
  EXPECT_EQ(m[0][1], 0.0);
}

// A grain law's energy joins the sum of the pair law before it in the list (the wall's and
// gravity's the contact's): per row, the pair energies and then the grain parts in one sum. With a
// pair energy of 1 and grain parts of 1e-16 the sum stays 1 (each 1e-16 is below half an ulp of 1),
// where a sum of its own would have reached 2e-16 and rounded 1 up.
TEST(EnergyPass, AGrainLawsEnergyJoinsTheSumOfThePairLawBeforeIt) {
  const double x[2] = {0.0, 0.5}, y[2] = {1.0, 1.0};
  const std::uint8_t species[2] = {0, 0};
  const std::uint32_t start[3] = {0, 1, 1}, nb[1] = {1};
  const PairSource src{x, y, species, start, nb, 10.0, 0.1};
  GrainEnergy tiny;
  tiny.energy = 1e-16;
  EnergyPass<PairEnergy, GrainEnergy> grouped{{PairEnergy{1.0}, tiny}, y, species};
  for_each_row(src, 0, 2, grouped);
  EXPECT_EQ(grouped.total(), 1.0);
  EnergyPass<GrainEnergy, PairEnergy> apart{{tiny, PairEnergy{1.0}}, y, species};
  for_each_row(src, 0, 2, apart);  // first in the list: a sum of its own
  EXPECT_EQ(apart.total(), 1.0 + 2e-16);
}
