// model/model.cpp: a time step that cannot resolve the run is refused, saying which check failed.
#include <gtest/gtest.h>

#include "reliability.hpp"
#include "shields/model/model.hpp"

using namespace shields;
using shields::test::contains;
using shields::test::error_of;
using shields::test::params_with;

TEST(ReliabilityModel, CollisionTimeFarLongerThanGravitationalTimeIsRefused) {
  // stiffness 1e-6: t_c = 2221 tau_s, dt = 55.5 tau_s > t_max = 5 (the case).
  const std::string err = error_of(
      [] { Model::from_params(params_with({"model.stiffness=1e-6", "run.t_max=5"})); });
  EXPECT_TRUE(contains(err, "collision time")) << err;
  EXPECT_TRUE(contains(err, "gravitational time")) << err;
  EXPECT_TRUE(contains(err, "model.stiffness")) << err;
  // The boundary: t_c = 10 tau_s exactly is K = pi^2 / 200.
  EXPECT_EQ(error_of([] { Model::from_params(params_with({"model.stiffness=0.05"})); }), "");
  EXPECT_NE(error_of([] { Model::from_params(params_with({"model.stiffness=0.049"})); }), "");
}

TEST(ReliabilityModel, TimeStepLongerThanTmaxIsRefused) {
  // K = 1: t_c = 2.22, dt = 0.2 t_c = 0.44 > t_max = 0.1.
  const std::string err = error_of([] {
    Model::from_params(
        params_with({"model.stiffness=1", "run.dt_fraction=0.2", "run.t_max=0.1"}));
  });
  EXPECT_TRUE(contains(err, "longer than run.t_max")) << err;
  EXPECT_EQ(error_of([] { Model::from_params(params_with({"run.t_max=0.01"})); }), "");
}

TEST(ReliabilityModel, SoftStiffnessOnTheCommandLineExitsTwo) {
  const auto cfg = test::write_config("soft", test::small_config);
  const auto out = test::fresh_dir("soft");
  std::string err;
  EXPECT_EQ(test::shields_cli("run " + cfg.string() + " --set model.stiffness=1e-6 --out " +
                                  out.string(), &err),
            2);
  EXPECT_TRUE(contains(err, "collision time")) << err;
  EXPECT_FALSE(std::filesystem::exists(out));
}
