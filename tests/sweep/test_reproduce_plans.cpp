// The reproduction plans (examples/reproduce/<scale>/*.toml) parse, expand, contain the study's
// cases (docs/reproduction.md), and the medium scale fits its budget by the cost estimate.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>

#include "shields/sweep/cost.hpp"
#include "shields/sweep/plan.hpp"

using namespace shields;
using namespace shields::sweep;
namespace fs = std::filesystem;

namespace {

fs::path plans_dir() { return fs::path(SHIELDS_SOURCE_DIR) / "examples" / "reproduce"; }

std::vector<PlannedRun> runs_of(const std::string& scale, const std::string& plan) {
  return expand_plan(load_plan(plans_dir() / scale / (plan + ".toml")));
}

// (b, Γ) of the runs of a protocol, with their (W, N) and Θ.
using Case = std::tuple<double, double, double, std::int64_t>;  // b, gamma, width, n
std::set<Case> cases(const std::vector<PlannedRun>& runs, const std::string& protocol) {
  std::set<Case> out;
  for (const auto& r : runs)
    if (r.config.string("run.protocol") == protocol)
      out.insert({r.config.real("model.b"), r.config.real("model.gamma"),
                  r.config.real("system.width"), r.config.integer("system.n")});
  return out;
}

std::set<double> thetas(const std::vector<PlannedRun>& runs, double b, double gamma) {
  std::set<double> out;
  for (const auto& r : runs)
    if (r.config.real("model.b") == b && r.config.real("model.gamma") == gamma)
      out.insert(r.config.real("model.theta"));
  return out;
}

int replicas(const std::vector<PlannedRun>& runs) {
  int m = 0;
  for (const auto& r : runs) m = std::max(m, r.replica + 1);
  return m;
}

}  // namespace

TEST(ReproducePlans, EveryScaleParsesAndExpands) {
  for (const char* scale : {"smoke", "small", "medium", "paper"})
    for (const auto& e : fs::directory_iterator(plans_dir() / scale)) {
      if (e.path().extension() != ".toml") continue;
      SCOPED_TRACE(e.path().string());
      EXPECT_FALSE(expand_plan(load_plan(e.path())).empty());
    }
}

TEST(ReproducePlans, PaperPlansHoldTheStudysCases) {
  const auto cess = runs_of("paper", "cessation");
  const auto onset = runs_of("paper", "onset");
  // Phase diagrams: b = 2, 4, 6 on Γ lines that include 0.1, 0.24 and 0.25, both protocols.
  for (double b : {2.0, 4.0, 6.0})
    for (double g : {0.1, 0.24, 0.25}) {
      EXPECT_TRUE(cases(cess, "A").count({b, g, 50.0, 400})) << b << " " << g;
      EXPECT_TRUE(cases(onset, "B").count({b, g, 50.0, 400})) << b << " " << g;
    }
  // Θ = 0 for t_s0, and the profile cases Θ = 0.2, 0.35, 0.4 at b = 4, Γ = 0.25.
  for (double th : {0.0, 0.2, 0.35, 0.4}) EXPECT_TRUE(thetas(cess, 4.0, 0.25).count(th)) << th;
  EXPECT_EQ(replicas(cess), 20);
  EXPECT_EQ(replicas(onset), 20);

  // Stopping times at b = 4, Γ = 0.24 on the study's three beds, Θ = 0 of the same beds (shared
  // seeds: replica r has one seed at every Θ of a bed).
  const auto stop = runs_of("paper", "stopping");
  EXPECT_EQ(cases(stop, "A"), (std::set<Case>{{4.0, 0.24, 100.0, 800}, {4.0, 0.24, 50.0, 400},
                                               {4.0, 0.24, 50.0, 800}}));
  EXPECT_TRUE(thetas(stop, 4.0, 0.24).count(0.0));
  EXPECT_GE(thetas(stop, 4.0, 0.24).size(), 20u);
  for (const auto& r : stop)
    EXPECT_EQ(r.seed, stop[static_cast<std::size_t>(r.replica)].seed) << r.id;

  // Size series at b = 4 for Γ = 0.25 and 0.1: W = 3.125 … 200 at the fill heights N D/W = 8,
  // 16, 32 and 80 with N from 25 to 1600 (the study's ranges).
  const auto size = runs_of("paper", "size");
  std::set<Case> expected;
  for (double g : {0.1, 0.25})
    for (double w : {3.125, 6.25, 12.5, 25.0, 50.0, 100.0, 200.0})
      for (double h : {8.0, 16.0, 32.0, 80.0})
        if (const auto n = static_cast<std::int64_t>(std::llround(h * w)); n <= 1600)
          expected.insert({4.0, g, w, n});
  EXPECT_EQ(cases(size, "B"), expected);
  EXPECT_EQ(replicas(size), 20);
}

