// Protocols A and B end to end through `shields run` (docs/protocols.md §6, §7).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include <fmt/format.h>

#include "../support/support.hpp"

namespace fs = std::filesystem;
using shields::test::fresh_dir;
using shields::test::read_text;
using shields::test::shields_cli;
using shields::test::write_text;

namespace {

nlohmann::json summary(const fs::path& dir) {
  return nlohmann::json::parse(read_text(dir / "summary.json"));
}

std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
  std::istringstream in(read_text(p));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (line.back() == ',') cells.push_back("");
    if (header.empty()) {
      header = cells;
      continue;
    }
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
    rows.push_back(row);
  }
  return rows;
}

const char* settle_config = R"(
[system]
n = 100
width = 10.0
seed = 5
[model]
theta = 0.0
gamma = 0.25
b = 4.0
[run]
protocol = "A"
t_max = 400.0
[output]
timeseries_interval = 5.0
)";

class Protocols : public ::testing::Test {
 protected:
  static fs::path settled;  // a protocol-A run at Θ = 0, shared by the tests
  static void SetUpTestSuite() {
    settled = fresh_dir("settled");
    const fs::path cfg = fs::temp_directory_path() / "shields_settle.toml";
    write_text(cfg, settle_config);
    ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + settled.string()), 0);
  }
};
fs::path Protocols::settled;

void expect_same_outputs(const fs::path& a, const fs::path& b) {
  for (const char* f : {"timeseries.csv", "profiles.csv", "final_state.csv", "config.toml"})
    EXPECT_EQ(read_text(a / f), read_text(b / f)) << f;
  if (fs::exists(a / "events.csv")) {
    EXPECT_EQ(read_text(a / "events.csv"), read_text(b / "events.csv"));
  }
  auto sa = summary(a), sb = summary(b);
  sa.erase("performance");
  sb.erase("performance");
  EXPECT_EQ(sa.dump(), sb.dump());
}

}  // namespace

TEST_F(Protocols, AtZeroShieldsNumberTheBedComesToRest) {
  const auto s = summary(settled);
  EXPECT_EQ(s["status"], "stopped");
  ASSERT_TRUE(s["results"]["t_stop"].is_number());
  const double t_stop = s["results"]["t_stop"];
  EXPECT_GT(t_stop, 5.0);
  EXPECT_LT(s["results"]["final"]["a_max"].get<double>(), 0.1);
  EXPECT_LT(s["results"]["final"]["max_speed"].get<double>(), 0.01);
  EXPECT_GT(s["results"]["final"]["surface_height"].get<double>(), 5.0);
}

TEST_F(Protocols, AtLargeShieldsNumberTheBedStaysMobile) {
  const fs::path out = fresh_dir("mobile");
  const fs::path cfg = fs::temp_directory_path() / "shields_mobile.toml";
  write_text(cfg, settle_config);
  ASSERT_EQ(shields_cli("run " + cfg.string() +
                        " --quiet --set model.theta=2.0 --set run.t_max=20 --out " + out.string()),
            0);
  const auto s = summary(out);
  EXPECT_EQ(s["status"], "mobile");
  EXPECT_TRUE(s["results"]["t_stop"].is_null());
  EXPECT_GT(s["results"]["final"]["mean_vx"].get<double>(), 1.0);
}

