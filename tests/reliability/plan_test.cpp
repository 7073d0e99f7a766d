// sweep/plan.cpp and sweep/plan_expand.cpp: bounded expansion, `when` statuses, axis counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "reliability.hpp"
#include "shields/model/model.hpp"
#include "shields/model/params.hpp"
#include "shields/run/registry.hpp"
#include "shields/sweep/plan.hpp"

using namespace shields;
using shields::test::contains;
using shields::test::error_of;

namespace {

std::string plan_error(const std::string& text) {
  return error_of([&] { sweep::expand_plan(sweep::parse_plan(text, "plan.toml")); });
}

// This process's resident and peak resident memory (kB), from /proc/self/status; 0 where absent.
long proc_status_kb(const std::string& field) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return 0;
}

}  // namespace

// A plan at the limit, 100 000 runs, fits in memory on a laptop: each planned run's configuration
// is a vector of values (once 1.5 GB for the whole plan, now about 0.3 GB).
TEST(ReliabilityPlan, APlanAtTheRunLimitExpandsInUnder600MB) {
  const long before = proc_status_kb("VmRSS");
  if (before == 0) GTEST_SKIP() << "no /proc/self/status: the memory is not measured";
  const auto runs = sweep::expand_plan(sweep::parse_plan(
      "[run]\nprotocol = \"A\"\n[sweep]\nreplicas = 2\n[[axis]]\nparam = \"model.theta\"\n"
      "linear = { from = 0.1, to = 0.6, count = 50000 }\n",
      "plan.toml"));
  ASSERT_EQ(runs.size(), sweep::max_plan_runs);
  const long grown = proc_status_kb("VmHWM") - before;
  EXPECT_LT(grown, 600 * 1024) << grown / 1024 << " MB";
}

TEST(ReliabilityPlan, ExpansionBeyondTheCapIsRefusedBeforeAllocating) {
  // 10 theta x 100000 replicas once grew past 7 GB.
  const std::string err = plan_error(
      "[sweep]\nreplicas = 100000\n[[axis]]\nparam = \"model.theta\"\n"
      "linear = { from = 0.1, to = 1.0, count = 10 }\n");
  EXPECT_TRUE(contains(err, "expands to 1000000 runs")) << err;
  EXPECT_TRUE(contains(err, std::to_string(sweep::max_plan_runs))) << err;
  EXPECT_TRUE(contains(err, "in memory")) << err;
  // Three axes of 1000 values: 1e9 runs, refused just as fast.
  std::string axes;
  for (const char* p : {"model.theta", "model.gamma", "model.b"})
    axes += std::string("[[axis]]\nparam = \"") + p +
            "\"\nlinear = { from = 0.1, to = 1.0, count = 1000 }\n";
  EXPECT_TRUE(contains(plan_error(axes), "expands to 1000000000 runs")) << plan_error(axes);
  EXPECT_EQ(plan_error("[sweep]\nreplicas = 1000\n[[axis]]\nparam = \"model.theta\"\n"
                       "values = [0.1, 0.2]\n"),
            "");
}

TEST(ReliabilityPlan, AxisCountAboveTheLimitNamesTheLimit) {
  const std::string err = plan_error(
      "[[axis]]\nparam = \"model.theta\"\nlinear = { from = 0.1, to = 1.0, count = 2000000 }\n");
  EXPECT_TRUE(contains(err, "count must be a whole number in [1, 1000000], got 2000000")) << err;
}

