// cli: exit statuses (I/O failures, numerical blow-ups), render and analyze refusals.
#include <gtest/gtest.h>

#include <sstream>

#include "reliability.hpp"
#include "shields/trajectory/frame_csv.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

// A finished small run (with a trajectory in `format`), made once per format.
fs::path finished_run(const std::string& format) {
  const fs::path out = fs::temp_directory_path() /
                       ("shields_rel_run_" + format + "_" + std::to_string(::getpid()));
  if (fs::exists(out / "summary.json")) return out;
  fs::remove_all(out);
  const auto cfg = test::write_config("run_" + format, test::small_config);
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + out.string() +
                        " --set output.trajectory_interval=0.5 --set output.trajectory_format=" +
                        format),
            0);
  return out;
}

}  // namespace

TEST(ReliabilityCli, CheckpointThatIsADirectoryIsAnIoFailureLeavingNoTemporaryFile) {
  const auto cfg = test::write_config("ckdir", test::small_config);
  const fs::path out = test::fresh_dir("ckdir");
  fs::create_directories(out / "checkpoint.bin" / "x");
  std::string err;
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --quiet --force --stop-at-step 10 --out " +
                            out.string(), &err),
            exit_io_failure);
  EXPECT_TRUE(contains(err, "I/O failure")) << err;
  EXPECT_TRUE(contains(err, "checkpoint.bin")) << err;
  EXPECT_FALSE(fs::exists(out / "checkpoint.bin.tmp"));
}

TEST(ReliabilityCli, FullDiskIsAnIoFailure) {
  // A file-size limit makes every write past 8 kB fail with EFBIG, as a full disk would.
  const auto cfg = test::write_config("full", test::small_config);
  const fs::path out = test::fresh_dir("full");
  const std::string cmd = "sh -c 'trap \"\" XFSZ; ulimit -f 16; exec " + std::string(SHIELDS_BINARY) +
                          " run " + cfg.string() + " --quiet --out " + out.string() +
                          " --set output.timeseries_interval=0.001'";
  const int rc = std::system((cmd + " 2>" + out.string() + ".err").c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), exit_io_failure);
  EXPECT_TRUE(contains(test::read_text(out.string() + ".err"), "I/O failure"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
}

TEST(ReliabilityCli, RenderRefusesDirectoryOutputNegativeFramesAndHugeSizes) {
  const fs::path run = finished_run("h5md");
  std::string err;
  const fs::path adir = test::fresh_dir("adir");
  fs::create_directories(adir);
  EXPECT_EQ(shields_cli("render " + run.string() + " --out " + adir.string(), &err), 2);
  EXPECT_TRUE(contains(err, "is a directory")) << err;
  EXPECT_FALSE(fs::exists(adir.string() + ".png"));
  EXPECT_EQ(shields_cli("render " + run.string() + " --out " + adir.string() + "/bed", &err), 2);
  EXPECT_TRUE(contains(err, "has no extension")) << err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --frame -1 --out x.png", &err), 2);
  EXPECT_TRUE(contains(err, "--frame '-1': give a frame index")) << err;
  EXPECT_FALSE(contains(err, "18446744073709551615")) << err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --frame 999 --out x.png", &err), 2);
  EXPECT_TRUE(contains(err, "the run has 5 trajectory frames (0 to 4)")) << err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --out /nonexistent/x.png", &err), 2);
  EXPECT_TRUE(contains(err, "directory '/nonexistent' does not exist")) << err;
  EXPECT_EQ(shields_cli("render " + run.string() + " --size 100000x100000 --out " +
                            (adir / "big.png").string(), &err),
            2);
  EXPECT_TRUE(contains(err, "at most 10000 pixels")) << err;
  EXPECT_FALSE(contains(err, "Traceback")) << err;
}

// render reads VTK and LAMMPS-dump trajectories as the Python readers do (it refused them), and
// names the frames a run holds when --frame is past them.
TEST(ReliabilityCli, RenderReadsVtkAndLammpsTrajectories) {
  for (const std::string format : {"vtk", "lammps"}) {
    const fs::path run = finished_run(format);
    const fs::path png = test::fresh_dir("render_out_" + format) / "x.png";
    fs::create_directories(png.parent_path());
    std::string err;
    EXPECT_EQ(shields_cli("render " + run.string() + " --frame 0 --out " + png.string(), &err), 0)
        << format << ": " << err;
    EXPECT_TRUE(fs::exists(png)) << format;
    EXPECT_EQ(shields_cli("render " + run.string() + " --frame 100000 --out " + png.string(), &err),
              2);
    EXPECT_TRUE(contains(err, "trajectory frames (0 to")) << format << ": " << err;
  }
}

TEST(ReliabilityCli, AnalyzeRefusesANonEmptyOut) {
  const fs::path out = test::fresh_dir("analyze_out");
  fs::create_directories(out);
  test::write_text(out / "notes.txt", "mine\n");
  std::string err;
  EXPECT_EQ(shields_cli("analyze /nonexistent --out " + out.string(), &err), 2);
  EXPECT_TRUE(contains(err, "not an empty directory")) << err;
  EXPECT_EQ(test::read_text(out / "notes.txt"), "mine\n");
}

TEST(ReliabilityCli, IdenticalRunsWriteByteIdenticalH5md) {
  const auto cfg = test::write_config("h5same", test::small_config);
  std::string bytes[2];
  for (int k = 0; k < 2; ++k) {
    const fs::path out = test::fresh_dir("h5same" + std::to_string(k));
    ASSERT_EQ(shields_cli("run " + cfg.string() + " --quiet --out " + out.string() +
                          " --set output.trajectory_interval=0.5"),
              0);
    bytes[k] = test::read_text(out / "trajectory.h5");
    if (k == 0) ::sleep(1);  // object-header times would differ by a second
  }
  EXPECT_GT(bytes[0].size(), 1000u);
  EXPECT_TRUE(bytes[0] == bytes[1]);
}

TEST(ReliabilityCli, RenderRefusesFramesItCannotDrawAndNamesTheMovieExtension) {
  // A frame whose first grain has diameter 1e308: refused before the plotting code sees it.
  const fs::path dir = test::fresh_dir("render_huge");
  fs::create_directories(dir / "frames");
  trajectory::Frame f;
  f.width = 10;
  f.id = {0, 1};
  f.x = {2, 6};
  f.y = {0.5, 0.5};
  f.vx = f.vy = f.phi = {0, 0};
  f.diameter = {1e308, 1};
  trajectory::write_frame_csv(dir / "frames" / "frame_000000000000.csv", f);
  std::string err;
  EXPECT_EQ(shields_cli("render " + dir.string() + " --out " + (dir / "bed.png").string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "with diameter 1e+308 is not one render can draw")) << err;
  EXPECT_FALSE(contains(err, "Traceback")) << err;
  EXPECT_EQ(shields_cli("render " + dir.string() + " --movie " + (dir / "m").string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "m.mp4")) << err;
  // A negative size is a size, not an option.
  EXPECT_EQ(shields_cli("render " + dir.string() + " --size -5x10 --out " + (dir / "b.png").string(),
                        &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "size (--size) = -5x10: not positive")) << err;
}

TEST(ReliabilityCli, OptionsAreConvertedExactlyAndAnalyzeNamesEachDirectoryOnce) {
  const auto cfg = test::write_config("opts", test::small_config);
  std::string err;
  const fs::path out = test::fresh_dir("opts");
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --stop-at-step 99999999999999999999 --out " +
                            out.string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "stop_at_step (--stop-at-step) = 99999999999999999999: out of range"))
      << err;
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --max-wall nan --out " + out.string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "max_wall (--max-wall) = nan: not a finite number")) << err;
  EXPECT_FALSE(fs::exists(out));
  const fs::path d = test::fresh_dir("analyze_twice");
  fs::create_directories(d);
  EXPECT_EQ(shields_cli("analyze " + d.string() + " " + d.string() + "/. --out " +
                            (d / "a").string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "the same directory as")) << err;
  EXPECT_EQ(shields_cli("analyze " + d.string() + " --confidence nan --out " + (d / "a").string(),
                        &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "confidence (--confidence) = nan")) << err;
  EXPECT_FALSE(fs::exists(d / "a"));
}

