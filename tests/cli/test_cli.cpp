// The `shields` command: bad input, refusal to overwrite, reproducibility, `shields params`.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../support/support.hpp"

namespace fs = std::filesystem;
using shields::test::fresh_dir;
using shields::test::read_text;
using shields::test::shields_cli;
using shields::test::write_text;

namespace {

fs::path config_file(const std::string& name, const std::string& text) {
  return shields::test::config_file("cli", name, text);
}

const char* small = "[system]\nn = 60\nwidth = 10.0\n[model]\ntheta = 0.3\n[run]\nt_max = 3.0\n";

}  // namespace

TEST(Cli, MisspeltKeyIsRefusedWithFileLineAndSuggestion) {
  const auto cfg = config_file("typo", "[system]\nn = 60\n\n[model]\nthetta = 0.3\n");
  const fs::path out = fresh_dir("typo");
  std::string err;
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --out " + out.string(), &err), 2);
  EXPECT_NE(err.find(cfg.string() + ":5"), std::string::npos) << err;
  EXPECT_NE(err.find("unknown parameter 'model.thetta'"), std::string::npos) << err;
  EXPECT_NE(err.find("did you mean 'model.theta'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, OutOfRangeWrongTypeAndMissingFileAreRefused) {
  std::string err;
  const fs::path out = fresh_dir("bad");
  EXPECT_EQ(shields_cli("run " + config_file("neg", "[run]\ndt_fraction = -0.1\n").string() +
                            " --out " + out.string(), &err),
            2);
  EXPECT_NE(err.find("run.dt_fraction"), std::string::npos) << err;
  EXPECT_NE(err.find("out of range"), std::string::npos) << err;
  EXPECT_EQ(shields_cli("run " + config_file("type", "[system]\nn = \"many\"\n").string() +
                            " --out " + out.string(), &err),
            2);
  EXPECT_NE(err.find("system.n"), std::string::npos) << err;
  EXPECT_EQ(shields_cli("run /nonexistent/x.toml --out " + out.string(), &err), 2);
  EXPECT_NE(err.find("/nonexistent/x.toml"), std::string::npos) << err;
  EXPECT_EQ(shields_cli("run " + config_file("choice", "[model]\nphi_wall = \"full\"\n").string() +
                            " --out " + out.string(), &err),
            2);
  EXPECT_NE(err.find("empty exclude"), std::string::npos) << err;
  EXPECT_EQ(shields_cli("run " + config_file("ok", small).string() + " --set model.gama=1 --out " +
                            out.string(), &err),
            2);
  EXPECT_NE(err.find("did you mean 'model.gamma'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, NonEmptyOutputDirectoryIsNeverOverwrittenWithoutForce) {
  const fs::path out = fresh_dir("exists");
  fs::create_directories(out);
  write_text(out / "timeseries.csv", "precious");
  std::string err;
  const auto cfg = config_file("small", small);
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + out.string(), &err), 2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
  EXPECT_EQ(read_text(out / "timeseries.csv"), "precious");
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --quiet --force --out " + out.string()), 0);
  EXPECT_NE(read_text(out / "timeseries.csv"), "precious");
}

TEST(Cli, SameConfigurationAndSeedGiveBitwiseIdenticalOutputs) {
  const auto cfg = config_file("repro", small);
  const fs::path a = fresh_dir("repro_a"), b = fresh_dir("repro_b"), c = fresh_dir("repro_c");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + a.string()), 0);
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + b.string()), 0);
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --set system.seed=2 --out " + c.string()), 0);
  for (const char* f : {"config.toml", "timeseries.csv", "profiles.csv", "final_state.csv"}) {
    EXPECT_EQ(read_text(a / f), read_text(b / f)) << f;
  }
  EXPECT_NE(read_text(a / "final_state.csv"), read_text(c / "final_state.csv"));
  auto sa = nlohmann::json::parse(read_text(a / "summary.json"));
  auto sb = nlohmann::json::parse(read_text(b / "summary.json"));
  EXPECT_GT(sa["performance"]["particle_steps_per_second"].get<double>(), 0.0);
  sa.erase("performance");
  sb.erase("performance");
  EXPECT_EQ(sa.dump(), sb.dump());
  // The resolved configuration re-reads to the same parameters and the same run.
  const fs::path d = fresh_dir("repro_d");
  EXPECT_EQ(shields_cli("run " + (a / "config.toml").string() + " --quiet --out " + d.string()), 0);
  EXPECT_EQ(read_text(a / "final_state.csv"), read_text(d / "final_state.csv"));
}

