// Bounds on what input can make the program do (README "Failure behaviour"): TOML nesting
// (model/params.cpp), --jobs (model/options.cpp, sweep/sweep.cpp), output intervals in steps
// (run/run_outputs.cpp), steps a run may take and the fluid speed a step resolves
// (model/model.cpp), grains running away within a step (run/run_setup.cpp).
#include <gtest/gtest.h>

#include "reliability.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/model/model.hpp"
#include "shields/model/options.hpp"
#include "shields/model/params.hpp"
#include "shields/run/run_setup.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

std::string dotted(std::size_t parts) {
  std::string s = "a";
  for (std::size_t i = 1; i < parts; ++i) s += ".a";
  return s;
}

}  // namespace

TEST(ReliabilityBounds, DeeplyDottedTomlIsRefusedBeforeTheParserRecurses) {
  for (const std::string& text : {"[" + dotted(35000) + "]\nx = 1\n", dotted(50000) + " = 1\n",
                                  "[system]\nn = 40\n" + dotted(257) + " = 1\n",
                                  "x = " + std::string(300, '[') + std::string(300, ']') + "\n",
                                  "x = " + std::string(300, '{') + "\n"}) {
    const std::string err =
        test::error_of([&] { ParamSet::from_toml_string(text, "deep.toml"); });
    EXPECT_TRUE(contains(err, "at most 256")) << err.substr(0, 300);
    EXPECT_TRUE(contains(err, "deep.toml:")) << err.substr(0, 300);
  }
  // Dotted values and quoted dots are not key parts.
  EXPECT_NO_THROW(ParamSet::from_toml_string(
      "# a.b.c." + dotted(300) + "\n[system]\nn = 40\n[run]\nstart_from = \"" + dotted(300) +
          "\"\n",
      "ok.toml"));
  // The command line: run, plan and sweep exit 2, no crash.
  const auto deep = test::write_config("deep", "[" + dotted(35000) + "]\nx = 1\n");
  std::string err;
  EXPECT_EQ(shields_cli("run " + deep.string() + " --out " + test::fresh_dir("deep").string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "dotted parts")) << err.substr(0, 300);
  EXPECT_EQ(shields_cli("plan " + deep.string(), &err), exit_bad_input);
  EXPECT_EQ(shields_cli("--version"), 0);
  EXPECT_EQ(shields_cli("run --set system.n=" + dotted(400) + " " +
                            test::write_config("tiny_deepset", test::small_config).string() +
                            " --out " + test::fresh_dir("deepset").string(),
                        &err),
            exit_bad_input);
}

TEST(ReliabilityBounds, JobsAreCappedByAStatedRule) {
  EXPECT_EQ(check_jobs(1), 1);
  EXPECT_EQ(check_jobs(max_jobs), max_jobs);
  for (std::int64_t bad : {std::int64_t{0}, std::int64_t{-1}, max_jobs + 1, std::int64_t{100000}})
    EXPECT_TRUE(contains(test::error_of([&] { check_jobs(bad); }), "give between 1 and 1024"))
        << bad;
  const fs::path plan = test::write_config(
      "jobs_plan", "[sweep]\nreplicas = 4\n[system]\nn = 40\nwidth = 10.0\n[run]\nt_max = 0.5\n");
  std::string err;
  const fs::path out = test::fresh_dir("jobs");
  EXPECT_EQ(shields_cli("sweep " + plan.string() + " --out " + out.string() + " -j 100000", &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "jobs (--jobs) = 100000")) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(ReliabilityBounds, OutputIntervalsInStepsCannotOverflowNorRunForever) {
  const auto cfg = test::write_config("tiny_dt", test::small_config);
  for (const char* dt : {"1e-18", "1e-300"}) {
    std::string err;
    const fs::path out = test::fresh_dir("dt");
    EXPECT_EQ(shields_cli("run " + cfg.string() + " --set run.dt_fraction=" + dt + " --out " +
                              out.string(),
                          &err),
              exit_bad_input)
        << dt;
    EXPECT_TRUE(contains(err, "steps, more than 1e+12")) << err;
    EXPECT_FALSE(fs::exists(out));
  }
  std::string err;
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --set output.timeseries_interval=1e-6 --out " +
                            test::fresh_dir("ivl").string(),
                        &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "output.timeseries_interval = 1e-06 is shorter than half the time step"))
      << err;
  // An interval longer than any run: a row at the start and at the end, nothing in between.
  const fs::path out = test::fresh_dir("longivl");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --set output.timeseries_interval=1e300 --out " +
                        out.string()),
            0);
  const std::string ts = test::read_text(out / "timeseries.csv");
  EXPECT_EQ(std::count(ts.begin(), ts.end(), '\n'), 3) << ts;
}

TEST(ReliabilityBounds, FlowsTheStepCannotResolveAreRefusedUpFront) {
  const auto cfg = test::write_config("tiny_theta", test::small_config);
  for (const char* sets : {"--set model.theta=1e6 --set model.fluid_profile=mixing_length",
                           "--set model.theta=1000"}) {
    std::string err;
    EXPECT_EQ(shields_cli("run " + cfg.string() + " " + sets + " --out " +
                              test::fresh_dir("fast").string(),
                          &err),
              exit_bad_input)
        << sets;
    EXPECT_TRUE(contains(err, "the step cannot resolve the drag toward the fluid")) << err;
  }
}

TEST(ReliabilityBounds, AGrainMovingADiameterInOneStepIsABlowUp) {
  const Model m = test::model_with({"system.n=2", "system.width=20", "model.theta=0"});
  const double fast = 1.2 / m.dt;  // 1.2 D_s per step
  // Grains in the air (a grain on the wall is held by its friction).
  Simulation sim(m, test::make_state(20, {{5, 3.0, fast, 0, 0}, {12, 3.0, 0, 0, 0}}));
  sim.step();
  try {
    check_numerics(sim);
    ADD_FAILURE() << "a runaway grain passed";
  } catch (const NumericalError& e) {
    EXPECT_TRUE(contains(e.what(), "D_s per step, at most 1 allowed")) << e.what();
  }
  Simulation slow(m, test::make_state(20, {{5, 3.0, 0.1 / m.dt, 0, 0}, {12, 3.0, 0, 0, 0}}));
  slow.step();
  EXPECT_NO_THROW(check_numerics(slow));
}
