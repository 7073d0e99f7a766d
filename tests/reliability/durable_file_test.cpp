// base/durable_file.cpp and run/run_loop.cpp: a full disk at any moment of a run (a
// 2 MB tmpfs filled to a few kB), device nodes, fifos and directories in place of files.
#include <fcntl.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "reliability.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/model/params.hpp"
#include "shields/base/durable_file.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

// tiny.toml of the issue: n = 40, W = 8, Θ = 0.3, fixed protocol, t_max = 2.
const char* tiny = "[system]\nn = 40\nwidth = 8.0\n[model]\ntheta = 0.3\n[run]\nt_max = 2.0\n";

// A 2 MB tmpfs mounted at `dir` for the test's life; skipped where mounting is not allowed.
class SmallDisk {
 public:
  explicit SmallDisk(const fs::path& dir) : dir_(dir) {
    fs::create_directories(dir_);
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=2m") == 0;
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  bool mounted() const { return mounted_; }
  // Fills the disk so that `bytes` stay free (a filler file; 0 removes it).
  void leave_free(std::uintmax_t bytes) {
    const fs::path filler = dir_ / "filler";
    fs::remove(filler);
    struct statvfs v {};
    ::statvfs(dir_.c_str(), &v);
    const std::uintmax_t free = static_cast<std::uintmax_t>(v.f_bavail) * v.f_frsize;
    if (bytes == 0 || free <= bytes) return;
    std::ofstream f(filler, std::ios::binary);
    const std::string block(4096, 'x');
    for (std::uintmax_t left = free - bytes; left > 0;) {
      const std::uintmax_t n = std::min<std::uintmax_t>(left, block.size());
      f.write(block.data(), static_cast<std::streamsize>(n));
      left -= n;
    }
  }
  void free_all() { fs::remove(dir_ / "filler"); }
  // `dir/r` runs `shields run CONFIG -q --out dir/r EXTRA` with `kb` kB free (dir/r removed
  // first); returns its exit status (must be 0 or 5) and its stderr in `err`.
  int run_with_free(std::uintmax_t kb, const fs::path& config, const std::string& extra,
                    std::string& err) {
    const fs::path out = dir_ / "r";
    free_all();
    fs::remove_all(out);
    leave_free(kb * 1024);
    const int rc = shields::test::shields_cli("run " + config.string() + " -q --out " +
                                                  out.string() + extra,
                                              &err);
    EXPECT_TRUE(rc == exit_ok || rc == exit_io_failure) << rc << ": " << err;
    return rc;
  }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

}  // namespace

TEST(ReliabilityDurable, FullDiskAtAnyMomentLeavesCompleteFilesAndAResumableCheckpoint) {
  const fs::path mount = test::fresh_dir("tmpfs_full");
  SmallDisk disk(mount);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): not tested";
  const auto cfg = test::write_config("tiny_full", tiny);
  // The reference: the same run on a disk with room.
  const fs::path ref = test::fresh_dir("tiny_ref");
  ASSERT_EQ(shields_cli("run " + cfg.string() + " -q --out " + ref.string()), 0);
  const std::string ref_final = test::read_text(ref / "final_state.csv");
  for (const std::uintmax_t kb : {4, 12, 16, 18, 20, 21, 22, 26, 40}) {
    SCOPED_TRACE(kb);
    const fs::path out = mount / "r";
    std::string err;
    const int rc = disk.run_with_free(kb, cfg, "", err);
    // Whatever whole file exists is complete (no empty one); no temporary is left. The appended
    // files (timeseries.csv, profiles.csv) are cut back to the checkpoint on a resume.
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec)) {
      const std::string name = e.path().filename().string();
      EXPECT_NE(e.path().extension(), ".tmp") << e.path();
      if (name != ".shields.lock" && name != "timeseries.csv" && name != "profiles.csv") {
        EXPECT_GT(fs::file_size(e.path()), 0u) << e.path();
      }
    }
    if (rc == exit_ok) {
      EXPECT_EQ(test::read_text(out / "final_state.csv"), ref_final);
      EXPECT_TRUE(nlohmann::json::parse(test::read_text(out / "summary.json")).is_object());
      continue;
    }
    EXPECT_TRUE(contains(err, "I/O failure")) << err;
    EXPECT_TRUE(contains(err, "disk full")) << err;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
    if (!fs::exists(out / "checkpoint.bin")) continue;  // full before the first checkpoint
    EXPECT_TRUE(contains(err, "shields run --resume")) << err;
    disk.free_all();
    ASSERT_EQ(shields_cli("run --resume " + out.string() + " -q", &err), 0) << err;
    EXPECT_EQ(test::read_text(out / "final_state.csv"), ref_final);
    EXPECT_TRUE(fs::exists(out / "summary.json"));
  }
}

