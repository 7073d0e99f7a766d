// The protocols as objects (run/protocol.hpp) on scripted beds: no engine, every observable
// set by the test step by step. Mostly protocol B's state machine (docs/protocols.md §7).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "../support/support.hpp"
#include "shields/model/model.hpp"
#include "shields/run/observers.hpp"
#include "shields/run/protocol_b.hpp"

using shields::Bed;
using shields::OnsetEvent;
using shields::OnsetSettings;
using shields::ProtocolB;

namespace {

// A bed whose observables are whatever the test last set. Two grains, at heights 8 and 4 under a
// surface at 10; `a2` their squared accelerations.
class ScriptedBed final : public Bed {
 public:
  double time() const override { return static_cast<double>(step_) * dt; }
  std::int64_t step() const override { return step_; }
  double theta() const override { return theta_; }
  void set_theta(double t) override {
    theta_ = t;
    ++theta_changes;
  }
  double a_max() const override { return a_max_; }
  double mean_vx() const override { return mean_vx_; }
  double local_flux(double) const override { return local_flux_; }
  bool at_rest() const override { return at_rest_; }
  double failure_depth(double a_thresh) override {
    ++depth_calls;
    return shields::failure_depth(y, a2, 10.0, a_thresh);
  }

  // The observables of the next steps: at rest, or moving with a_max and v̄_g.
  void rest() { a_max_ = 0.01, mean_vx_ = 0, at_rest_ = true; }
  void move(double a_max, double mean_vx) { a_max_ = a_max, mean_vx_ = mean_vx, at_rest_ = false; }
  // Runs `n` steps of protocol `p` (stops early if it ends).
  void run(shields::Protocol& p, int n) {
    for (int k = 0; k < n && !p.ended(); ++k) {
      ++step_;
      p.update(*this);
    }
  }

  static constexpr double dt = 0.1;
  std::vector<double> y{8.0, 4.0}, a2{1.0, 0.0};  // only the upper grain accelerates
  int theta_changes = 0, depth_calls = 0;

 private:
  std::int64_t step_ = 0;
  double theta_ = 0.1, a_max_ = 0.01, mean_vx_ = 0;

 public:
  double local_flux_ = 0;  // what local_flux returns, whatever the window
  bool at_rest_ = true;
};

OnsetSettings settings() {
  OnsetSettings s;
  s.a_thresh = 0.1;
  s.window_steps = 10;  // 1 τ
  s.sample_every = 1;
  s.t_max = 1000;
  s.t_hold_max = 2.0;
  s.ramp_fraction = 0.1;
  s.theta_max = 1.0;
  return s;  // mobile: a_max > 1 and v̄_g > 0.04
}

}  // namespace

TEST(ProtocolB, AQuietWindowRaisesThetaByTheRampFraction) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.run(p, 9);
  EXPECT_EQ(bed.theta_changes, 0);
  bed.run(p, 1);  // the end of the first window
  EXPECT_EQ(bed.theta_changes, 1);
  EXPECT_DOUBLE_EQ(bed.theta(), 0.1 * 1.1);
  bed.run(p, 10);
  EXPECT_DOUBLE_EQ(bed.theta(), 0.1 * 1.1 * 1.1);
  EXPECT_FALSE(p.holding());
  EXPECT_TRUE(p.events().empty());
}

TEST(ProtocolB, MotionThatStopsWithoutTurningMobileIsARearrangement) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.run(p, 4);
  bed.move(0.5, 0.01);  // above a_thresh, far below the mobile criterion
  bed.run(p, 1);        // the crossing, at t = 0.5
  EXPECT_EQ(bed.depth_calls, 1);
  bed.run(p, 5);  // the window ends in motion: Θ is held
  EXPECT_TRUE(p.holding());
  EXPECT_EQ(bed.theta_changes, 0);
  bed.run(p, 3);
  bed.rest();
  bed.run(p, 1);  // at rest at t = 1.4
  EXPECT_FALSE(p.holding());
  ASSERT_EQ(p.events().size(), 1u);
  const OnsetEvent& e = p.events()[0];
  EXPECT_EQ(e.kind, OnsetEvent::rearrangement);
  EXPECT_DOUBLE_EQ(e.theta, 0.1);
  EXPECT_DOUBLE_EQ(e.start, 0.5);  // from the first crossing, not the end of the window
  EXPECT_DOUBLE_EQ(e.end, 1.4);
  EXPECT_DOUBLE_EQ(e.failure_depth, 2.0);  // the upper grain, 2 below the surface
  EXPECT_LT(e.first_mobile, 0);
  EXPECT_DOUBLE_EQ(bed.theta(), 0.11);  // the ramp goes on
  EXPECT_FALSE(p.ended());
}