TEST(ReliabilityPlan, WhenWithAnUnknownStatusIsRefused) {
  // The chain B runs after A when A ended with `status` (concatenated: GCC 12's -Wrestrict
  // misreads std::string::replace here).
  auto with = [](const std::string& status) {
    return "[[chain]]\nname = \"A\"\n[chain.run]\nprotocol = \"A\"\n"
           "[[chain]]\nname = \"B\"\nfrom = \"A\"\nwhen = [\"" +
           status + "\"]\n[chain.run]\nprotocol = \"B\"\n";
  };
  const std::string err = plan_error(with("Stopped"));
  EXPECT_TRUE(contains(err, "'Stopped' is not a run status")) << err;
  EXPECT_TRUE(contains(err, "stopped")) << err;
  EXPECT_TRUE(contains(err, "plan.toml:")) << err;
  // Issue 37, group 9: a status that A never ends with (completed, failed) skipped every B run;
  // only A's own statuses are accepted after an A step.
  const std::vector<std::string> of_a = statuses_of(*find_protocol("A"));
  for (const std::string& s : run_statuses()) {
    const std::string e = plan_error(with(s));
    if (std::find(of_a.begin(), of_a.end(), s) != of_a.end()) {
      EXPECT_EQ(e, "") << s;
    } else {
      EXPECT_TRUE(contains(e, "[[chain]] 'B': when: '" + s + "' is not a status of protocol A, "
                              "which step 'A' runs (it ends as one of: stopped, mobile)"))
          << s << ": " << e;
    }
  }
}

// Issue 37, group 9: `shields run --force` into a sweep's run directory replaced its results while
// the catalog still listed the old point as done; refused, the run left as it was.
TEST(ReliabilityPlan, RunForceIntoASweepsRunDirectoryIsRefused) {
  const auto dir = test::fresh_dir("sweep_force");
  const auto plan = dir.string() + ".toml";
  test::write_text(plan, "[sweep]\nname = \"f\"\n[system]\nn = 40\nwidth = 10.0\n[run]\n"
                         "protocol = \"fixed\"\nt_max = 0.5\n");
  ASSERT_EQ(test::shields_cli("sweep " + plan + " --out " + dir.string() + " --quiet"), 0);
  std::filesystem::path run;
  for (const auto& e : std::filesystem::directory_iterator(dir / "runs")) run = e.path();
  const std::string summary = test::read_text(run / "summary.json");
  const auto cfg = test::write_config("sweep_force", test::small_config);
  std::string err;
  EXPECT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --force --out " + run.string(),
                              &err),
            2);
  EXPECT_TRUE(contains(err, "is a run of the sweep in")) << err;
  EXPECT_EQ(test::read_text(run / "summary.json"), summary);
  // The sweep's own runs still write there (a second pass finds them done; --retry-failed none).
  EXPECT_EQ(test::shields_cli("sweep " + plan + " --out " + dir.string() + " --quiet"), 0);
}

TEST(ReliabilityPlan, MessagesSayWhatTheyMean) {
  // One run past the cap is counted exactly, not rounded to the cap.
  const std::string err = plan_error("[sweep]\nreplicas = 100001\n");
  EXPECT_TRUE(contains(err, "expands to 100001 runs (")) << err;
  EXPECT_TRUE(contains(err, "more than the 100000 a plan may hold")) << err;
  // No far-fetched suggestion for an unknown key.
  const std::string far = error_of([] { ParamSet::from_toml_string("[fluid]\nfoo = 1\n", "c.toml"); });
  EXPECT_FALSE(contains(far, "did you mean")) << far;
  EXPECT_TRUE(contains(far, "`shields params` lists them all")) << far;
  // A huge value is not echoed whole.
  ParamSet set;
  const std::string huge = error_of([&] { set.set_from_assignment("system.n=" + std::string(1 << 20, '7') + "x"); });
  EXPECT_LT(huge.size(), 400u);
  EXPECT_TRUE(contains(huge, "characters)")) << huge;
  // The narrowest width is said exactly (not rounded to the width refused).
  const std::string narrow = error_of([] {
    Model::from_params(
        test::params_with({"system.size_ratio=1.25", "run.skin=0.30001", "system.width=2.8"}));
  });
  EXPECT_TRUE(contains(narrow, "at least 2 size_ratio + skin = 2.80001")) << narrow;
  EXPECT_TRUE(contains(error_of([] { Model::from_params(test::params_with({"system.width=1e308"})); }),
                       "wider than 1e+06"));
}
