// Plan files: parsing, validation errors that name the file and line, expansion, ids and seeds.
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

}  // namespace

TEST(SweepPlan, ExpandsPointsReplicasAndChainInOrder) {
  const Plan plan = parse(R"(
[system]
n = 20
[sweep]
replicas = 2
[[axis]]
param = "model.theta"
values = [0.1, 0.2, 0.3]
[[axis]]
param = "b"
values = [2, 4]
[[chain]]
name = "A"
[chain.run]
protocol = "A"
[[chain]]
name = "B"
from = "A"
[chain.run]
protocol = "B"
)");
  const auto runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 3u * 2 * 2 * 2);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    EXPECT_EQ(r.index, i);
    ids.insert(r.id);
    EXPECT_EQ(r.config.integer("system.n"), 20);
    EXPECT_EQ(r.config.integer("system.seed"), static_cast<std::int64_t>(r.seed));
    EXPECT_EQ(r.config.string("run.protocol"), r.step);
  }
  EXPECT_EQ(ids.size(), runs.size());
  // The first axis varies slowest; "b" resolved to model.b.
  EXPECT_DOUBLE_EQ(runs[0].config.real("model.theta"), 0.1);
  EXPECT_DOUBLE_EQ(runs[0].config.real("model.b"), 2.0);
  EXPECT_DOUBLE_EQ(runs[4].config.real("model.b"), 4.0);
  EXPECT_DOUBLE_EQ(runs[8].config.real("model.theta"), 0.2);
  // Nesting: point, replica, step. B starts from A of the same point and replica, same seed.
  EXPECT_EQ(runs[0].step, "A");
  EXPECT_EQ(runs[1].step, "B");
  EXPECT_EQ(runs[1].upstream, runs[0].id);
  EXPECT_EQ(runs[1].seed, runs[0].seed);
  EXPECT_EQ(runs[2].replica, 1);
  EXPECT_NE(runs[2].seed, runs[0].seed);
  EXPECT_NE(runs[4].seed, runs[0].seed);  // another point
  EXPECT_TRUE(runs[0].upstream.empty());
  EXPECT_EQ(runs[0].id.substr(0, 1), "p");
  EXPECT_NE(runs[0].id.find("-r0-A"), std::string::npos);
}

TEST(SweepPlan, LinearAndLogRanges) {
  const Plan plan = parse(R"(
[[axis]]
param = "model.gamma"
log = { from = 0.1, to = 10.0, count = 3 }
[[axis]]
param = "model.b"
linear = { from = 2.0, to = 6.0, count = 5 }
[[axis]]
param = "system.n"
linear = { from = 100, to = 400, count = 4 }
)");
  ASSERT_EQ(plan.axes.size(), 3u);
  auto reals = [](const Axis& a) {
    std::vector<double> v;
    for (const auto& x : a.values) v.push_back(std::get<double>(x));
    return v;
  };
  EXPECT_EQ(reals(plan.axes[0]), (std::vector<double>{0.1, 1.0, 10.0}));
  EXPECT_EQ(reals(plan.axes[1]), (std::vector<double>{2.0, 3.0, 4.0, 5.0, 6.0}));
  std::vector<std::int64_t> n;
  for (const auto& x : plan.axes[2].values) n.push_back(std::get<std::int64_t>(x));
  EXPECT_EQ(n, (std::vector<std::int64_t>{100, 200, 300, 400}));
  EXPECT_EQ(expand_plan(plan).size(), 3u * 5 * 4);
}