TEST(ProtocolB, MotionThatTurnsMobileAndStopsIsTemporary) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.move(0.5, 0.01);
  bed.run(p, 10);  // crossing at t = 0.1, hold from the end of the window
  ASSERT_TRUE(p.holding());
  bed.move(2.0, 0.03);  // a_max beyond 10 a_thresh but v̄_g below 0.04: not mobile
  bed.run(p, 2);
  bed.move(2.0, 0.05);  // mobile from t = 1.3
  bed.run(p, 5);
  bed.rest();
  bed.run(p, 1);
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_EQ(p.events()[0].kind, OnsetEvent::temporary);
  EXPECT_DOUBLE_EQ(p.events()[0].first_mobile, 1.3);
  EXPECT_DOUBLE_EQ(p.events()[0].start, 0.1);
  EXPECT_FALSE(p.ended());
}

TEST(ProtocolB, MotionMobileForTHoldMaxIsPermanentFailure) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.run(p, 10);  // Θ = 0.11
  bed.move(2.0, 0.05);
  bed.run(p, 1);  // crossing and mobile at t = 1.1, window ends at step 20
  bed.run(p, 9);
  ASSERT_TRUE(p.holding());  // the hold opened at the end of the window, t = 2.0
  // v̄_g climbs from 0.15 by 0.1 per step (mobile from t = 2.1), then stays at 1.0: the late-time
  // mean (t >= 2.1 + t_hold_max / 2) is 1.0, and 90 % of it is first reached at t = 2.9.
  for (int k = 1; k <= 10; ++k) {
    bed.move(2.0, 0.1 * k + 0.05);
    bed.run(p, 1);
  }
  bed.move(2.0, 1.0);
  bed.run(p, 20);
  ASSERT_TRUE(p.ended());
  EXPECT_EQ(p.status(), "failed");
  ASSERT_EQ(p.events().size(), 1u);
  const OnsetEvent& e = p.events()[0];
  EXPECT_EQ(e.kind, OnsetEvent::permanent);
  EXPECT_DOUBLE_EQ(e.first_mobile, 2.1);
  EXPECT_NEAR(e.end, 4.1, 1e-12);  // t_hold_max = 2 after turning mobile
  EXPECT_EQ(bed.step(), 41);
  EXPECT_DOUBLE_EQ(p.theta_failure(), 0.1 * 1.1);
  EXPECT_DOUBLE_EQ(p.failure_depth(), 2.0);
  // The event started at the crossing, t = 1.1.
  EXPECT_NEAR(p.mobilization_time(), 1.8, 1e-12);
  nlohmann::json r;
  p.results(r);
  EXPECT_DOUBLE_EQ(r["theta_failure"].get<double>(), 0.1 * 1.1);
  EXPECT_EQ(r["events"].size(), 1u);
  EXPECT_EQ(r["events"][0]["kind"], "permanent");
  EXPECT_DOUBLE_EQ(r["early_verdict"].get<double>(), 2.0);  // summary.json records it
}

// A bed that turned mobile but is settling when t_hold_max has passed (a_max still above 10
// a_thresh from a few rattling grains, v̄_g ~ 0) has not stayed mobile: no failure. Coming to
// rest, the event is temporary motion.
TEST(ProtocolB, ABedNoLongerMobileAtTHoldMaxHoldsOnAndAtRestIsTemporary) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.move(2.0, 0.05);
  bed.run(p, 10);  // crossing at t = 0.1; the window ends in motion: hold from t = 1.0
  ASSERT_TRUE(p.holding());
  bed.run(p, 5);   // mobile from t = 1.1
  bed.move(2.0, 0.001);
  bed.run(p, 30);  // t = 4.5: t_hold_max = 2 has passed, but the bed is not mobile
  EXPECT_FALSE(p.ended());
  EXPECT_TRUE(p.holding());
  bed.rest();
  bed.run(p, 1);
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_EQ(p.events()[0].kind, OnsetEvent::temporary);
  EXPECT_DOUBLE_EQ(p.events()[0].first_mobile, 1.1);
  EXPECT_FALSE(p.ended());
  EXPECT_TRUE(std::isnan(p.theta_failure()));
}

