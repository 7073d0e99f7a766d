// Friction from the command line: its parameters are validated like every other, and a
// frictional run writes angular velocities that `shields render --color spin` draws.
#include <gtest/gtest.h>

#include <fstream>

#include "../support/support.hpp"
#include "shields/io/state_file.hpp"
#include "shields/trajectory/h5md.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::fresh_dir;
using shields::test::read_text;
using shields::test::shields_cli;

namespace {

fs::path config_file(const std::string& name, const std::string& text) {
  return shields::test::config_file("friction", name, text);
}

const char* small = "[system]\nn = 60\nwidth = 10.0\n[run]\nt_max = 2.0\n";

}  // namespace

TEST(FrictionCli, BadFrictionParametersAreRefusedWithExitTwo) {
  for (const char* bad : {"model.friction=-0.1", "model.friction=nan", "model.friction=inf",
                          "model.tangential_stiffness_ratio=0", "model.tangential_stiffness_ratio=-1",
                          "model.tangential_stiffness_ratio=inf", "model.tangential_damping=-0.5",
                          "model.tangential_damping=nan", "model.wall_friction=sticky"}) {
    const fs::path out = fresh_dir("bad_friction");
    std::string err;
    EXPECT_EQ(shields_cli("run " + config_file("bad", small).string() + " --set " + bad +
                              " --quiet --out " + out.string(),
                          &err),
              2)
        << bad;
    const std::string name = std::string(bad).substr(0, std::string(bad).find('='));
    EXPECT_NE(err.find(name), std::string::npos) << bad << ": " << err;
    EXPECT_FALSE(fs::exists(out / "timeseries.csv")) << bad;
  }
}

TEST(FrictionCli, FrictionalRunWritesSpinsThatRenderDraws) {
  const auto cfg = config_file("spin", std::string(small) +
                                           "[model]\ntheta = 0.5\nfriction = 0.5\n"
                                           "[output]\ntrajectory_interval = 1.0\n");
  const fs::path run = fresh_dir("friction_spin");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + run.string()), 0);
  const auto frame = trajectory::read_h5md_frame(run / "trajectory.h5", 1);
  ASSERT_EQ(frame.omega.size(), 60u);
  double spin = 0;
  for (double w : frame.omega) spin += std::abs(w);
  EXPECT_GT(spin, 0.0);  // grains falling into a frictional pile turn
  const auto final_state = io::read_state_csv(run / "final_state.csv", test::default_size_ratio()).state;
  EXPECT_EQ(final_state.omega.size(), 60u);
  EXPECT_NE(read_text(run / "profiles.csv").find("angular_velocity"), std::string::npos);
  EXPECT_NE(read_text(run / "timeseries.csv").find("rotational_energy"), std::string::npos);
  const fs::path png = run / "spin.png";
  EXPECT_EQ(shields_cli("render " + run.string() + " --color spin --out " + png.string()), 0);
  EXPECT_TRUE(fs::exists(png));

  // A frictionless run has no spins to draw: refused with a message that says why.
  const fs::path plain = fresh_dir("friction_plain");
  ASSERT_EQ(shields_cli("run " + config_file("plain", small).string() + " --quiet --out " +
                        plain.string()),
            0);
  std::string err;
  EXPECT_EQ(shields_cli("render " + plain.string() + " --color spin --out " + png.string(), &err), 2);
  EXPECT_NE(err.find("model.friction"), std::string::npos) << err;
  EXPECT_EQ(read_text(plain / "profiles.csv").find("angular_velocity"), std::string::npos);
}

TEST(FrictionCli, InterruptedFrictionalRunResumesBitForBit) {
  // The checkpoint holds ω and the contact springs ("contacts" section): stopping and resuming,
  // twice, gives the same files as the uninterrupted run, spins and springs included.
  const auto cfg = config_file("resume", "[system]\nn = 120\nwidth = 12.0\n[model]\ntheta = 0.5\n"
                                         "friction = 0.5\nwall_friction = \"coulomb\"\n"
                                         "tangential_damping = 0.3\n[run]\nt_max = 12.0\n"
                                         "[output]\nprofile_interval = 2.0\n"
                                         "trajectory_interval = 3.0\ntrajectory_format = \"csv\"\n");
  const fs::path whole = fresh_dir("friction_whole"), parts = fresh_dir("friction_parts");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + whole.string()), 0);
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --stop-at-step 4321 --out " +
                        parts.string()),
            3);
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string() + " --stop-at-step 9000"), 3);
  ASSERT_EQ(shields_cli("run --quiet --resume " + parts.string()), 0);
  for (const char* f : {"timeseries.csv", "profiles.csv", "final_state.csv"})
    EXPECT_EQ(read_text(whole / f), read_text(parts / f)) << f;
  for (const auto& e : fs::directory_iterator(whole / "frames"))
    EXPECT_EQ(read_text(e.path()), read_text(parts / "frames" / e.path().filename()))
        << e.path().filename();
  EXPECT_NE(read_text(whole / "final_state.csv").find("omega"), std::string::npos);
}

TEST(FrictionCli, StateFileOfAFrictionalRunKeepsOmega) {
  const fs::path dir = fresh_dir("friction_state");
  fs::create_directories(dir);
  const Model m = test::model_with({"system.n=2", "model.friction=0.5"});
  State s = test::make_state(20, {{1, 2, 0.1, 0, 0}, {5, 2, 0, 0, 1}});
  s.omega = {0.75, -1.0 / 3.0};
  io::write_state_csv(dir / "s.csv", s, m, 1.0);
  EXPECT_EQ(io::read_state_csv(dir / "s.csv", m.size_ratio).state.omega, s.omega);
  // Frictionless runs write no omega column (the format of docs/model.md's model is unchanged).
  const Model plain = test::model_with({"system.n=2"});
  io::write_state_csv(dir / "p.csv", s, plain, 1.0);
  EXPECT_EQ(read_text(dir / "p.csv").find("omega"), std::string::npos);
  fs::remove_all(dir);
}
