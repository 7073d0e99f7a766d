// The fluid profiles and drag laws in the engine's fused step: u_i = v0 f(φ_i) for every law,
// the drag's terminal velocity, and second-order convergence of the nonlinear drag integrator.
#include <gtest/gtest.h>

#include <cmath>

#include "../support/support.hpp"
#include "shields/base/error.hpp"

using namespace shields;
using test::model_with;

namespace {

TEST(EngineLaws, SmoothStepProfileFeedsTheStep) {
  const Model m = model_with({"model.fluid_profile=\"smooth_step\"", "model.step_in_bed=0.2",
                              "model.step_phi=0.45", "model.step_width=0.1", "model.theta=0.5"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 400; ++k) sim.step();
  const auto& phi = sim.phi();
  const auto& u = sim.fluid_velocity();
  double lo = 1e300, hi = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const double f = 0.2 + 0.8 / (1 + std::exp(2 * (phi[i] - 0.45) / 0.1));
    EXPECT_NEAR(u[i], m.v0 * f, 1e-13 * m.v0) << i;
    lo = std::min(lo, u[i]), hi = std::max(hi, u[i]);
  }
  EXPECT_LT(lo, 0.5 * hi);  // the profile varies across the bed
}

// A lone grain far above the wall: gravity, drag toward u = v0 f(φ_own).
Model lone_grain_model(const std::string& dt_fraction, const std::string& stiffness = "10") {
  return model_with({"system.n=2", "system.large_fraction=0", "model.drag_law=\"dallavalle\"",
                     "model.drag_reynolds=20", "model.theta=1", "model.stiffness=" + stiffness,
                     "run.dt_fraction=" + dt_fraction});
}

State lone_grain(double width) {
  return test::make_state(width, {{1.0, 1000.0, -2.0, 3.0, 0}});
}

TEST(EngineLaws, DallavalleTerminalVelocity) {
  // dt = t_c/40 at K = 5000 (the default step): the discrete steady state is within O(dt²).
  const Model m = lone_grain_model("0.025", "5000");
  Simulation sim(m, lone_grain(m.width));
  const double t_end = 60.0;
  while (sim.time() < t_end) sim.step();
  const double u = sim.fluid_velocity()[0];
  EXPECT_NEAR(sim.state().vx[0], u, 1e-9);
  // Terminal fall: m g = B c(v) v with c = (0.63 sqrt(Re v) + 4.8)² / 23.04 (bisection).
  const Species& sp = m.species[0];
  double lo = 0, hi = sp.mass / sp.drag;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi);
    const double c = std::pow(0.63 * std::sqrt(20.0 * v) + 4.8, 2) / 23.04;
    (sp.drag * c * v < sp.mass ? lo : hi) = v;
  }
  EXPECT_NEAR(-sim.state().vy[0], lo, 1e-7 * lo);
  EXPECT_LT(lo, 0.5 * sp.mass / sp.drag);  // far below the linear law's terminal speed
}

TEST(EngineLaws, DallavalleTendsToLinearAtLowReynolds) {
  const Model lin = model_with({"system.n=2", "system.large_fraction=0", "model.theta=1"});
  const Model dal = model_with({"system.n=2", "system.large_fraction=0", "model.theta=1",
                                "model.drag_law=\"dallavalle\"", "model.drag_reynolds=1e-12"});
  Simulation a(lin, lone_grain(lin.width)), b(dal, lone_grain(dal.width));
  for (int k = 0; k < 2000; ++k) a.step(), b.step();
  EXPECT_NEAR(a.state().vx[0], b.state().vx[0], 1e-5);
  EXPECT_NEAR(a.state().vy[0], b.state().vy[0], 1e-5);
  EXPECT_NE(a.state().vy[0], b.state().vy[0]);
}

// Global error at a fixed time for the nonlinear drag: halving dt divides it by four.
TEST(EngineLaws, NonlinearDragIntegratorIsSecondOrder) {
  auto final_state = [](const char* fraction, double t_end) {
    const Model m = lone_grain_model(fraction);
    Simulation sim(m, lone_grain(m.width));
    const auto steps = std::llround(t_end / m.dt);
    for (long k = 0; k < steps; ++k) sim.step();
    return std::array<double, 4>{sim.state().x[0], sim.state().y[0], sim.state().vx[0],
                                 sim.state().vy[0]};
  };
  const double t_c = lone_grain_model("0.1").collision_time, t_end = 8.0 * t_c;
  const auto ref = final_state("0.0015625", t_end);
  double prev = 0;
  const char* fractions[] = {"0.2", "0.1", "0.05", "0.025"};
  for (int k = 0; k < 4; ++k) {
    const auto s = final_state(fractions[k], t_end);
    double err = 0;
    for (int c = 0; c < 4; ++c) err = std::max(err, std::abs(s[c] - ref[c]));
    std::printf("dt_fraction %s: error %.3e\n", fractions[k], err);
    if (k > 0) {
      const double ratio = prev / err;
      EXPECT_GT(ratio, 3.5) << fractions[k];
      EXPECT_LT(ratio, 4.4) << fractions[k];
    }
    prev = err;
  }
}

TEST(EngineLaws, UnknownLawIsRefused) {
  ParamSet p;
  EXPECT_THROW(p.set_from_assignment("model.drag_law=\"quadratic\""), Error);
  EXPECT_THROW(p.set_from_assignment("model.drag_reynolds=0"), Error);
  EXPECT_THROW(p.set_from_assignment("model.step_width=-1"), Error);
}

}  // namespace

namespace {

// A Simulation moved to another object (as the run driver does) steps like the one it came from.
TEST(EngineLaws, MovedSimulationStepsBitwiseLikeTheOriginal) {
  const Model m = model_with({"model.theta=0.5"});
  Simulation a(m, random_placement(m));
  Simulation b0(m, random_placement(m));
  Simulation b(std::move(b0));
  for (int k = 0; k < 300; ++k) a.step(), b.step();
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().vy, b.state().vy);
  EXPECT_EQ(a.phi(), b.phi());
}

}  // namespace

TEST(EngineLaws, SetThetaChangesTheDriveAndLeavesTheModelAsConfigured) {
  // Protocols change Θ through the Simulation's Drive (Θ, v0, τ); the Model stays model.theta.
  const Model m = model_with({"system.n=40", "system.width=10", "model.theta=0.3",
                              "model.gamma=0.25"});
  Simulation sim(m, test::settled_bed(m, 200));
  EXPECT_EQ(sim.theta(), 0.3);
  sim.set_theta(0.6);
  EXPECT_EQ(sim.theta(), 0.6);
  EXPECT_EQ(sim.model().theta, 0.3);
  EXPECT_EQ(sim.model().v0, m.v0);
  const Drive d = m.drive_at(0.6);
  EXPECT_EQ(sim.drive().v0, d.v0);
  EXPECT_DOUBLE_EQ(d.v0, 2.0 * m.v0);  // v0 = Θ m g' / B
  EXPECT_DOUBLE_EQ(d.fluid_stress, 2.0 * m.fluid.stress);
  // u_i = v0 f(φ_i) at the new Θ; a model set to Θ before the run drives the same bed alike.
  Model at = m;
  at.set_theta(0.6);
  Simulation same(at, sim.state());
  EXPECT_EQ(same.drive().v0, sim.drive().v0);
  EXPECT_EQ(same.fluid_velocity(), sim.fluid_velocity());
}
