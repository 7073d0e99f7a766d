// Rest over a window (model.rest_window; run/rest_window.hpp, docs/protocols.md §6.3): a block's
// motion against the closed form of a grain slowing under the linear drag, the periodic image and
// the guard against it, a bed held in place by its pockets under the turbulent fluctuations
// (at rest over blocks, not at single steps) against a flowing one, protocol B's check window,
// the checkpoint and the bitwise resume.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "../support/resume.hpp"
#include "../support/support.hpp"
#include "shields/base/error.hpp"
#include "shields/run/protocol_b.hpp"
#include "shields/run/rest_window.hpp"

using namespace shields;

namespace {

std::vector<double> column(const State& s, const std::vector<double>& v) {
  std::vector<double> by_id(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) by_id[static_cast<std::size_t>(s.id[i])] = v[i];
  return by_id;
}

}  // namespace

// A free grain (gravity off, Θ = 0: the fluid at rest) launched at v0 slows as v0 e^{-t/τ_p}
// under the linear drag; over the block [kT, (k+1)T] its mean velocity is
// v0 τ_p e^{-kT/τ_p} (1 - e^{-T/τ_p}) / T and its mean acceleration v0 e^{-kT/τ_p}
// (1 - e^{-T/τ_p}) / T. It starts 0.2 D_s short of the periodic edge and crosses it. τ_p is read
// from the velocity after the first block (the exact O step of the linear drag); each block's
// verdict is the closed form's against v_thresh and a_thresh.
TEST(RestWindow, BlockMeansAreThoseOfAGrainSlowingUnderTheLinearDrag) {
  const double width = 12.5, v0 = 0.5;
  const Model m = test::model_with({"system.n=2", "system.width=12.5", "model.theta=0",
                                    "model.rest_window=0.5"});
  Simulation sim(m, test::make_state(width, {{3.0, 4.0, 0.0, 0.0, 0},
                                             {width - 0.2, 8.0, v0, 0.0, 0}}));
  sim.set_gravity(0.0);
  RestWindow rest(m);
  ASSERT_TRUE(rest.on());
  const double T = static_cast<double>(rest.steps()) * m.dt;
  EXPECT_NEAR(T, 0.5, m.dt);
  rest.restart(sim);
  double tau_p = 0;
  int first_rest = -1;
  for (int k = 0; k < 40; ++k) {
    for (std::int64_t j = 0; j < rest.steps(); ++j) {
      sim.step();
      rest.after_step(sim);
    }
    if (k == 0) {
      const std::vector<double> vx = column(sim.state(), sim.state().vx);
      tau_p = -T / std::log(vx[1] / v0);
      ASSERT_GT(tau_p, 0.0);
    }
    const double decay = std::exp(-k * T / tau_p) * (1 - std::exp(-T / tau_p));
    const double speed = v0 * tau_p * decay / T, accel = v0 * decay / T;
    EXPECT_NEAR(rest.last_mean_speed(), speed, 1e-4 * speed + 1e-12) << "block " << k;
    const bool expected = speed < m.v_thresh && accel < m.a_thresh;
    if (std::abs(speed - m.v_thresh) > 1e-3 * m.v_thresh) EXPECT_EQ(rest.at_rest(), expected) << k;
    if (rest.at_rest() && first_rest < 0) first_rest = k;
  }
  EXPECT_GT(first_rest, 0);  // moving at first, at rest once slow enough
}

// Δx is taken to the nearest image; a block in which a grain was fast enough to pass half the
// width is not at rest, whatever its displacement's image says.
TEST(RestWindow, DisplacementIsTheNearestImageAndAFastBlockIsNotAtRest) {
  State now = test::make_state(10.0, {{0.05, 2.0, 0.0, 0.0, 0}, {5.0, 3.0, 0.0, 0.0, 0}});
  const std::vector<double> x0{9.95, 5.0}, y0{2.0, 3.0}, v0{0.0, 0.0};
  const BlockMotion m = block_motion(now, x0, y0, v0, v0, 2.0);
  EXPECT_NEAR(m.speed, 0.1 / 2.0, 1e-12);
  EXPECT_EQ(m.accel, 0.0);
  EXPECT_FALSE(block_at_rest(m, 0.0, 2.0, 10.0, 0.1, 0.01));  // 0.05 V_s > v_thresh
  const BlockMotion still{0.001, 0.001};
  EXPECT_TRUE(block_at_rest(still, 2.4, 2.0, 10.0, 0.1, 0.01));
  EXPECT_FALSE(block_at_rest(still, 2.5, 2.0, 10.0, 0.1, 0.01));  // could have gone round
  EXPECT_FALSE(block_at_rest({0.001, 0.2}, 0.0, 2.0, 10.0, 0.1, 0.01));
}

