// Short-range cohesion (kernels/cohesion.hpp, docs/model.md "Cohesion"): the force, energy and
// force moments of a pair against the closed forms, a bed against an independent all-pairs sum,
// energy conservation, the equilibrium overlap of a cohesive pair, threads, and the default off.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "../support/support.hpp"
#include "shields/engine/placement.hpp"

using namespace shields;

namespace {

constexpr double bond = 0.8, lambda = 0.2;  // model.cohesion, model.cohesion_range of the tests

std::string set(const char* key, double v) { return std::string(key) + "=" + std::to_string(v); }

// No gravity, no fluid: two grains and the pair law alone (b = 0: no φ in the pass).
Model pair_model(double bo = bond, double range = lambda) {
  return test::model_with({"system.n=2", "system.width=20", "model.theta=0", "model.gamma=0",
                           "model.b=0", set("model.cohesion", bo), set("model.cohesion_range", range)});
}

// Closed forms of docs/model.md, "Cohesion": the pull (attractive magnitude) and its potential.
double pull(double r, double d) {
  const double l = lambda * d, gap = r - d;
  if (gap >= l) return 0.0;
  return gap <= 0 ? bond : bond * (1 - gap / l);
}
double cohesion_energy(double r, double d) {
  const double l = lambda * d, gap = r - d;
  if (gap >= l) return 0.0;
  if (gap <= 0) return -bond * (l / 2 - gap);
  return -bond * (l - gap) * (l - gap) / (2 * l);
}

Simulation pair_at(const Model& m, double r, int si, int sj, double angle = 0.3) {
  Simulation sim(m, test::make_state(20, {{5.0, 5.0, 0, 0, double(si)},
                                          {5.0 + r * std::cos(angle), 5.0 + r * std::sin(angle),
                                           0, 0, double(sj)}}));
  sim.set_gravity(0);
  return sim;
}

double by_id(const Simulation& sim, const std::vector<double>& v, std::int64_t id) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (sim.state().id[k] == id) return v[k];
  ADD_FAILURE() << "no grain " << id;
  return 0;
}

}  // namespace

TEST(Cohesion, OffByDefaultAndOnWithItsParameter) {
  EXPECT_FALSE(std::get<0>(test::model_with({}).pair_laws).has_value());
  const Model m = pair_model();
  ASSERT_TRUE(std::get<0>(m.pair_laws).has_value());
  EXPECT_EQ(std::get<0>(m.pair_laws)->pull, bond);
}

TEST(Cohesion, PairForceAndEnergyAreTheClosedForms) {
  const Model m = pair_model();
  const double K = m.stiffness, ratio = m.size_ratio;
  const double angle = 0.3, c = std::cos(angle), s = std::sin(angle);
  for (const auto& [si, sj] : {std::pair{0, 0}, std::pair{0, 1}, std::pair{1, 1}}) {
    const double d = 0.5 * ((si ? ratio : 1.0) + (sj ? ratio : 1.0));
    // Inside contact, at contact, in the range (near both ends), just beyond it.
    for (const double r : {0.97 * d, d, 1.0001 * d, d * (1 + 0.5 * lambda),
                           d * (1 + 0.999 * lambda), d * (1 + 1.001 * lambda)}) {
      Simulation sim = pair_at(m, r, si, sj, angle);
      // F on grain 1 (at r_0 + r n): repulsion K (1 - r/D) along n, the pull against it.
      const double push = r < d ? K * (1 - r / d) : 0.0;
      const double f1 = push - pull(r, d);
      const double tol = 1e-12 * (1 + K);
      EXPECT_NEAR(by_id(sim, sim.force_x(), 1), f1 * c, tol) << si << sj << " r/D " << r / d;
      EXPECT_NEAR(by_id(sim, sim.force_y(), 1), f1 * s, tol) << si << sj << " r/D " << r / d;
      EXPECT_NEAR(by_id(sim, sim.force_x(), 0), -f1 * c, tol);
      const double u = (r < d ? 0.5 * K * d * (1 - r / d) * (1 - r / d) : 0.0) + cohesion_energy(r, d);
      EXPECT_NEAR(sim.potential_energy(), u, 1e-13 * (1 + std::abs(u))) << si << sj << " r/D " << r / d;
      // A pull counts no contact; a touching pair does (r = D itself is left to round-off).
      if (r != d) {
        EXPECT_EQ(sim.observables().contacts, r < d ? 1 : 0);
      }
    }
  }
}

TEST(Cohesion, ForceIsMinusTheEnergysDerivative) {
  const Model m = pair_model();
  const double d = 1.0, h = 1e-6;
  for (const double r : {0.99, 1.03, 1.1, 1.17}) {
    const double up = pair_at(m, r + h, 0, 0, 0).potential_energy();
    const double down = pair_at(m, r - h, 0, 0, 0).potential_energy();
    Simulation sim = pair_at(m, r, 0, 0, 0);
    EXPECT_NEAR(by_id(sim, sim.force_x(), 1), -(up - down) / (2 * h), 1e-6) << r / d;
  }
}

