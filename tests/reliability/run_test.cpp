// run/run*.cpp: what --force removes, the run-directory lock, what resume checks, SIGHUP,
// --stop-at-step / --max-wall / --resume --out, neighbour-list builds over sessions.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>

#include <nlohmann/json.hpp>

#include "reliability.hpp"
#include "shields/run/run_lock.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::read_text;
using shields::test::shields_cli;
using shields::test::write_text;

namespace {

const char* longer_config =
    "[system]\nn = 40\nwidth = 10.0\n[model]\ntheta = 0.3\n[run]\nt_max = 4.0\n";

fs::path config() { return test::write_config("run", longer_config); }

// A run stopped with a checkpoint at `step`.
fs::path stopped_run(const std::string& name, int step) {
  const fs::path out = test::fresh_dir(name);
  EXPECT_EQ(shields_cli("run " + config().string() + " --quiet --out " + out.string() +
                        " --stop-at-step " + std::to_string(step)),
            exit_interrupted);
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  return out;
}

}  // namespace

TEST(ReliabilityRun, ForceRemovesOnlyTheFilesARunWrites) {
  const fs::path out = test::fresh_dir("force");
  fs::create_directories(out / "frames");
  fs::create_directories(out / "trajectory");
  write_text(out / "frames" / "notes.txt", "x\n");
  write_text(out / "trajectory" / "data.dat", "x\n");
  write_text(out / "mine.txt", "x\n");
  write_text(out / "summary.json", "stale\n");
  write_text(out / "frames" / "frame_000000000128.csv", "stale\n");
  write_text(out / "trajectory" / "frame_000000128.vtp", "stale\n");
  std::string err;
  ASSERT_EQ(shields_cli("run " + config().string() + " --out " + out.string() + " --force", &err), 0);
  EXPECT_EQ(read_text(out / "frames" / "notes.txt"), "x\n");
  EXPECT_EQ(read_text(out / "trajectory" / "data.dat"), "x\n");
  EXPECT_EQ(read_text(out / "mine.txt"), "x\n");
  EXPECT_FALSE(fs::exists(out / "frames" / "frame_000000000128.csv"));
  EXPECT_FALSE(fs::exists(out / "trajectory" / "frame_000000128.vtp"));
  EXPECT_NE(read_text(out / "summary.json"), "stale\n");
  EXPECT_TRUE(contains(err, "--force left 3 file(s) a run does not write")) << err;
}

TEST(ReliabilityRun, SecondWriterOfARunDirectoryIsRefusedNamingTheHolder) {
  const fs::path out = stopped_run("lock", 200);
  const std::string holder = "process " + std::to_string(::getpid()) + " (the test)";
  {
    const RunDirLock held(out, "the test");
    std::string err;
    EXPECT_EQ(shields_cli("run --resume " + out.string(), &err), exit_bad_input);
    EXPECT_TRUE(contains(err, "is in use by " + holder)) << err;
    EXPECT_EQ(shields_cli("run " + config().string() + " --force --out " + out.string(), &err),
              exit_bad_input);
    EXPECT_TRUE(contains(err, "is in use by " + holder)) << err;
    EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));  // --force removed nothing
    EXPECT_EQ(shields_cli("render " + out.string() + " --out " + (out / "bed.png").string(), &err),
              exit_bad_input);
    EXPECT_TRUE(contains(err, "is in use by " + holder)) << err;
  }
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --quiet"), 0);
}