TEST(ReliabilityDurable, AnH5mdTrajectoryOnAFullDiskIsAnIoFailureWithoutHdf5Diagnostics) {
  const fs::path mount = test::fresh_dir("tmpfs_h5md");
  SmallDisk disk(mount);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): not tested";
  const auto cfg = test::write_config("tiny_h5md", tiny);
  bool failed_once = false;
  for (const std::uintmax_t kb : {40, 60, 80, 120}) {
    SCOPED_TRACE(kb);
    const fs::path out = mount / "r";
    std::string err;
    const int rc = disk.run_with_free(kb, cfg, " --set output.trajectory_interval=0.01", err);
    EXPECT_FALSE(contains(err, "HDF5-DIAG")) << err.substr(0, 500);
    EXPECT_LT(err.size(), 2000u) << err.substr(0, 500);
    if (rc == exit_io_failure) {
      failed_once = true;
      EXPECT_TRUE(contains(err, "I/O failure")) << err;
      EXPECT_FALSE(fs::exists(out / "summary.json"));
    }
  }
  EXPECT_TRUE(failed_once) << "no fill level made the trajectory fail";
}

TEST(ReliabilityDurable, ASweepOnAFullDiskIsAnIoFailureAndTheNextPassFinishesIt) {
  const fs::path mount = test::fresh_dir("tmpfs_sweep");
  SmallDisk disk(mount);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): not tested";
  const auto plan = test::write_config(
      "full_plan", "[sweep]\nreplicas = 4\n[system]\nn = 40\nwidth = 8.0\n[run]\nt_max = 0.5\n");
  const std::string sweep = "sweep " + plan.string() + " --out " + (mount / "sw").string() +
                            " -j 2 --no-mpi --quiet";
  for (const std::uintmax_t kb : {120, 300, 360}) {
    SCOPED_TRACE(kb);
    disk.free_all();
    fs::remove_all(mount / "sw");
    disk.leave_free(kb * 1024);
    std::string err;
    const int rc = shields_cli(sweep, &err);
    // Never "bad input": the disk, not the plan, failed.
    EXPECT_TRUE(rc == 0 || rc == 4 || rc == exit_io_failure) << rc << ": " << err;
    if (rc == exit_io_failure) {
      EXPECT_TRUE(contains(err, "disk is full")) << err;
    }
    disk.free_all();
    ASSERT_EQ(shields_cli(sweep, &err), 0) << err;
    ASSERT_EQ(shields_cli("catalog " + (mount / "sw").string() + " > " + mount.string() + "/c.txt"), 0);
    EXPECT_TRUE(contains(test::read_text(mount / "c.txt"), "done: 4")) << test::read_text(mount / "c.txt");
  }
}

