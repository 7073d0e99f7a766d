// base/durable_file.cpp (InputFile: regular files only, opened without blocking) and the
// readers that open through it (issue 37, group 2), and trajectory/frame.cpp (check_read_frame:
// the same checks of what every trajectory reader returns, group 5).
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>

#include "reliability.hpp"
#include "shields/io/checkpoint.hpp"
#include "shields/run/run_checkpoint.hpp"
#include "shields/base/durable_file.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/run_frames.hpp"

namespace fs = std::filesystem;
using namespace shields;
using shields::test::contains;
using shields::test::shields_cli;

namespace {

// Every call below must come back at once: a reader that opened a fifo would block in open().
const std::string bounded = "timeout -s KILL 30 ";

fs::path stopped_run(const std::string& name, const std::string& format) {
  const auto cfg = test::write_config("in_" + name, test::small_config);
  const fs::path out = test::fresh_dir("in_" + name);
  EXPECT_EQ(shields_cli("run " + cfg.string() + " -q --stop-at-step 600 --out " + out.string() +
                        " --set output.trajectory_interval=0.05 --set output.trajectory_format=" +
                        format),
            exit_interrupted);
  return out;
}

void make_fifo(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
  ASSERT_EQ(::mkfifo(p.c_str(), 0644), 0) << p;
}

// The library call's error message, which must come within a second (no blocking open).
template <class F>
std::string quick_error(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = test::error_of(f);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  return e;
}

}  // namespace

TEST(ReliabilityInputFile, AFifoDeviceOrDirectoryIsRefusedBeforeOneByteIsRead) {
  const fs::path dir = test::fresh_dir("inputfile");
  fs::create_directories(dir / "d");
  make_fifo(dir / "fifo");
  EXPECT_TRUE(contains(quick_error([&] { check_input_file(dir / "fifo", "x"); }),
                       "cannot read x '" + (dir / "fifo").string() + "': it is a fifo"));
  EXPECT_TRUE(contains(quick_error([&] { read_input_file("/dev/zero", "x"); }),
                       "it is a character device"));
  EXPECT_TRUE(contains(quick_error([&] { InputFile f(dir / "d", "x"); }), "it is a directory"));
  EXPECT_TRUE(contains(quick_error([&] { InputFile f(dir / "none", "x"); }),
                       "No such file or directory"));
  fs::create_symlink("loop", dir / "loop");
  EXPECT_TRUE(contains(quick_error([&] { InputFile f(dir / "loop", "x"); }),
                       "Too many levels of symbolic links"));
  test::write_text(dir / "f", "0123456789");
  EXPECT_EQ(read_input_file(dir / "f", "x"), "0123456789");
  EXPECT_TRUE(contains(quick_error([&] { InputFile f(dir / "f", "x", 4); }),
                       "it holds 10 bytes, more than the 4"));
}

// Issue 37, group 2: a fifo checkpoint blocked `--resume` in open() (SIGTERM ignored), and
// run.start_from and Simulation.from_checkpoint (read_run_checkpoint) with it.
TEST(ReliabilityInputFile, AFifoCheckpointIsRefusedByEveryReader) {
  const fs::path out = stopped_run("fifo_ckpt", "h5md");
  make_fifo(out / "checkpoint.bin");
  std::string err;
  EXPECT_EQ(shields_cli("run --resume " + out.string() + " -q", &err, bounded), exit_bad_input);
  EXPECT_TRUE(contains(err, "checkpoint.bin': it is a fifo, not a regular file")) << err;
  const auto cfg = test::write_config("in_fifo_ckpt_b", test::small_config);
  const fs::path other = test::fresh_dir("in_fifo_ckpt_b");
  EXPECT_EQ(shields_cli("run " + cfg.string() + " -q --out " + other.string() +
                            " --set run.start_from=" + (out / "checkpoint.bin").string(),
                        &err, bounded),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "it is a fifo")) << err;
  EXPECT_FALSE(fs::exists(other));
  EXPECT_TRUE(contains(quick_error([&] { read_run_checkpoint(out / "checkpoint.bin"); }),
                       "it is a fifo"));
}