// Mobile again after not being mobile at the end of a t_hold_max: the clock starts anew, and the
// failure comes t_hold_max after that; first_mobile keeps the first time.
TEST(ProtocolB, MobileAgainAfterAQuietSpellRestartsTheClock) {
  ScriptedBed bed;
  ProtocolB p(settings());
  p.start(bed);
  bed.move(2.0, 0.05);
  bed.run(p, 11);  // hold from t = 1.0, mobile from t = 1.1
  bed.move(2.0, 0.001);
  bed.run(p, 30);  // not mobile at t = 3.1 (t_hold_max after 1.1): the clock stops
  ASSERT_TRUE(p.holding());
  bed.move(2.0, 0.5);
  bed.run(p, 19);  // mobile again from t = 4.2; 1.8 later, at t = 6.0, still holding
  EXPECT_FALSE(p.ended());
  bed.run(p, 2);   // t = 6.2 = 4.2 + t_hold_max
  ASSERT_TRUE(p.ended());
  EXPECT_EQ(p.status(), "failed");
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_EQ(p.events()[0].kind, OnsetEvent::permanent);
  EXPECT_DOUBLE_EQ(p.events()[0].first_mobile, 1.1);
  EXPECT_NEAR(p.events()[0].end, 6.2, 1e-12);
  // v̄_g is 0.5 over the late half of the clock that ended mobile (from 5.2): 90 % of it is
  // first reached at t = 4.2, counted from the crossing at t = 0.1.
  EXPECT_NEAR(p.mobilization_time(), 4.1, 1e-12);
}

TEST(ProtocolB, ReachingThetaMaxEndsTheRunWithoutSettingIt) {
  ScriptedBed bed;
  OnsetSettings s = settings();
  s.theta_max = 0.125;  // 0.1 -> 0.11 -> 0.121 -> (0.1331 >= 0.125)
  ProtocolB p(s);
  p.start(bed);
  bed.run(p, 100);
  EXPECT_TRUE(p.ended());
  EXPECT_EQ(p.status(), "theta_max");
  EXPECT_EQ(bed.theta_changes, 2);
  EXPECT_DOUBLE_EQ(bed.theta(), 0.1 * 1.1 * 1.1);
  EXPECT_EQ(bed.step(), 30);
  nlohmann::json r;
  p.results(r);
  EXPECT_TRUE(r["theta_failure"].is_null());
}

// Neither at rest nor mobile when the horizon t_max since the event's start has passed: the run
// ends undecided.
TEST(ProtocolB, ACreepingBedAtTheHorizonEndsTheRunUndecided) {
  ScriptedBed bed;
  OnsetSettings s = settings();
  s.t_max = 3.0;
  ProtocolB p(s);
  p.start(bed);
  bed.move(0.5, 0.01);  // moving, never mobile, never at rest: one endless hold
  bed.run(p, 1000);
  EXPECT_TRUE(p.ended());
  EXPECT_EQ(p.status(), "t_max");
  EXPECT_EQ(bed.step(), 31);  // the event started at the crossing, t = 0.1
  EXPECT_TRUE(p.events().empty());  // the open hold is no event
}

// The rule by default (no early verdict): permanence on protocol A's clock, t_max from the
// event's start. A flow that stops after 1500 τ_s under a 2000 τ_s horizon is temporary motion
// and the ramp goes on; one mobile to the horizon is permanent, whatever its length.
OnsetSettings horizon_settings() {
  OnsetSettings s = settings();
  s.t_hold_max = 0;
  s.t_max = 2000;
  return s;
}

TEST(ProtocolB, AFlowThatStopsAfter1500TauIsTemporaryUnderA2000TauHorizon) {
  ScriptedBed bed;
  ProtocolB p(horizon_settings());
  p.start(bed);
  bed.move(2.0, 0.5);  // crossing and mobile from t = 0.1
  bed.run(p, 15000);   // t = 1500
  ASSERT_FALSE(p.ended());
  ASSERT_TRUE(p.holding());
  bed.rest();
  bed.run(p, 1);
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_EQ(p.events()[0].kind, OnsetEvent::temporary);
  EXPECT_FALSE(p.ended());
  EXPECT_DOUBLE_EQ(bed.theta(), 0.1 * 1.1);  // the ramp resumed
  EXPECT_TRUE(std::isnan(p.theta_failure()));
}

