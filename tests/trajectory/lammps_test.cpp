#include <gtest/gtest.h>

#include "shields/trajectory/lammps_data.hpp"
#include "shields/trajectory/lammps_dump.hpp"
#include "trajectory_test_support.hpp"

namespace shields::trajectory {
namespace {

using testing::expect_error_containing;
using testing::ScratchDir;
using testing::synthetic_frame;

TEST(LammpsData, WriteThenReadIsExact) {
  ScratchDir dir;
  const Frame frame = synthetic_frame(50, 4);
  write_lammps_data(dir / "bed.data", frame);
  const Frame back = read_lammps_data(dir / "bed.data");
  EXPECT_EQ(back.step, frame.step);
  EXPECT_EQ(back.time, frame.time);
  EXPECT_EQ(back.theta, frame.theta);
  EXPECT_EQ(back.width, frame.width);
  EXPECT_EQ(back.id, frame.id);
  EXPECT_EQ(back.x, frame.x);
  EXPECT_EQ(back.y, frame.y);
  EXPECT_EQ(back.vx, frame.vx);
  EXPECT_EQ(back.vy, frame.vy);
  EXPECT_EQ(back.diameter, frame.diameter);
  EXPECT_EQ(back.phi, std::vector<double>(50, 0.0));  // phi is not part of a data file
  EXPECT_TRUE(back.fx.empty());
}

TEST(LammpsData, WrittenFileHasSphereAtomsAndTypesBySize) {
  ScratchDir dir;
  Frame frame = synthetic_frame(4, 1);
  write_lammps_data(dir / "bed.data", frame);
  const auto text = testing::read_text(dir / "bed.data");
  EXPECT_NE(text.find("\n4 atoms\n2 atom types\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nAtoms # sphere\n\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nVelocities\n\n"), std::string::npos) << text;
  // id 0 (small, D = 1) is atom 1 of type 1; the grain with id 3 (D = 1.4) is atom 4, type 2.
  EXPECT_NE(text.find("\n1 1 1 "), std::string::npos) << text;
  EXPECT_NE(text.find("\n4 2 1.3999999999999999 "), std::string::npos) << text;
  EXPECT_EQ(grain_types(frame), (std::vector<int>{1, 2, 1, 2}));
}

TEST(LammpsData, ReadsForeignFileWithImageFlagsOffsetBoxAndMasses) {
  ScratchDir dir;
  testing::write_text(dir / "in.data",
                      "LAMMPS data file via write_data\n"
                      "\n"
                      "3 atoms\n"
                      "2 atom types\n"
                      "0 bonds\n"
                      "-5 5 xlo xhi   # a comment\n"
                      "0 20 ylo yhi\n"
                      "-0.5 0.5 zlo zhi\n"
                      "\n"
                      "Masses\n\n1 0.785\n2 1.54\n"
                      "\n"
                      "Atoms # sphere\n"
                      "\n"
                      "1 1 1.0 1.27 -4.5 0.5 0.0 0 0 0\n"
                      "2 2 1.4 1.27 4.0 1.7 0.0 -1 0 0\n"
                      "3 1 1.0 1.27 6.0 2.5 0.0\n"
                      "\n"
                      "Velocities\n"
                      "\n"
                      "2 0.25 -0.5 0 0 0 0\n"
                      "1 1.5 0 0\n"
                      "3 0 0 0\n");
  const Frame frame = read_lammps_data(dir / "in.data");
  EXPECT_EQ(frame.width, 10.0);
  EXPECT_EQ(frame.id, (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(frame.x, (std::vector<double>{0.5, 9.0, 1.0}));
  EXPECT_EQ(frame.y, (std::vector<double>{0.5, 1.7, 2.5}));
  EXPECT_EQ(frame.diameter, (std::vector<double>{1.0, 1.4, 1.0}));
  EXPECT_EQ(frame.vx, (std::vector<double>{1.5, 0.25, 0.0}));
  EXPECT_EQ(frame.vy, (std::vector<double>{0.0, -0.5, 0.0}));
}

constexpr const char* kGoodHeader =
    "title\n\n2 atoms\n2 atom types\n0 10 xlo xhi\n0 10 ylo yhi\n-0.5 0.5 zlo zhi\n\n";

struct BadDataCase {
  const char* name;
  std::string text;
  std::string expected;  // the message must contain it
};

class LammpsDataErrors : public ::testing::TestWithParam<BadDataCase> {};

TEST_P(LammpsDataErrors, NameFileAndLine) {
  ScratchDir dir;
  const auto path = dir / "bad.data";
  testing::write_text(path, GetParam().text);
  expect_error_containing([&] { read_lammps_data(path); }, path.string() + GetParam().expected);
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, LammpsDataErrors,
    ::testing::Values(
        BadDataCase{"MissingAtomsHeader",
                    "title\n\n0 10 xlo xhi\n\nAtoms # sphere\n\n1 1 1 1 1 1 0\n",
                    ":5: missing header line 'N atoms'"},
        BadDataCase{"WrongColumnCount",
                    std::string(kGoodHeader) + "Atoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 2 1\n",
                    ":12: expected 7 columns"},
        BadDataCase{"NonNumericField",
                    std::string(kGoodHeader) + "Atoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 abc 1 0\n",
                    ":12: x 'abc' is not a finite number"},
        BadDataCase{"NonPositiveDiameter",
                    std::string(kGoodHeader) + "Atoms # sphere\n\n1 1 0 1 1 1 0\n2 1 1 1 2 1 0\n",
                    ":11: diameter 0 is not positive"},
        BadDataCase{"TooFewAtoms",
                    std::string(kGoodHeader) + "Atoms # sphere\n\n1 1 1 1 1 1 0\n\nVelocities\n\n",
                    ":13: atom count mismatch: header says 2 but section 'Atoms' has 1 rows"},
        BadDataCase{"TooManyAtoms",
                    std::string(kGoodHeader) +
                        "Atoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 2 1 0\n3 1 1 1 3 1 0\n",
                    ":13: atom count mismatch: section 'Atoms' has more than the 2 rows"},
        BadDataCase{"UnknownVelocityAtom",
                    std::string(kGoodHeader) +
                        "Atoms # sphere\n\n1 1 1 1 1 1 0\n2 1 1 1 2 1 0\n\nVelocities\n\n7 0 0 0\n",
                    ":16: unknown atom-ID 7"},
        BadDataCase{"WrongAtomStyle", std::string(kGoodHeader) + "Atoms # atomic\n\n1 1 1 1 1\n",
                    ":9: unsupported atom style '# atomic'"},
        BadDataCase{"UnrecognisedHeaderLine", "title\n\n2 atoms\nfoo bar\n",
                    ":4: unrecognised header line 'foo bar'"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(LammpsDump, WritesOvitoReadableFrames) {
  ScratchDir dir;
  LammpsDumpWriter dump;
  dump.open(dir / "bed.dump");
  Frame frame = synthetic_frame(3, 2);
  dump.append(frame);
  dump.close();
  const auto text = testing::read_text(dir / "bed.dump");
  const std::string expected_start =
      "ITEM: TIMESTEP\n20\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp ff pp\n0 "
      "12.345678901234567\n";
  EXPECT_EQ(text.substr(0, expected_start.size()), expected_start);
  EXPECT_NE(text.find("\n-0.5 0.5\nITEM: ATOMS id type x y z vx vy vz radius phi\n1 1 0 "),
            std::string::npos)
      << text;
  std::istringstream lines(text);
  std::string line;
  int rows = 0;
  bool in_atoms = false;
  while (std::getline(lines, line)) {
    if (in_atoms) {
      std::istringstream fields(line);
      std::vector<std::string> f{std::istream_iterator<std::string>(fields), {}};
      EXPECT_EQ(f.size(), 10u) << line;
      ++rows;
    }
    in_atoms = in_atoms || line.rfind("ITEM: ATOMS", 0) == 0;
  }
  EXPECT_EQ(rows, 3);
}

TEST(LammpsDump, OpenAppendContinuesTheSameFileExactly) {
  ScratchDir dir;
  std::vector<Frame> frames;
  for (std::uint64_t k = 0; k < 4; ++k) frames.push_back(synthetic_frame(5, k));
  LammpsDumpWriter straight;
  straight.open(dir / "straight.dump");
  for (const auto& frame : frames) straight.append(frame);
  straight.close();

  const auto full = testing::read_text(dir / "straight.dump");
  // A crashed run: all four frames plus half of a fifth, resumed from the checkpoint at step 10.
  testing::write_text(dir / "resumed.dump",
                      full + "ITEM: TIMESTEP\n40\nITEM: NUMBER OF ATOMS\n5\n");
  LammpsDumpWriter resumed;
  EXPECT_EQ(resumed.open_append(dir / "resumed.dump", 10), 2u);
  resumed.append(frames[2]);
  resumed.append(frames[3]);
  resumed.close();
  EXPECT_EQ(testing::read_text(dir / "resumed.dump"), full);

  LammpsDumpWriter torn;  // resuming past the end keeps complete frames, drops the torn one
  testing::write_text(dir / "torn.dump", full + "ITEM: TIMESTEP\n40\n");
  EXPECT_EQ(torn.open_append(dir / "torn.dump", 1000), 4u);
  torn.close();
  EXPECT_EQ(testing::read_text(dir / "torn.dump"), full);
}

}  // namespace
}  // namespace shields::trajectory
