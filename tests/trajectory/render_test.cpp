#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sys/wait.h>

#include <array>

#include "shields/trajectory/frame_csv.hpp"
#include "trajectory_test_support.hpp"

namespace shields::trajectory {
namespace {

using testing::ScratchDir;

const std::string kRender =
    std::string(SHIELDS_PYTHON) + " " SHIELDS_SOURCE_DIR "/python/render.py";

struct PngSize {
  std::uint32_t width = 0, height = 0;
};

// Width and height from the IHDR chunk, after checking the PNG signature.
PngSize png_size(const std::filesystem::path& path) {
  const auto bytes = testing::read_text(path);
  static constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P',  'N',  'G',
                                                              '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 24 ||
      !std::equal(kSignature.begin(), kSignature.end(), bytes.begin(),
                  [](unsigned char a, char b) { return a == static_cast<unsigned char>(b); }) ||
      bytes.substr(12, 4) != "IHDR") {
    return {};
  }
  auto big_endian = [&](std::size_t at) {
    std::uint32_t value = 0;
    for (std::size_t k = 0; k < 4; ++k)
      value = (value << 8) | static_cast<unsigned char>(bytes[at + k]);
    return value;
  };
  return {big_endian(16), big_endian(20)};
}

testing::CommandResult render(const ScratchDir& dir, const std::string& arguments) {
  return testing::run_command("MPLCONFIGDIR=" + testing::quoted(dir.path()) + " " + kRender + " " +
                              arguments);
}

Frame small_bed() {
  Frame frame = testing::synthetic_frame(12, 1);
  frame.width = 6.0;
  for (std::size_t i = 0; i < frame.x.size(); ++i) frame.x[i] = 0.5 * static_cast<double>(i);
  return frame;
}

TEST(Render, WritesPngOfRequestedSizeWithProfile) {
  ScratchDir dir;
  write_frame_csv(dir / "frame.csv", small_bed());
  testing::write_text(dir / "profile.csv",
                      "# fluid profile\ny,fluid_velocity\n0.5,0.1\n1.5,0.8\n9.5,3\n");
  const auto result =
      render(dir, testing::quoted(dir / "frame.csv") + " --color phi --out " +
                      testing::quoted(dir / "bed.png") + " --size 640x360 --profile " +
                      testing::quoted(dir / "profile.csv"));
  ASSERT_EQ(result.status, 0) << result.output;
  const PngSize size = png_size(dir / "bed.png");
  EXPECT_EQ(size.width, 640u);
  EXPECT_EQ(size.height, 360u);
}

TEST(Render, VelocityColouringDefaultSize) {
  ScratchDir dir;
  write_frame_csv(dir / "frame.csv", small_bed());
  const auto result = render(dir, testing::quoted(dir / "frame.csv") + " --color velocity --out " +
                                      testing::quoted(dir / "bed.png"));
  ASSERT_EQ(result.status, 0) << result.output;
  // The default size draws the bed to scale inside a fixed frame (python/render.py size_for, at
  // 100 dpi: 75 pixels left, 107 right for the colour bar, 60 below, 45 above): 1200 wide, or
  // 1200 high for a bed too tall for that; what the frame leaves has the bed's aspect.
  const Frame f = small_bed();
  double top = 0;
  for (std::size_t i = 0; i < f.y.size(); ++i) top = std::max(top, f.y[i] + 0.5 * f.diameter[i]);
  top *= 1.05;
  const PngSize size = png_size(dir / "bed.png");
  EXPECT_TRUE(size.width == 1200u || size.height == 1200u) << size.width << "x" << size.height;
  const double box_aspect = (size.height - 105.0) / (size.width - 182.0);
  EXPECT_NEAR(box_aspect, top / f.width, 0.005 * top / f.width) << size.width << "x" << size.height;
  // A bed twice as wide gets a lower image (a flat bed fills the canvas).
  Frame wide = testing::synthetic_frame(12, 1);
  wide.width = 60.0;
  for (std::size_t i = 0; i < wide.x.size(); ++i) wide.x[i] = 5.0 * static_cast<double>(i);
  write_frame_csv(dir / "wide.csv", wide);
  ASSERT_EQ(render(dir, testing::quoted(dir / "wide.csv") + " --out " +
                            testing::quoted(dir / "wide.png")).status, 0);
  EXPECT_EQ(png_size(dir / "wide.png").width, 1200u);
  EXPECT_LT(png_size(dir / "wide.png").height, size.height);
}

TEST(Render, MalformedFrameIsAnInputError) {
  ScratchDir dir;
  testing::write_text(dir / "bad.csv", "# width = 4\nx,y,diameter\n1,2\n");
  const auto result =
      render(dir, testing::quoted(dir / "bad.csv") + " --out " + testing::quoted(dir / "bed.png"));
  ASSERT_TRUE(WIFEXITED(result.status)) << result.output;
  EXPECT_EQ(WEXITSTATUS(result.status), 2) << result.output;
  EXPECT_NE(result.output.find("bad.csv:3: expected 3 columns"), std::string::npos)
      << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bed.png"));
}

TEST(Render, MovieFromAFramesDirectory) {
  if (testing::run_command("command -v ffmpeg").status != 0) GTEST_SKIP() << "ffmpeg not installed";
  ScratchDir dir;
  std::filesystem::create_directories(dir / "frames");
  for (int k = 0; k < 3; ++k) {
    Frame frame = small_bed();
    frame.step = k;
    for (auto& y : frame.y) y += 0.1 * k;
    write_frame_csv(dir / "frames" / ("frame_" + std::to_string(k) + ".csv"), frame);
  }
  const auto movie = dir / "bed.mp4";
  const auto result = render(dir, "--movie " + testing::quoted(movie) + " --frames-dir " +
                                      testing::quoted(dir / "frames") + " --size 321x201 --fps 5");
  ASSERT_EQ(result.status, 0) << result.output;
  ASSERT_TRUE(std::filesystem::exists(movie));
  const auto bytes = testing::read_text(movie);
  EXPECT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes.substr(4, 4), "ftyp");  // an MP4 container
}

}  // namespace
}  // namespace shields::trajectory
