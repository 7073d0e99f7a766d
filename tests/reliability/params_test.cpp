// model/params.cpp: finite-only parameters refuse inf, and the table says which allow it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "reliability.hpp"
#include "shields/model/params.hpp"

using namespace shields;
using shields::test::contains;
using shields::test::error_of;

TEST(ReliabilityParams, EveryUnboundedRealRefusesInfUnlessItsRowAllowsIt) {
  const double inf = std::numeric_limits<double>::infinity();
  int finite_only = 0;
  for (const auto& spec : parameter_table()) {
    if (spec.kind != ParamKind::Real && spec.kind != ParamKind::RealList) continue;
    const ParamValue value = spec.kind == ParamKind::Real ? ParamValue{inf}
                                                          : ParamValue{std::vector<double>{inf}};
    ParamSet p;
    const std::string err = error_of([&] { p.set(spec.name(), value); });
    if (spec.allows_inf) {
      EXPECT_EQ(err, "") << spec.name();
      EXPECT_TRUE(contains(spec.range_text(), "inf]")) << spec.range_text();
    } else {
      ++finite_only;
      EXPECT_TRUE(contains(err, "must be finite")) << spec.name() << ": " << err;
      EXPECT_FALSE(contains(spec.range_text(), "inf]")) << spec.range_text();
    }
  }
  EXPECT_GT(finite_only, 20);
}

TEST(ReliabilityParams, IssueCasesThetaTmaxProfileTimesAreRefusedOnTheCommandLine) {
  for (const char* a : {"model.theta=inf", "run.t_max=inf", "output.profile_times=[1.0, inf]",
                        "system.width=inf", "model.stiffness=inf", "model.gamma=inf",
                        "model.theta=-inf"}) {
    ParamSet p;
    const std::string err = error_of([&] { p.set_from_assignment(a); });
    EXPECT_TRUE(contains(err, "must be finite")) << a << ": " << err;
  }
  ParamSet p;
  EXPECT_EQ(error_of([&] { p.set_from_assignment("model.v_thresh=inf"); }), "");
  EXPECT_TRUE(std::isinf(p.real("model.v_thresh")));
}

TEST(ReliabilityParams, InfCasesExitTwoWithNothingWritten) {
  // width = inf crashed random_placement, stiffness = inf hung at dt = 0, gamma = inf wrote -nan.
  const auto cfg = test::write_config("inf", test::small_config);
  for (const char* set : {"system.width=inf", "model.stiffness=inf", "model.gamma=inf",
                          "model.theta=inf"}) {
    const auto out = test::fresh_dir("inf");
    std::string err;
    EXPECT_EQ(test::shields_cli("run " + cfg.string() + " --set " + set + " --out " + out.string(),
                                &err),
              2)
        << set;
    EXPECT_TRUE(contains(err, "must be finite")) << err;
    EXPECT_FALSE(std::filesystem::exists(out)) << set;
  }
}

TEST(ReliabilityParams, SetWithANewlineIsRefusedNotHalfApplied) {
  ParamSet p;
  const std::string err =
      error_of([&] { p.set_from_assignment("model.theta=0.5\nsystem.n=3"); });
  EXPECT_TRUE(contains(err, "one section.key=value per --set")) << err;
  EXPECT_FALSE(p.explicitly_set("model.theta"));
  EXPECT_FALSE(p.explicitly_set("system.n"));
}

// Issue 37, group 3: model.cohesion = 10000 (inside its [0, 1e4]) with cohesion_range = 1 ran to
// exit 0 with grains overlapping 99.5 % of their contact distance: the rest overlap F_c/K is now
// bounded by Model::max_cohesion_overlap, and `shields params` says why.
TEST(ReliabilityParams, CohesionWhoseRestOverlapIsNotSmallIsRefused) {
  const auto cfg = test::write_config("cohesion", test::small_config);
  for (const char* bond : {"10000", "1000", "101"}) {
    const auto out = test::fresh_dir("cohesion");
    std::string err;
    EXPECT_EQ(test::shields_cli("run " + cfg.string() + " --set model.cohesion=" + bond +
                                    " --set model.cohesion_range=1 --out " + out.string(),
                                &err),
              2)
        << bond;
    EXPECT_TRUE(contains(err, std::string("model.cohesion = ") + bond + ": a cohesive pair at rest "
                              "overlaps F_c/K")) << err;
    EXPECT_FALSE(std::filesystem::exists(out)) << bond;
  }
  EXPECT_NO_THROW(test::model_with({"model.cohesion=100", "model.cohesion_range=1"}));
  // A stiffer contact allows a stronger pull.
  EXPECT_NO_THROW(test::model_with({"model.cohesion=1000", "model.stiffness=50000"}));
  std::string doc;
  for (const auto& spec : parameter_table())
    if (spec.name() == "model.cohesion") doc = spec.doc;
  EXPECT_TRUE(contains(doc, "at most 0.02 model.stiffness")) << doc;
}

// Issue 37, group 3: a run.theta_schedule table with Θ = 1e6 passed the up-front bound that
// refuses model.theta = 1e6, and blew up at step 1275 (rc 4). Each entry is checked up front.
TEST(ReliabilityParams, AThetaScheduleTableIsUnderModelThetasBound) {
  const auto cfg = test::write_config("schedule_table", test::small_config);
  const auto out = test::fresh_dir("schedule_table");
  std::string err;
  EXPECT_EQ(test::shields_cli("run " + cfg.string() +
                                  " --set run.protocol=schedule --set 'run.theta_schedule=[0.0, "
                                  "0.3, 1.0, 1e6]' --out " + out.string(),
                              &err),
            2);
  EXPECT_TRUE(contains(err, "run.theta_schedule (t = 1): Θ = 1000000: the fluid velocity scale"))
      << err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // The same bound as model.theta's.
  EXPECT_TRUE(contains(test::shields_cli("run " + cfg.string() + " --set model.theta=1e6 --out " +
                                             out.string(), &err) == 2 ? err : "",
                       "carries a grain"));
}
