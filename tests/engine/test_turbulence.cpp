// Turbulent velocity fluctuations (docs/model.md "Turbulent fluctuations"; engine/eddies.hpp,
// engine/turbulence.cpp): the forcing's statistics against the closed forms of a renewal process,
// a free grain's velocity variance against the linear drag's response to it, bitwise restart,
// threads, and the parameters' checks. Off by default: the golden tests hold the switch-off path.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "../support/support.hpp"
#include "shields/engine/eddies.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/base/error.hpp"

using namespace shields;

namespace {

std::vector<std::int64_t> ids_upto(std::size_t n) {
  std::vector<std::int64_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0);
  return ids;
}

}  // namespace

// Over an ensemble of grains with eddies of fixed lifetime τ_e and stationary phases, ξ has mean
// 0 and variance 1, and ⟨ξ(t) ξ(t + s)⟩ = 1 − s/τ_e for s < τ_e, 0 beyond (the probability that
// no renewal falls in (t, t + s]), in x and y, at step-grid lags; within four standard errors.
TEST(Turbulence, ForcingHasZeroMeanUnitVarianceAndTheTriangularAutocorrelation) {
  constexpr std::size_t n = 20000;
  constexpr double tau = 1.0, dt = 0.01;
  const auto ids = ids_upto(n);
  Eddies e(42);
  auto lifetime = [](std::size_t) { return tau; };
  e.start(ids, 0.0, lifetime);
  for (int k = 1; k <= 300; ++k) e.renew(ids, k * dt, lifetime);  // well past the first eddies
  const std::vector<double> x0(e.xi_x(), e.xi_x() + n), y0(e.xi_y(), e.xi_y() + n);
  double mean = 0, var = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mean += x0[i] + y0[i];
    var += x0[i] * x0[i] + y0[i] * y0[i];
  }
  const double se = 1.0 / std::sqrt(2.0 * n);
  EXPECT_NEAR(mean / (2.0 * n), 0.0, 4 * se);
  EXPECT_NEAR(var / (2.0 * n), 1.0, 4 * std::sqrt(2.0) * se);
  int step = 300;
  for (const int lag : {10, 25, 50, 75, 100, 150}) {
    while (step < 300 + lag) e.renew(ids, ++step * dt, lifetime);
    double c = 0;
    for (std::size_t i = 0; i < n; ++i) c += x0[i] * e.xi_x()[i] + y0[i] * e.xi_y()[i];
    const double s = lag * dt, expected = s < tau ? 1.0 - s / tau : 0.0;
    EXPECT_NEAR(c / (2.0 * n), expected, 4 * se * std::sqrt(1.0 + expected * expected))
        << "lag " << s;
  }
}

// The normals are a function of (seed, grain id, eddy index) alone; another seed gives others.
TEST(Turbulence, EddiesAreAFunctionOfSeedIdAndIndex) {
  double ax, ay, bx, by, cx, cy;
  Eddies::normals(7, 12, 3, ax, ay);
  Eddies::normals(7, 12, 3, bx, by);
  Eddies::normals(8, 12, 3, cx, cy);
  EXPECT_EQ(ax, bx);
  EXPECT_EQ(ay, by);
  EXPECT_NE(ax, cx);
  const auto ids = ids_upto(50);
  Eddies e(7);
  e.start(ids, 0.0, [](std::size_t) { return 0.5; });
  for (int k = 1; k < 400; ++k) e.renew(ids, k * 0.01, [](std::size_t) { return 0.5; });
  Eddies r(7);
  r.restore(ids, e.index(), e.end());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(r.xi_x()[i], e.xi_x()[i]);
    EXPECT_EQ(r.xi_y()[i], e.xi_y()[i]);
    EXPECT_GE(e.index()[i], 7);  // 4 τ_s of eddies of 0.5
  }
}

