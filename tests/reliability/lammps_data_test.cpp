// trajectory/lammps_data.cpp: the header cannot make the reader allocate beyond the file.
#include <gtest/gtest.h>

#include "reliability.hpp"
#include "shields/io/state_file.hpp"
#include "shields/trajectory/lammps_data.hpp"

using namespace shields;
using shields::test::contains;

TEST(ReliabilityLammpsData, HugeAtomCountInTheHeaderIsRefusedBeforeAllocating) {
  // "40000000000 atoms" once allocated 4.9 GB before failing.
  const auto path = std::filesystem::temp_directory_path() /
                    ("shields_rel_huge_" + std::to_string(::getpid()) + ".data");
  test::write_text(path,
                   "shields\n\n40000000000 atoms\n2 atom types\n\n0 10 xlo xhi\n0 10 ylo yhi\n"
                   "-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n1 1 1 1 1 1 0\n");
  const std::string err = test::error_of([&] { trajectory::read_lammps_data(path); });
  EXPECT_TRUE(contains(err, "header says 40000000000 atoms")) << err;
  EXPECT_TRUE(contains(err, "refusing to allocate")) << err;
  EXPECT_TRUE(contains(err, path.string())) << err;
}

TEST(ReliabilityLammpsData, ImportErrorsNameTheLineOfTheAtom) {
  // Atoms on lines 12 and 13; the second overlaps the first, the third is of no known diameter.
  const auto path = std::filesystem::temp_directory_path() /
                    ("shields_rel_lines_" + std::to_string(::getpid()) + ".data");
  const std::string head =
      "shields\n\n3 atoms\n2 atom types\n\n0 10 xlo xhi\n0 10 ylo yhi\n-0.5 0.5 zlo zhi\n\n"
      "Atoms # sphere\n\n1 1 1 1 2 0.5 0\n";
  test::write_text(path, head + "2 1 1 1 2.1 0.5 0\n3 1 1 1 6 0.5 0\n");
  std::string err = test::error_of([&] {
    io::LoadedState s = io::load_start_state(path.string(), test::default_size_ratio());
    io::check_start_state(s, test::default_size_ratio());
  });
  EXPECT_TRUE(contains(err, path.string() + ":13: grain id 1")) << err;
  test::write_text(path, head + "2 1 1 1 4 0.5 0\n3 1 3.5 1 6 2 0\n");
  err = test::error_of([&] { io::load_start_state(path.string(), test::default_size_ratio()); });
  EXPECT_TRUE(contains(err, path.string() + ":14: atom 3 has diameter 3.5")) << err;
}
