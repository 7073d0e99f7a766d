// analyze_sweeps on a synthetic sweep directory: a hand-made catalog.sqlite and run files with
// known answers (the boundary gap, the lowest mobilising Θ, Weibull samples of known shape, an
// exponential fluid-force profile with a closed-form H_eff, failure depths).
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "shields/model/params.hpp"
#include "shields/model/protocol_table.hpp"
#include <nlohmann/json.hpp>

#include "shields/analysis/sweep_analysis.hpp"
#include "shields/analysis/weibull.hpp"
#include "shields/model/model.hpp"
#include "shields/model/result_schema.hpp"
#include "shields/sweep/catalog.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;
using shields::analysis::testing::read_rows;

namespace {

struct FakeRun {
  std::string id, step, protocol, status;
  double theta = 0, gamma = 1, b = 4, width = 10;
  long n = 100, seed = 1;
  double density_ratio = NAN, galileo = NAN;  // set: the coupled fluid (fluid_profile mixing_length)
  double t_stop = NAN, theta_failure = NAN, failure_depth = NAN, t_m = NAN;
  std::map<std::string, std::string> columns = {};  // other columns (SQL literals), or overrides
};

void exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
}

std::string sql_num(double v) { return std::isnan(v) ? "NULL" : fmt::format("{:.17g}", v); }


class SweepAnalysis : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("shields_sweep_analysis_{}", ::testing::UnitTest::GetInstance()->random_seed() + getpid());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "runs");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The runs table as the catalog defines it (sweep/catalog.hpp, from the parameter table and the
  // result schema), filled by column name.
  void write_catalog(const std::vector<FakeRun>& runs) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir_ / "catalog.sqlite").c_str(), &db), SQLITE_OK);
    std::string create = "CREATE TABLE runs (";
    for (const auto& c : shields::sweep::column_table()) create += c.name + " " + c.type + ", ";
    create.resize(create.size() - 2);
    exec(db, create + ")");
    auto result = [](const char* path) { return shields::result_field(path)->column; };
    int i = 0;
    for (const auto& r : runs) {
      std::map<std::string, std::string> row = {
          {"id", "'" + r.id + "'"}, {"plan_index", std::to_string(i++)}, {"state", "'done'"},
          {"step", "'" + r.step + "'"}, {"protocol", "'" + r.protocol + "'"},
          {result("status"), "'" + r.status + "'"}, {"output", "'runs/" + r.id + "'"},
          {"reference_diameter", "'small'"}, {"replica", "0"}, {"seed", std::to_string(r.seed)},
          {"n", std::to_string(r.n)}, {"width", sql_num(r.width)}, {"theta", sql_num(r.theta)},
          {"gamma", sql_num(r.gamma)}, {"b", sql_num(r.b)}, {"rep_factor", "1.0"},
          {"t_max", "100.0"}, {"ramp_fraction", "0.02"}, {"theta_start", "0.05"},
          {result("results.t_stop"), sql_num(r.t_stop)},
          {result("results.theta_failure"), sql_num(r.theta_failure)},
          {result("results.failure_depth"), sql_num(r.failure_depth)},
          {result("results.mobilization_time"), sql_num(r.t_m)},
          {result("simulated_time"), "100.0"}, {result("reynolds"), "0"},
          {result("performance.wall_seconds"), "1.0"},
          {"fluid_profile", std::isnan(r.galileo) ? "'smooth_step'" : "'mixing_length'"},
          {"density_ratio", sql_num(r.density_ratio)}, {"galileo", sql_num(r.galileo)}};
      for (const auto& [k, v] : r.columns) row[k] = v;
      std::string names, values;
      for (const auto& [k, v] : row) names += (names.empty() ? "" : ", ") + k, values += (values.empty() ? "" : ", ") + v;
      exec(db, "INSERT INTO runs (" + names + ") VALUES (" + values + ")");
      fs::create_directories(dir_ / "runs" / r.id);
    }
    // A run that is not done must be ignored.
    exec(db, "INSERT INTO runs (id, plan_index, state, protocol) VALUES ('x', 999, 'failed', 'A')");
    sqlite3_close(db);
  }
  fs::path dir_;
};

}  // namespace

