// The run graph (dependencies, skips) and the SQLite catalog (plan sync, results, CSV), without
// running any simulation.
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "shields/base/error.hpp"
#include "shields/sweep/catalog.hpp"
#include "shields/sweep/graph.hpp"
#include "shields/sweep/plan.hpp"

using namespace shields;
using namespace shields::sweep;

namespace {

Plan chain_plan(const std::string& thetas) {
  return parse_plan(sweep_test::tiny_base() +
                        "[[axis]]\nparam = \"model.theta\"\nvalues = " + thetas +
                        "\n[[chain]]\nname = \"A\"\n[[chain]]\nname = \"B\"\nfrom = \"A\"\n"
                        "when = [\"stopped\"]\n[chain.run]\nprotocol = \"B\"\n",
                    "chain.toml");
}

Report done(const std::string& id, const std::string& status) {
  Report r;
  r.id = id;
  r.outcome = Outcome::Done;
  r.exit_code = 0;
  r.spawned = 1;
  r.summary = nlohmann::json{{"protocol", "A"},
                             {"status", status},
                             {"steps", 1234},
                             {"simulated_time", 12.5},
                             {"reynolds", 0.5},
                             {"results",
                              {{"t_stop", 11.25},
                               {"theta_failure", nullptr},
                               {"failure_depth", nullptr},
                               {"mobilization_time", nullptr},
                               {"final", {{"mean_vx", 0.001}, {"a_max", 0.05}, {"contacts", 33}}}}},
                             {"performance", {{"wall_seconds", 0.25}, {"particle_steps_per_second", 1e6}}}}
                  .dump();
  r.host = "h";
  r.worker = "local.0";
  r.finished_at = utc_now();
  return r;
}

}  // namespace

TEST(SweepGraph, ChainsWaitForUpstreamAndSkipOnFailureOrStatus) {
  const Plan plan = chain_plan("[0.1, 0.2, 0.3]");
  const auto runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 6u);
  RunGraph g(runs, {});
  // Only the A runs are ready, in plan order.
  EXPECT_EQ(g.count(RunGraph::State::Ready), 3u);
  auto a0 = g.take_ready(), a1 = g.take_ready(), a2 = g.take_ready();
  ASSERT_TRUE(a0 && a1 && a2);
  EXPECT_EQ(*a0, 0u);
  EXPECT_EQ(*a1, 2u);
  EXPECT_EQ(*a2, 4u);
  EXPECT_FALSE(g.take_ready());
  g.complete(0, Outcome::Done, "stopped", false);   // B of point 0 may run
  g.complete(2, Outcome::Failed, "", false);        // B of point 1 is skipped
  g.complete(4, Outcome::Done, "mobile", false);    // B of point 2: status not accepted
  auto skipped = g.take_skipped();
  ASSERT_EQ(skipped.size(), 2u);
  EXPECT_EQ(skipped[0].first, 3u);
  EXPECT_NE(skipped[0].second.find("failed"), std::string::npos);
  EXPECT_EQ(skipped[1].first, 5u);
  EXPECT_NE(skipped[1].second.find("mobile"), std::string::npos);
  auto b0 = g.take_ready();
  ASSERT_TRUE(b0);
  EXPECT_EQ(*b0, 1u);
  EXPECT_FALSE(g.finished());
  // An interrupted run goes back: to Waiting (sweep stopping) or Ready (requeue).
  g.complete(1, Outcome::Interrupted, "", true);
  EXPECT_EQ(g.take_ready(), std::optional<std::size_t>(1));
  g.complete(1, Outcome::Done, "failed", false);
  EXPECT_TRUE(g.finished());
  EXPECT_EQ(g.count(RunGraph::State::Done), 3u);
  EXPECT_EQ(g.count(RunGraph::State::Failed), 1u);
  EXPECT_EQ(g.count(RunGraph::State::Skipped), 2u);
}

TEST(SweepGraph, StartsFromCatalogStates) {
  const auto runs = expand_plan(chain_plan("[0.1, 0.2]"));
  RunGraph g(runs, {{runs[0].id, kDone, "stopped"}, {runs[1].id, kRunning, ""},
                    {runs[2].id, kFailed, ""}});
  // A0 done -> B0 ready (it was running when the sweep died); A1 failed -> B1 skipped.
  EXPECT_EQ(g.state(0), RunGraph::State::Done);
  EXPECT_EQ(g.state(1), RunGraph::State::Ready);
  EXPECT_EQ(g.state(3), RunGraph::State::Skipped);
  EXPECT_EQ(g.take_skipped().size(), 1u);
}