// A free grain (no gravity, no neighbours) in a uniform flow u with the linear drag,
// dv/dt = γ (u + u'(t) − v): v_x has mean u and, with the autocovariance σ² (1 − |s|/τ_e) of the
// forcing, the stationary variance γ ∫_0^∞ e^{−γ s} R(s) ds = σ² [1 − (1 − e^{−γτ_e})/(γτ_e)],
// v_y the same about 0. 32 grains over 300 τ_s, the per-grain estimates' spread giving the error.
TEST(Turbulence, FreeGrainVelocityVarianceIsTheDragResponseToTheForcing) {
  const Model m = test::model_with(
      {"system.n=32", "system.width=320", "system.large_fraction=0", "model.gamma=1",
       "model.theta=0.5", "model.b=0", "turbulence.fluctuations=random_walk",
       "turbulence.intensity=0.2", "turbulence.eddy_lifetime=1", "run.t_max=1000"});
  State s;
  s.width = m.width;
  s.resize(32);
  for (std::size_t i = 0; i < 32; ++i) {
    s.x[i] = 10.0 * static_cast<double>(i);
    s.y[i] = 100.0;
    s.id[i] = static_cast<std::int64_t>(i);
  }
  Simulation sim(m, s);
  sim.set_gravity(0.0);
  const double u = m.v0, sigma = 0.2 * u, gamma = m.species[0].drag_rate, tau = 1.0;
  ASSERT_NEAR(gamma, 1.0, 1e-12);
  const double expected = sigma * sigma * (1.0 - (1.0 - std::exp(-gamma * tau)) / (gamma * tau));
  const auto every = static_cast<std::int64_t>(0.05 / m.dt), burn = static_cast<std::int64_t>(10 / m.dt);
  const auto total = static_cast<std::int64_t>(310 / m.dt);
  std::vector<double> sx(32, 0), sxx(32, 0), syy(32, 0);
  int samples = 0;
  for (std::int64_t k = 1; k <= total; ++k) {
    sim.step();
    if (k < burn || k % every) continue;
    ++samples;
    for (std::size_t i = 0; i < 32; ++i) {
      const auto g = static_cast<std::size_t>(sim.state().id[i]);
      const double wx = sim.state().vx[i] - u, vy = sim.state().vy[i];
      sx[g] += wx;
      sxx[g] += wx * wx;
      syy[g] += vy * vy;
    }
  }
  auto mean_and_se = [&](const std::vector<double>& per_grain) {
    double a = 0, b = 0;
    for (double v : per_grain) {
      a += v / samples;
      b += (v / samples) * (v / samples);
    }
    a /= 32;
    return std::pair{a, std::sqrt((b / 32 - a * a) / 31)};
  };
  const auto [mx, mx_se] = mean_and_se(sx);
  const auto [vx, vx_se] = mean_and_se(sxx);
  const auto [vy, vy_se] = mean_and_se(syy);
  EXPECT_NEAR(mx, 0.0, 4 * mx_se);
  EXPECT_NEAR(vx, expected, 4 * vx_se) << "expected " << expected;
  EXPECT_NEAR(vy, expected, 4 * vy_se) << "expected " << expected;
  EXPECT_LT(vx_se, 0.1 * expected);  // the test resolves the variance to better than 10 %
}

namespace {

// Runs `steps` steps; then a simulation restored from its state, list, step and eddies as a
// checkpoint holds them runs `more` beside the original: they must agree bit for bit.
void expect_restart_bitwise(const Model& m, int steps, int more) {
  Simulation a(m, random_placement(m));
  for (int k = 0; k < steps; ++k) a.step();
  ASSERT_NE(a.eddies(), nullptr);
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count());
  b.restore_eddies(a.eddies()->index(), a.eddies()->end());
  if (const FluidColumn* f = a.fluid_column())
    b.restore_fluid(f->face_velocity(), f->cell_solid_fraction(), f->face_drag(),
                    f->applied_stress());
  EXPECT_EQ(a.fluctuation_x(), b.fluctuation_x());
  for (int k = 0; k < more; ++k) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.state().vy, b.state().vy);
  EXPECT_EQ(a.eddies()->index(), b.eddies()->index());
  EXPECT_EQ(a.eddies()->end(), b.eddies()->end());
}

}  // namespace

TEST(Turbulence, RestoredRunContinuesBitForBit) {
  expect_restart_bitwise(
      test::model_with({"system.n=200", "system.width=20", "model.theta=0.6",
                        "turbulence.fluctuations=random_walk", "turbulence.intensity=0.3",
                        "turbulence.eddy_lifetime=0.2"}),
      1500, 1500);
}

TEST(Turbulence, RestoredFrictionalRunContinuesBitForBit) {
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0.6",
                                    "model.friction=0.5", "model.drag_law=dallavalle",
                                    "turbulence.fluctuations=random_walk"});
  Simulation a(m, random_placement(m));
  for (int k = 0; k < 1500; ++k) a.step();
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count(),
               a.keyed_history());
  b.restore_eddies(a.eddies()->index(), a.eddies()->end());
  for (int k = 0; k < 1500; ++k) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.state().omega, b.state().omega);
}

TEST(Turbulence, RestoredCoupledRunContinuesBitForBit) {
  expect_restart_bitwise(
      test::model_with({"system.n=160", "system.width=16", "model.theta=0.4",
                        "model.fluid_profile=mixing_length", "fluid.height=80",
                        "fluid.update_interval=7", "turbulence.fluctuations=random_walk"}),
      1203, 1500);
}

