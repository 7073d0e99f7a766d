// The steps of analyze_sweeps (analysis/sweep_steps.hpp) one at a time, on hand-made run records.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "shields/analysis/sweep_steps.hpp"
#include "shields/analysis/weibull.hpp"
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

std::string fmt_id(int seed, double theta) {
  return "s" + std::to_string(seed) + "_" + std::to_string(theta);
}

}  // namespace

// The factor study's arms (docs/factors.md): friction and turbulent fluctuations make systems of
// their own, labelled after the size; the study's model keeps its label.
TEST(SweepSteps, FrictionAndFluctuationsMakeSystemsOfTheirOwn) {
  std::vector<RunRecord> runs = {run("m", "A", "stopped", 0.3), run("f", "A", "stopped", 0.3),
                                 run("t", "A", "stopped", 0.3), run("ft", "A", "stopped", 0.3)};
  const std::pair<const char*, const char*> arms[] = {
      {"0.0", "off"}, {"0.5", "off"}, {"0.0", "random_walk"}, {"0.5", "random_walk"}};
  for (std::size_t i = 0; i < runs.size(); ++i)
    runs[i].settings = {{"friction", arms[i].first}, {"fluctuations", arms[i].second}};
  EXPECT_EQ(key_of(runs[0]).label(), "G1_b4_n100_W10");
  EXPECT_EQ(key_of(runs[1]).label(), "G1_b4_n100_W10_mu0.5");
  EXPECT_EQ(key_of(runs[2]).label(), "G1_b4_n100_W10_turb");
  EXPECT_EQ(key_of(runs[3]).label(), "G1_b4_n100_W10_mu0.5_turb");
  EXPECT_FALSE(key_of(runs[0]).same_fluid(key_of(runs[1])));
  EXPECT_EQ(group_runs(runs).a.size(), 4u);
  // Families too: the sizes of one arm are collapsed together, never with another arm's.
  EXPECT_EQ(family_label(family_of(key_of(runs[0]))), "G1_b4");
  EXPECT_EQ(family_label(family_of(key_of(runs[3]))), "G1_b4_mu0.5_turb");
  EXPECT_FALSE(family_of(key_of(runs[2])) == family_of(key_of(runs[0])));
}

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