// Issue 37, group 2: --rates-from FIFO (plan --cost, reproduce --dry-run) and analyze on a
// sweep whose catalog.sqlite is a fifo hung.
TEST(ReliabilityInputFile, AFifoForRatesOrACatalogIsRefused) {
  const fs::path dir = test::fresh_dir("in_rates");
  fs::create_directories(dir / "sweep");
  make_fifo(dir / "rates.json");
  make_fifo(dir / "sweep" / "catalog.sqlite");
  const std::string plan = std::string(SHIELDS_SOURCE_DIR) + "/examples/sweep/phase_small.toml";
  std::string err;
  EXPECT_EQ(shields_cli("plan " + plan + " --cost --rates-from " + (dir / "rates.json").string(),
                        &err, bounded),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "rates.json': it is a fifo")) << err;
  EXPECT_EQ(shields_cli("reproduce all --scale smoke --dry-run --out " + (dir / "r").string() +
                            " --rates-from " + (dir / "rates.json").string(),
                        &err, bounded),
            exit_bad_input);
  EXPECT_TRUE(contains(err, "rates.json': it is a fifo")) << err;
  EXPECT_EQ(shields_cli("analyze " + (dir / "sweep").string(), &err, bounded), exit_bad_input);
  EXPECT_TRUE(contains(err, "catalog.sqlite': it is a fifo")) << err;
}

// Issue 37, group 2 and 5: trajectories that are fifos, devices, symlink loops, or a .pvd naming
// /dev/urandom, are refused at once naming the file, not read forever nor "no trajectory".
TEST(ReliabilityInputFile, TrajectoriesThatAreNotRegularFilesAreRefusedAtOnce) {
  struct Case {
    std::string format, name;
    fs::path file;  // relative to the run directory
    std::function<void(const fs::path&)> make;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"lammps", "dump_fifo", "trajectory.dump", make_fifo, "it is a fifo"},
      {"lammps", "dump_zero", "trajectory.dump",
       [](const fs::path& p) { fs::remove(p), fs::create_symlink("/dev/zero", p); },
       "it is a character device"},
      {"lammps", "dump_loop", "trajectory.dump",
       [](const fs::path& p) { fs::remove(p), fs::create_symlink(p.filename(), p); },
       "Too many levels of symbolic links"},
      {"h5md", "h5_fifo", "trajectory.h5", make_fifo, "it is a fifo"},
      {"h5md", "h5_loop", "trajectory.h5",
       [](const fs::path& p) { fs::remove(p), fs::create_symlink(p.filename(), p); },
       "Too many levels of symbolic links"},
      {"vtk", "vtp_fifo", "trajectory/frame_000000064.vtp", make_fifo, "it is a fifo"},
      {"vtk", "pvd_loop", "trajectory/frame.pvd",
       [](const fs::path& p) { fs::remove(p), fs::create_symlink(p.filename(), p); },
       "Too many levels of symbolic links"},
      {"vtk", "dir_loop", "trajectory",
       [](const fs::path& p) { fs::remove_all(p), fs::create_symlink(p.filename(), p); },
       "Too many levels of symbolic links"},
      {"vtk", "pvd_urandom", "trajectory/frame.pvd",
       [](const fs::path& p) {
         std::string text = test::read_text(p);
         const auto at = text.find("file=\"") + 6;
         text.replace(at, text.find('"', at) - at, "/dev/urandom");
         test::write_text(p, text);
       },
       "/dev/urandom: cannot open for reading: it is a character device"},
      {"vtk", "pvd_junk", "trajectory/frame.pvd",
       [](const fs::path& p) { test::write_text(p, "junk\n\x01\x02\n"); },
       "not a VTK Collection"},
  };
  for (const auto& c : cases) {
    const fs::path out = stopped_run(c.name, c.format);
    c.make(out / c.file);
    const std::string e = quick_error([&] {
      const std::size_t n = trajectory::any_frame_count(out);
      for (std::size_t k = 0; k < n; ++k) trajectory::read_any_frame(out, k);
    });
    EXPECT_TRUE(contains(e, c.message)) << c.name << ": " << e;
    EXPECT_FALSE(contains(e, "no trajectory")) << c.name << ": " << e;
  }
}

