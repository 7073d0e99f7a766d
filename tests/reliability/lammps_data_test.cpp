// trajectory/lammps_data.cpp: the header cannot make the reader allocate beyond the file.
#include <gtest/gtest.h>

#include "reliability.hpp"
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