TEST(SweepSteps, ThetaZeroBoundIsTheLowestMobilisingThetaWithOneRampStepBelow) {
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
  // Two runs are too few for either end of the lower quartile's interval: no value, and why;
  // the lowest mobilising Θ stays as the bound.
  const BoundaryRow& b = theta_0.at(key_of(runs[0]));
  EXPECT_TRUE(std::isnan(b.value));
  EXPECT_TRUE(std::isnan(b.determined()));
  EXPECT_EQ(b.method, "quantile_0.25");
  EXPECT_TRUE(std::isinf(b.hi));
  EXPECT_NE(b.note.find("unresolved: 2 runs, too few"), std::string::npos) << b.note;
  EXPECT_EQ(cell(rep.boundaries, 0, "quantity"), "theta_0");
  EXPECT_EQ(cell(rep.boundaries, 1, "quantity"), "theta_0_min");
  EXPECT_EQ(cell(rep.boundaries, 1, "value"), num(0.25));
  EXPECT_EQ(cell(rep.boundaries, 1, "ci_hi"), num(0.25));
  EXPECT_EQ(cell(rep.boundaries, 1, "ci_lo"), num(0.25 / 1.02));
  EXPECT_EQ(cell(rep.boundaries, 1, "n_runs"), "2");
  EXPECT_EQ(cell(rep.boundaries, 2, "quantity"), "theta_first_mobile_mean");
  EXPECT_EQ(cell(rep.boundaries, 2, "value"), num(0.275));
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

// t_s − t_s0 on replica means: three replicas per Θ (seeds 1 … 3, each with its Θ = 0 run), and
// at Θ = 0.35 one replica never stopped: that Θ is left out and counted.
TEST(SweepSteps, StoppingTimeMeansLeaveOutCensoredThetasAndFitTheExponent) {
  std::vector<RunRecord> runs;
  for (int seed = 1; seed <= 3; ++seed) {
    runs.push_back(run("z" + std::to_string(seed), "A", "stopped", 0.0));
    runs.back().seed = seed, runs.back().t_stop = 10.0 * seed;
    for (double th : {0.1, 0.15, 0.2, 0.25, 0.3, 0.35}) {
      const bool censored = th == 0.35 && seed == 2;
      runs.push_back(run(fmt_id(seed, th), "A", censored ? "mobile" : "stopped", th));
      runs.back().seed = seed;
      runs.back().t_stop = 10.0 * seed + 2 * std::pow(0.4 - th, -1.5) * (1 + 0.05 * (seed - 2));
    }
    runs.push_back(run(fmt_id(seed, 0.5), "A", "mobile", 0.5));
    runs.back().seed = seed;
  }
  for (RunRecord& r : runs) r.t_max = 100;  // a mobile run's horizon
  const RunGroups g = group_runs(runs);
  Report rep({}, runs.size(), 0.95);
  const auto theta_c = theta_c_step(g, 0.95, rep);  // the gap [0.35, 0.5]
  stopping_means_step(g, theta_c, 0.95, rep);
  ASSERT_EQ(rep.power_law_means.rows.size(), 4u);
  EXPECT_EQ(cell(rep.power_law_means, 0, "critical_kind"), "fitted");
  EXPECT_EQ(cell(rep.power_law_means, 0, "n_points"), "5");
  EXPECT_EQ(cell(rep.power_law_means, 0, "n_excluded_points"), "2");  // Θ = 0.35 and 0.5
  EXPECT_EQ(cell(rep.power_law_means, 0, "n_censored_runs"), "4");
  EXPECT_NEAR(std::stod(cell(rep.power_law_means, 0, "exponent")), 1.5, 1e-3);
  EXPECT_NEAR(std::stod(cell(rep.power_law_means, 0, "critical")), 0.4, 1e-4);
  // Both outcomes at Θ = 0.35: Θ_c = 0.35 (a tie) with an interval reaching down to 0.154, and
  // x_c = Θ_c with that interval propagated keeps only the means below it: too few, and why.
  EXPECT_EQ(cell(rep.power_law_means, 1, "critical_kind"), "theta_c");
  EXPECT_EQ(cell(rep.power_law_means, 1, "exponent"), "");
  EXPECT_NE(cell(rep.power_law_means, 1, "note").find("need at least 3 usable means, got 2"),
            std::string::npos)
      << cell(rep.power_law_means, 1, "note");
  EXPECT_EQ(rep.power_law_mean_points.rows.size(), 7u);
  // The censored likelihood keeps Θ = 0.35 (its mobile replica enters at its horizon) and leaves
  // out Θ = 0.5, where no replica stopped.
  EXPECT_EQ(cell(rep.power_law_means, 2, "critical_kind"), "fitted_censored");
  EXPECT_EQ(cell(rep.power_law_means, 2, "n_points"), "6");
  EXPECT_EQ(cell(rep.power_law_means, 2, "n_censored_runs"), "1");
  EXPECT_NEAR(std::stod(cell(rep.power_law_means, 2, "exponent")), 1.5, 0.05)
      << cell(rep.power_law_means, 2, "note");
  EXPECT_NEAR(std::stod(cell(rep.power_law_means, 2, "critical")), 0.4, 0.01);
  EXPECT_EQ(cell(rep.power_law_means, 3, "critical_kind"), "theta_c_censored");
  EXPECT_EQ(cell(rep.power_law_means, 3, "exponent"), "");
  EXPECT_NE(cell(rep.power_law_means, 3, "note").find("needs >= 3 values of x"), std::string::npos)
      << cell(rep.power_law_means, 3, "note");
}

// 100 protocol-B runs per width whose Θ_f follow the weakest-link law α = 3, Θ_loc = 0.3,
// β = 0.2 M^(−1/3) with M = 2 W (H_eff = 2), and each width's SizeData.
void weakest_link_family(const std::vector<double>& widths, std::vector<RunRecord>& runs,
                         std::vector<SizeData>& sizes) {
  runs.reserve(100 * widths.size());  // g.events keys the runs by address
  for (std::size_t s = 0; s < widths.size(); ++s) {
    const double m = widths[s] * 2.0;
    for (double v : sample_weibull({3.0, 0.2 * std::pow(m, -1 / 3.0), 0.3}, 100, 7 + s)) {
      runs.push_back(run("b" + std::to_string(runs.size()), "B", "failed", 0.0));
      runs.back().width = widths[s];
      runs.back().theta_failure = v;
    }
    SizeData sd;
    sd.k = key_of(runs.back());
    sd.h_eff = 2.0;
    sizes.push_back(sd);
  }
}

// A family of three sizes whose Θ_f follow the weakest-link law: the collapse recovers α, and the
// lowest mobilising Θ gives the family's Θ_0 below every sample.
TEST(SweepSteps, FamilyCollapseRecoversTheShapeAndLocatesThetaZero) {
  const std::vector<double> widths{10.0, 20.0, 40.0};  // H_eff = 2: M = 20, 40, 80
  std::vector<RunRecord> runs;
  std::vector<SizeData> sizes;
  weakest_link_family(widths, runs, sizes);
  RunGroups g = group_runs(runs);
  for (std::size_t s = 0; s < widths.size(); ++s) {  // the lowest mobilising Θ: Θ_0 = 0.25
    const auto t1 = sample_weibull({3.0, 0.15 * std::pow(widths[s] * 2.0, -1 / 3.0), 0.25}, 100,
                                   19 + s);
    for (std::size_t j = 0; j < 100; ++j) g.events[&runs[100 * s + j]].first_mobile_theta = t1[j];
  }
  Report rep({}, runs.size(), 0.95);
  const auto fam = family_weibull_step(sizes, g, {}, 0.95, rep);
  const FamilyWeibull& f = fam.at({1.0, 4.0});
  // The first mobilisations pass the weakest-link diagnostic: Θ_0 is their collapse's location.
  EXPECT_EQ(f.theta_0.method, "weakest_link_location") << f.theta_0.note;
  EXPECT_NEAR(f.theta_0.value, 0.25, 0.01);
  EXPECT_LT(f.theta_0.lo, f.theta_0.value);
  EXPECT_GT(f.theta_0.hi, f.theta_0.value);
  EXPECT_NEAR(f.alpha.at("fitted"), 3.0, 0.6);
  EXPECT_TRUE(std::isnan(f.alpha.at("theta_c")));  // no protocol-A system
  EXPECT_EQ(f.regime, "undecided");                // and so no Θ_c to tell the regime
  // first_mobile fitted, then Θ_f at theta_c (not fitted), fitted and theta_0, and the readings
  // at the regime's location (none here: no Θ_c).
  ASSERT_EQ(rep.weibull_family.rows.size(), 6u);
  EXPECT_EQ(cell(rep.weibull_family, 4, "size_measure"), "pooled_rescaled");
  EXPECT_EQ(cell(rep.weibull_family, 5, "size_measure"), "mean_scaling");
  EXPECT_EQ(cell(rep.weibull_family, 5, "alpha"), "");
  EXPECT_EQ(cell(rep.weibull_family, 2, "location_kind"), "fitted");
  EXPECT_EQ(cell(rep.weibull_family, 2, "lr_dof"), "2");
  EXPECT_EQ(cell(rep.weibull_family, 2, "n_samples"), "300");
  EXPECT_EQ(cell(rep.weibull_family, 3, "location_kind"), "theta_0");
  EXPECT_EQ(cell(rep.boundaries, 0, "quantity"), "theta_0_family");
  EXPECT_EQ(cell(rep.boundaries, 1, "quantity"), "regime");
}

// The weakest-link family of three sizes, each run first mobilising where it fails, and a
// protocol-A bed of the same fluid (W = 25) to give it a Θ_c. Not copied: the groups key the
// runs by address.
struct FamilyBesideA {
  std::vector<RunRecord> runs;
  std::vector<SizeData> sizes;
  RunGroups g;
  Key ka;
  FamilyBesideA() {
    weakest_link_family({10.0, 20.0, 40.0}, runs, sizes);
    g = group_runs(runs);
    for (auto& r : runs) g.events[&r].first_mobile_theta = r.theta_failure;
    ka = sizes.front().k;
    ka.width = 25;
  }
  FamilyBesideA(const FamilyBesideA&) = delete;
};

// The same family beside a protocol-A Θ_c: below the Θ_f collapse's location (high Re_p, Θ_0 is
// that location) or consistent with it (low Re_p, the readings at Θ_c).
TEST(SweepSteps, TheRegimeIsDecidedFromTheThetaFLocationAgainstThetaC) {
  FamilyBesideA fx;
  auto& [runs, sizes, g, ka] = fx;
  for (const auto& [tc, regime] : {std::pair{0.2, "high_re_p"}, std::pair{0.3, "low_re_p"}}) {
    SCOPED_TRACE(regime);
    std::map<Key, BoundaryRow> theta_c;
    theta_c[ka] = BoundaryRow{tc, 0.005, tc - 0.01, tc + 0.001, "gap_midpoint", "", 20};
    Report rep({}, runs.size(), 0.95);
    const FamilyWeibull f = family_weibull_step(sizes, g, theta_c, 0.95, rep).at({1.0, 4.0});
    EXPECT_EQ(f.regime, regime);
    bool pooled = false;
    for (std::size_t r = 0; r < rep.weibull_family.rows.size(); ++r)
      if (cell(rep.weibull_family, r, "size_measure") == "pooled_rescaled") {
        pooled = true;
        EXPECT_EQ(cell(rep.weibull_family, r, "location_kind"),
                  std::string(regime) == "high_re_p" ? "theta_0" : "theta_c");
        EXPECT_NEAR(std::stod(cell(rep.weibull_family, r, "alpha")), 3.0, 0.6);
      }
    EXPECT_TRUE(pooled);
    if (std::string(regime) == "high_re_p") {
      EXPECT_EQ(f.theta_0.method, "theta_f_collapse_location");
      EXPECT_NEAR(f.theta_0.value, 0.3, 0.01);
      EXPECT_GT(f.theta_0.lo, tc);
    }
  }
}

// Low Re_p with a Θ_f below Θ_c's value (Θ_c = 0.315 [0.25, 0.35], truth Θ_loc = 0.3): the fixed
// location cannot be used; the fitted one lies inside Θ_c's interval, so Θ_loc is profiled within
// it (the fitted collapse, row theta_c_profiled) and α at Θ_c is that fit's, near the truth 3.
// Θ_c = 0.35 [0.34, 0.365] does not hold the fitted location: no α at Θ_c at all.
TEST(SweepSteps, AThetaFBelowThetaCProfilesTheLocationWithinThetaCsInterval) {
  FamilyBesideA fx;
  auto& [runs, sizes, g, ka] = fx;
  double min_f = 1;
  for (const auto& r : runs) min_f = std::min(min_f, r.theta_failure);
  ASSERT_LT(min_f, 0.315);  // the case of this test: a failure below Θ_c's value
  for (const auto& [tc, lo, hi] : {std::tuple{0.315, 0.25, 0.35}, std::tuple{0.35, 0.34, 0.365}}) {
    SCOPED_TRACE(tc);
    std::map<Key, BoundaryRow> theta_c;
    theta_c[ka] = BoundaryRow{tc, 0.02, lo, hi, "gap_midpoint", "", 20};
    Report rep({}, runs.size(), 0.95);
    const FamilyWeibull f = family_weibull_step(sizes, g, theta_c, 0.95, rep).at({1.0, 4.0});
    int profiled = 0;
    for (std::size_t r = 0; r < rep.weibull_family.rows.size(); ++r)
      profiled += cell(rep.weibull_family, r, "location_kind") == "theta_c_profiled";
    if (tc == 0.315) {
      EXPECT_EQ(f.regime, "low_re_p");
      EXPECT_GE(profiled, 1);
      EXPECT_NEAR(f.alpha.at("theta_c"), 3.0, 0.6);
      EXPECT_EQ(f.alpha.at("theta_c"), f.alpha.at("fitted"));
      EXPECT_EQ(f.location.at("theta_c"), f.location.at("fitted"));
      EXPECT_GE(f.location.at("theta_c"), lo);
    } else {
      EXPECT_EQ(profiled, 0);  // the fitted location lies below Θ_c's interval (or no regime)
      EXPECT_TRUE(std::isnan(f.alpha.at("theta_c")));
    }
  }
}
