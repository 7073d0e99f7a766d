// run/run_outputs.cpp, io/trajectory_output.cpp: a resume checks every trajectory format
// against the checkpoint's frame count before anything is cut, as it checks the CSV files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <vector>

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

// Issue 37, group 4: the trajectory up to the checkpoint is checked by size and content, not only
// by its frame count: a dump cut by 10 bytes (its last number), a .vtp truncated to 500 bytes or
// edited, a CSV frame truncated to 100 bytes are refused, before anything is cut; an intact one
// resumes to the same files as an uninterrupted run.
TEST(ReliabilityResumeTrajectory, TrajectoryFilesAreCheckedBySizeAndContent) {
  struct Case {
    std::string format, name;
    std::function<fs::path(const fs::path&)> damage;  // returns the damaged file
  };
  auto first_file = [](const fs::path& dir, const std::string& ext) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ext) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files.at(1);
  };
  const std::vector<Case> cases = {
      {"lammps", "dump_cut_10",
       [](const fs::path& out) {
         fs::resize_file(out / "trajectory.dump", fs::file_size(out / "trajectory.dump") - 10);
         return out / "trajectory.dump";
       }},
      {"vtk", "vtp_500",
       [&](const fs::path& out) {
         const fs::path f = first_file(out / "trajectory", ".vtp");
         fs::resize_file(f, 500);
         return f;
       }},
      {"vtk", "vtp_edited",
       [&](const fs::path& out) {
         const fs::path f = first_file(out / "trajectory", ".vtp");
         std::string text = test::read_text(f);
         text[text.size() / 2] = text[text.size() / 2] == '1' ? '2' : '1';
         test::write_text(f, text);
         return f;
       }},
      {"csv", "csv_100",
       [&](const fs::path& out) {
         const fs::path f = first_file(out / "frames", ".csv");
         fs::resize_file(f, 100);
         return f;
       }},
      {"h5md", "h5md_edited",  // one position of the first frame, in place (the same size)
       [&](const fs::path& out) {
         const fs::path f = out / "trajectory.h5";
         const std::string cmd = std::string(SHIELDS_PYTHON) +
                                 " -c \"import h5py; f = h5py.File('" + f.string() +
                                 "', 'r+'); d = f['particles/all/position/value']; "
                                 "d[0, 0, 0] = d[0, 0, 0] + 1e-9; f.close()\"";
         EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
         return f;
       }},
  };
  for (const auto& c : cases) {
    const fs::path out = stopped_run(c.format);
    const fs::path file = c.damage(out);
    const auto size = fs::file_size(file);
    const std::string ts = test::read_text(out / "timeseries.csv");
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_bad_input)
        << c.name << ": " << err;
    EXPECT_TRUE(contains(err, file.filename().string())) << c.name << ": " << err;
    EXPECT_TRUE(contains(err, "cannot resume")) << c.name << ": " << err;
    EXPECT_EQ(fs::file_size(file), size) << c.name;
    EXPECT_EQ(test::read_text(out / "timeseries.csv"), ts) << c.name;
  }
  // Intact: resumes.
  for (const std::string format : {"lammps", "vtk", "csv", "h5md"}) {
    const fs::path out = stopped_run(format);
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), exit_ok) << format << err;
  }
}