TEST(ReproducePlans, MediumHoldsTheCasesAndFitsANightOnTwoCores) {
  const auto cess = runs_of("medium", "cessation");
  const auto stop = runs_of("medium", "stopping");
  const auto onset = runs_of("medium", "onset");
  const auto size = runs_of("medium", "size");
  // Θ_c at Γ = 0.25 (cessation) and 0.24 (stopping, with Θ = 0 for t_s0).
  EXPECT_TRUE(cases(cess, "A").count({4.0, 0.25, 25.0, 200}));
  EXPECT_TRUE(cases(stop, "A").count({4.0, 0.24, 25.0, 200}));
  EXPECT_TRUE(thetas(stop, 4.0, 0.24).count(0.0));
  EXPECT_TRUE(thetas(cess, 4.0, 0.25).count(0.0));
  EXPECT_GE(replicas(stop), 10);  // the power law on per-Θ means (docs/analysis.md §2b)
  // Weibull α at Γ = 0.1 and 0.25; ξ at both from at least four widths, W = 100 among them (it
  // sets the prefactor of the study's ξ, docs/analysis.md §4).
  for (double g : {0.1, 0.25}) {
    std::set<double> widths;
    for (const auto& c : cases(onset, "B")) if (std::get<1>(c) == g) widths.insert(std::get<2>(c));
    for (const auto& c : cases(size, "B")) if (std::get<1>(c) == g) widths.insert(std::get<2>(c));
    EXPECT_GE(widths.size(), 4u) << g;
    EXPECT_TRUE(widths.count(100.0)) << g;
  }
  EXPECT_GE(replicas(onset), 20);
  EXPECT_GE(replicas(size), 20);
  // The estimate (an upper bound for protocol A) on 2 cores at the recorded rates.
  const Throughput rates = recorded_throughput();
  double wall = 0;
  for (const auto* runs : {&cess, &stop, &onset, &size})
    wall += wall_seconds_on(estimate_plan("medium", *runs, rates), 2);
  // "A workstation overnight": the estimate bounds protocol A from above (every A run to t_max)
  // and runs each failing B hold to its horizon t_max = 2000 τ_s (permanence on protocol A's
  // clock, docs/protocols.md), 5.3 h; the recorded actual was half of its estimate
  // (docs/reproduction.md).
  EXPECT_LE(wall, 6.0 * 3600) << wall / 3600 << " h";
  EXPECT_GE(wall, 0.5 * 3600) << "medium should use its budget: " << wall / 3600 << " h";
}

namespace {

std::string differing_lines(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb, out;
  while (std::getline(sa, la) && std::getline(sb, lb))
    if (la != lb) out += la + "  |  " + lb + "\n";
  return out;
}

// Every run of `plan` has a run of `partner` with the same id and seed, whose configuration is
// the same but for `differ` (the settings a paired comparison changes): the same beds,
// identical until the changed setting acts.
void expect_paired(const fs::path& plan, const fs::path& partner,
                   const std::vector<std::string>& differ) {
  const auto runs = expand_plan(load_plan(plan));
  std::map<std::string, const PlannedRun*> by_id;
  const auto others = expand_plan(load_plan(partner));
  for (const auto& r : others) by_id[r.id] = &r;
  ASSERT_FALSE(runs.empty());
  for (const auto& r : runs) {
    SCOPED_TRACE(plan.filename().string() + " " + r.id);
    const auto it = by_id.find(r.id);
    ASSERT_NE(it, by_id.end()) << "no run of that id in " << partner;
    EXPECT_EQ(r.seed, it->second->seed);
    ParamSet c = r.config;
    for (const auto& name : differ) c.set(name, it->second->config.value(name));
    // start_from names the upstream run's directory, the same id in either sweep
    EXPECT_TRUE(c == it->second->config)
        << "configurations differ beyond the compared settings:\n"
        << differing_lines(c.to_toml(), it->second->config.to_toml());
  }
}

}  // namespace

// The early-verdict plans run the medium reproduction's beds (docs/protocols.md, Permanence), and
// the mobile-criterion plans the size series' (docs/protocols.md, "What mobile measures"): pairs by
// run id hold one bed each only if ids, seeds and every other setting agree.
TEST(ReproducePlans, TheComparisonPlansRunTheBedsOfThePlansTheyArePairedWith) {
  const fs::path ex = fs::path(SHIELDS_SOURCE_DIR) / "examples";
  const fs::path medium = plans_dir() / "medium";
  const std::vector<std::string> verdict = {"run.t_hold_max", "output.profile_times"};
  expect_paired(ex / "protocol_b/early/w25_gamma0.1.toml", medium / "onset.toml", verdict);
  expect_paired(ex / "protocol_b/early/w50.toml", medium / "size.toml", verdict);
  expect_paired(ex / "protocol_b/early/deep_early.toml", ex / "protocol_b/early/deep_horizon.toml",
                verdict);
  const fs::path lf = ex / "mobility/local_flux.toml";
  expect_paired(ex / "mobility/bed_wide_w25.toml", lf, {"run.mobile_measure", "run.mobile_window"});
  // local_flux.toml's widths other than 25 are size.toml's points
  const auto size = expand_plan(load_plan(medium / "size.toml"));
  std::set<std::string> ids;
  for (const auto& r : size) ids.insert(r.id);
  for (const auto& r : expand_plan(load_plan(lf)))
    if (r.config.real("system.width") != 25.0) {
      EXPECT_TRUE(ids.count(r.id)) << r.id;
    }
}