TEST(Cohesion, ForceMomentOfAPullIsAtTheContactPoint) {
  // M^i = (1/r_i) F^i ⊗ b^i with b^i from i's centre to the point that splits the centre line
  // as D_i : D_j, for a pair apart (only the pull acts).
  const Model m = pair_model();
  const double ratio = m.size_ratio, d = 0.5 * (1 + ratio), r = d * (1 + 0.5 * lambda);
  const double angle = 0.3, nx = std::cos(angle), ny = std::sin(angle);
  Simulation sim = pair_at(m, r, 0, 1, angle);
  const auto moments = sim.grain_moments();
  const double f = pull(r, d);  // on grain 0, toward grain 1: +f n
  for (std::size_t k = 0; k < 2; ++k) {
    const bool small = sim.state().id[k] == 0;
    const double ri = small ? 0.5 : 0.5 * ratio, sign = small ? 1.0 : -1.0;
    const double fx = sign * f * nx, fy = sign * f * ny;
    const double w = small ? 1.0 / (1 + ratio) : ratio / (1 + ratio);
    const double bx = sign * w * r * nx, by = sign * w * r * ny;
    const double expect[4] = {fx * bx / ri, fx * by / ri, fy * bx / ri, fy * by / ri};
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(moments[k][c], expect[c], 1e-13) << k << " " << c;
  }
}

TEST(Cohesion, BedForcesEqualAnIndependentAllPairsSum) {
  // 60 grains at random, many pairs in the pull's range, some across the periodic boundary:
  // the engine's forces against an O(N²) sum over explicit images of contact, pull, wall and
  // gravity (docs/model.md §3 and "Cohesion").
  const double width = 8.0;
  const Model m = test::model_with({"system.n=60", "system.width=8", "model.b=0",
                                    set("model.cohesion", bond), set("model.cohesion_range", lambda)});
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(0, width), uy(0.3, 7.0);
  State s;
  s.width = width;
  s.resize(60);
  for (std::size_t i = 0; i < 60; ++i) {
    s.x[i] = ux(rng), s.y[i] = uy(rng), s.vx[i] = s.vy[i] = 0;
    s.species[i] = i % 2;
    s.id[i] = static_cast<std::int64_t>(i);
  }
  Simulation sim(m, s);
  const State& t = sim.state();
  int pulled = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double di = t.species[i] ? m.size_ratio : 1.0;
    double fx = 0, fy = 0;
    for (std::size_t j = 0; j < t.size(); ++j) {
      if (j == i) continue;
      const double dj = t.species[j] ? m.size_ratio : 1.0, dij = 0.5 * (di + dj);
      for (int image = -1; image <= 1; ++image) {
        const double dx = t.x[i] - (t.x[j] + image * width), dy = t.y[i] - t.y[j];
        const double r = std::hypot(dx, dy);
        double f = (r < dij ? m.stiffness * (1 - r / dij) : 0.0) - pull(r, dij);
        if (r >= dij && pull(r, dij) > 0) ++pulled;
        fx += f * dx / r;
        fy += f * dy / r;
      }
    }
    if (t.y[i] < di / 2) fy += m.stiffness * (1 - 2 * t.y[i] / di);
    fy -= m.species[t.species[i]].mass;
    EXPECT_NEAR(sim.force_x()[i], fx, 1e-9 * (1 + std::abs(fx))) << i;
    EXPECT_NEAR(sim.force_y()[i], fy, 1e-9 * (1 + std::abs(fy))) << i;
  }
  EXPECT_GT(pulled, 10);  // the configuration does exercise the pull beyond contact
}

namespace {

// Two grains released at rest inside the pull's range fall together, touch, bounce and come back,
// again and again (no drag, no gravity). Returns the largest change of kinetic plus potential
// energy while the pair is apart, relative to the well depth F_c ℓ/2, over `t` τ_s.
double energy_change_apart(double dt_fraction, double t, int& bounces) {
  const Model m = test::model_with({"system.n=2", "system.width=20", "model.theta=0",
                                    "model.gamma=0", "model.b=0", set("model.cohesion", bond),
                                    set("model.cohesion_range", lambda),
                                    set("run.dt_fraction", dt_fraction)});
  Simulation sim = pair_at(m, 1 + 0.8 * lambda, 0, 0);
  const double e0 = sim.observables().kinetic_energy + sim.potential_energy();
  double worst = 0;
  bool was_touching = false;
  bounces = 0;
  for (long k = 0; k < std::lround(t / m.dt); ++k) {
    sim.step();
    const bool now = sim.observables().contacts > 0;
    bounces += was_touching && !now;
    was_touching = now;
    if (!now)
      worst = std::max(worst, std::abs(sim.observables().kinetic_energy + sim.potential_energy() - e0));
  }
  return worst / (bond * lambda / 2);
}

}  // namespace