TEST(SweepPlan, TypoInAxisNamesFileLineAndSuggestion) {
  const std::string msg = error_of("[sweep]\nreplicas = 2\n\n[[axis]]\nparam = \"model.thetaa\"\n"
                                   "values = [0.1]\n");
  EXPECT_NE(msg.find("plan.toml:5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("model.thetaa"), std::string::npos) << msg;
  EXPECT_NE(msg.find("model.theta'"), std::string::npos) << msg;
}

TEST(SweepPlan, BadValuesAndKeysAreErrorsWithLines) {
  // Out of range (gamma > 0).
  std::string msg = error_of("[[axis]]\nparam = \"model.gamma\"\nvalues = [1.0,\n  -2.0]\n");
  EXPECT_NE(msg.find("plan.toml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("model.gamma"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
  // Unknown parameter in the base sections.
  msg = error_of("[model]\nthetta = 0.1\n");
  EXPECT_NE(msg.find("plan.toml:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("model.thetta"), std::string::npos) << msg;
  // Unknown top-level key and unknown [sweep] key.
  msg = error_of("[sweeep]\nreplicas = 2\n");
  EXPECT_NE(msg.find("sweeep"), std::string::npos) << msg;
  msg = error_of("[sweep]\nreplica = 2\n");
  EXPECT_NE(msg.find("plan.toml:2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("replicas"), std::string::npos) << msg;
  // A chain step that starts from a step that does not exist (yet).
  msg = error_of("[[chain]]\nname = \"B\"\nfrom = \"A\"\n[chain.run]\nprotocol = \"B\"\n");
  EXPECT_NE(msg.find("'A'"), std::string::npos) << msg;
  // An axis and a step that set the same parameter.
  msg = error_of("[[axis]]\nparam = \"run.t_max\"\nvalues = [1.0, 2.0]\n[[chain]]\nname = \"A\"\n"
                 "[chain.run]\nt_max = 5.0\n");
  EXPECT_NE(msg.find("run.t_max"), std::string::npos) << msg;
  // Duplicate values, a string range, TOML syntax.
  EXPECT_NE(error_of("[[axis]]\nparam = \"model.b\"\nvalues = [2, 2.0]\n").find("twice"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]]\nparam = \"model.fluid_profile\"\nlinear = { from = 1, to = 2, "
                     "count = 2 }\n")
                .find("numeric"),
            std::string::npos);
  EXPECT_NE(error_of("[[axis]\n").find("plan.toml:1"), std::string::npos);
  // Ambiguous bare key? ("seed" exists once: fine; an unknown bare key suggests a full name.)
  EXPECT_NE(error_of("[[axis]]\nparam = \"thet\"\nvalues = [0.1]\n").find("model.theta"),
            std::string::npos);
}

TEST(SweepPlan, AddingPointsKeepsIdsSeedsAndConfigs) {
  const std::string head = "[sweep]\nreplicas = 3\nseed = 11\n[[axis]]\nparam = \"model.theta\"\n";
  const auto small = expand_plan(parse(head + "values = [0.1, 0.2]\n"));
  const auto big = expand_plan(parse(head + "values = [0.05, 0.1, 0.15, 0.2, 0.3]\n"));
  ASSERT_EQ(small.size(), 6u);
  ASSERT_EQ(big.size(), 15u);
  for (const auto& r : small) {
    auto it = std::find_if(big.begin(), big.end(), [&](const PlannedRun& b) { return b.id == r.id; });
    ASSERT_NE(it, big.end()) << r.id;
    EXPECT_EQ(it->seed, r.seed);
    EXPECT_TRUE(it->config == r.config);
  }
  // More replicas keep the existing replicas too.
  const auto more = expand_plan(parse("[sweep]\nreplicas = 5\nseed = 11\n[[axis]]\nparam = "
                                      "\"model.theta\"\nvalues = [0.1, 0.2]\n"));
  for (const auto& r : small)
    EXPECT_TRUE(std::any_of(more.begin(), more.end(),
                            [&](const PlannedRun& b) { return b.id == r.id && b.seed == r.seed; }));
}

TEST(SweepPlan, SeedModes) {
  const std::string axes = "[[axis]]\nparam = \"model.theta\"\nvalues = [0.1, 0.2]\n";
  auto shared = expand_plan(parse("[sweep]\nreplicas = 2\nseeds = \"shared\"\n" + axes));
  ASSERT_EQ(shared.size(), 4u);
  EXPECT_EQ(shared[0].seed, shared[2].seed);  // same replica, other point
  EXPECT_NE(shared[0].seed, shared[1].seed);
  auto fixed = expand_plan(parse("[sweep]\nseed = 42\nseeds = \"fixed\"\n" + axes));
  EXPECT_EQ(fixed[0].seed, 42u);
  EXPECT_EQ(fixed[1].seed, 42u);
  EXPECT_NE(error_of("[sweep]\nreplicas = 2\nseeds = \"fixed\"\n").find("replicas"),
            std::string::npos);
  // Another base seed, other seeds.
  auto a = expand_plan(parse("[sweep]\nseed = 1\n" + axes));
  auto b = expand_plan(parse("[sweep]\nseed = 2\n" + axes));
  EXPECT_NE(a[0].seed, b[0].seed);
  EXPECT_EQ(a[0].id, b[0].id);
}

// The derivation is frozen: published sweeps and existing catalogs depend on these numbers.
TEST(SweepPlan, SeedAndHashDerivationIsFrozen) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(derive_seed(1, 0, 0), derive_seed(1, 0, 0));
  EXPECT_NE(derive_seed(1, 0, 0), derive_seed(1, 0, 1));
  EXPECT_NE(derive_seed(1, 5, 0), derive_seed(1, 6, 0));
  EXPECT_LT(derive_seed(123, 456, 789), std::uint64_t{1} << 62);
  const auto runs = expand_plan(parse("[sweep]\nseed = 7\n[[axis]]\nparam = \"model.theta\"\n"
                                      "values = [0.1]\n"));
  EXPECT_EQ(point_key(runs[0].point_values), "model.theta=0.1\n");
  EXPECT_EQ(runs[0].point_hash, fnv1a64("model.theta=0.1\n"));
  EXPECT_EQ(runs[0].seed, derive_seed(7, fnv1a64("model.theta=0.1\n"), 0));
}

TEST(SweepPlan, BaseFileAndInlineOverrides) {
  sweep_test::TempDir dir("plan-base");
  sweep_test::write_file(dir / "base.toml", "[system]\nn = 30\nwidth = 12.0\n");
  sweep_test::write_file(dir / "p.toml", "base = \"base.toml\"\n[system]\nwidth = 9.0\n");
  const auto runs = expand_plan(load_plan(dir / "p.toml"));
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].config.integer("system.n"), 30);
  EXPECT_DOUBLE_EQ(runs[0].config.real("system.width"), 9.0);
  EXPECT_EQ(runs[0].step, "fixed");  // one step, named after the base protocol
  sweep_test::write_file(dir / "q.toml", "base = \"missing.toml\"\n");
  try {
    load_plan(dir / "q.toml");
    ADD_FAILURE() << "a missing base file must be an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("q.toml:1"), std::string::npos) << e.what();
  }
}

TEST(SweepPlan, TableListsEveryRun) {
  const Plan plan = parse(sweep_test::twelve_run_plan());
  const auto runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 12u);
  const std::string table = format_plan_table(plan, runs);
  for (const auto& r : runs) EXPECT_NE(table.find(r.id), std::string::npos);
  EXPECT_NE(table.find("3 points x 2 replicas x 2 steps = 12 runs"), std::string::npos) << table;
  const std::string json = format_plan_json(plan, runs);
  EXPECT_EQ(std::count(json.begin(), json.end(), '\n'), 12);
}