TEST(ReliabilityDurable, DeviceNodesAndFifosAreNeverReplacedNorWrittenThrough) {
  io::Checkpoint c;
  c.section("run").put<std::int64_t>("step", 1);
  for (const char* device : {"/dev/full", "/dev/null"}) {
    const std::string err = test::error_of([&] { io::write_checkpoint(device, c); });
    EXPECT_TRUE(contains(err, "is a character device, not a regular file")) << err;
    struct stat st {};
    ASSERT_EQ(::stat(device, &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << device << " was replaced";
  }
  const fs::path dir = test::fresh_dir("fifo_out");
  fs::create_directories(dir);
  const fs::path fifo = dir / "state.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  // A fifo as an output is refused at once (no writer blocks on it), and kept.
  EXPECT_TRUE(contains(test::error_of([&] { write_file_durably(fifo, "x"); }), "is a fifo"));
  EXPECT_TRUE(fs::is_fifo(fifo));
  // As an input (a configuration), it is refused before it is opened.
  EXPECT_TRUE(contains(test::error_of([&] { ParamSet::from_toml_file(fifo); }), "is a fifo"));
  std::string err;
  EXPECT_EQ(shields_cli("run " + fifo.string() + " --out " + (dir / "r").string(), &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "it is a fifo")) << err;
  // A directory where a file belongs is an I/O failure naming it.
  fs::create_directories(dir / "sub");
  try {
    write_file_durably(dir / "sub", "x");
    ADD_FAILURE() << "a directory was written";
  } catch (const IoError& e) {
    EXPECT_TRUE(contains(e.what(), "is a directory where a file belongs")) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "sub.tmp"));
  fs::remove_all(dir);
}

TEST(ReliabilityDurable, ADirectoryForACheckpointIsReadAsNothingButAnError) {
  const fs::path dir = test::fresh_dir("ckpt_as_dir");
  fs::create_directories(dir);
  const std::string err = test::error_of([&] { io::read_checkpoint(dir); });
  EXPECT_TRUE(contains(err, "it is a directory, not a regular file")) << err;
  fs::remove_all(dir);
}

TEST(ReliabilityDurable, ReadersOfACatalogWorkOnReadOnlyMediaAndASweepThereIsAnIoFailure) {
  const fs::path dir = test::fresh_dir("tmpfs_ro");
  SmallDisk disk(dir);
  if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): not tested";
  const auto plan = test::write_config(
      "ro_plan", "[system]\nn = 20\nwidth = 8.0\n[model]\nstiffness = 1000.0\n[run]\nt_max = 0.5\n");
  const fs::path out = dir / "sw";
  ASSERT_EQ(shields_cli("sweep " + plan.string() + " --out " + out.string() + " --quiet --no-mpi"),
            0);
  if (::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr) != 0)
    GTEST_SKIP() << "cannot remount the tmpfs read-only here: not tested";
  std::string err;
  EXPECT_EQ(shields_cli("catalog " + out.string() + " > /dev/null", &err), 0) << err;
  EXPECT_EQ(shields_cli("catalog --csv " + out.string() + " > /dev/null", &err), 0) << err;
  // analyze reads the catalog the same way; its tables go elsewhere.
  const fs::path tables = test::fresh_dir("tmpfs_ro_tables");
  EXPECT_EQ(shields_cli("analyze " + out.string() + " --out " + tables.string() + " > /dev/null",
                        &err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(tables / "runs.csv"));
  // Issue 37, group 8: without --out its tables would go to the read-only medium: an I/O failure
  // (status 5) naming the directory, not a raw "filesystem error" with status 2.
  EXPECT_EQ(shields_cli("analyze " + out.string(), &err), exit_io_failure) << err;
  EXPECT_TRUE(contains(err, "cannot write the analysis tables")) << err;
  EXPECT_TRUE(contains(err, "Read-only file system")) << err;
  EXPECT_EQ(shields_cli("sweep " + plan.string() + " --out " + out.string() + " --no-mpi", &err),
            exit_io_failure);
  EXPECT_TRUE(contains(err, "I/O failure")) << err;
  ::mount(nullptr, dir.c_str(), nullptr, MS_REMOUNT, nullptr);
}

TEST(ReliabilityDurable, AGarbageCatalogIsRefusedBeforeTheSweepMakesAnything) {
  const fs::path out = test::fresh_dir("garbage_catalog");
  fs::create_directories(out);
  test::write_text(out / "catalog.sqlite", "this is not a database, just text\n");
  const auto plan = test::write_config(
      "garbage_plan", "[system]\nn = 20\nwidth = 8.0\n[run]\nt_max = 0.5\n");
  std::string err;
  EXPECT_EQ(shields_cli("sweep " + plan.string() + " --out " + out.string() + " --no-mpi", &err),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "is not an SQLite database")) << err;
  EXPECT_FALSE(fs::exists(out / "runs"));
  EXPECT_FALSE(fs::exists(out / ".sweep.lock"));
}
