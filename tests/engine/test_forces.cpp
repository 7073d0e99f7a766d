#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include "../support/support.hpp"
#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens.hpp"

using namespace shields;

namespace {

struct Brute {
  std::vector<double> fx, fy, phi;
};

// Independent O(N²) evaluation over explicit periodic images, written from docs/model.md §3-§4.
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
State dense_configuration(double width, std::size_t n = 50) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(0, width), uy(0.3, 6.0);
  State s;
  s.width = width;
  s.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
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

// Narrow beds (cutoff <= W < 2 cutoff): the list holds each image of a pair in reach
// (engine/neighbors.hpp). W = 3.125, the study's narrowest bed: the φ range of two large grains
// (2.8) plus the skin (0.3) is 3.1 <= W, so pairs meet through up to two images.
namespace {
constexpr const char* narrow_width = "system.width=3.125";
}

TEST(NarrowBed, ForcesAndPhiEqualTheBruteForceOverExplicitImages) {
  for (const char* b : {"model.b=4", "model.b=0"}) {  // φ every step; φ on demand
    const Model m = test::model_with({"system.n=12", narrow_width, b});
    Simulation sim(m, dense_configuration(3.125, 12));
    const State& s = sim.state();
    const Brute brute = brute_force(s, m);
    ASSERT_GT(sim.observables().contacts, 8) << b;
    for (std::size_t i = 0; i < s.size(); ++i) {
      EXPECT_NEAR(sim.force_x()[i], brute.fx[i], 1e-9 * (1 + std::abs(brute.fx[i]))) << b << i;
      EXPECT_NEAR(sim.force_y()[i], brute.fy[i], 1e-9 * (1 + std::abs(brute.fy[i]))) << b << i;
      EXPECT_NEAR(sim.phi()[i], brute.phi[i], 1e-13) << b << i;
    }
  }
}

TEST(NarrowBed, ListHoldsEveryImageInReachOnceAndNothingBeyondTheSkin) {
  const Model m = test::model_with({"system.n=25", narrow_width, "model.theta=0.6"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 20000; ++k) sim.step();
  const NeighborList& list = sim.neighbor_list();
  ASSERT_GT(list.builds(), 5);
  ASSERT_EQ(list.images().size(), list.neighbors().size());
  const State& s = sim.state();
  std::set<std::tuple<std::uint32_t, std::uint32_t, int>> listed;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    for (auto k = list.start()[i]; k < list.start()[i + 1]; ++k)
      EXPECT_TRUE(listed.insert({i, list.neighbors()[k], list.images()[k]}).second) << i;
  // The separation of role 0 (the minimum image) and 1 (the other), computed here from scratch.
  auto distance = [&](std::uint32_t i, std::uint32_t j, int role) {
    double dx = s.x[i] - s.x[j];
    dx -= s.width * std::nearbyint(dx / s.width);
    if (role == 1) dx = dx > 0 ? dx - s.width : dx + s.width;
    return std::hypot(dx, s.y[i] - s.y[j]);
  };
  int interacting = 0, both = 0;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    for (std::uint32_t j = i + 1; j < s.size(); ++j) {
      int images = 0;
      for (int role : {0, 1})
        if (distance(i, j, role) < m.phi_range(s.species[i], s.species[j])) {
          ++images;
          EXPECT_TRUE(listed.count({i, j, role})) << i << "," << j << " image " << role;
        }
      interacting += images;
      both += images == 2;
    }
  EXPECT_GT(interacting, 25);
  EXPECT_GT(both, 5);  // the case the images are listed for
  for (auto [i, j, role] : listed)
    EXPECT_LT(distance(i, j, role), m.phi_range(s.species[i], s.species[j]) + 2 * m.skin);
}

namespace {

// A narrow bed and two copies of it side by side (W = 6.25, one image per pair) at Θ = 0.6:
// equal forces and φ, and equal motion while round-off stays small.
void expect_copies_move_like_the_narrow_bed(std::initializer_list<std::string> extra) {
  std::vector<std::string> narrow{"system.n=25", narrow_width, "model.theta=0.6"};
  std::vector<std::string> wide{"system.n=50", "system.width=6.25", "model.theta=0.6"};
  narrow.insert(narrow.end(), extra);
  wide.insert(wide.end(), extra);
  auto model = [](const std::vector<std::string>& a) {
    ParamSet p = test::params_with({});
    for (const auto& kv : a) p.set_from_assignment(kv);
    return Model::from_params(p);
  };
  const Model mn = model(narrow), mw = model(wide);
  const State bed = test::settled_bed(mn, 4000).sorted_by_id();
  Simulation one(mn, bed), two(mw, tile_side_by_side(bed, 2));
  ASSERT_FALSE(one.neighbor_list().images().empty());
  ASSERT_TRUE(two.neighbor_list().images().empty());
  auto compare = [&](double tol_x, double tol_f) {
    const State &s1 = one.state(), &s2 = two.state();
    std::vector<std::size_t> where(s1.size());
    for (std::size_t k = 0; k < s1.size(); ++k) where[static_cast<std::size_t>(s1.id[k])] = k;
    const std::vector<double> phi1 = one.phi(), phi2 = two.phi();
    double worst_x = 0, worst_f = 0, worst_phi = 0, worst_w = 0;
    for (std::size_t k = 0; k < s2.size(); ++k) {
      const std::size_t i = where[static_cast<std::size_t>(s2.id[k]) % s1.size()];
      const double shift = s2.id[k] >= static_cast<std::int64_t>(s1.size()) ? s1.width : 0.0;
      double dx = s2.x[k] - s1.x[i] - shift;
      dx -= s2.width * std::nearbyint(dx / s2.width);
      dx = std::min(std::abs(dx), std::abs(std::abs(dx) - s1.width));  // a copy may cross over
      worst_x = std::max({worst_x, dx, std::abs(s2.y[k] - s1.y[i])});
      worst_f = std::max({worst_f, std::abs(two.force_x()[k] - one.force_x()[i]),
                          std::abs(two.force_y()[k] - one.force_y()[i])});
      worst_phi = std::max(worst_phi, std::abs(phi2[k] - phi1[i]));
      worst_w = std::max(worst_w, std::abs(s2.omega[k] - s1.omega[i]));
    }
    EXPECT_LT(worst_x, tol_x);
    EXPECT_LT(worst_f, tol_f);
    EXPECT_LT(worst_phi, std::max(tol_x, 1e-12));
    EXPECT_LT(worst_w, tol_f);
  };
  compare(1e-12, 1e-9);  // the same positions: forces and φ to round-off
  const std::int64_t builds = one.neighbor_list().builds();
  for (int k = 0; k < 3000; ++k) {
    one.step();
    two.step();
  }
  EXPECT_GT(one.neighbor_list().builds(), builds + 3);  // rebuilds within the comparison
  EXPECT_GT(one.observables().mean_vx, 0.05);           // a moving bed
  compare(1e-7, 1e-5);
}

}  // namespace

TEST(NarrowBed, TwoCopiesSideBySideMoveLikeTheNarrowBed) {
  expect_copies_move_like_the_narrow_bed({});
}

// The tangential springs survive rebuilds on the right image: a spring given to the wrong image
// is cleared at the next step, and the copies would slip apart.
TEST(NarrowBed, FrictionalCopiesMoveLikeTheNarrowBedAndRestoreBitForBit) {
  expect_copies_move_like_the_narrow_bed({"model.friction=0.5", "model.wall_friction=coulomb"});
  const Model m = test::model_with({"system.n=25", narrow_width, "model.theta=0.6",
                                    "model.friction=0.5", "model.wall_friction=coulomb"});
  Simulation a(m, test::settled_bed(m, 3000));
  for (int k = 0; k < 500; ++k) a.step();
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count(),
               a.keyed_history());
  for (int k = 0; k < 2000; ++k) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().omega, b.state().omega);
  EXPECT_EQ(a.keyed_history(), b.keyed_history());
}
