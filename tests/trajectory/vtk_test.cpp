#include <gtest/gtest.h>

#include "shields/trajectory/vtk_writer.hpp"
#include "trajectory_test_support.hpp"

namespace shields::trajectory {
namespace {

using testing::ScratchDir;
using testing::synthetic_frame;

// Parses the .vtp with xml.etree and reports its structure and values.
constexpr const char* kVtpScript = R"PY(
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
print("type", root.get("type"))
piece = root.find("PolyData/Piece")
print("points", piece.get("NumberOfPoints"), "verts", piece.get("NumberOfVerts"))
def values(array):
    return array.text.split()
for array in piece.find("PointData").findall("DataArray"):
    print("array", array.get("Name"), array.get("type"), array.get("NumberOfComponents") or "1",
          len(values(array)))
points = values(piece.find("Points/DataArray"))
print("pointvalues", len(points))
print("zmax", max(abs(float(z)) for z in points[2::3]))
print("x", *[float(v).hex() for v in points[0::3]])
radius = [a for a in piece.find("PointData") if a.get("Name") == "radius"][0]
print("radius", *[float(v).hex() for v in values(radius)])
print("offsets", len(values(piece.find("Verts/DataArray[@Name='offsets']"))))
for array in root.find("PolyData/FieldData"):
    print("field", array.get("Name"), array.text.strip())
)PY";

TEST(Vtk, VtpParsesAsXmlWithTheExpectedArraysAndPointCount) {
  ScratchDir dir;
  const Frame frame = synthetic_frame(50, 3, true);
  write_vtp(dir / "bed.vtp", frame);
  const auto result = testing::run_python(dir, kVtpScript, testing::quoted(dir / "bed.vtp"));
  ASSERT_EQ(result.status, 0) << result.output;
  const std::string& out = result.output;
  auto has = [&](const std::string& line) {
    EXPECT_NE(out.find(line + "\n"), std::string::npos) << "missing line: " << line << "\n" << out;
  };
  has("type PolyData");
  has("points 50 verts 50");
  has("array radius Float64 1 50");
  has("array velocity Float64 3 150");
  has("array speed Float64 1 50");
  has("array phi Float64 1 50");
  has("array id Int64 1 50");
  has("array force Float64 3 150");
  has("pointvalues 150");
  has("zmax 0.0");
  has("offsets 50");
  has("field step 30");
  auto table = testing::parse_keyed_lines(out);
  ASSERT_EQ(table["x"].size(), 50u);
  ASSERT_EQ(table["radius"].size(), 50u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(testing::from_hex(table["x"][i]), frame.x[i]);
    EXPECT_EQ(testing::from_hex(table["radius"][i]), 0.5 * frame.diameter[i]);
  }
}

TEST(Vtk, VtpWithoutForcesHasNoForceArray) {
  ScratchDir dir;
  write_vtp(dir / "bed.vtp", synthetic_frame(10, 1));
  const auto text = testing::read_text(dir / "bed.vtp");
  EXPECT_EQ(text.find("Name=\"force\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"velocity\""), std::string::npos);
}

constexpr const char* kPvdScript = R"PY(
import sys, os, xml.etree.ElementTree as ET
path = sys.argv[1]
root = ET.parse(path).getroot()
print("type", root.get("type"))
for d in root.find("Collection").findall("DataSet"):
    full = os.path.join(os.path.dirname(path), d.get("file"))
    print("dataset", float(d.get("timestep")).hex(), d.get("file"), os.path.exists(full))
)PY";

TEST(Vtk, CollectionIndexesEveryFrameByTimeAndResumes) {
  ScratchDir dir;
  VtkSeriesWriter series;
  series.open(dir / "vtk", "bed");
  std::vector<Frame> frames;
  for (std::uint64_t k = 1; k <= 3; ++k) frames.push_back(synthetic_frame(20, k));
  for (const auto& frame : frames) series.append(frame);
  const auto pvd = dir / "vtk" / "bed.pvd";
  auto result = testing::run_python(dir, kPvdScript, testing::quoted(pvd));
  ASSERT_EQ(result.status, 0) << result.output;
  EXPECT_NE(result.output.find("type Collection\n"), std::string::npos) << result.output;
  for (const auto& frame : frames) {
    char hex[64];
    std::snprintf(hex, sizeof hex, "%a", frame.time);
    const auto name = series.frame_path(frame.step).filename().string();
    EXPECT_NE(result.output.find(std::string("dataset ") + hex + " " + name + " True"),
              std::string::npos)
        << result.output;
  }
  EXPECT_EQ(series.frame_path(30).filename(), "bed_000000030.vtp");

  VtkSeriesWriter resumed;  // resume from step 20: the step-30 frame is dropped and rewritten
  EXPECT_EQ(resumed.open_append(dir / "vtk", "bed", 20), 2u);
  EXPECT_FALSE(std::filesystem::exists(dir / "vtk" / "bed_000000030.vtp"));
  const auto before = testing::read_text(pvd);
  resumed.append(frames[2]);
  const auto after_resume = testing::read_text(pvd);
  EXPECT_NE(before, after_resume);
  VtkSeriesWriter fresh;
  fresh.open(dir / "fresh", "bed");
  for (const auto& frame : frames) fresh.append(frame);
  EXPECT_EQ(testing::read_text(dir / "fresh" / "bed.pvd"), after_resume);
}

}  // namespace
}  // namespace shields::trajectory