TEST(Cli, ParamsListsEveryParameter) {
  const fs::path out = fs::temp_directory_path() / "shields_params.txt";
  ASSERT_EQ(shields_cli("params > " + out.string()), 0);
  const std::string text = read_text(out);
  for (const auto& p : shields::parameter_table()) {
    EXPECT_NE(text.find(p.key), std::string::npos) << p.name();
    EXPECT_FALSE(p.doc.empty()) << p.name();
    EXPECT_FALSE(p.unit.empty()) << p.name();
  }
}

namespace {
// Width and height from a PNG's IHDR chunk.
std::pair<int, int> png_size(const fs::path& p) {
  const std::string b = read_text(p);
  if (b.size() < 24 || b.compare(1, 3, "PNG") != 0) return {0, 0};
  auto be32 = [&](std::size_t o) {
    return (int(static_cast<unsigned char>(b[o])) << 24) |
           (int(static_cast<unsigned char>(b[o + 1])) << 16) |
           (int(static_cast<unsigned char>(b[o + 2])) << 8) | int(static_cast<unsigned char>(b[o + 3]));
  };
  return {be32(16), be32(20)};
}
}  // namespace

TEST(Cli, RenderWritesAnImageOfTheExpectedSizeAndAMovie) {
  const auto cfg = config_file("render", std::string(small) +
                                             "[output]\ntrajectory_interval = 0.5\n"
                                             "trajectory_format = \"csv\"\nprofile_interval = 1.0\n");
  const fs::path run = fresh_dir("render");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + run.string()), 0);
  const fs::path png = run / "bed.png", png2 = run / "bed2.png";
  ASSERT_EQ(shields_cli("render " + run.string() + " --color phi --out " + png.string()), 0);
  // Without --size: the bed to scale, 1200 wide or (a bed taller than that allows) 1200 high
  // (python/render.py size_for; tests/trajectory/render_test.cpp checks the aspect).
  const auto [w, h] = png_size(png);
  EXPECT_TRUE(w == 1200 || h == 1200) << w << "x" << h;
  EXPECT_GE(std::min(w, h), 300);
  EXPECT_LE(std::max(w, h), 1200);
  ASSERT_EQ(shields_cli("render " + run.string() + " --frame 2 --size 640x360 --out " + png2.string()), 0);
  EXPECT_EQ(png_size(png2), std::make_pair(640, 360));
  std::string err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --frame 999 --out " + png2.string(), &err), 2);
  EXPECT_NE(err.find("trajectory frames"), std::string::npos) << err;
  if (std::system("command -v ffmpeg >/dev/null 2>&1") == 0) {
    const fs::path movie = run / "bed.mp4";
    ASSERT_EQ(shields_cli("render " + run.string() + " --size 320x200 --movie " + movie.string()), 0);
    EXPECT_GT(fs::file_size(movie), 1000u);
  }
}

// render reads every trajectory format a run writes (a LAMMPS dump's frames take their time from
// the run's dt), and says when a run without one is drawn from its final state.
TEST(Cli, RenderDrawsEveryTrajectoryFormatAndSaysWhenItDrawsTheFinalState) {
  for (const std::string format : {"lammps", "vtk", "h5md"}) {
    SCOPED_TRACE(format);
    const auto cfg = config_file("render_" + format,
                                 std::string(small) + "[output]\ntrajectory_interval = 0.5\n"
                                                      "trajectory_format = \"" + format + "\"\n");
    const fs::path run = fresh_dir("render_" + format);
    ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + run.string()), 0);
    std::string err;
    EXPECT_EQ(shields_cli("render " + run.string() + " --frame 2 --out " + (run / "f2.png").string(),
                          &err),
              0)
        << err;
    EXPECT_GT(fs::file_size(run / "f2.png"), 1000u);
  }
  const auto cfg = config_file("render_none", std::string(small));
  const fs::path run = fresh_dir("render_none");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + run.string()), 0);
  std::string err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --out " + (run / "bed.png").string(), &err), 0);
  EXPECT_NE(err.find("drawing its final state (final_state.csv)"), std::string::npos) << err;
}

// `shields bench`: the JSON of the issue (cases with name, n, width, b, theta, gamma, threads and
// particle_steps_per_second), measured `--repeat` times; bad values refused.
TEST(Cli, BenchPrintsTheJsonOfEveryCaseAndRefusesBadOptions) {
  const fs::path out = fresh_dir("bench") += ".json";
  ASSERT_EQ(shields_cli("bench --quick --case contact_only --repeat 2 --json > " + out.string()), 0);
  const auto j = nlohmann::json::parse(read_text(out));
  ASSERT_EQ(j["cases"].size(), 1u);
  const auto& c = j["cases"][0];
  EXPECT_EQ(c["name"], "contact_only");
  EXPECT_EQ(c["n"], 800);
  EXPECT_EQ(c["width"], 50.0);
  EXPECT_EQ(c["b"], 0.0);
  EXPECT_EQ(c["theta"], 0.3);
  EXPECT_EQ(c["gamma"], 0.25);
  EXPECT_EQ(c["threads"], 1);
  EXPECT_EQ(c["best_of"], 2);
  EXPECT_GT(c["particle_steps_per_second"].get<double>(), 1e5);
  EXPECT_GT(c["measured_steps"].get<long>(), 0);
  std::string err;
  EXPECT_EQ(shields_cli("bench --quick --repeat 0", &err), 2);
  EXPECT_NE(err.find("--repeat"), std::string::npos) << err;
  EXPECT_EQ(shields_cli("bench --quick --case nonesuch", &err), 2);
  EXPECT_NE(err.find("no case 'nonesuch'"), std::string::npos) << err;
  fs::remove(out);
}

