// The reference back end (engine/backend.hpp): every pair in place of the neighbour list. Where the
// list misses no pair, the terms are added in the same order, so a run on it is the serial run
// bit for bit: the oracle for the list, its cells and images and the back ends' plumbing, on each
// model, friction included: its contact springs are laid out on its own rows (docs/model.md,
// "Where a back end plugs in").
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"

using namespace shields;

namespace {

Model model_of(const std::vector<std::string>& settings) {
  ParamSet p;
  for (const auto& a : settings) p.set_from_assignment(a);
  return Model::from_params(p);
}

// The same bits in the state, the forces and the observables.
void expect_same_run(const Simulation& a, const Simulation& b) {
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().y, b.state().y);
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.state().omega, b.state().omega);
  EXPECT_EQ(a.force_y(), b.force_y());
  EXPECT_EQ(a.torque(), b.torque());
  EXPECT_EQ(a.observables().kinetic_energy, b.observables().kinetic_energy);
  EXPECT_EQ(a.observables().rotational_energy, b.observables().rotational_energy);
  EXPECT_EQ(a.observables().contacts, b.observables().contacts);
  EXPECT_EQ(a.potential_energy(), b.potential_energy());
  EXPECT_EQ(a.tangential_energy(), b.tangential_energy());
  EXPECT_EQ(a.keyed_history(), b.keyed_history());
}

// A bed of `settings` (the system alone) settled from a dense random placement at Θ = 0 without
// friction, so that a frictional run from it has contacts, and springs, from its first steps.
State settled(std::vector<std::string> settings) {
  settings.insert(settings.end(), {"system.initial_fraction=0.5", "model.theta=0"});
  const Model m = model_of(settings);
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 12000; ++k) sim.step();
  return sim.state();
}

// `steps` steps of the same bed (random placement, or `start`) on the serial and on the
// reference back end: the same bits.
void expect_the_serial_run(const std::vector<std::string>& settings, int steps,
                           const State* start_state = nullptr) {
  const Model m = model_of(settings);
  const State start = start_state ? *start_state : random_placement(m);
  Simulation serial(m, start), reference(m, start);
  reference.use_reference_backend();
  ASSERT_EQ(reference.force_x(), serial.force_x());
  for (int k = 0; k < steps; ++k) {
    serial.step();
    reference.step();
  }
  EXPECT_GT(serial.observables().contacts, 0);
  EXPECT_GT(serial.neighbor_list().builds(), 1);
  if (m.frictional()) {
    EXPECT_GT(serial.keyed_history().size(), serial.state().size() / 2);
  }
  expect_same_run(reference, serial);
  EXPECT_EQ(reference.fluid_velocity(), serial.fluid_velocity());
}

// A frictional run on the reference back end, and the same run restored at step `at` from its
// state, list positions and the springs `keep` gives of its keyed form, both to step `steps`.
struct Restored {
  Simulation whole, resumed;
};
Restored restore_on_the_reference(
    const Model& m, const State& start, int at, int steps,
    std::vector<KeyedContact> (*keep)(const std::vector<KeyedContact>&)) {
  Simulation a(m, start);
  a.use_reference_backend();
  for (int k = 0; k < at; ++k) a.step();
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count(),
               keep(a.keyed_history()));
  b.use_reference_backend();
  for (int k = at; k < steps; ++k) {
    a.step();
    b.step();
  }
  return {std::move(a), std::move(b)};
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

// The springs on the reference's own rows, re-laid at every re-sort of the grains: friction with
// the pinning wall and with the Coulomb wall, and on a narrow bed (both images of every pair).
TEST(ReferenceBackend, FrictionWithEitherWallIsTheSerialRunBitForBit) {
  const std::vector<std::string> bed = {"system.n=100", "system.width=10"};
  const State start = settled(bed);
  auto with = [&](std::vector<std::string> extra) {
    extra.insert(extra.begin(), bed.begin(), bed.end());
    return extra;
  };
  expect_the_serial_run(with({"model.theta=0.5", "model.friction=0.5"}), 4000, &start);
  expect_the_serial_run(
      with({"model.theta=0.5", "model.friction=0.5", "model.wall_friction=coulomb"}), 4000,
      &start);
  const std::vector<std::string> narrow = {"system.n=40", "system.width=3.125"};
  const State narrow_start = settled(narrow);
  expect_the_serial_run({"system.n=40", "system.width=3.125", "model.theta=0.6",
                         "model.friction=0.5", "model.wall_friction=coulomb"},
                        3000, &narrow_start);
}

// A checkpoint of a frictional run on the reference (its springs by grain ids) continues it bit
// for bit; without its springs it does not, so the runs above would see a spring lost.
TEST(ReferenceBackend, FrictionRestoresFromItsKeyedSpringsAndDiffersWithoutThem) {
  const Model m = model_of({"system.n=100", "system.width=10", "model.theta=0.5",
                            "model.friction=0.5", "model.wall_friction=coulomb"});
  const State start = settled({"system.n=100", "system.width=10"});
  const Restored kept = restore_on_the_reference(m, start, 2000, 4000, [](const auto& keyed) {
    EXPECT_GT(keyed.size(), 50u);
    return keyed;
  });
  expect_same_run(kept.resumed, kept.whole);
  const Restored dropped = restore_on_the_reference(
      m, start, 2000, 4000, [](const auto&) { return std::vector<KeyedContact>{}; });
  EXPECT_NE(dropped.resumed.state().x, dropped.whole.state().x);
}
