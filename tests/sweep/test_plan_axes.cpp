// Axes over several parameters at once: params = [..] with tuple values, and derive = {..}.
#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "helpers.hpp"

#include "shields/base/error.hpp"
#include "shields/sweep/hash.hpp"
#include "shields/sweep/plan.hpp"

using namespace shields;
using namespace shields::sweep;

namespace {

using sweep_test::error_of;
using sweep_test::parse;

const PlannedRun* find_id(const std::vector<PlannedRun>& runs, const std::string& id) {
  auto it = std::find_if(runs.begin(), runs.end(), [&](const PlannedRun& r) { return r.id == id; });
  return it == runs.end() ? nullptr : &*it;
}

}  // namespace

TEST(SweepPlanAxes, TuplesSetEveryParameterOfTheAxisTogether) {
  const Plan plan = parse(R"(
[[axis]]
params = ["system.width", "n"]
values = [[50, 400], [100.0, 800], [50, 800]]
[[axis]]
param = "model.theta"
values = [0.0, 0.1]
)");
  ASSERT_EQ(plan.axes.size(), 2u);
  EXPECT_EQ(plan.axes[0].params(), (std::vector<std::string>{"system.width", "system.n"}));
  const auto runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 3u * 2);  // not the 2 x 2 x 2 grid of widths and N
  const double widths[] = {50, 50, 100, 100, 50, 50};
  const std::int64_t ns[] = {400, 400, 800, 800, 800, 800};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    EXPECT_DOUBLE_EQ(runs[i].config.real("system.width"), widths[i]) << i;
    EXPECT_EQ(runs[i].config.integer("system.n"), ns[i]) << i;
    ASSERT_EQ(runs[i].point_values.size(), 3u);
  }
  // The point's identity is its sorted assignments, every parameter of the tuple included.
  EXPECT_EQ(point_key(runs[0].point_values), "model.theta=0.0\nsystem.n=400\nsystem.width=50.0\n");
  EXPECT_EQ(runs[0].point_hash, fnv1a64(point_key(runs[0].point_values)));
  // A table header column for each parameter of each axis.
  const std::string table = format_plan_table(plan, runs);
  EXPECT_NE(table.find("system.width  system.n  model.theta"), std::string::npos) << table;
  EXPECT_NE(format_plan_json(plan, runs).find("\"system.n\":800"), std::string::npos);
}

TEST(SweepPlanAxes, AddingTuplesKeepsIdsSeedsAndConfigs) {
  const std::string head = "[sweep]\nreplicas = 2\nseed = 5\n[[axis]]\nparams = [\"system.width\", "
                           "\"system.n\"]\n";
  const auto small = expand_plan(parse(head + "values = [[50, 400], [100, 800]]\n"));
  const auto big = expand_plan(parse(head + "values = [[25, 200], [50, 400], [50, 800], "
                                            "[100, 800]]\n"));
  ASSERT_EQ(small.size(), 4u);
  ASSERT_EQ(big.size(), 8u);
  for (const auto& r : small) {
    const PlannedRun* b = find_id(big, r.id);
    ASSERT_NE(b, nullptr) << r.id;
    EXPECT_EQ(b->seed, r.seed);
    EXPECT_TRUE(b->config == r.config);
  }
  // The same point written as two one-parameter axes has the same id: identity is the
  // assignments, not how the plan spells them.
  const auto grid = expand_plan(parse("[sweep]\nreplicas = 2\nseed = 5\n[[axis]]\nparam = "
                                      "\"system.n\"\nvalues = [400]\n[[axis]]\nparam = "
                                      "\"system.width\"\nvalues = [50]\n"));
  ASSERT_NE(find_id(small, grid[0].id), nullptr) << grid[0].id;
}