TEST(ReliabilityRun, ResumeRefusesAppendedFilesThatDisagreeWithTheCheckpoint) {
  std::string err;
  fs::path out = stopped_run("trunc", 300);
  fs::resize_file(out / "timeseries.csv", 100);
  EXPECT_EQ(shields_cli("run --resume " + out.string(), &err), exit_bad_input);
  EXPECT_TRUE(contains(err, "timeseries.csv' holds 100 bytes, fewer than")) << err;
  EXPECT_EQ(fs::file_size(out / "timeseries.csv"), 100u);  // nothing padded with NUL bytes

  out = stopped_run("deleted", 300);
  fs::remove(out / "profiles.csv");
  EXPECT_EQ(shields_cli("run --resume " + out.string(), &err), exit_bad_input);
  EXPECT_TRUE(contains(err, "profiles.csv' is missing")) << err;
  EXPECT_FALSE(fs::exists(out / "profiles.csv"));

  out = stopped_run("edited", 300);
  std::string text = read_text(out / "timeseries.csv");
  const auto before = fs::file_size(out / "profiles.csv");
  text[text.size() / 2] = text[text.size() / 2] == '1' ? '2' : '1';
  write_text(out / "timeseries.csv", text);
  EXPECT_EQ(shields_cli("run --resume " + out.string(), &err), exit_bad_input);
  EXPECT_TRUE(contains(err, "checksum differs")) << err;
  EXPECT_EQ(fs::file_size(out / "profiles.csv"), before);  // checked before anything is cut

  // Rows written after the checkpoint (a run killed later) are cut back, as before.
  out = stopped_run("extra", 300);
  std::ofstream(out / "timeseries.csv", std::ios::app) << "9,9,9,9,9,9,9,9\n";
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --quiet", &err), 0) << err;
  EXPECT_FALSE(contains(read_text(out / "timeseries.csv"), "9,9,9,9,9,9,9,9"));
}

TEST(ReliabilityRun, SighupWritesACheckpoint) {
  const fs::path out = test::fresh_dir("hup");
  const std::string script =
      std::string(SHIELDS_BINARY) + " run " + config().string() + " --quiet --out " + out.string() +
      " --set run.t_max=1e4 & pid=$!; while [ ! -s " + (out / "timeseries.csv").string() +
      " ]; do sleep 0.05; done; sleep 0.3; kill -HUP $pid; wait $pid; exit $?";
  const int rc = std::system(("sh -c '" + script + "'").c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), exit_signalled(SIGHUP));
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
}

TEST(ReliabilityRun, StopAtStepStopsAtThatStepAndIsValidated) {
  std::string err;
  const fs::path out = test::fresh_dir("step1");
  EXPECT_EQ(shields_cli("run " + config().string() + " --out " + out.string() + " --stop-at-step 1",
                        &err),
            exit_interrupted);
  EXPECT_TRUE(contains(err, "(step 1)")) << err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --stop-at-step 1", &err), exit_bad_input);
  EXPECT_TRUE(contains(err, "at step 1 already")) << err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --stop-at-step 130", &err),
            exit_interrupted);
  EXPECT_TRUE(contains(err, "(step 130)")) << err;
  for (const char* bad : {"0", "-1"}) {
    const fs::path o = test::fresh_dir("stepbad");
    EXPECT_EQ(shields_cli("run " + config().string() + " --out " + o.string() + " --stop-at-step " +
                          bad, &err),
              exit_bad_input)
        << bad;
    EXPECT_TRUE(contains(err, "give a step >= 1")) << err;
    EXPECT_FALSE(fs::exists(o));
  }
}

TEST(ReliabilityRun, MaxWallMustBePositive) {
  std::string err;
  for (const char* bad : {"0", "-1", "nan"}) {
    const fs::path o = test::fresh_dir("wallbad");
    EXPECT_EQ(shields_cli("run " + config().string() + " --out " + o.string() + " --max-wall " + bad,
                          &err),
              exit_bad_input)
        << bad;
    EXPECT_FALSE(fs::exists(o)) << bad;
  }
}

TEST(ReliabilityRun, ResumeWithAnotherOutIsRefused) {
  const fs::path out = stopped_run("resumeout", 200);
  std::string err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --out /tmp/elsewhere", &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "--out '/tmp/elsewhere' is not taken")) << err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " --out " + out.string() + " --quiet"), 0);
}