// `shields bench --case ramp_static --phi-tolerance E`: the bed come to rest under the flow
// (cached), driven on below failure, with the φ tolerance; a tolerance out of range is refused naming the parameter.
TEST(Cli, BenchRampCaseStartsAtRestAndTakesAPhiTolerance) {
  const fs::path cache = fresh_dir("bench_rest_cache");
  const fs::path out = fresh_dir("bench_rest") += ".json";
  const std::string env = "SHIELDS_BENCH_CACHE=" + cache.string() + " ";
  std::string err;
  ASSERT_EQ(shields_cli("bench --quick --case ramp_static --phi-tolerance 0.001 --json > " +
                            out.string(),
                        &err, env),
            0)
      << err;
  EXPECT_TRUE(fs::exists(cache / "rest_n800_w50_b4_theta0.35_gamma0.25_mu0_t20.csv")) << err;
  const auto j = nlohmann::json::parse(read_text(out));
  ASSERT_EQ(j["cases"].size(), 1u);
  EXPECT_EQ(j["cases"][0]["start"], "at_rest");
  EXPECT_EQ(j["cases"][0]["phi_tolerance"], 0.001);
  EXPECT_EQ(j["cases"][0]["theta"], 0.35);
  EXPECT_EQ(shields_cli("bench --quick --case ramp_static --phi-tolerance 0.5", &err, env), 2);
  EXPECT_NE(err.find("model.phi_tolerance"), std::string::npos) << err;
  fs::remove_all(cache);
  fs::remove(out);
}

// `shields bench --case mobile_developed`: the long-mobile bed is made once, cached as a state CSV
// in SHIELDS_BENCH_CACHE and read back by the next invocation; the JSON gives the rebuild rhythm.
TEST(Cli, BenchDevelopedMobileBedIsCachedAndReportsItsRebuildRhythm) {
  const fs::path cache = fresh_dir("bench_cache");
  const fs::path out = fresh_dir("bench_dev") += ".json";
  const std::string env = "SHIELDS_BENCH_CACHE=" + cache.string() + " ";
  std::string err;
  // shields_cli runs the binary through the shell; the variable is set for that command only.
  ASSERT_EQ(shields_cli("bench --quick --case mobile_developed --json > " + out.string(), &err, env),
            0) << err;
  const fs::path file = cache / "developed_n800_w50_b4_theta0.5_gamma0.25_mu0_t10.csv";
  ASSERT_TRUE(fs::exists(file)) << err;
  EXPECT_NE(err.find("developing"), std::string::npos) << err;
  const auto j = nlohmann::json::parse(read_text(out));
  ASSERT_EQ(j["cases"].size(), 1u);
  const auto& c = j["cases"][0];
  EXPECT_EQ(c["name"], "mobile_developed");
  EXPECT_EQ(c["theta"], 0.5);
  EXPECT_EQ(c["start"], "developed_mobile");
  EXPECT_GT(c["measured_list_builds"].get<long>(), 0);
  EXPECT_NEAR(c["steps_per_list_build"].get<double>(),
              c["measured_steps"].get<double>() / c["measured_list_builds"].get<double>(), 1e-9);
  // The bed was mobile: the rebuild rhythm is that of moving grains, not of a settled bed.
  EXPECT_LT(c["steps_per_list_build"].get<double>(), 200.0);
  const auto written = fs::last_write_time(file);
  ASSERT_EQ(shields_cli("bench --quick --case mobile_developed > /dev/null", &err, env), 0) << err;
  EXPECT_NE(err.find("start state from"), std::string::npos) << err;
  EXPECT_EQ(fs::last_write_time(file), written);
  // A cache file that does not hold the bed is made again, not trusted.
  { std::ofstream(file) << "garbage\n"; }
  ASSERT_EQ(shields_cli("bench --quick --case mobile_developed > /dev/null", &err, env), 0) << err;
  EXPECT_NE(err.find("does not hold this bed"), std::string::npos) << err;
  fs::remove_all(cache);
  fs::remove(out);
}