TEST_F(SweepAnalysis, RecoversKnownBoundariesFitsAndProfiles) {
  std::vector<FakeRun> runs;
  // Protocol A: t_s0 = 10 (Θ = 0, seed 1); runs stop below Θ = 0.45 with
  // t_s − t_s0 = 2 (0.6 − Θ)^−1.5 (so the divergence points at x_c = 0.6 beyond the boundary).
  runs.push_back({"a0", "A", "A", "stopped", 0.0});
  runs.back().t_stop = 10;
  for (double th : {0.1, 0.2, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7}) {
    FakeRun r{fmt::format("a{}", th), "A", "A", th < 0.45 ? "stopped" : "mobile", th};
    if (th < 0.45) r.t_stop = 10 + 2 * std::pow(0.6 - th, -1.5);
    runs.push_back(r);
  }
  // Protocol B: 200 Θ_f samples from Weibull(α = 3, β = 0.2, Θ_loc = 0.3) and a first temporary
  // event below each; the lowest is at Θ = 0.31.
  const auto samples = shields::analysis::sample_weibull({3.0, 0.2, 0.3}, 200, 7);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    FakeRun r{fmt::format("b{}", i), "onset", "B", "failed"};
    r.theta_failure = samples[i];
    r.failure_depth = 1.0 + static_cast<double>(i % 4);  // 1, 2, 3, 4 equally often
    r.t_m = 5.0 * std::pow(samples[i] - 0.3, -0.5);
    runs.push_back(r);
  }
  write_catalog(runs);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::ofstream ev(dir_ / "runs" / fmt::format("b{}", i) / "events.csv");
    const double first = i == 17 ? 0.31 : 0.31 + 0.001 * static_cast<double>(i % 50 + 1);
    ev << "index,theta,start,end,kind,first_mobile,failure_depth\n"
       << "0,0.2,1,2,rearrangement,,1\n"
       << fmt::format("1,{},3,4,temporary,3.5,2\n", first)
       << fmt::format("2,{},5,60,permanent,5.5,{}\n", samples[i], 1.0 + double(i % 4));
    // Static profile at the ramp start: fluid force f = exp(−depth / 2) in layers of 0.25 (the
    // surface value is extrapolated), so H_eff = ∫ f / f(0) → 2 (1 − e^{−depth_max/2}).
    std::ofstream pr(dir_ / "runs" / fmt::format("b{}", i) / "profiles.csv");
    pr << "snapshot,t,theta,y,depth,count,phi,fluid_velocity,grain_velocity,fluid_force,pressure,"
          "stress_xx,stress_yy\n";
    for (int k = 0; k < 80; ++k) {
      const double depth = 20.0 - 0.125 - 0.25 * k;  // layers from the wall up to the surface
      const double y = 0.125 + 0.25 * k;
      const bool occupied = depth > 0;
      pr << fmt::format("0,0.2,0.05,{},{},{},0.8,0.01,0,{},1,1,1\n", y, depth, occupied ? 3 : 0,
                        occupied ? std::exp(-depth / 2) : 0.0);
    }
  }
  shields::analysis::SweepAnalysisOptions opt;
  opt.n_boot = 200;
  auto res = shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt);
  EXPECT_EQ(res.runs, runs.size());

  std::map<std::string, std::map<std::string, std::string>> b;
  for (auto& r : read_rows(dir_ / "analysis" / "boundaries.csv")) b[r["quantity"]] = r;
  EXPECT_DOUBLE_EQ(std::stod(b["theta_c"]["value"]), 0.45);
  EXPECT_DOUBLE_EQ(std::stod(b["theta_c"]["std_error"]), 0.05);
  EXPECT_EQ(b["theta_c"]["method"], "gap_midpoint");
  EXPECT_NEAR(std::stod(b["theta_c_power_law"]["value"]), 0.6, 1e-6);
  // Θ_0's bound is the lowest mobilising Θ with one ramp step below it; the bed's Θ_0 is the
  // lower quartile of the 200 runs' lowest mobilising Θ (uniform on 0.311 … 0.36: 0.3225 at the
  // steps' upper ends), inside its distribution-free interval.
  EXPECT_DOUBLE_EQ(std::stod(b["theta_0_min"]["value"]), 0.31);
  EXPECT_NEAR(std::stod(b["theta_0_min"]["ci_lo"]), 0.31 / 1.02, 1e-12);
  EXPECT_EQ(b["theta_0"]["method"], "quantile_0.25");
  const double q = std::stod(b["theta_0"]["value"]);
  EXPECT_NEAR(q, 0.3225 * (1 + 1 / 1.02) / 2, 0.002);
  EXPECT_LT(std::stod(b["theta_0"]["ci_lo"]), q);
  EXPECT_GT(std::stod(b["theta_0"]["ci_hi"]), q);
  EXPECT_GE(std::stod(b["theta_0"]["ci_lo"]), 0.31 / 1.02);
  // One size tells nothing of how the runs move with the size: the family's Θ_0 is undecided.
  EXPECT_EQ(b["theta_0_family"]["method"], "undecided");
  EXPECT_EQ(b["theta_0_family"]["value"], "");

  bool saw_fitted_ts = false, saw_tm = false;
  for (auto& r : read_rows(dir_ / "analysis" / "power_laws.csv")) {
    if (r["quantity"] == "t_stop_excess" && r["critical_kind"] == "fitted") {
      saw_fitted_ts = true;
      EXPECT_NEAR(std::stod(r["exponent"]), 1.5, 1e-5);
    }
    if (r["quantity"] == "mobilization_time" && r["critical_kind"] == "theta_0") {
      // Fixed at Θ_0 = 0.31 instead of the true 0.3: only the points above 0.31, exponent off.
      saw_tm = true;
      EXPECT_FALSE(r["exponent"].empty()) << r["note"];
    }
  }
  EXPECT_TRUE(saw_fitted_ts);
  EXPECT_TRUE(saw_tm);

  bool saw_fitted = false;
  for (auto& r : read_rows(dir_ / "analysis" / "weibull.csv")) {
    if (r["location_kind"] != "fitted") continue;
    saw_fitted = true;
    ASSERT_FALSE(r["alpha"].empty()) << r["note"];
    EXPECT_LE(std::stod(r["alpha_lo"]), 3.0);
    EXPECT_GE(std::stod(r["alpha_hi"]), 3.0);
    EXPECT_NEAR(std::stod(r["location"]), 0.3, 0.03);
    EXPECT_EQ(r["n_samples"], "200");
  }
  EXPECT_TRUE(saw_fitted);

  auto es = read_rows(dir_ / "analysis" / "effective_size.csv");
  ASSERT_EQ(es.size(), 1u);
  // Layers of h = 0.25 over an exponential of decay length λ = 2: the surface value extrapolated
  // from the first two bins is low by 3h²/(8λ²) (docs/analysis.md §4), so H_eff is high by as much.
  EXPECT_NEAR(std::stod(es[0]["h_eff"]), 2 * (1 + 3 * 0.0625 / 32), 2e-3);

  double total = 0;
  for (auto& r : read_rows(dir_ / "analysis" / "failure_depth.csv"))
    total += std::stod(r["density"]) * (std::stod(r["bin_hi"]) - std::stod(r["bin_lo"]));
  EXPECT_NEAR(total, 1.0, 1e-12);

  std::ifstream js(dir_ / "analysis" / "analysis.json");
  auto j = nlohmann::json::parse(js);
  EXPECT_EQ(j["done_runs"], runs.size());
  EXPECT_DOUBLE_EQ(j["systems"]["G1_b4_n100_W10"]["theta_c"]["value"].get<double>(), 0.45);
}

