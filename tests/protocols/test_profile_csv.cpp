// profiles.csv rows (run/observers.cpp, docs/formats.md): an empty layer has no mean over
// its grains, so those fields are empty; its stresses are zero, and the coupled fluid's column
// fields are written as at any height.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "shields/run/observers.hpp"

using shields::Profile;

namespace {

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

}  // namespace

TEST(ProfileCsv, AnEmptyLayerHasEmptyMeansAndZeroStress) {
  Profile p;
  p.time = 2.0;
  p.spin = true;
  p.coupled = true;
  p.layers.resize(2);
  p.layers[0].y = 0.5, p.layers[0].count = 3, p.layers[0].phi = 0.8;
  p.layers[0].fluid_velocity = 0.1, p.layers[0].angular_velocity = -0.2;
  p.layers[1].y = 1.5, p.layers[1].count = 0, p.layers[1].fluid_u = 2.5;
  std::stringstream rows(shields::profile_csv_rows(p, 0, true));
  std::string header, full, empty;
  std::getline(rows, header), std::getline(rows, full), std::getline(rows, empty);
  const auto h = fields(header), a = fields(full), e = fields(empty);
  ASSERT_EQ(a.size(), h.size());
  ASSERT_EQ(e.size(), h.size()) << empty;
  for (std::size_t k = 0; k < h.size(); ++k) {
    const std::string& c = h[k];
    if (c == "phi" || c == "fluid_velocity" || c == "grain_velocity" || c == "fluid_force" ||
        c == "pressure" || c == "angular_velocity") {
      EXPECT_EQ(e[k], "") << c;
      EXPECT_NE(a[k], "") << c;
    } else {
      EXPECT_NE(e[k], "") << c;
    }
  }
  EXPECT_EQ(e[5], "0");      // count
  EXPECT_EQ(e[11], "0");     // stress_xx
  EXPECT_EQ(e[14], "2.5");   // fluid_u: the column's, above the grains too
  EXPECT_EQ(a[6], "0.80000000000000004");
}
