// `shields reproduce all --scale smoke`: the whole chain (sweeps, analysis, figures) on tiny beds,
// from the built binary (SHIELDS_BINARY) with the Debian python (SHIELDS_PYTHON). Every figure of
// examples/reproduce/figures.toml must come out as a real PNG of sensible size and a PDF. (How
// long it takes is measured by bench/reproduce/smoke.sh, not here.)
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_helpers.hpp"

namespace fs = std::filesystem;
using shields::analysis::testing::read_rows;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Figure names: the [figures.<name>] headers of the manifest.
std::vector<std::string> manifest_figures() {
  const std::string text = slurp(fs::path(SHIELDS_SOURCE_DIR) / "examples/reproduce/figures.toml");
  std::vector<std::string> out;
  const std::regex re(R"(^\[figures\.([A-Za-z0-9_]+)\])");
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, re)) out.push_back(m[1]);
  }
  return out;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}

}  // namespace

TEST(ReproduceSmoke, WritesEveryFigure) {
  const auto figures = manifest_figures();
  ASSERT_GE(figures.size(), 7u) << "examples/reproduce/figures.toml lists too few figures";
  const fs::path out = fs::temp_directory_path() / fmt::format("shields_reproduce_smoke_{}", getpid());
  fs::remove_all(out);
  const std::string log = (out.string() + ".log");
  const std::string cmd = fmt::format(
      "cd '{}' && '{}' reproduce all --scale smoke --out '{}' --jobs 2 --quiet --python '{}' "
      "--plans '{}/examples/reproduce' > '{}' 2>&1",
      SHIELDS_SOURCE_DIR, SHIELDS_BINARY, out.string(), SHIELDS_PYTHON, SHIELDS_SOURCE_DIR, log);
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << "shields reproduce failed (main.cpp must register "
                                       "add_reproduce_command); its output:\n" << slurp(log);

  for (const auto& name : figures) {
    SCOPED_TRACE(name);
    const fs::path png = out / "figures" / (name + ".png");
    const fs::path pdf = out / "figures" / (name + ".pdf");
    ASSERT_TRUE(fs::exists(png));
    ASSERT_TRUE(fs::exists(pdf));
    const std::string p = slurp(png);
    ASSERT_GT(p.size(), 24u);
    EXPECT_EQ(p.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(p.substr(12, 4), "IHDR");
    const std::uint32_t w = be32(p, 16), h = be32(p, 20);
    EXPECT_GE(w, 600u);
    EXPECT_GE(h, 400u);
    EXPECT_LE(w, 4000u);
    EXPECT_LE(h, 4000u);
    EXPECT_GT(p.size(), 15000u) << "a near-empty image";
    EXPECT_EQ(slurp(pdf).substr(0, 5), "%PDF-");
  }
  for (const char* t : {"runs.csv", "boundaries.csv", "weibull.csv", "power_laws.csv",
                        "effective_size.csv", "profiles.csv", "failure_depth.csv",
                        "flow_curves.csv", "phase_marks.csv", "velocity_ratios.csv",
                        "re_p_crossing.csv", "analysis.json"})
    EXPECT_TRUE(fs::exists(out / "tables" / t)) << t;

  for (const char* t : {"weibull_family.csv", "weibull_family_collapse.csv", "power_law_means.csv",
                        "power_law_mean_points.csv", "finite_size_study.csv",
                        "finite_size_zeta.csv"})
    EXPECT_TRUE(fs::exists(out / "tables" / t)) << t;

  // Real runs went into the tables: protocol A and B runs, a located Θ_c, Θ_0's bound and the
  // family's Θ_0 row (a value or the reason there is none).
  auto rec = nlohmann::json::parse(slurp(out / "reproduce.json"));
  EXPECT_GT(rec["analysis"]["done_runs"].get<int>(), 20);
  // Each sweep's cost: --dry-run's estimate beside the CPU its catalog spent.
  for (const auto& [plan, sw] : rec["sweeps"].items()) {
    SCOPED_TRACE(plan);
    ASSERT_TRUE(sw.contains("estimate_core_hours")) << sw.dump();
    EXPECT_GT(sw["estimate_core_hours"].get<double>(), 0.0);
    EXPECT_GT(sw["actual_core_hours"].get<double>(), 0.0);
    EXPECT_NEAR(sw["actual_over_estimate"].get<double>(),
                sw["actual_core_hours"].get<double>() / sw["estimate_core_hours"].get<double>(),
                1e-9);
  }
  const std::string bounds = slurp(out / "tables" / "boundaries.csv");
  EXPECT_NE(bounds.find(",theta_0_min,0."), std::string::npos) << bounds;
  EXPECT_NE(bounds.find(",theta_0_family,"), std::string::npos) << bounds;

  // reproduce also writes results.md: python/figures/results_tables.py's markdown of the tables
  // (what docs/reproduction.md's Results are made of).
  const fs::path md = out / "results.md";
  ASSERT_TRUE(fs::exists(md)) << slurp(log);
  EXPECT_EQ(rec["results_md"]["exit"].get<int>(), 0);
  const std::string text = slurp(md);
  for (const char* part : {"**The study's numbers per family**", "**Boundaries**", "**Weibull fits of Θ_f**", "**Power laws**",
                           "**Weibull collapse of each family**", "**Power laws on replica means**",
                           "**Finite-size fits (C and ξ together)**",
                           "**ξ as the study (C from the largest width)**", "**Failure depths**"})
    EXPECT_NE(text.find(part), std::string::npos) << part;
  EXPECT_TRUE(std::regex_search(text, std::regex(R"(\| 0\.\d+ \[0\.\d+, 0\.\d+\] \|)")))
      << "no number with its interval:\n" << text;
  // Nothing unresolved reaches a table or results.md as a number (docs/analysis.md §1c): no
  // negative Θ_0, no value with an open interval, no fit at an unresolved Θ_0.
  auto open = [](const std::string& v) { return v == "inf" || v == "-inf"; };
  std::map<std::string, bool> family_theta_0;  // family -> its Θ_0 is resolved
  for (auto& r : read_rows(out / "tables" / "boundaries.csv")) {
    SCOPED_TRACE(r["system"] + " " + r["quantity"]);
    if (r["value"].empty()) continue;
    // a Θ_0 whose interval reaches 0 is a bound (Θ_0 >= 0 holds by physics, not by the data)
    if (r["quantity"] == "theta_0_family") {
      EXPECT_GT(std::stod(r["ci_lo"]), 0.0) << r["note"];
    }
    if (r["quantity"].rfind("theta_0", 0) == 0) {
      EXPECT_GE(std::stod(r["value"]), 0.0);
    }
    EXPECT_FALSE(open(r["ci_lo"]) || open(r["ci_hi"])) << r["note"];
  }
  for (auto& r : read_rows(out / "tables" / "boundaries.csv"))
    if (r["quantity"] == "theta_0_family") family_theta_0[r["system"]] = !r["value"].empty();
  for (auto& r : read_rows(out / "tables" / "weibull_family.csv")) {
    SCOPED_TRACE(r["system"] + " " + r["sample"] + " " + r["location_kind"]);
    if (r["alpha"].empty()) continue;
    EXPECT_FALSE(open(r["alpha_lo"]) || open(r["alpha_hi"]) || open(r["location_lo"]));
    if (r["location_kind"] == "theta_0") {
      EXPECT_TRUE(family_theta_0[r["system"]]);
    }
  }
  for (auto& r : read_rows(out / "tables" / "power_law_means.csv")) {
    if (r["critical_kind"] == "theta_0" && !r["exponent"].empty()) {
      EXPECT_TRUE(family_theta_0[r["system"]]) << r["system"];
    }
    // t_m's exponent is a value only with a closed interval above 0 (open below: a bound)
    if (r["quantity"] == "mobilization_time" && !r["exponent"].empty()) {
      EXPECT_GT(std::stod(r["exponent_lo"]), 0.0) << r["system"];
      EXPECT_FALSE(open(r["exponent_hi"])) << r["system"];
    }
  }
  for (auto& r : read_rows(out / "tables" / "finite_size_study.csv")) {
    if (!r["xi"].empty()) {
      EXPECT_EQ(r["xi_resolved"], "1") << r["gamma"];
    }
  }
  // a per-run power law whose exponent's interval holds 0 is no divergence, not an exponent
  EXPECT_FALSE(std::regex_search(
      text, std::regex(R"(\| (fitted|theta_c|theta_0) = [^|]+ \| [-−]?[0-9.e+-]+ \[[-−])")))
      << "an exponent whose interval holds 0 in results.md:\n" << text;
  for (const char* bad : {"[−∞", "[-inf", ", ∞]", ", inf]", "nan, nan"})
    EXPECT_EQ(text.find(bad), std::string::npos) << bad << " in results.md:\n" << text;
  fs::remove_all(out);
  fs::remove(log);
}
