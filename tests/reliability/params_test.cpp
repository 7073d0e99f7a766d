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