TEST(ProtocolB, AFlowMobileToTheHorizonIsPermanent) {
  ScriptedBed bed;
  ProtocolB p(horizon_settings());
  p.start(bed);
  bed.run(p, 10);  // Θ = 0.11
  bed.move(2.0, 0.5);
  bed.run(p, 100000);
  ASSERT_TRUE(p.ended());
  EXPECT_EQ(p.status(), "failed");
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_EQ(p.events()[0].kind, OnsetEvent::permanent);
  EXPECT_NEAR(p.events()[0].start, 1.1, 1e-12);
  EXPECT_NEAR(p.events()[0].end, 1.1 + 2000, 1e-9);
  EXPECT_DOUBLE_EQ(p.theta_failure(), 0.1 * 1.1);
  nlohmann::json r;
  p.results(r);
  EXPECT_TRUE(r["early_verdict"].is_null());  // summary.json: permanence at the horizon
}

// t_m against the developed flow: v̄_g = v_inf (1 - exp(-(t - t_0) / 300)) approaches its
// asymptote over far longer than 200 τ_s. The asymptote is the mean of the samples over the
// second half of the horizon, and t_m the first time v̄_g reaches 90 % of it, from the crossing.
// The early verdict at 200 τ_s reads its asymptote from 100 ... 200 τ_s after the hold opened and
// cuts t_m short.
TEST(ProtocolB, TheMobilisationTimeIsMeasuredAgainstTheFlowOverTheHorizon) {
  const double v_inf = 2.0, tau = 300, t0 = 0.1;
  auto speed = [&](double t) { return v_inf * (1 - std::exp(-(t - t0) / tau)) + 0.05; };
  auto drive = [&](OnsetSettings s) {
    s.sample_every = 10;  // every 1 τ
    ScriptedBed bed;
    ProtocolB p(s);
    p.start(bed);
    for (int k = 0; k < 40000 && !p.ended(); ++k) {
      bed.move(2.0, speed((k + 1) * ScriptedBed::dt));
      bed.run(p, 1);
    }
    EXPECT_EQ(p.status(), "failed");
    return p.mobilization_time();
  };
  // The same computation from the closed form, sampled as the hold samples (t = 1, 2, ... τ).
  auto expected = [&](double from, double to) {
    double sum = 0;
    int count = 0;
    for (int j = 1; j * 1.0 <= to + 1e-9; ++j)
      if (j >= from - 1e-9) sum += speed(j), ++count;
    const double target = 0.9 * sum / count;
    for (int j = 1;; ++j)
      if (speed(j) >= target) return j - t0;
  };
  const double horizon = drive(horizon_settings());
  EXPECT_NEAR(horizon, expected(t0 + 1000, t0 + 2000), 1e-9);
  EXPECT_GT(horizon, 600);  // ≈ τ ln 10 = 691 of the exact asymptote
  OnsetSettings early = horizon_settings();
  early.t_hold_max = 200;
  const double cut = drive(early);
  // Mobile from the hold's first step, t = 1.1 (it opened at the end of the first window).
  EXPECT_NEAR(cut, expected(1.1 + 100, 1.1 + 200), 1e-9);
  EXPECT_LT(cut, 0.5 * horizon);
}