TEST_F(Protocols, SpeedThresholdRejectsGrainsFallingAtTerminalVelocity) {
  // Two grains high above the wall, already at terminal velocity -m_i g'/B_i: no net acceleration.
  const shields::Model m = shields::Model::from_params(
      shields::ParamSet::from_toml_string(settle_config, "settle_config"));
  const auto& small = m.species[shields::small_species];
  const auto& large = m.species[shields::large_species];
  const fs::path state = fs::temp_directory_path() / "shields_falling.csv";
  write_text(state, fmt::format("x,y,diameter,vx,vy\n2,3000,{:.17g},0,{:.17g}\n"
                                "7,3000,{:.17g},0,{:.17g}\n",
                                small.diameter, -1 / small.drag_rate, large.diameter,
                                -1 / large.drag_rate));
  const std::string base = "run " + fs::temp_directory_path().string() +
                           "/shields_settle.toml --quiet --set run.t_max=2 --set run.start_from=" +
                           state.string();
  const fs::path guarded = fresh_dir("guarded"), bare = fresh_dir("bare");
  ASSERT_EQ(shields_cli(base + " --out " + guarded.string()), 0);
  ASSERT_EQ(shields_cli(base + " --set model.v_thresh=inf --out " + bare.string()), 0);
  EXPECT_EQ(summary(guarded)["status"], "mobile");
  EXPECT_EQ(summary(bare)["status"], "stopped");
  EXPECT_LT(summary(bare)["results"]["t_stop"].get<double>(), 0.01);
}

TEST_F(Protocols, ProtocolBFailsAboveItsStartWithConsistentEvents) {
  const fs::path out = fresh_dir("onset");
  const fs::path cfg = fs::temp_directory_path() / "shields_onset.toml";
  write_text(cfg, std::string(settle_config) + "");
  ASSERT_EQ(shields_cli("run " + cfg.string() +
                        " --quiet --set run.protocol=B --set run.theta_start=0.05"
                        " --set run.ramp_fraction=0.05 --set run.t_hold_max=10 --set run.t_max=3000"
                        " --set run.start_from=" + settled.string() + " --out " + out.string()),
            0);
  const auto s = summary(out);
  ASSERT_EQ(s["status"], "failed");
  const double theta_f = s["results"]["theta_failure"];
  EXPECT_GT(theta_f, 0.05);
  const double height = summary(settled)["results"]["final"]["surface_height"];
  const double depth = s["results"]["failure_depth"];
  EXPECT_GT(depth, -1.5);
  EXPECT_LT(depth, height);
  EXPECT_TRUE(s["results"]["mobilization_time"].is_number());
  const auto events = read_csv(out / "events.csv");
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().at("kind"), "permanent");
  EXPECT_DOUBLE_EQ(std::stod(events.back().at("theta")), theta_f);
  double last_end = 0, last_theta = 0;
  for (const auto& e : events) {
    const double start = std::stod(e.at("start")), end = std::stod(e.at("end"));
    const double theta = std::stod(e.at("theta"));
    EXPECT_LE(start, end);
    EXPECT_GE(start, last_end);
    EXPECT_GE(theta, last_theta);
    last_end = end;
    last_theta = theta;
  }
  EXPECT_EQ(events.size(), s["results"]["events"].size());
}

TEST_F(Protocols, ContactStressOfAStaticBedCarriesTheWeightAbove) {
  const fs::path out = fresh_dir("static");
  ASSERT_EQ(shields_cli("run " + fs::temp_directory_path().string() +
                        "/shields_settle.toml --quiet --set run.protocol=fixed --set run.t_max=0.01"
                        " --set run.start_from=" + settled.string() + " --out " + out.string()),
            0);
  // Weight per unit width above each height, from the grains themselves (m_i = D_i^2, g' = 1).
  const auto grains = read_csv(out / "final_state.csv");
  const auto layers = read_csv(out / "profiles.csv");
  const double width = 10.0;
  const double surface = summary(out)["results"]["final"]["surface_height"];
  // Layers are one grain thick and hold ~7 grains in this narrow bed, so the layer stress
  // fluctuates with the layering: compare 3-layer running means, and the bulk as a whole.
  const std::string last = layers.back().at("snapshot");  // the final snapshot
  std::vector<double> ys, syy, weight;
  for (const auto& L : layers) {
    if (L.at("snapshot") != last) continue;
    const double y = std::stod(L.at("y"));
    double w = 0;
    for (const auto& g : grains) {
      const double d = std::stod(g.at("diameter"));
      if (std::stod(g.at("y")) > y) w += d * d / width;
    }
    ys.push_back(y);
    syy.push_back(std::stod(L.at("stress_yy")));
    weight.push_back(w);
    if (y > 1.0 && y < surface - 1.0) {
      EXPECT_GT(std::stod(L.at("pressure")), 0.0) << y;
    }
  }
  int compared = 0;
  double total_s = 0, total_w = 0;
  for (std::size_t k = 1; k + 1 < ys.size(); ++k) {
    if (ys[k] < 2.0 || ys[k] > surface - 2.0) continue;
    const double s3 = (syy[k - 1] + syy[k] + syy[k + 1]) / 3;
    const double w3 = (weight[k - 1] + weight[k] + weight[k + 1]) / 3;
    EXPECT_NEAR(s3, w3, 0.25 * w3) << "layers around y = " << ys[k];
    total_s += syy[k];
    total_w += weight[k];
    ++compared;
  }
  EXPECT_GE(compared, 3);
  EXPECT_NEAR(total_s / total_w, 1.0, 0.1);
}

