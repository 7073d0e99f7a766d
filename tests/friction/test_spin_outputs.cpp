// Angular velocities in the trajectory formats and the state file (frictional runs), and their
// absence for frictionless frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "shields/base/error.hpp"
#include "shields/trajectory/frame_csv.hpp"
#include "shields/trajectory/h5md.hpp"
#include "shields/trajectory/lammps_dump.hpp"
#include "shields/trajectory/vtk_writer.hpp"

using namespace shields;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("shields-spin-" + name + "-" +
                                                  std::to_string(std::random_device{}()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

trajectory::Frame spinning_frame(std::size_t n, unsigned seed, bool spin = true) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  trajectory::Frame f = trajectory::make_frame(n, 12.5);
  f.step = seed * 10;
  f.time = 0.25 * seed;
  for (std::size_t i = 0; i < n; ++i) {
    f.x[i] = 12.5 * u(rng);
    f.y[i] = 0.5 + 5 * u(rng);
    f.vx[i] = u(rng) - 0.5;
    f.diameter[i] = i % 2 ? 1.4 : 1.0;
    f.phi[i] = u(rng);
    if (spin) f.omega.push_back(3.0 * (u(rng) - 0.5) + 1.0 / 3.0);
  }
  return f;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace

TEST(SpinOutputs, H5mdKeepsAngularVelocityBitForBit) {
  const fs::path dir = scratch("h5md");
  trajectory::H5mdWriter w;
  w.open(dir / "t.h5", 8, 12.5, {}, false, true);
  w.append(spinning_frame(8, 1));
  w.append(spinning_frame(8, 2));
  EXPECT_THROW(w.append(spinning_frame(8, 3, false)), Error);  // the file was opened with spin
  w.close();
  EXPECT_EQ(trajectory::read_h5md_frame(dir / "t.h5", 1).omega, spinning_frame(8, 2).omega);
  // Appending after a restart keeps the spin element.
  EXPECT_EQ(w.open_append(dir / "t.h5", 10), 1u);
  w.append(spinning_frame(8, 4));
  w.close();
  EXPECT_EQ(trajectory::read_h5md_frame(dir / "t.h5", 1).omega, spinning_frame(8, 4).omega);
  // A frictionless file has no such element and refuses spinning frames.
  trajectory::H5mdWriter plain;
  plain.open(dir / "p.h5", 8, 12.5, {});
  EXPECT_THROW(plain.append(spinning_frame(8, 1)), Error);
  plain.append(spinning_frame(8, 1, false));
  plain.close();
  EXPECT_TRUE(trajectory::read_h5md_frame(dir / "p.h5", 0).omega.empty());
  fs::remove_all(dir);
}

TEST(SpinOutputs, CsvFramesRoundTripOmega) {
  const fs::path dir = scratch("csv");
  const auto f = spinning_frame(6, 5);
  trajectory::write_frame_csv(dir / "f.csv", f);
  EXPECT_EQ(trajectory::read_frame_csv(dir / "f.csv").omega, f.omega);
  trajectory::write_frame_csv(dir / "g.csv", spinning_frame(6, 5, false));
  EXPECT_EQ(slurp(dir / "g.csv").find("omega"), std::string::npos);
  fs::remove_all(dir);
}

TEST(SpinOutputs, VtkAndLammpsDumpCarryAngularVelocity) {
  const fs::path dir = scratch("vtk");
  const auto f = spinning_frame(4, 7);
  trajectory::write_vtp(dir / "f.vtp", f);
  const std::string vtp = slurp(dir / "f.vtp");
  const auto at = vtp.find("Name=\"angular_velocity\"");
  ASSERT_NE(at, std::string::npos);
  std::istringstream values(vtp.substr(vtp.find('>', at) + 1));
  for (double w : f.omega) {
    double v;
    values >> v;
    EXPECT_EQ(v, w);
  }
  trajectory::write_vtp(dir / "g.vtp", spinning_frame(4, 7, false));
  EXPECT_EQ(slurp(dir / "g.vtp").find("angular_velocity"), std::string::npos);

  trajectory::LammpsDumpWriter dump;
  dump.open(dir / "t.dump");
  dump.append(f);
  dump.close();
  std::istringstream text(slurp(dir / "t.dump"));
  std::string line;
  while (std::getline(text, line) && line.rfind("ITEM: ATOMS", 0) != 0) {
  }
  EXPECT_EQ(line, "ITEM: ATOMS id type x y z vx vy vz radius phi omegax omegay omegaz");
  for (std::size_t i = 0; i < f.omega.size(); ++i) {
    ASSERT_TRUE(std::getline(text, line));
    std::istringstream row(line);
    double v[13];
    for (double& c : v) row >> c;
    EXPECT_EQ(v[0], static_cast<double>(f.id[i] + 1));
    EXPECT_EQ(v[10], 0.0);
    EXPECT_EQ(v[11], 0.0);
    EXPECT_EQ(v[12], f.omega[i]);
  }
  fs::remove_all(dir);
}