TEST(Cohesion, EnergyIsConservedToSecondOrderThroughCohesiveCollisions) {
  // The force derives from the energy, so velocity Verlet keeps it to O(dt²) through every
  // collision (each crossing of the contact's kink leaves an O(dt²) change, of a phase that
  // varies from crossing to crossing, that does not add up): bounded over many bounces, and
  // about sixteen times smaller at a quarter of the step (measured: 2.8e-3 and 1.3e-4; at dt/16
  // 1.6e-5).
  const double dt_fraction = ParamSet().real("run.dt_fraction");
  int bounces = 0, bounces_fine = 0;
  const double coarse = energy_change_apart(dt_fraction, 30, bounces);
  const double fine = energy_change_apart(dt_fraction / 4, 30, bounces_fine);
  std::printf("%d bounces; largest energy change apart %.2e (dt) and %.2e (dt/4) of the well "
              "depth\n", bounces, coarse, fine);
  EXPECT_GE(bounces, 10);
  EXPECT_EQ(bounces, bounces_fine);
  EXPECT_LT(coarse, 1e-2);
  EXPECT_GT(coarse / fine, 8.0);
  EXPECT_LT(coarse / fine, 40.0);
}

TEST(Cohesion, ADampedPairComesToRestAtTheOverlapWhereThePullHoldsTheContact) {
  // With drag (Γ = 0.25, no flow) the pair loses its energy and rests where K (1 - r/D) = F_c.
  const Model m = test::model_with({"system.n=2", "system.width=20", "model.theta=0", "model.b=0",
                                    set("model.cohesion", bond), set("model.cohesion_range", lambda)});
  Simulation sim = pair_at(m, 1 + 0.5 * lambda, 0, 0);
  for (int k = 0; k < 200000 && !(k > 1000 && sim.observables().max_speed < 1e-9); ++k) sim.step();
  const State& s = sim.state();
  const double r = std::hypot(s.x[0] - s.x[1], s.y[0] - s.y[1]);
  // The overlap F_c / K = 1.6e-4 D_s, to 1 % of it.
  EXPECT_NEAR(r, 1.0 - bond / m.stiffness, 1e-2 * bond / m.stiffness);
}

TEST(Cohesion, ThreadedBedMatchesOneThread) {
  const char* common[] = {"model.theta=0.6", "model.cohesion=0.8", "model.cohesion_range=0.2"};
  const Model m200 = test::model_with({"system.n=200", "system.width=20", common[0], common[1],
                                       common[2]});
  const Model m = test::model_with({"system.n=4800", "system.width=480", common[0], common[1],
                                    common[2]});
  const State start = tile_side_by_side(test::settled_bed(m200, 3000), 24);
  auto run = [&](int threads) {
    Simulation sim(m, start);
    sim.set_threads(threads);
    EXPECT_EQ(sim.threads(), threads);
    for (int k = 0; k < 200; ++k) sim.step();
    return sim;
  };
  const Simulation one = run(1), two = run(2), again = run(2);
  EXPECT_EQ(two.state().x, again.state().x);
  EXPECT_EQ(one.state().id, two.state().id);
  double dy = 0;
  for (std::size_t i = 0; i < one.state().size(); ++i)
    dy = std::max(dy, std::abs(one.state().y[i] - two.state().y[i]));
  EXPECT_LT(dy, 1e-9);
}

TEST(Cohesion, PhiOnlyWhereItChangesKeepsThePull) {
  // With model.phi_tolerance the contacts (and the pull) run on a list of their own, taken from
  // the φ list: the cohesion's range stays inside the φ range, so no pair is lost.
  const char* common[] = {"system.n=200", "system.width=20", "model.cohesion=0.8",
                          "model.cohesion_range=1"};
  const Model exact = test::model_with({common[0], common[1], common[2], common[3]});
  const Model tolerant = test::model_with({common[0], common[1], common[2], common[3],
                                           "model.phi_tolerance=1e-3"});
  const State bed = test::settled_bed(exact, 2000);
  Simulation a(exact, bed), b(tolerant, bed);
  for (std::int64_t id = 0; id < 200; ++id) {
    const double fa = by_id(a, a.force_y(), id);
    EXPECT_NEAR(by_id(b, b.force_y(), id), fa, 1e-10 * (1 + std::abs(fa))) << id;
  }
}

TEST(Cohesion, RangeOutsideItsRowIsRefusedNamingTheParameter) {
  for (const char* bad : {"model.cohesion_range=0", "model.cohesion_range=1.5", "model.cohesion=-1"}) {
    try {
      test::model_with({"model.cohesion=0.5", bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::exception& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}