namespace {

// A bed of 100 grains settled at Θ = 0, then driven at `theta` with the turbulent fluctuations
// (I = 0.1, τ_e = 1 τ_s) for 30 τ_s: the fraction of steps at rest by the instantaneous test, and
// of the blocks of 2 τ_s after the first two at rest by the window.
std::pair<double, double> fluctuating_rest(double theta) {
  ParamSet p = test::params_with({"system.n=100", "system.width=12.5", "model.gamma=0.1",
                                   "model.b=4"});
  Simulation settle(Model::from_params(p), random_placement(Model::from_params(p)));
  while (!(settle.step_count() > 1000 && settle.at_rest()) && settle.time() < 300) settle.step();
  EXPECT_TRUE(settle.at_rest()) << "not settled by t = 300";
  const State bed = settle.state();
  p.set_from_assignment(fmt::format("model.theta={}", theta));
  p.set_from_assignment("model.rest_window=2");
  p.set_from_assignment("turbulence.fluctuations=\"random_walk\"");
  const Model m = Model::from_params(p);
  Simulation sim(m, bed);
  RestWindow rest(m);
  rest.restart(sim);
  std::int64_t steps = 0, instant = 0;
  int blocks = 0, resting = 0;
  while (sim.time() < 30.0) {
    sim.step();
    rest.after_step(sim);
    ++steps;
    instant += sim.at_rest();
    if (steps % rest.steps() == 0 && steps / rest.steps() > 2) ++blocks, resting += rest.at_rest();
  }
  return {static_cast<double>(instant) / static_cast<double>(steps),
          static_cast<double>(resting) / blocks};
}

}  // namespace

// Below its first mobilisation (Θ = 0.15 at Γ = 0.1, b = 4) the bed stays in its pockets, and the
// fluctuating drag keeps the instantaneous test from passing on most steps; over blocks of two
// eddy lifetimes it is at rest. A bed far above (Θ = 1.5) flows, and no block is at rest.
TEST(RestWindow, AFluctuatingBedHeldInPlaceIsAtRestOverBlocksNotAtSteps) {
  const auto [instant_low, window_low] = fluctuating_rest(0.15);
  EXPECT_LT(instant_low, 0.1);  // none of its steps as written
  EXPECT_GT(window_low, 0.9);
  const auto [instant_high, window_high] = fluctuating_rest(1.5);
  EXPECT_EQ(window_high, 0.0);
  EXPECT_LT(instant_high, 0.01);
}

// Protocol B's check window is at least a block, so a raise's verdict is read on the level it
// tests; without a window it is run.check_window.
TEST(RestWindow, ProtocolBChecksOncePerBlock) {
  ParamSet p = test::params_with({"run.protocol=\"B\""});
  const auto plain = OnsetSettings::from(p, Model::from_params(p));
  p.set_from_assignment("model.rest_window=2");
  const Model m = Model::from_params(p);
  EXPECT_EQ(OnsetSettings::from(p, m).window_steps, RestWindow(m).steps());
  EXPECT_GT(RestWindow(m).steps(), plain.window_steps);
  EXPECT_EQ(RestWindow(Model::from_params(test::params_with({}))).steps(), 0);
}

// The block's state goes into the checkpoint; one of another bed's size is refused.
TEST(RestWindow, CheckpointOfAnotherBedIsRefused) {
  const Model m = test::model_with({"system.n=2", "system.width=12.5", "model.rest_window=1"});
  Simulation sim(m, test::make_state(12.5, {{3.0, 0.5, 0.1, 0.0, 0}, {6.0, 0.5, 0.0, 0.0, 0}}));
  RestWindow rest(m);
  rest.restart(sim);
  io::Checkpoint c;
  rest.save(c.section("rest_window"));
  RestWindow back(m);
  back.load(c.section("rest_window"), 2);
  EXPECT_FALSE(back.at_rest());
  EXPECT_THROW(back.load(c.section("rest_window"), 3), Error);
}

// Protocol B under the fluctuations with the window, from a bed settled by protocol A with it,
// interrupted at steps 4321 and 6500 (blocks of 637 steps) and resumed twice, writes the
// whole run's files byte for byte.
TEST(RestWindow, ProtocolBRunResumesBitForBit) {
  const std::string bed = "[system]\nn = 100\nwidth = 12.5\n[model]\ngamma = 0.1\nb = 4.0\n"
                          "rest_window = 0.5\n[turbulence]\nfluctuations = \"random_walk\"\n";
  const auto settled = test::fresh_dir("rw_settle");
  const auto settle_cfg =
      test::config_file("rest_window", "settle", bed + "[run]\nprotocol = \"A\"\nt_max = 300.0\n");
  ASSERT_EQ(test::shields_cli("run " + settle_cfg.string() + " --quiet --out " + settled.string()),
            0);
  test::expect_resumes_bit_for_bit(
      test::config_file("rest_window", "onset",
                        bed + "[run]\nprotocol = \"B\"\nstart_from = \"" + settled.string() +
                            "\"\ntheta_start = 0.1\nramp_fraction = 0.05\ntheta_max = 0.4\n"
                            "t_max = 20.0\n"),
      "rw_onset", "rest_window", {"timeseries.csv", "final_state.csv", "events.csv"});
}