TEST_F(Protocols, InterruptAndResumeEqualsTheContinuousRunForA) {
  const fs::path cfg = fs::temp_directory_path() / "shields_settle.toml";
  const fs::path whole = fresh_dir("whole_a"), parts = fresh_dir("parts_a");
  const std::string args = "run " + cfg.string() + " --quiet --set run.t_max=30 --set output.profile_interval=7";
  ASSERT_EQ(shields_cli(args + " --out " + whole.string()), 0);
  ASSERT_EQ(shields_cli(args + " --stop-at-step 12345 --out " + parts.string()), 3);
  ASSERT_TRUE(fs::exists(parts / "checkpoint.bin"));
  ASSERT_FALSE(fs::exists(parts / "summary.json"));
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string() + " --stop-at-step 20000"), 3);
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string()), 0);
  expect_same_outputs(whole, parts);
}

TEST_F(Protocols, InterruptAndResumeEqualsTheContinuousRunForB) {
  const fs::path cfg = fs::temp_directory_path() / "shields_settle.toml";
  const fs::path whole = fresh_dir("whole_b"), parts = fresh_dir("parts_b");
  const std::string args = "run " + cfg.string() +
                           " --quiet --set run.protocol=B --set run.theta_start=0.05"
                           " --set run.ramp_fraction=0.05 --set run.t_hold_max=10 --set run.t_max=3000"
                           " --set run.start_from=" + settled.string();
  ASSERT_EQ(shields_cli(args + " --out " + whole.string()), 0);
  const std::int64_t total = summary(whole)["steps"];
  ASSERT_EQ(shields_cli(args + " --stop-at-step " + std::to_string(total / 2) + " --out " +
                        parts.string()),
            3);
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string()), 0);
  expect_same_outputs(whole, parts);
}

TEST_F(Protocols, CorruptedOrTruncatedCheckpointIsRefusedAndNothingIsLost) {
  const fs::path cfg = fs::temp_directory_path() / "shields_settle.toml";
  const fs::path dir = fresh_dir("corrupt");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --set run.t_max=5 --stop-at-step 3000 --out " + dir.string()), 3);
  const std::string ts = read_text(dir / "timeseries.csv");
  std::string ckpt = read_text(dir / "checkpoint.bin");
  std::string bad = ckpt;
  bad[bad.size() / 2] ^= 0x20;
  write_text(dir / "checkpoint.bin", bad);
  std::string err;
  EXPECT_EQ(shields_cli("run --quiet --resume " + dir.string(), &err), 2);
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  write_text(dir / "checkpoint.bin", ckpt.substr(0, ckpt.size() - 100));
  EXPECT_EQ(shields_cli("run --quiet --resume " + dir.string(), &err), 2);
  EXPECT_NE(err.find("truncated"), std::string::npos) << err;
  EXPECT_EQ(read_text(dir / "timeseries.csv"), ts);  // untouched
  write_text(dir / "checkpoint.bin", ckpt);           // the good one still resumes
  EXPECT_EQ(shields_cli("run --quiet --resume " + dir.string()), 0);
}
