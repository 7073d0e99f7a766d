// The steps of analyze_sweeps (analysis/sweep_steps.hpp) one at a time, on hand-made run records.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "shields/analysis/sweep_steps.hpp"
#include "shields/model/model.hpp"

namespace fs = std::filesystem;
using namespace shields::analysis;
using namespace shields::analysis::steps;

namespace {

RunRecord run(const std::string& id, const std::string& protocol, const std::string& status,
              double theta, double gamma = 1.0) {
  RunRecord r;
  r.id = id;
  r.protocol = protocol;
  r.status = status;
  r.theta = theta;
  r.gamma = gamma;
  r.b = 4;
  r.n = 100;
  r.width = 10;
  r.seed = 1;
  r.rep_factor = 2.0;
  r.ramp_fraction = 0.02;
  r.dir = fs::temp_directory_path() / ("shields_steps_none_" + id);  // no run files
  return r;
}

// The column `name` of row `i` of a table.
std::string cell(const detail::Table& t, std::size_t i, const std::string& name) {
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    if (t.columns[c] == name) return t.rows.at(i).at(c);
  ADD_FAILURE() << "no column " << name;
  return "";
}

}  // namespace

TEST(SweepSteps, GroupRunsPairsEachARunWithItsSettlingReference) {
  std::vector<RunRecord> runs = {run("a0", "A", "stopped", 0.0), run("a1", "A", "stopped", 0.1),
                                 run("b1", "B", "failed", 0.2), run("a2", "A", "mobile", 0.3, 2.0)};
  runs[0].t_stop = 7.5;
  const RunGroups g = group_runs(runs);
  ASSERT_EQ(g.ts0.size(), 1u);
  EXPECT_EQ(g.ts0.begin()->second, 7.5);
  EXPECT_EQ(g.a.size(), 2u);  // Γ = 1 and Γ = 2; the Θ = 0 run is the reference only
  EXPECT_EQ(g.a.at(key_of(runs[1])).size(), 1u);
  EXPECT_EQ(g.b.size(), 1u);
  EXPECT_TRUE(std::isnan(g.events.at(&runs[2]).first_mobile_theta));  // no events.csv
}

TEST(SweepSteps, ReynoldsNumbersComeFromTheModel) {
  std::vector<RunRecord> runs = {run("a1", "A", "stopped", 0.3, 0.5)};
  const RunGroups g = group_runs(runs);
  const auto [runs_t, marks_t] = run_tables(runs, g);
  const double expected = shields::Model::particle_reynolds(2.0, 0.3, 0.5);
  EXPECT_NEAR(expected, 2.0 * 0.3 / 0.25, 1e-15);
  EXPECT_EQ(cell(runs_t, 0, "re_p"), num(expected));
  EXPECT_EQ(cell(marks_t, 0, "re_p"), num(expected));
}

TEST(SweepSteps, ThetaCLiesInTheGapBetweenStoppingAndMobileRuns) {
  std::vector<RunRecord> runs;
  int i = 0;
  for (double th : {0.1, 0.2, 0.3}) runs.push_back(run(std::to_string(i++), "A", "stopped", th));
  for (double th : {0.5, 0.6}) runs.push_back(run(std::to_string(i++), "A", "mobile", th));
  const RunGroups g = group_runs(runs);
  Report rep({}, runs.size(), 0.95);
  const auto theta_c = theta_c_step(g, 0.95, rep);
  const BoundaryRow& b = theta_c.at(key_of(runs[0]));
  EXPECT_EQ(b.method, "gap_midpoint");
  EXPECT_DOUBLE_EQ(b.value, 0.4);
  EXPECT_DOUBLE_EQ(b.lo, 0.3);
  EXPECT_DOUBLE_EQ(b.hi, 0.5);
  EXPECT_EQ(cell(rep.boundaries, 0, "quantity"), "theta_c");
  EXPECT_EQ(cell(rep.boundaries, 0, "re_p"), num(2.0 * 0.4));
  EXPECT_EQ(rep.summary["systems"][key_of(runs[0]).label()]["theta_c"]["value"], 0.4);
}

TEST(SweepSteps, ThetaZeroIsTheLowestMobilisingThetaWithOneRampStepBelow) {
  const fs::path dir = fs::temp_directory_path() / "shields_steps_events";
  std::vector<RunRecord> runs = {run("b1", "B", "failed", 0.2), run("b2", "B", "failed", 0.2)};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    runs[i].dir = dir / runs[i].id;
    fs::create_directories(runs[i].dir);
    std::ofstream(runs[i].dir / "events.csv")
        << "index,theta,start,end,kind,first_mobile,failure_depth\n"
        << "0,0.1,1,2,rearrangement,,1\n"
        << (i == 0 ? "1,0.25,3,4,temporary,3.5,2\n" : "1,0.3,3,4,permanent,3.5,2\n");
  }
  const RunGroups g = group_runs(runs);
  Report rep({}, runs.size(), 0.95);
  const auto theta_0 = theta_0_step(g, 0.95, rep);
  const BoundaryRow& b = theta_0.at(key_of(runs[0]));
  EXPECT_DOUBLE_EQ(b.value, 0.25);
  EXPECT_DOUBLE_EQ(b.hi, 0.25);
  EXPECT_DOUBLE_EQ(b.lo, 0.25 / 1.02);
  EXPECT_EQ(b.n, 2u);
  EXPECT_EQ(cell(rep.boundaries, 1, "quantity"), "theta_first_mobile_mean");
  EXPECT_EQ(cell(rep.boundaries, 1, "value"), num(0.275));
  fs::remove_all(dir);
}

TEST(SweepSteps, ReynoldsCrossingInterpolatesInLogGamma) {
  // ln(Θ_0/Θ_c) = ln 0.5 at Γ = 1 and ln 2 at Γ = 2: zero half way in ln Γ, at Γ = √2.
  std::vector<RunRecord> runs = {run("a", "A", "stopped", 0.1)};
  std::map<Key, BoundaryRow> theta_c, theta_0;
  for (double gamma : {1.0, 2.0}) {
    const Key k{gamma, 4, 100, 10};
    theta_c[k].value = 0.2;
    theta_0[k].value = gamma == 1.0 ? 0.1 : 0.4;
  }
  Report rep({}, 1, 0.95);
  const auto t = re_p_crossing_step(runs, theta_c, theta_0, rep);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_NEAR(std::stod(cell(t, 0, "gamma_cross")), std::sqrt(2.0), 1e-10);
  EXPECT_NEAR(std::stod(cell(t, 0, "theta_cross")), 0.2, 1e-10);
  EXPECT_NEAR(std::stod(cell(t, 0, "re_p_cross")), 2.0 * 0.2 / 2.0, 1e-10);
}
