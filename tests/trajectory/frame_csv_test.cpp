#include "shields/trajectory/frame_csv.hpp"

#include <gtest/gtest.h>

#include "trajectory_test_support.hpp"

namespace shields::trajectory {
namespace {

using testing::expect_error_containing;
using testing::ScratchDir;
using testing::synthetic_frame;

TEST(FrameCsv, WriteThenReadIsExactIncludingMetadata) {
  ScratchDir dir;
  const Frame frame = synthetic_frame(50, 5);
  write_frame_csv(dir / "frame.csv", frame);
  const Frame back = read_frame_csv(dir / "frame.csv");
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
  EXPECT_EQ(back.phi, frame.phi);
  EXPECT_TRUE(back.fx.empty());
}

TEST(FrameCsv, ForcesRoundTripWhenPresent) {
  ScratchDir dir;
  const Frame frame = synthetic_frame(8, 2, true);
  write_frame_csv(dir / "frame.csv", frame);
  EXPECT_NE(testing::read_text(dir / "frame.csv").find("id,x,y,vx,vy,diameter,phi,fx,fy\n"),
            std::string::npos);
  const Frame back = read_frame_csv(dir / "frame.csv");
  EXPECT_EQ(back.fx, frame.fx);
  EXPECT_EQ(back.fy, frame.fy);
}

TEST(FrameCsv, ImportsMinimalColumnsWithCommentsAndWrapsX) {
  ScratchDir dir;
  testing::write_text(dir / "bed.csv",
                      "# a hand-made bed\n"
                      "x, y, diameter\n"
                      "\n"
                      "1.5,0.5,1\n"
                      "# interleaved comment\n"
                      "-0.5,1.7,1.4\n"
                      "10.25,2.5,1.0\r\n");
  const Frame frame = read_frame_csv(dir / "bed.csv", 10.0);
  EXPECT_EQ(frame.width, 10.0);
  EXPECT_EQ(frame.id, (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(frame.x, (std::vector<double>{1.5, 9.5, 0.25}));
  EXPECT_EQ(frame.y, (std::vector<double>{0.5, 1.7, 2.5}));
  EXPECT_EQ(frame.diameter, (std::vector<double>{1.0, 1.4, 1.0}));
  EXPECT_EQ(frame.vx, std::vector<double>(3, 0.0));
  EXPECT_EQ(frame.phi, std::vector<double>(3, 0.0));
}

TEST(FrameCsv, OptionalVelocitiesInAnyColumnOrder) {
  ScratchDir dir;
  testing::write_text(dir / "bed.csv", "# width = 4\ndiameter,vy,x,vx,y\n1,-2,1,3,0.5\n");
  const Frame frame = read_frame_csv(dir / "bed.csv");
  EXPECT_EQ(frame.width, 4.0);
  EXPECT_EQ(frame.vx, (std::vector<double>{3.0}));
  EXPECT_EQ(frame.vy, (std::vector<double>{-2.0}));
}

struct BadCsvCase {
  const char* name;
  std::string text;
  std::string expected;
};

class FrameCsvErrors : public ::testing::TestWithParam<BadCsvCase> {};

TEST_P(FrameCsvErrors, NameFileAndLine) {
  ScratchDir dir;
  const auto path = dir / "bad.csv";
  testing::write_text(path, GetParam().text);
  expect_error_containing([&] { read_frame_csv(path, 10.0); }, path.string() + GetParam().expected);
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, FrameCsvErrors,
    ::testing::Values(
        BadCsvCase{"MissingHeader", "# comment\n1,2,3\n", ":2: missing header line"},
        BadCsvCase{"EmptyFile", "# only a comment\n", ": missing header line"},
        BadCsvCase{"MissingRequiredColumn", "x,y\n1,2\n",
                   ":1: header lacks the required column 'diameter'"},
        BadCsvCase{"UnknownColumn", "x,y,diameter,colour\n", ":1: unknown column 'colour'"},
        BadCsvCase{"HalfAVelocity", "x,y,diameter,vx\n", ":1: header must have both vx and vy"},
        BadCsvCase{"WrongColumnCount", "x,y,diameter\n1,2,1\n3,4\n",
                   ":3: expected 3 columns, found 2"},
        BadCsvCase{"NonNumericField", "x,y,diameter\n1,2,1\n1,two,1\n",
                   ":3: y 'two' is not a finite number"},
        BadCsvCase{"NonPositiveDiameter", "x,y,diameter\n1,2,-1\n",
                   ":2: diameter -1 is not positive"},
        BadCsvCase{"DuplicateId", "id,x,y,diameter\n4,1,1,1\n4,2,2,1\n", ":3: duplicate id 4"},
        BadCsvCase{"NoGrains", "x,y,diameter\n", ": no grains after the header"},
        BadCsvCase{"BadMetadata", "# step = soon\nx,y,diameter\n",
                   ":1: step 'soon' is not an integer"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(FrameCsv, WidthIsRequiredFromArgumentOrComment) {
  ScratchDir dir;
  testing::write_text(dir / "bed.csv", "x,y,diameter\n1,1,1\n");
  expect_error_containing([&] { read_frame_csv(dir / "bed.csv"); }, "no width");
  expect_error_containing([&] { read_frame_csv(dir / "absent.csv"); }, "absent.csv: cannot open");
}

}  // namespace
}  // namespace shields::trajectory
