// The reference back end (engine/backend.hpp): every pair in place of the neighbour list. Where the
// list misses no pair, the terms are added in the same order, so a run on it is the serial run
// bit for bit: the oracle for the list, its cells and images and the back ends' plumbing, on each
// frictionless model (docs/model.md, "Where a back end plugs in").
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "../support/model_support.hpp"
#include "shields/base/error.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"

using namespace shields;

namespace {

// `steps` steps of the same bed on the serial and on the reference back end: the same bits.
void expect_the_serial_run(const std::vector<std::string>& settings, int steps) {
  ParamSet p;
  for (const auto& a : settings) p.set_from_assignment(a);
  const Model m = Model::from_params(p);
  const State start = random_placement(m);
  Simulation serial(m, start), reference(m, start);
  reference.use_reference_backend();
  ASSERT_EQ(reference.force_x(), serial.force_x());
  for (int k = 0; k < steps; ++k) {
    serial.step();
    reference.step();
  }
  EXPECT_GT(serial.observables().contacts, 0);
  EXPECT_GT(serial.neighbor_list().builds(), 1);
  EXPECT_EQ(reference.state().x, serial.state().x);
  EXPECT_EQ(reference.state().y, serial.state().y);
  EXPECT_EQ(reference.state().vx, serial.state().vx);
  EXPECT_EQ(reference.force_y(), serial.force_y());
  EXPECT_EQ(reference.fluid_velocity(), serial.fluid_velocity());
  EXPECT_EQ(reference.observables().kinetic_energy, serial.observables().kinetic_energy);
  EXPECT_EQ(reference.observables().contacts, serial.observables().contacts);
}

}  // namespace

TEST(ReferenceBackend, TheFullModelIsTheSerialRunBitForBit) {
  expect_the_serial_run({"system.n=120", "system.width=12.5", "model.theta=0.6", "model.b=4"}, 4000);
}

TEST(ReferenceBackend, ANarrowBedWithBothImagesInReachIsTheSerialRunBitForBit) {
  expect_the_serial_run({"system.n=40", "system.width=3.125", "model.theta=0.6", "model.b=4"}, 4000);
}

TEST(ReferenceBackend, CohesionTheCoupledFluidTheToleranceAndTurbulenceAreTheSerialRunBitForBit) {
  const std::vector<std::string> bed = {"system.n=100", "system.width=10", "model.theta=0.5"};
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), bed.begin(), bed.end());
    return extra;
  };
  expect_the_serial_run(with({"model.cohesion=0.5", "model.cohesion_range=0.1"}), 3000);
  expect_the_serial_run(with({"model.fluid_profile=mixing_length", "fluid.height=40"}), 3000);
  expect_the_serial_run(with({"model.phi_tolerance=0.002"}), 3000);
  expect_the_serial_run(with({"turbulence.fluctuations=random_walk"}), 3000);
}

TEST(ReferenceBackend, AModelWithContactSpringsIsRefused) {
  const Model m = test::model_with({"system.n=20", "model.friction=0.5"});
  Simulation sim(m, random_placement(m));
  EXPECT_THROW(sim.use_reference_backend(), Error);
}