void checkpointed_mid_hold(const OnsetSettings& settings) {
  auto script = [](ScriptedBed& bed, ProtocolB& p, int from, int to) {
    for (int k = from; k < to && !p.ended(); ++k) {
      if (k < 5) bed.rest();
      else if (k < 25) bed.move(0.5, 0.01);
      else bed.move(2.0, 0.05 + 0.01 * (k - 25));
      bed.run(p, 1);
    }
  };
  ScriptedBed whole_bed;
  ProtocolB whole(settings);
  whole.start(whole_bed);
  script(whole_bed, whole, 0, 200);
  ASSERT_EQ(whole.status(), "failed");

  ScriptedBed bed;
  ProtocolB first(settings);
  first.start(bed);
  script(bed, first, 0, 30);
  ASSERT_TRUE(first.holding());
  // Through a checkpoint file, as a run writes it.
  const auto dir = shields::test::fresh_dir(settings.t_hold_max > 0 ? "protocol_b_ckpt_early" : "protocol_b_ckpt");
  std::filesystem::create_directories(dir);
  const auto path = dir / "checkpoint.bin";
  shields::io::Checkpoint c;
  first.save(c.section("protocol.B"));
  shields::io::write_checkpoint(path, c);
  ProtocolB second(settings);
  second.load(shields::io::read_checkpoint(path).section("protocol.B"));
  EXPECT_TRUE(second.holding());
  script(bed, second, 30, 200);
  ASSERT_EQ(second.status(), "failed");
  EXPECT_EQ(second.events_csv(), whole.events_csv());
  EXPECT_EQ(second.mobilization_time(), whole.mobilization_time());
  EXPECT_EQ(bed.theta(), whole_bed.theta());
}

TEST(ProtocolB, CheckpointedMidHoldItContinuesLikeTheUninterruptedOne) {
  checkpointed_mid_hold(settings());  // the early verdict
  OnsetSettings s = horizon_settings();
  s.t_max = 15;  // the horizon, reached within the script
  checkpointed_mid_hold(s);
}

TEST(ProtocolObjects, EveryChoiceOfRunProtocolHasAnImplementationAndNoOther) {
  std::vector<std::string> choices;
  for (const auto& spec : shields::parameter_table())
    if (spec.section == "run" && spec.key == "protocol") choices = spec.choices;
  std::vector<std::string> registered;
  for (const auto& e : shields::protocol_registry) registered.emplace_back(e.name);
  EXPECT_EQ(registered, choices);
  for (const auto& name : registered) {
    shields::ParamSet p = shields::test::params_with({"run.protocol=" + name});
    EXPECT_EQ(shields::make_protocol(p, shields::Model::from_params(p))->name(), name);
  }
}

namespace {
// A protocol under the name of a registered one that tries to end with a status the registry row
// does not list.
class Misnamed final : public shields::Protocol {
 public:
  std::string name() const override { return "A"; }
  void update(Bed&) override { end("finished"); }
};
}  // namespace

