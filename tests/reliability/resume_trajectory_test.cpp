// run/run_outputs.cpp, io/trajectory_output.cpp: a resume checks every trajectory format
// against the checkpoint's frame count before anything is cut, as it checks the CSV files.
#include <gtest/gtest.h>

#include "reliability.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

// A run with a frame every ~0.05 tau_s, stopped at step 600 with its checkpoint.
fs::path stopped_run(const std::string& format) {
  const auto cfg = test::write_config("traj_" + format, test::small_config);
  const fs::path out = test::fresh_dir("traj_" + format);
  EXPECT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 600 --out " + out.string() +
                        " --set output.trajectory_interval=0.05 --set output.trajectory_format=" +
                        format),
            exit_interrupted);
  return out;
}

}  // namespace

TEST(ReliabilityResumeTrajectory, ATruncatedTrajectoryIsRefusedBeforeAnythingIsCut) {
  for (const std::string format : {"lammps", "h5md"}) {
    const fs::path out = stopped_run(format);
    const fs::path file = out / (format == "lammps" ? "trajectory.dump" : "trajectory.h5");
    if (format == "lammps") {
      fs::resize_file(file, 5000);
    } else {
      // Another run's trajectory, with fewer frames, in its place.
      const auto cfg = test::write_config("traj_short", test::small_config);
      const fs::path shorter = test::fresh_dir("traj_short");
      ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 200 --out " +
                            shorter.string() + " --set output.trajectory_interval=0.05"),
                exit_interrupted);
      fs::copy_file(shorter / "trajectory.h5", file, fs::copy_options::overwrite_existing);
    }
    const std::string ts = test::read_text(out / "timeseries.csv");
    const auto size = fs::file_size(file);
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_bad_input) << format;
    EXPECT_TRUE(contains(err, "the checkpoint recorded")) << err;
    EXPECT_EQ(fs::file_size(file), size) << format;
    EXPECT_EQ(test::read_text(out / "timeseries.csv"), ts) << format;
  }
}

TEST(ReliabilityResumeTrajectory, CsvFramesAfterTheCheckpointAreRemovedAndMissingOnesRefused) {
  const fs::path out = stopped_run("csv");
  std::size_t frames = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) frames += e.is_regular_file();
  ASSERT_GT(frames, 2u);
  // A frame named for a step the run has not reached is not kept.
  test::write_text(out / "frames" / "frame_000099999999.csv", "stray\n");
  ASSERT_EQ(shields_cli("run --resume " + out.string() + " -q --stop-at-step 700"),
            exit_interrupted);
  EXPECT_FALSE(fs::exists(out / "frames" / "frame_000099999999.csv"));
  // A frame missing before the checkpoint: refused.
  fs::remove(out / "frames" / "frame_000000000000.csv");
  std::string err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_bad_input);
  EXPECT_TRUE(contains(err, "the checkpoint recorded")) << err;
}