TEST(SweepPlanAxes, DeriveKeepsTheRatioOfTwoParameters) {
  const Plan plan = parse(R"(
[[axis]]
param = "system.width"
values = [3.125, 6.25, 12.5, 25, 200]
derive = { param = "system.n", factor = 8.0 }
)");
  const auto runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 5u);
  const std::int64_t ns[] = {25, 50, 100, 200, 1600};
  for (std::size_t i = 0; i < runs.size(); ++i)
    EXPECT_EQ(runs[i].config.integer("system.n"), ns[i]) << i;
  // Identical to the tuple form: the same ids.
  const auto tuples = expand_plan(parse("[[axis]]\nparams = [\"system.width\", \"system.n\"]\n"
                                        "values = [[3.125, 25], [6.25, 50], [12.5, 100], "
                                        "[25, 200], [200, 1600]]\n"));
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].id, tuples[i].id);
  // Several derived parameters; a real one is tidied to 12 digits.
  const auto two = expand_plan(parse("[[axis]]\nparam = \"system.n\"\nvalues = [30]\n"
                                     "derive = [{ param = \"system.width\", factor = 0.1 },\n"
                                     "          { param = \"run.t_max\", factor = 10 }]\n"));
  EXPECT_DOUBLE_EQ(two[0].config.real("system.width"), 3.0);
  EXPECT_EQ(format_value(two[0].config.value("system.width")), "3.0");
  EXPECT_DOUBLE_EQ(two[0].config.real("run.t_max"), 300.0);
}

TEST(SweepPlanAxes, MistakesAreErrorsNamingTheLine) {
  const std::string p = "[[axis]]\nparams = [\"system.width\", \"system.n\"]\n";
  // A tuple of the wrong length.
  std::string msg = error_of(p + "values = [[50, 400],\n  [100]]\n");
  EXPECT_NE(msg.find("plan.toml:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("array of 2 values"), std::string::npos) << msg;
  // A scalar where a tuple belongs.
  EXPECT_NE(error_of(p + "values = [50, 100]\n").find("array of 2 values"), std::string::npos);
  // A value out of range names its parameter.
  msg = error_of(p + "values = [[50, -4]]\n");
  EXPECT_NE(msg.find("system.n"), std::string::npos) << msg;
  // The same tuple twice; the same width with another N is fine.
  EXPECT_NE(error_of(p + "values = [[50, 400], [50.0, 400]]\n").find("twice"), std::string::npos);
  EXPECT_EQ(error_of(p + "values = [[50, 400], [50, 800]]\n"), "");
  // Ranges, both param and params, a single name, a name twice, an unknown name.
  EXPECT_NE(error_of(p + "linear = { from = 1, to = 2, count = 2 }\n").find("values = [[..]"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparam = \"n\"\nparams = [\"n\", \"width\"]\nvalues = [[1, 2]]\n")
                .find("one of them"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparams = [\"n\"]\nvalues = [[1]]\n").find("two or more"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparams = [\"n\", \"system.n\"]\nvalues = [[1, 2]]\n").find("twice"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparams = [\"n\", \"widht\"]\nvalues = [[1, 2]]\n")
                .find("system.width"),
            std::string::npos);
  // A parameter of a tuple axis that another axis or a chain step also sets.
  EXPECT_NE(error_of(p + "values = [[50, 400]]\n[[axis]]\nparam = \"system.n\"\nvalues = [100]\n")
                .find("a second axis over system.n"),
            std::string::npos);
  EXPECT_NE(error_of(p + "values = [[50, 400]]\n[[chain]]\nname = \"A\"\n[chain.system]\nn = 3\n")
                .find("also an axis"),
            std::string::npos);
  // derive: a non-numeric parameter, a missing factor, with params.
  EXPECT_NE(error_of("[[axis]]\nparam = \"system.width\"\nvalues = [5]\nderive = { param = "
                     "\"model.fluid_profile\", factor = 2 }\n")
                .find("not a number"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparam = \"system.width\"\nvalues = [5]\nderive = { param = "
                     "\"system.n\" }\n")
                .find("factor"),
            std::string::npos);
  EXPECT_NE(error_of(p + "values = [[5, 40]]\nderive = { param = \"run.t_max\", factor = 2 }\n")
                .find("not with params"),
            std::string::npos);
  // A derived value out of range.
  EXPECT_NE(error_of("[[axis]]\nparam = \"system.width\"\nvalues = [5]\nderive = { param = "
                     "\"system.n\", factor = -2 }\n")
                .find("system.n"),
            std::string::npos);
}