namespace {

// A finished run's trajectory in `format`, edited by `edit` (a text substitution in its first
// frame's file, or a change of the H5MD file), and the error of reading it back ("" if none).
std::string read_edited(const std::string& format, const std::string& name,
                        const std::function<void(const fs::path&)>& edit) {
  const fs::path out = stopped_run("frame_" + name, format);
  edit(out);
  return quick_error([&] {
    const std::size_t n = trajectory::any_frame_count(out);
    for (std::size_t k = 0; k < n; ++k) trajectory::read_any_frame(out, k);
  });
}

void replace_in(const fs::path& file, const std::string& from, const std::string& to) {
  std::string text = test::read_text(file);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << file << ": " << from;
  text.replace(at, from.size(), to);
  test::write_text(file, text);
}

}  // namespace

// Issue 37, group 5: the readers check what the writers guarantee, the same rules for every
// format, naming the file, the frame and the field.
TEST(ReliabilityInputFile, EveryReaderChecksWhatTheWritersGuarantee) {
  // LAMMPS dump: ids 1 and 1e23 (was INT64_MAX), a duplicate id, a first frame announcing more
  // atoms than the file holds (was "no trajectory").
  auto dump_row = [](const fs::path& out, const std::string& from, const std::string& to) {
    replace_in(out / "trajectory.dump", from, to);
  };
  std::string e = read_edited("lammps", "dump_id_huge", [&](const fs::path& out) {
    dump_row(out, "ITEM: ATOMS id type x y z vx vy vz radius phi\n1 ",
             "ITEM: ATOMS id type x y z vx vy vz radius phi\n1e23 ");
  });
  EXPECT_TRUE(contains(e, "id is not an integer from 1 to 2^53")) << e;
  e = read_edited("lammps", "dump_dup", [&](const fs::path& out) {
    dump_row(out, "ITEM: ATOMS id type x y z vx vy vz radius phi\n1 ",
             "ITEM: ATOMS id type x y z vx vy vz radius phi\n2 ");
  });
  EXPECT_TRUE(contains(e, "duplicate id")) << e;
  for (const std::string atoms : {"1000000000000000000", "10000000", "4294967336"}) {
    e = read_edited("lammps", "dump_atoms_" + atoms, [&](const fs::path& out) {
      dump_row(out, "ITEM: NUMBER OF ATOMS\n40\n", "ITEM: NUMBER OF ATOMS\n" + atoms + "\n");
    });
    EXPECT_TRUE(contains(e, "NUMBER OF ATOMS " + atoms + " is more than the file's")) << e;
  }
  // VTK: id -7, radius -0.7 and 0, a duplicate id.
  auto vtp = [](const fs::path& out) { return out / "trajectory" / "frame_000000000.vtp"; };
  auto vtk_array = [&](const fs::path& out, const std::string& name, const std::string& value) {
    std::string text = test::read_text(vtp(out));
    auto at = text.find("Name=\"" + name + "\"");
    at = text.find('>', at) + 1;
    while (text[at] == '\n' || text[at] == ' ') ++at;
    text.replace(at, text.find_first_of(" \n", at) - at, value);
    test::write_text(vtp(out), text);
  };
  for (const auto& [name, value, message] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"id", "-7", "id -7 is not an integer from 0 to 2^53"},
           {"id", "1", "duplicate id"},
           {"radius", "-0.7", "diameter -1.4 is not a finite positive number"},
           {"radius", "0", "diameter 0 is not a finite positive number"}}) {
    e = read_edited("vtk", "vtp_" + name + value,
                    [&](const fs::path& out) { vtk_array(out, name, value); });
    EXPECT_TRUE(contains(e, message)) << name << value << ": " << e;
    EXPECT_TRUE(contains(e, "frame_000000000.vtp: frame at step 0: grain ")) << e;
  }
}