TEST(ProtocolObjects, StatusesComeFromTheRegistry) {
  // The statuses summary.json and a sweep chain's `when` know, each protocol's in registry order.
  EXPECT_EQ(shields::run_statuses(),
            (std::vector<std::string>{"completed", "stopped", "mobile", "failed", "theta_max",
                                      "t_max"}));
  ScriptedBed bed;
  Misnamed p;
  try {
    p.update(bed);
    FAIL() << "an unlisted status was accepted";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("'finished'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(p.ended());
}

namespace {
// The registered protocol `name`, with t_max = 2.
std::unique_ptr<shields::Protocol> protocol_named(const std::string& name) {
  const shields::ParamSet params = shields::test::params_with({"run.protocol=" + name, "run.t_max=2.0"});
  return shields::make_protocol(params, shields::Model::from_params(params));
}
// Its result fields.
nlohmann::json results_of(const shields::Protocol& p) {
  nlohmann::json r;
  p.results(r);
  return r;
}
}  // namespace

TEST(ProtocolObjects, FixedEndsAtTMax) {
  ScriptedBed bed;
  auto p = protocol_named("fixed");
  bed.move(5.0, 3.0);
  bed.run(*p, 19);
  EXPECT_FALSE(p->ended());
  bed.run(*p, 1);
  EXPECT_EQ(p->status(), "completed");
  EXPECT_TRUE(results_of(*p).empty());  // no result fields of its own
}

TEST(ProtocolObjects, AStopsAtTheFirstStepAtRestAndReportsItsTime) {
  ScriptedBed bed;
  auto p = protocol_named("A");
  bed.move(5.0, 3.0);
  bed.run(*p, 7);
  bed.rest();
  bed.run(*p, 5);
  EXPECT_EQ(p->status(), "stopped");
  EXPECT_EQ(bed.step(), 8);
  EXPECT_DOUBLE_EQ(results_of(*p)["t_stop"].get<double>(), 0.8);
  // Still moving at t_max: "mobile", no t_stop.
  ScriptedBed moving;
  auto q = protocol_named("A");
  moving.move(5.0, 3.0);
  moving.run(*q, 100);
  EXPECT_EQ(q->status(), "mobile");
  EXPECT_EQ(moving.step(), 20);
  EXPECT_FALSE(results_of(*q).contains("t_stop"));
}

// The mobile criterion and the mobilisation fraction are parameters (docs/protocols.md §7.3, §7.5).
TEST(ProtocolB, SettingsComeFromTheParameterTable) {
  shields::ParamSet params;
  const shields::Model dflt = shields::Model::from_params(params);
  const OnsetSettings d = OnsetSettings::from(params, dflt);
  EXPECT_EQ(d.mobile_accel_ratio, 10.0);  // docs/protocols.md §7.3
  EXPECT_EQ(d.mobile_speed, 0.04);
  EXPECT_EQ(d.mobilization_fraction, 0.9);  // docs/protocols.md §7.5
  EXPECT_EQ(d.sample_every, std::max<std::int64_t>(1, std::llround(0.01 / dflt.dt)));
  params.set("run.mobile_accel_ratio", 30.0);
  params.set("run.mobile_speed", 0.5);
  params.set("run.mobilization_fraction", 0.5);
  params.set("run.hold_sample_interval", 0.5);
  const shields::Model m = shields::Model::from_params(params);
  const OnsetSettings s = OnsetSettings::from(params, m);
  EXPECT_EQ(s.mobile_accel_ratio, 30.0);
  EXPECT_EQ(s.mobile_speed, 0.5);
  EXPECT_EQ(s.mobilization_fraction, 0.5);
  EXPECT_EQ(s.sample_every, std::llround(0.5 / m.dt));
}

// The sequence of MotionThatTurnsMobileAndStopsIsTemporary under the settings `s`: a_max = 2
// (20 a_thresh) throughout, v̄_g = 0.01, then 0.03, then 0.05, then rest. The first_mobile of its
// one event, or -2 (a rearrangement, never mobile).
namespace {
double first_mobile_of_sequence(const OnsetSettings& s) {
  ScriptedBed bed;
  ProtocolB p(s);
  p.start(bed);
  bed.move(0.5, 0.01);
  bed.run(p, 10);
  bed.move(2.0, 0.03);
  bed.run(p, 2);
  bed.move(2.0, 0.05);
  bed.run(p, 5);
  bed.rest();
  bed.run(p, 1);
  EXPECT_EQ(p.events().size(), 1u);
  return p.events().empty() || p.events()[0].first_mobile < 0 ? -2.0 : p.events()[0].first_mobile;
}
}  // namespace

TEST(ProtocolB, TheMobileCriterionFollowsItsThresholds) {
  auto first_mobile = [](double accel_ratio, double speed) {
    OnsetSettings s = settings();
    s.mobile_accel_ratio = accel_ratio;
    s.mobile_speed = speed;
    return first_mobile_of_sequence(s);
  };
  EXPECT_DOUBLE_EQ(first_mobile(10.0, 0.04), 1.3);  // the defaults: v̄_g = 0.05 > 0.04
  EXPECT_DOUBLE_EQ(first_mobile(10.0, 0.02), 1.1);  // v̄_g = 0.03 is mobile now
  EXPECT_LT(first_mobile(30.0, 0.04), 0);           // 20 a_thresh is not: a rearrangement
  EXPECT_LT(first_mobile(10.0, 0.06), 0);
}

// The grain-flux criterion: q = v̄_g N D_s / W against mobile_flux (docs/protocols.md).
TEST(ProtocolB, TheGrainFluxCriterionScalesTheMeanSpeedByTheGrainsPerWidth) {
  shields::ParamSet params;
  params.set("system.n", std::int64_t{400});
  params.set("system.width", 25.0);
  params.set("run.mobile_measure", std::string("grain_flux"));
  params.set("run.mobile_flux", 0.5);
  const OnsetSettings s = OnsetSettings::from(params, shields::Model::from_params(params));
  EXPECT_DOUBLE_EQ(s.mobile_scale, 16.0);
  EXPECT_EQ(s.mobile_speed, 0.5);
  // At 16 grains per unit width q = 0.48 (v̄_g = 0.03) is not mobile and 0.8 (0.05) is; at 20,
  // q = 0.6 is; v̄_g alone never passes 0.5.
  auto first_mobile = [](double scale) {
    OnsetSettings t = settings();
    t.mobile_scale = scale, t.mobile_speed = 0.5;
    return first_mobile_of_sequence(t);
  };
  EXPECT_DOUBLE_EQ(first_mobile(16.0), 1.3);
  EXPECT_DOUBLE_EQ(first_mobile(20.0), 1.1);
  EXPECT_LT(first_mobile(1.0), 0);
}

// The width-local criterion: the largest window's grain flux against mobile_flux
// (docs/protocols.md), so that one failing stretch of a wide bed counts.
TEST(ProtocolB, TheLocalFluxIsTheLargestWindowsGrainFluxPerUnitWidth) {
  // W = 50 in four windows of 12.5: two grains at speed 1 in the second window give 2 / 12.5;
  // the bed's grain flux is 4 times smaller (one window: the same as grain_flux).
  const double x[] = {13.0, 20.0, 30.0, 49.9, 0.0}, vx[] = {1.0, 1.0, 0.5, -0.2, 0.1};
  EXPECT_DOUBLE_EQ(shields::local_flux(x, vx, 5, 50.0, 12.5), 2.0 / 12.5);
  EXPECT_DOUBLE_EQ(shields::local_flux(x, vx, 5, 50.0, 30.0), (2.0 + 0.5 - 0.2 + 0.1) / 50.0);
  // floor(50 / 20) = 2 windows of 25: [0, 25) holds 2.1, [25, 50) 0.3.
  EXPECT_DOUBLE_EQ(shields::local_flux(x, vx, 5, 50.0, 20.0), 2.1 / 25.0);
  // A grain at x = W (rounding) stays in the last window.
  const double xe[] = {50.0}, ve[] = {1.0};
  EXPECT_DOUBLE_EQ(shields::local_flux(xe, ve, 1, 50.0, 12.5), 1.0 / 12.5);
}

TEST(ProtocolB, TheLocalFluxCriterionDecidesWithTheLargestWindowAlone) {
  shields::ParamSet params;
  params.set("run.mobile_measure", std::string("local_flux"));
  params.set("run.mobile_flux", 0.3);
  params.set("run.mobile_window", 10.0);
  const OnsetSettings from = OnsetSettings::from(params, shields::Model::from_params(params));
  EXPECT_EQ(from.mobile_window, 10.0);
  EXPECT_EQ(from.mobile_speed, 0.3);
  EXPECT_EQ(from.mobile_scale, 1.0);
  // v̄_g stays 0 (the mean-speed test would never pass); the largest window's flux 0.5 > 0.3
  // makes the hold mobile.
  OnsetSettings s = settings();
  s.mobile_window = 10.0, s.mobile_speed = 0.3;
  ScriptedBed bed;
  ProtocolB p(s);
  p.start(bed);
  bed.move(2.0, 0.0);
  bed.local_flux_ = 0.2;
  bed.run(p, 12);
  bed.local_flux_ = 0.5;
  bed.run(p, 3);
  bed.rest();
  bed.run(p, 1);
  ASSERT_EQ(p.events().size(), 1u);
  EXPECT_DOUBLE_EQ(p.events()[0].first_mobile, 1.3);
}

TEST(ProtocolB, TheMobilisationTimeEndsAtTheMobilisationFraction) {
  // The permanent hold of MotionMobileForTHoldMaxIsPermanentFailure: v̄_g = 0.15, 0.25, ... at
  // t = 2.1, 2.2, ..., late-time mean 1.0; half of it is first reached at t = 2.5 (0.55).
  ScriptedBed bed;
  OnsetSettings s = settings();
  s.mobilization_fraction = 0.5;
  ProtocolB p(s);
  p.start(bed);
  bed.run(p, 10);
  bed.move(2.0, 0.05);
  bed.run(p, 10);
  for (int k = 1; k <= 10; ++k) {
    bed.move(2.0, 0.1 * k + 0.05);
    bed.run(p, 1);
  }
  bed.move(2.0, 1.0);
  bed.run(p, 20);
  ASSERT_EQ(p.status(), "failed");
  EXPECT_NEAR(p.mobilization_time(), 2.5 - 1.1, 1e-12);
}