TEST(ReliabilityRun, NeighborListBuildsCountEverySession) {
  const fs::path whole = test::fresh_dir("builds_whole");
  ASSERT_EQ(shields_cli("run " + config().string() + " --quiet --out " + whole.string()), 0);
  const fs::path split = stopped_run("builds_split", 1000);
  ASSERT_EQ(shields_cli("run --resume " + split.string() + " --quiet"), 0);
  auto builds = [](const fs::path& d) {
    return nlohmann::json::parse(read_text(d / "summary.json"))["performance"]["neighbor_list_builds"]
        .get<long long>();
  };
  EXPECT_GT(builds(whole), 2);
  EXPECT_EQ(builds(split), builds(whole));
}

TEST(ReliabilityRun, ReadOnlyResumeDirectoryFailsUpFront) {
  if (::geteuid() != 0 || std::system("command -v setpriv >/dev/null") != 0)
    GTEST_SKIP() << "needs root and setpriv to run the binary as a user who cannot write there";
  const fs::path out = stopped_run("readonly", 200);
  const auto size = fs::file_size(out / "timeseries.csv");
  std::string err;
  // nobody can read the run (mode 755/644) but not write in it.
  EXPECT_EQ(shields_cli("--version >/dev/null; setpriv --reuid=65534 --regid=65534 --clear-groups " +
                            std::string(SHIELDS_BINARY) + " run --resume " + out.string(),
                        &err),
            exit_io_failure);
  EXPECT_TRUE(contains(err, "cannot write in")) << err;
  EXPECT_EQ(fs::file_size(out / "timeseries.csv"), size);
}

TEST(ReliabilityRun, ASignalDuringTheSetupIsHonoured) {
  // A bed of 100000 grains takes a while to place; SIGTERM arrives during that setup (or, on a
  // fast machine, just after it): the run stops with 143, never finishes as if not asked.
  const fs::path out = test::fresh_dir("setup_term");
  const auto cfg = test::write_config(
      "setup_term", "[system]\nn = 100000\nwidth = 400.0\n[model]\ntheta = 0.3\n[run]\nt_max = 1e3\n");
  const std::string script = std::string(SHIELDS_BINARY) + " run " + cfg.string() +
                             " --quiet --out " + out.string() +
                             " & pid=$!; sleep 0.2; kill -TERM $pid; wait $pid; exit $?";
  const int rc = std::system(("sh -c '" + script + "'").c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << "killed by the signal instead of stopping";
  EXPECT_EQ(WEXITSTATUS(rc), exit_signalled(SIGTERM));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  // Stopped before the directory was touched, or with the first checkpoint.
  if (fs::exists(out / "config.toml")) {
    EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  }
}

// Issue 37, group 6: signals were looked at every 128 steps only, so a SIGTERM in a run shorter
// than that (a large bed: 127 steps of 150000 grains) or in its last stretch was dropped (exit 0).
// The flag is looked at after every step now: the run stops with its checkpoint, 143.
TEST(ReliabilityRun, ASignalInTheLastStretchOfARunIsHonoured) {
  const fs::path out = test::fresh_dir("late_term");
  const auto cfg = test::write_config(
      "late_term",
      "[system]\nn = 150000\nwidth = 300.0\n[model]\ntheta = 0.3\n[run]\nt_max = 0.1\n");
  const std::string script =
      std::string(SHIELDS_BINARY) + " run " + cfg.string() + " --quiet --out " + out.string() +
      " & pid=$!; while [ ! -s " + (out / "checkpoint.bin").string() +
      " ]; do sleep 0.02; done; sleep 0.3; kill -TERM $pid; wait $pid; exit $?";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(("sh -c '" + script + "'").c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << "killed by the signal instead of stopping";
  EXPECT_EQ(WEXITSTATUS(rc), exit_signalled(SIGTERM));
  EXPECT_TRUE(fs::exists(out / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0);
}