// A run that has not finished (a checkpoint, no summary.json) whose trajectory.h5 cannot be read,
// as while it is being written: render says the run may still be running, not only HDF5's error.
TEST(ReliabilityCli, RenderOfARunInProgressSaysSo) {
  const auto cfg = test::write_config("in_progress", test::small_config);
  const fs::path out = test::fresh_dir("in_progress");
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --quiet --stop-at-step 200 --out " +
                        out.string() +
                        " --set output.trajectory_interval=0.01 --set output.trajectory_format=h5md"),
            3);
  ASSERT_TRUE(fs::exists(out / "checkpoint.bin"));
  ASSERT_FALSE(fs::exists(out / "summary.json"));
  fs::resize_file(out / "trajectory.h5", fs::file_size(out / "trajectory.h5") / 2);
  std::string err;
  EXPECT_EQ(shields_cli("render " + out.string() + " --frame 0 --out " +
                            (test::fresh_dir("in_progress_png").string() + ".png"),
                        &err),
            2);
  EXPECT_TRUE(contains(err, "has not finished: is it still running?")) << err;
}

// With stderr redirected (a batch job's log) a run writes log lines as it goes, after a header;
// --quiet writes none, and a negative interval is refused before anything is written.
TEST(ReliabilityCli, ARunLogsProgressLinesWhenStderrIsNotATerminal) {
  const auto cfg = test::write_config("log_lines", test::small_config);
  const fs::path out = test::fresh_dir("log_lines");
  std::string err;
  ASSERT_EQ(shields_cli("run " + cfg.string() + " --log-interval 0.001 --out " + out.string(), &err),
            0)
      << err;
  EXPECT_TRUE(contains(err, "#            t      theta      mean_vx        a_max")) << err;
  std::size_t rows = 0;
  std::istringstream lines(err);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("  ", 0) == 0) ++rows;
  EXPECT_GE(rows, 2u) << err;
  const fs::path quiet = test::fresh_dir("log_lines_quiet");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --log-interval 0.001 --out " + quiet.string(),
                        &err),
            0);
  EXPECT_FALSE(contains(err, "mean_vx")) << err;
  const fs::path bad = test::fresh_dir("log_lines_bad");
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --log-interval -1 --out " + bad.string(), &err), 2);
  EXPECT_TRUE(contains(err, "log_interval (--log-interval)")) << err;
  EXPECT_FALSE(fs::exists(bad / "config.toml"));
}

// An unknown key of a megabyte is named by an excerpt, not echoed whole into stderr.
TEST(ReliabilityCli, AHugeUnknownKeyIsNamedByAnExcerpt) {
  const fs::path cfg = test::fresh_dir("huge_key").string() + ".toml";
  test::write_text(cfg, "[model]\nk" + std::string(1000000, 'y') + " = 1\n");
  std::string err;
  EXPECT_EQ(shields_cli("run " + cfg.string() + " --out " + test::fresh_dir("huge_key_out").string(),
                        &err),
            2);
  EXPECT_TRUE(contains(err, "unknown parameter 'model.kyyy")) << err.substr(0, 300);
  EXPECT_TRUE(contains(err, "(1000007 characters)")) << err.substr(0, 300);
  EXPECT_LT(err.size(), 1000u);
}