// With the coupled fluid the catalog's model.gamma is the unused default: systems differ by s and
// Ga, and Γ is the one derived from them.
TEST_F(SweepAnalysis, CoupledFluidSystemsAreTheirDensityRatioAndGalileo) {
  std::vector<FakeRun> runs;
  for (double ga : {20.0, 100.0}) {
    const double theta_c = ga == 20.0 ? 0.25 : 0.15;  // stopped below, mobile above
    for (double th : {0.1, 0.2, 0.3}) {
      FakeRun r{fmt::format("g{}t{}", ga, th), "A", "A", th < theta_c ? "stopped" : "mobile", th};
      r.density_ratio = 2.65;
      r.galileo = ga;
      if (th < theta_c) r.t_stop = 50;
      runs.push_back(r);
    }
  }
  write_catalog(runs);
  shields::analysis::SweepAnalysisOptions opt;
  opt.n_boot = 0;
  shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt);
  std::map<std::string, std::map<std::string, std::string>> theta_c;
  for (auto& r : read_rows(dir_ / "analysis" / "boundaries.csv"))
    if (r["quantity"] == "theta_c") theta_c[r["system"]] = r;
  ASSERT_EQ(theta_c.size(), 2u);
  EXPECT_DOUBLE_EQ(std::stod(theta_c["s2.65_Ga20_n100_W10"]["value"]), 0.25);
  EXPECT_DOUBLE_EQ(std::stod(theta_c["s2.65_Ga100_n100_W10"]["value"]), 0.15);
  EXPECT_EQ(theta_c["s2.65_Ga100_n100_W10"]["galileo"], "100");
  EXPECT_EQ(theta_c["s2.65_Ga100_n100_W10"]["density_ratio"], "2.65");
  // (tables print 12 significant digits)
  EXPECT_NEAR(std::stod(theta_c["s2.65_Ga100_n100_W10"]["gamma"]),
              shields::Model::coupled_gamma(2.65, 100.0), 1e-12);
}