TEST(SweepCatalog, NewPlanAddsRunsAndChangedPlanIsRefusedUntouched) {
  sweep_test::TempDir dir("catalog");
  const auto file = catalog_path(dir.path());
  const Plan p1 = chain_plan("[0.1, 0.2]");
  const auto r1 = expand_plan(p1);
  {
    auto cat = Catalog::open(file, true);
    EXPECT_EQ(cat->sync_plan(p1, r1, dir.path().string()), 4u);
    EXPECT_EQ(cat->sync_plan(p1, r1, dir.path().string()), 0u);
    cat->mark_running(r1[0].id, "h", "local.0", utc_now());
    EXPECT_EQ(cat->record(done(r1[0].id, "stopped")), "stopped");
  }
  // Only adding points is accepted.
  const Plan p2 = chain_plan("[0.05, 0.1, 0.2]");
  {
    auto cat = Catalog::open(file, true);
    EXPECT_EQ(cat->sync_plan(p2, expand_plan(p2), dir.path().string()), 2u);
  }
  auto before = sweep_test::query_runs(dir.path(), {"state", "config", "plan_index"});
  ASSERT_EQ(before.size(), 6u);
  // A changed base parameter, a removed point: refused, with the run and parameter named.
  for (const std::string& changed : {std::string("[0.05, 0.1]"), std::string("")}) {
    Plan p3 = changed.empty() ? chain_plan("[0.05, 0.1, 0.2]") : chain_plan(changed);
    if (changed.empty()) p3.base.set("model.gamma", 3.0);
    auto cat = Catalog::open(file, true);
    try {
      cat->sync_plan(p3, expand_plan(p3), dir.path().string());
      ADD_FAILURE() << "a changed plan must be refused";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("different plan"), std::string::npos) << msg;
      if (changed.empty()) {
        EXPECT_NE(msg.find("model.gamma"), std::string::npos) << msg;
      } else {
        EXPECT_NE(msg.find("not in the plan"), std::string::npos) << msg;
      }
    }
  }
  EXPECT_EQ(sweep_test::query_runs(dir.path(), {"state", "config", "plan_index"}), before);
}

TEST(SweepCatalog, RecordsResultsFailuresAndExportsCsv) {
  sweep_test::TempDir dir("catalog-csv");
  const Plan plan = chain_plan("[0.1]");
  const auto runs = expand_plan(plan);
  auto cat = Catalog::open(catalog_path(dir.path()), true);
  cat->sync_plan(plan, runs, dir.path().string());
  cat->mark_running(runs[0].id, "h", "local.0", utc_now());
  cat->record(done(runs[0].id, "stopped"));
  Report f;
  f.id = runs[1].id;
  f.outcome = Outcome::Failed;
  f.exit_code = 4;
  f.error = "numerical failure: blow-up, \"quoted\"";
  cat->record(f);
  auto rows = sweep_test::query_runs(dir.path(), {"state", "status", "t_stop", "steps",
                                                  "final_contacts", "theta_failure", "error",
                                                  "attempts", "seed", "theta", "output"});
  const auto& a = rows.at(runs[0].id);
  EXPECT_EQ(a.at("state"), "done");
  EXPECT_EQ(a.at("status"), "stopped");
  EXPECT_EQ(a.at("t_stop"), "11.25");
  EXPECT_EQ(a.at("steps"), "1234");
  EXPECT_EQ(a.at("final_contacts"), "33");
  EXPECT_EQ(a.at("theta_failure"), "NULL");
  EXPECT_EQ(a.at("attempts"), "1");
  EXPECT_EQ(a.at("seed"), std::to_string(runs[0].seed));
  EXPECT_EQ(a.at("output"), "runs/" + runs[0].id);
  const auto& b = rows.at(runs[1].id);
  EXPECT_EQ(b.at("state"), "failed");
  EXPECT_EQ(b.at("status"), "NULL");
  EXPECT_NE(b.at("error").find("numerical"), std::string::npos);

  std::ostringstream csv;
  export_csv(dir.path(), csv, false);
  std::istringstream lines(csv.str());
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("id,plan_index,point,", 0), 0u) << header;
  for (const char* col : {",theta,", ",gamma,", ",seed,", ",state,", ",status,", ",t_stop,",
                          ",theta_failure,", ",failure_depth,", ",mobilization_time,", ",host,",
                          ",version", ",elapsed_seconds,"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  EXPECT_EQ(header.find(",config"), std::string::npos);
  int n = 0;
  while (std::getline(lines, line)) ++n;
  EXPECT_EQ(n, 2);
  EXPECT_NE(csv.str().find("\"numerical failure: blow-up, \"\"quoted\"\"\""), std::string::npos);
  std::ostringstream all;
  export_csv(dir.path(), all, true);
  EXPECT_NE(all.str().find(",config,summary"), std::string::npos);
  const std::string summary = catalog_summary(dir.path());
  EXPECT_NE(summary.find("runs: 2"), std::string::npos) << summary;
  EXPECT_NE(summary.find("failed: 1"), std::string::npos) << summary;
}

TEST(SweepCatalog, ColumnsAreUniqueAndCoverTheParameters) {
  std::set<std::string> names;
  for (const auto& c : column_table()) EXPECT_TRUE(names.insert(c.name).second) << c.name;
  for (const char* p : {"system.n", "system.width", "system.seed", "model.theta", "model.gamma",
                        "model.b", "run.protocol", "run.t_max"}) {
    EXPECT_TRUE(std::any_of(column_table().begin(), column_table().end(),
                            [&](const Column& c) { return c.param == p; }))
        << p;
  }
}

// docs/sweep.md documents the schema: every column of the runs table is named there.
TEST(SweepCatalog, EveryColumnIsDocumented) {
  const std::string doc =
      sweep_test::read_file(std::filesystem::path(SHIELDS_SOURCE_DIR) / "docs" / "sweep.md");
  ASSERT_FALSE(doc.empty());
  for (const auto& c : column_table())
    EXPECT_NE(doc.find("`" + c.name + "`"), std::string::npos) << c.name << " is not in docs/sweep.md";
}
