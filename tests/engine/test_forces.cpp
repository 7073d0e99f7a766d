#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "../support/support.hpp"
#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens.hpp"

using namespace shields;

namespace {

struct Brute {
  std::vector<double> fx, fy, phi;
};

// Independent O(N²) evaluation over explicit periodic images, written from MODEL.md §3-§4.
Brute brute_force(const State& s, const Model& m) {
  const std::size_t n = s.size();
  Brute b{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  const double K = m.stiffness, Dl = m.size_ratio;
  for (std::size_t i = 0; i < n; ++i) {
    const double di = s.species[i] ? Dl : 1.0;
    const double Ri = di / 2 + Dl;
    double area = M_PI * di * di / 4;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dj = s.species[j] ? Dl : 1.0;
      for (int image = -1; image <= 1; ++image) {
        const double dx = s.x[i] - (s.x[j] + image * s.width), dy = s.y[i] - s.y[j];
        const double r = std::hypot(dx, dy), dij = (di + dj) / 2;
        if (r < dij) {
          b.fx[i] += K * (1 - r / dij) * dx / r;
          b.fy[i] += K * (1 - r / dij) * dy / r;
        }
        area += kernels::lens_area(Ri, dj / 2, r);
      }
    }
    if (s.y[i] < di / 2) b.fy[i] += K * (1 - 2 * s.y[i] / di);
    b.fy[i] -= m.species[s.species[i]].mass;
    b.phi[i] = area / (M_PI * Ri * Ri);
  }
  return b;
}

// A compressed random configuration of 50 grains with many contacts, some on the wall, some
// across the periodic boundary.
State dense_configuration(double width) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0, width), uy(0.3, 6.0);
  State s;
  s.width = width;
  s.resize(50);
  for (std::size_t i = 0; i < 50; ++i) {
    s.x[i] = ux(rng);
    s.y[i] = uy(rng);
    s.vx[i] = s.vy[i] = 0;
    s.species[i] = i % 2;
    s.id[i] = static_cast<std::int64_t>(i);
  }
  return s;
}

}  // namespace

TEST(Forces, EqualIndependentBruteForce) {
  const Model m = test::model_with({"system.n=50", "system.width=8"});
  Simulation sim(m, dense_configuration(8.0));
  const State& s = sim.state();
  const Brute b = brute_force(s, m);
  ASSERT_GT(sim.observables().contacts, 50);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(sim.force_x()[i], b.fx[i], 1e-9 * (1 + std::abs(b.fx[i]))) << i;
    EXPECT_NEAR(sim.force_y()[i], b.fy[i], 1e-9 * (1 + std::abs(b.fy[i]))) << i;
    EXPECT_NEAR(sim.phi()[i], b.phi[i], 1e-13) << i;
  }
}

TEST(Forces, NewtonsThirdLaw) {
  const Model m = test::model_with({"system.n=50", "system.width=8"});
  Simulation sim(m, dense_configuration(8.0));
  sim.set_gravity(0.0);
  const State& s = sim.state();
  double sx = 0, sy = 0, wall = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    sx += sim.force_x()[i];
    sy += sim.force_y()[i];
    wall += kernels::wall_force(m.stiffness, m.species[s.species[i]].diameter, s.y[i]);
  }
  EXPECT_GT(wall, 0.0);
  EXPECT_NEAR(sx, 0.0, 1e-9);
  EXPECT_NEAR(sy, wall, 1e-9);  // pair forces cancel; only the wall pushes
}

TEST(NeighborList, HoldsEveryInteractingPairAfterManyStepsOfAShearedBed) {
  const Model m = test::model_with({"system.n=300", "system.width=20", "model.theta=0.6"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 20000; ++k) sim.step();
  ASSERT_GT(sim.neighbor_list().builds(), 5);
  const State& s = sim.state();
  std::set<std::pair<std::uint32_t, std::uint32_t>> listed;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    for (auto k = sim.neighbor_list().start()[i]; k < sim.neighbor_list().start()[i + 1]; ++k)
      listed.insert({i, sim.neighbor_list().neighbors()[k]});
  int interacting = 0;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    for (std::uint32_t j = i + 1; j < s.size(); ++j) {
      double dx = s.x[i] - s.x[j];
      dx -= s.width * std::nearbyint(dx / s.width);
      const double r = std::hypot(dx, s.y[i] - s.y[j]);
      if (r < m.phi_range(s.species[i], s.species[j])) {
        ++interacting;
        EXPECT_TRUE(listed.count({i, j})) << "pair " << i << "," << j << " at r=" << r;
      }
    }
  EXPECT_GT(interacting, 300);
  // The list holds nothing it should not (beyond the skin).
  for (auto [i, j] : listed) {
    double dx = s.x[i] - s.x[j];
    dx -= s.width * std::nearbyint(dx / s.width);
    EXPECT_LT(std::hypot(dx, s.y[i] - s.y[j]),
              m.phi_range(s.species[i], s.species[j]) + 2 * m.skin);
  }
}

// tile_side_by_side (the benchmarks' large beds): copies of a periodic bed join without seams, so
// every grain of every copy feels the force and sees the φ of its original.
TEST(Placement, SideBySideCopiesOfAPeriodicBedFeelTheOriginalsForces) {
  const Model m = test::model_with({"system.n=200", "system.width=12"});
  Simulation base(m, random_placement(m));
  for (int k = 0; k < 3000; ++k) base.step();
  const State bed = base.state().sorted_by_id();
  const int copies = 3;
  const State tiled = tile_side_by_side(bed, copies);
  ASSERT_EQ(tiled.size(), bed.size() * copies);
  EXPECT_DOUBLE_EQ(tiled.width, bed.width * copies);
  const Model mt = test::model_with({"system.n=600", "system.width=36"});
  Simulation one(m, bed), three(mt, tiled);
  const State& s1 = one.state();
  const State& s3 = three.state();
  std::vector<std::size_t> where1(bed.size());
  for (std::size_t k = 0; k < s1.size(); ++k) where1[static_cast<std::size_t>(s1.id[k])] = k;
  auto phi1 = one.phi();
  auto phi3 = three.phi();
  for (std::size_t k = 0; k < s3.size(); ++k) {
    const std::size_t i = where1[static_cast<std::size_t>(s3.id[k]) % bed.size()];
    EXPECT_NEAR(three.force_x()[k], one.force_x()[i], 1e-9) << k;
    EXPECT_NEAR(three.force_y()[k], one.force_y()[i], 1e-9) << k;
    EXPECT_NEAR(phi3[k], phi1[i], 1e-13) << k;
  }
}