// The forcing is the same on any thread count: the eddies depend on time and ids alone (prescribed
// profiles), so their indices, ends and normals agree exactly; the trajectories of two threads
// are reproducible bit for bit and differ from one thread's by the pair sums' round-off only.
TEST(Turbulence, ThreadsSeeTheSameEddies) {
  const Model m = test::model_with({"system.n=4000", "system.width=250", "model.theta=0.5",
                                    "turbulence.fluctuations=random_walk",
                                    "turbulence.eddy_lifetime=0.1"});
  const State start = random_placement(m);
  auto run = [&](int threads) {
    Simulation sim(m, start);
    sim.set_threads(threads);
    for (int k = 0; k < 200; ++k) sim.step();
    return sim;
  };
  const Simulation one = run(1), a = run(2), b = run(2);
  if (a.threads() < 2) GTEST_SKIP() << "built without OpenMP";
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.fluctuation_x(), b.fluctuation_x());
  ASSERT_EQ(one.state().id, a.state().id);
  EXPECT_EQ(one.eddies()->index(), a.eddies()->index());
  EXPECT_EQ(one.eddies()->end(), a.eddies()->end());
  EXPECT_GT(one.eddies()->index()[0], 0);
  for (std::size_t i = 0; i < a.state().size(); ++i) {
    ASSERT_EQ(one.eddies()->xi_x()[i], a.eddies()->xi_x()[i]) << i;
    ASSERT_NEAR(one.state().vx[i], a.state().vx[i], 1e-8) << i;
  }
}

// σ_i follows the flow: I u_i for the prescribed profiles, c ℓ_m |du/dy| in the coupled column.
TEST(Turbulence, FluctuationIsSigmaTimesTheEddysNormals) {
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0.6",
                                    "turbulence.fluctuations=random_walk",
                                    "turbulence.intensity=0.3"});
  Simulation sim(m, random_placement(m));
  for (int k = 0; k < 50; ++k) sim.step();
  const auto& u = sim.fluid_velocity();
  for (std::size_t i = 0; i < sim.state().size(); ++i) {
    EXPECT_EQ(sim.fluctuation_x()[i], 0.3 * u[i] * sim.eddies()->xi_x()[i]);
    EXPECT_EQ(sim.fluctuation_y()[i], 0.3 * u[i] * sim.eddies()->xi_y()[i]);
  }
  const Model c = test::model_with({"system.n=160", "system.width=16", "model.theta=0.4",
                                    "model.fluid_profile=mixing_length", "fluid.height=80",
                                    "turbulence.fluctuations=random_walk",
                                    "turbulence.stress_factor=0.5"});
  Simulation cs(c, random_placement(c));
  for (int k = 0; k < 50; ++k) cs.step();
  int above = 0;
  for (std::size_t i = 0; i < cs.state().size(); ++i) {
    double shear, mixing;
    cs.fluid_column()->shear_at(cs.state().y[i], shear, mixing);
    EXPECT_EQ(cs.fluctuation_x()[i], 0.5 * mixing * shear * cs.eddies()->xi_x()[i]);
    above += mixing * shear > 0;
  }
  EXPECT_GT(above, 0);
}

TEST(Turbulence, ParametersAreChecked) {
  EXPECT_EQ(test::model_with({}).turbulence.on, false);
  try {
    test::model_with({"turbulence.fluctuations=random_walk", "turbulence.eddy_lifetime=1e-3"});
    FAIL() << "an eddy shorter than ten steps was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("turbulence.eddy_lifetime"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(test::model_with({"turbulence.fluctuations=gaussian"}), Error);
  EXPECT_THROW(test::model_with({"turbulence.intensity=-0.1"}), Error);
}

namespace {

// A bed whose grains move fast relative to each other: 500 steps under strong fluctuations.
Model fast_bed_model() {
  return test::model_with({"system.n=120", "system.width=12", "system.seed=5", "model.theta=0.5",
                           "model.gamma=0.25", "turbulence.fluctuations=random_walk",
                           "turbulence.intensity=0.25", "turbulence.eddy_lifetime=0.5"});
}
Simulation fast_bed(const Model& m) {
  Simulation a(m, random_placement(m));
  for (int k = 0; k < 500; ++k) a.step();
  return a;
}

}  // namespace

// The lists stay complete under the fluctuations (grains that move fast relative to each other):
// φ of a stepped run is φ of its positions in a simulation built afresh from them.
TEST(Turbulence, SteppedRunKeepsItsListsComplete) {
  const Model m = fast_bed_model();
  const Simulation a = fast_bed(m);
  Simulation stepped = a;
  const std::vector<double> pa = stepped.phi();
  Simulation b(m, a.state());  // sorted afresh: rows by id
  const std::vector<double>& pb = b.phi();
  std::vector<double> by_id(pa.size());
  for (std::size_t i = 0; i < pa.size(); ++i) by_id[static_cast<std::size_t>(a.state().id[i])] = pa[i];
  for (std::size_t i = 0; i < pa.size(); ++i)
    EXPECT_NEAR(by_id[static_cast<std::size_t>(b.state().id[i])], pb[i], 1e-12) << i;
}

// A list built at positions its grains are not sorted for would lose pairs: refused. (The
// restore constructor is for a checkpoint's list positions; a changed state is sorted afresh.)
TEST(Turbulence, AListAtPositionsOutOfCellOrderIsRefused) {
  const Model m = fast_bed_model();
  const Simulation a = fast_bed(m);
  EXPECT_THROW(Simulation(m, a.state(), a.state().x, a.state().y, a.step_count()), Error);
  EXPECT_NO_THROW(Simulation(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(),
                             a.step_count()));
}