TEST_F(SweepAnalysis, NoDoneRunsIsAnError) {
  write_catalog({});
  EXPECT_THROW(shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis"), std::runtime_error);
  EXPECT_THROW(shields::analysis::read_catalog(dir_ / "nowhere"), std::runtime_error);
}

TEST_F(SweepAnalysis, TheParameterTableSaysWhichSettingsDefineAMeasurement) {
  // A row marked in the table (model.phi_tolerance: "all") splits runs the analysis would pool;
  // an unmarked one (run.skin, performance only) does not.
  FakeRun a1{"a1", "A", "A", "stopped", 0.1}, a2{"a2", "A", "A", "stopped", 0.1};
  a1.t_stop = 50, a2.t_stop = 60;
  a1.columns["phi_tolerance"] = "0.0", a2.columns["phi_tolerance"] = "0.001";
  write_catalog({a1, a2});
  shields::analysis::SweepAnalysisOptions opt;
  opt.n_boot = 0;
  try {
    shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt);
    FAIL() << "pooled two phi tolerances";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("differ in phi_tolerance"), std::string::npos) << e.what();
  }
  fs::remove(dir_ / "catalog.sqlite");
  a1.columns = {{"skin", "0.3"}}, a2.columns = {{"skin", "0.5"}};
  write_catalog({a1, a2});
  EXPECT_NO_THROW(shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt));
  // Every marked row is a catalog column, and names every run, the coupled fluid or a protocol.
  std::set<std::string> columns;
  for (const auto& c : shields::sweep::column_table()) columns.insert(c.name);
  int marked = 0;
  for (const auto& spec : shields::parameter_table()) {
    if (spec.measurement.empty()) continue;
    ++marked;
    EXPECT_TRUE(columns.count(spec.key)) << spec.name();
    EXPECT_TRUE(spec.measurement == "all" || spec.measurement == "coupled" ||
                shields::find_protocol(spec.measurement))
        << spec.name() << ": " << spec.measurement;
  }
  EXPECT_GE(marked, 40);
}

TEST_F(SweepAnalysis, RunsOfOneSystemThatDifferInAProtocolSettingAreRefused) {
  // Two ramps of one bed with different t_hold_max are two measurements, not one sample of 2.
  FakeRun b1{"b1", "B", "B", "failed"}, b2{"b2", "B", "B", "failed"};
  b1.theta_failure = 0.5, b2.theta_failure = 0.6;
  b1.columns["t_hold_max"] = "50.0", b2.columns["t_hold_max"] = "100.0";
  write_catalog({b1, b2});
  shields::analysis::SweepAnalysisOptions opt;
  opt.n_boot = 0;
  try {
    shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt);
    FAIL() << "pooled two t_hold_max";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("protocol-B runs of system G1_b4_n100_W10 differ in t_hold_max"),
              std::string::npos) << m;
    EXPECT_NE(m.find("'50.0' in b1"), std::string::npos) << m;
    EXPECT_NE(m.find("'100.0' in b2"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(dir_ / "analysis"));
  // Protocol A: t_max decides which beds count as stopped.
  fs::remove(dir_ / "catalog.sqlite");
  FakeRun a1{"a1", "A", "A", "stopped", 0.1}, a2{"a2", "A", "A", "mobile", 0.3};
  a1.t_stop = 50, a2.columns["t_max"] = "1000.0";
  write_catalog({a1, a2});
  EXPECT_THROW(shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt),
               std::runtime_error);
  // The same runs agreeing in t_max are one measurement; a setting of the other protocol
  // (ramp_fraction on A runs) does not count.
  fs::remove(dir_ / "catalog.sqlite");
  a2.columns = {{"ramp_fraction", "0.5"}};
  write_catalog({a1, a2});
  EXPECT_NO_THROW(shields::analysis::analyze_sweeps({dir_}, dir_ / "analysis", opt));
}
