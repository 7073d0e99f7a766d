#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../support/support.hpp"
#include "shields/kernels/fluid.hpp"

using namespace shields;

namespace {

std::vector<double> by_id(const State& s, const std::vector<double>& v) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[s.id[i]] = v[i];
  return out;
}

}  // namespace

TEST(Dynamics, IsolatedGrainReachesTerminalVelocity) {
  const Model m = test::model_with(
      {"system.n=2", "system.width=20", "model.theta=0.3", "model.gamma=0.25", "model.b=4"});
  Simulation sim(m, test::make_state(20, {{1, 2000, 0, 0, 0}, {11, 2000, 0, 0, 1}}));
  while (sim.time() < 150.0) sim.step();
  const State& s = sim.state();
  const auto& phi = sim.phi();
  for (std::size_t i = 0; i < 2; ++i) {
    const Species& sp = m.species[s.species[i]];
    const double vy = -sp.mass / sp.drag;
    const double vx = m.v0 * m.fluid_f(phi[i]);
    EXPECT_NEAR(s.vy[i], vy, 1e-6 * std::abs(vy)) << "species " << int(s.species[i]);
    EXPECT_NEAR(s.vx[i], vx, 1e-6 * vx) << "species " << int(s.species[i]);
  }
  EXPECT_LT(sim.observables().a_max, 1e-6);
}

TEST(Dynamics, WallGrainsHaveNoHorizontalVelocityAfterEveryStep) {
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0.5"});
  Simulation sim(m, random_placement(m));
  int touching_seen = 0;
  for (int k = 0; k < 30000; ++k) {
    sim.step();
    const State& s = sim.state();
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.y[i] < 0.5 * m.species[s.species[i]].diameter) {
        ++touching_seen;
        ASSERT_EQ(s.vx[i], 0.0) << "step " << k << " grain " << s.id[i];
      }
  }
  EXPECT_GT(touching_seen, 1000);
}

TEST(Dynamics, EnergyConservedWithoutGravityAndDrag) {
  // A dense bed settled under gravity, then lifted off the wall, fluid and gravity off, stirred.
  const Model settle = test::model_with({"system.n=200", "system.width=20", "model.theta=0"});
  State s = test::settled_bed(settle, 60000);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.y[i] += 500.0;  // far above the wall: the frictional wall would take energy
    s.vx[i] = g(rng);
    s.vy[i] = g(rng);
  }
  const Model dry = test::model_with(
      {"system.n=200", "system.width=20", "model.theta=0", "model.gamma=0"});
  Simulation sim(dry, s);
  sim.set_gravity(0.0);
  const double e0 = sim.observables().kinetic_energy + sim.potential_energy();
  ASSERT_GT(sim.observables().contacts, 150);  // a dense packing
  // Drift: the change of the energy averaged over the first and the last tenth of the run (the
  // bounded O(dt^2) oscillation of Verlet's energy averages out); the oscillation is bounded too.
  std::vector<double> samples;
  for (int k = 1; k <= 100000; ++k) {
    sim.step();
    if (k % 100 == 0) samples.push_back(sim.observables().kinetic_energy + sim.potential_energy());
  }
  double first = 0, last = 0, worst = 0;
  const std::size_t tenth = samples.size() / 10;
  for (std::size_t k = 0; k < tenth; ++k) first += samples[k] / tenth;
  for (std::size_t k = samples.size() - tenth; k < samples.size(); ++k) last += samples[k] / tenth;
  for (double e : samples) worst = std::max(worst, std::abs(e - e0) / e0);
  const double drift = std::abs(last - first) / e0;
  std::printf("relative energy drift over 1e5 steps: %.3e (largest excursion %.3e)\n", drift, worst);
  EXPECT_LT(drift, 1e-6);
  EXPECT_LT(worst, 1e-4);
}

TEST(Dynamics, SecondOrderConvergence) {
  // Colliding grains with drag, fluid and gravity, away from the wall.
  // Same end time for every dt: steps double as dt halves.
  auto run = [](double dt_fraction, std::int64_t steps) {
    ParamSet p = test::params_with({"system.n=30", "system.width=10", "model.theta=0.4",
                                    "model.gamma=0.5", "model.b=4"});
    p.set("run.dt_fraction", dt_fraction);
    const Model m = Model::from_params(p);
    State s;
    s.width = 10;
    s.resize(30);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    for (std::size_t i = 0; i < 30; ++i) {
      // A loose lattice, perturbed and overlapping a little: many collisions.
      s.x[i] = 1.0 + (i % 6) * 1.3 + 0.1 * u(rng);
      s.y[i] = 40.0 + (i / 6) * 1.3 + 0.1 * u(rng);
      s.vx[i] = 0.5 * u(rng);
      s.vy[i] = 0.5 * u(rng);
      s.species[i] = i % 3 == 0;
      s.id[i] = static_cast<std::int64_t>(i);
    }
    Simulation sim(m, s);
    for (std::int64_t k = 0; k < steps; ++k) sim.step();
    return std::make_pair(by_id(sim.state(), sim.state().x), by_id(sim.state(), sim.state().y));
  };
  const double base = 1.0 / 20;
  const std::int64_t base_steps = 320;
  const auto ref = run(base / 32, base_steps * 32);
  double err[3];
  for (int k = 0; k < 3; ++k) {
    const auto r = run(base / (1 << k), base_steps << k);
    double e = 0;
    for (std::size_t i = 0; i < r.first.size(); ++i) {
      double dx = r.first[i] - ref.first[i];
      dx -= 10 * std::nearbyint(dx / 10);
      e = std::max(e, std::hypot(dx, r.second[i] - ref.second[i]));
    }
    err[k] = e;
  }
  std::printf("trajectory errors: %.3e %.3e %.3e (ratios %.2f %.2f)\n", err[0], err[1], err[2],
              err[0] / err[1], err[1] / err[2]);
  EXPECT_GT(err[0], 1e-9);
  EXPECT_NEAR(err[0] / err[1], 4.0, 1.0);
  EXPECT_NEAR(err[1] / err[2], 4.0, 1.0);
}

TEST(Dynamics, SettledBedIsDenseAndJammed) {
  const Model m = test::model_with({"system.n=300", "system.width=20", "model.theta=0"});
  Simulation sim(m, random_placement(m));
  while (!sim.at_rest() && sim.time() < 300) sim.step();
  ASSERT_TRUE(sim.at_rest()) << "bed did not settle by t = 300";
  const auto [bulk, count] = test::bulk_phi(sim.state(), sim.phi());
  ASSERT_GT(count, 60);
  std::printf("settled at t = %.2f; bulk mean phi = %.4f over %d grains\n", sim.time(), bulk, count);
  EXPECT_GT(bulk, 0.78);
  EXPECT_LT(bulk, 0.88);
}
