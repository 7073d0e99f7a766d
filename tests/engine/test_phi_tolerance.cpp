// φ only where it changes (model.phi_tolerance > 0; engine/lazy_phi.hpp, docs/model.md §4).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "../support/support.hpp"
#include "shields/engine/placement.hpp"
#include "shields/base/error.hpp"
#include "shields/kernels/lens.hpp"

using namespace shields;
using shields::test::model_with;

namespace {

// φ_i by brute force: every pair (both images in x), the closed-form lens (docs/model.md §4,
// empty wall), independent of the engine's lists and tables.
std::vector<double> brute_force_phi(const Model& m, const State& s) {
  const std::size_t n = s.size();
  std::vector<double> phi(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Species& si = m.species[s.species[i]];
    double sum = 0.25 * std::numbers::pi * si.diameter * si.diameter;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double r = 0.5 * m.species[s.species[j]].diameter;
      for (int image = -1; image <= 1; ++image) {
        const double dx = s.x[i] - s.x[j] + image * s.width, dy = s.y[i] - s.y[j];
        const double d = std::sqrt(dx * dx + dy * dy);
        if (d < si.phi_radius + r) sum += kernels::lens_area(si.phi_radius, r, d);
      }
    }
    phi[i] = sum / si.phi_area;
  }
  return phi;
}

}  // namespace

TEST(PhiTolerance, TheDragsPhiStaysWithinTheToleranceOfTheExactPhiOverAMobileRun) {
  // A bed released from random placement at Θ = 0.8: grains fall, collide and saltate, so φ
  // changes everywhere. Every step the φ_i the drag uses is within its bound, and the bound
  // within the tolerance, of φ_i computed by brute force.
  const double tol = 1e-3;
  const Model m = model_with({"system.n=150", "system.width=15", "model.theta=0.8",
                              "model.phi_tolerance=0.001"});
  Simulation sim(m, random_placement(m));
  ASSERT_NE(sim.phi_cache(), nullptr);
  double worst = 0, worst_ratio = 0;
  const std::int64_t evaluations = sim.phi_cache()->evaluations();
  const std::int64_t steps = 3000;
  for (std::int64_t k = 0; k < steps; ++k) {
    sim.step();
    const std::vector<double> exact = brute_force_phi(m, sim.state());
    const std::vector<double>& used = sim.drag_phi();
    const std::vector<double>& bound = sim.phi_cache()->bounds();
    for (std::size_t i = 0; i < exact.size(); ++i) {
      const double err = std::abs(used[i] - exact[i]);
      worst = std::max(worst, err);
      // The bound is rigorous: 1e-13 leaves room for the tables' and sums' rounding.
      ASSERT_LE(err, bound[i] + 1e-13) << "step " << k << " grain " << sim.state().id[i];
      ASSERT_LE(bound[i], tol);
      if (bound[i] > 0) worst_ratio = std::max(worst_ratio, err / bound[i]);
    }
    // The fluid velocity the drag sees is v0 f(φ) of the cached φ.
    const std::size_t i = k % exact.size();
    ASSERT_EQ(sim.fluid_velocity()[i], m.v0 * std::exp(-m.b * (used[i] - 0.5)));
  }
  EXPECT_GT(worst, 0.0);  // φ did lag: the test sees the scheme at work, not φ every step
  EXPECT_LT(sim.phi_cache()->evaluations() - evaluations, steps * 150);
  // phi() stays the exact φ.
  const std::vector<double> exact = brute_force_phi(m, sim.state());
  for (std::size_t i = 0; i < exact.size(); ++i) EXPECT_NEAR(sim.phi()[i], exact[i], 1e-13);
  RecordProperty("worst_error", std::to_string(worst));
  RecordProperty("worst_error_over_bound", std::to_string(worst_ratio));
}

TEST(PhiTolerance, ContactsAreTheExactModelsBitForBit) {
  // The contact list beside the φ list lists the same contacts in the same order: forces of the
  // same bed are the exact model's to the bit.
  const Model exact = model_with({"system.n=300", "system.width=20", "model.theta=0.3"});
  const Model lazy = model_with({"system.n=300", "system.width=20", "model.theta=0.3",
                                 "model.phi_tolerance=0.002"});
  const State bed = test::settled_bed(exact, 4000);
  Simulation a(exact, bed), b(lazy, bed);
  EXPECT_EQ(a.force_x(), b.force_x());
  EXPECT_EQ(a.force_y(), b.force_y());
  EXPECT_EQ(a.observables().contacts, b.observables().contacts);
  EXPECT_EQ(a.potential_energy(), b.potential_energy());
  // At construction every φ is evaluated: the same φ (to the sums' order) and fluid velocities.
  for (std::size_t i = 0; i < bed.size(); ++i) {
    EXPECT_NEAR(a.phi()[i], b.drag_phi()[i], 1e-14);
    EXPECT_NEAR(a.fluid_velocity()[i], b.fluid_velocity()[i], 1e-13);
  }
}

TEST(PhiTolerance, ABedAtRestReevaluatesFewGrains) {
  // A settled bed driven below failure hardly moves: the bound grows slowly and few φ_i are
  // evaluated again (the speed of protocol B's ramps, docs/performance.md).
  const Model settle = model_with({"system.n=150", "system.width=15", "model.theta=0"});
  Simulation rest(settle, random_placement(settle));
  for (std::int64_t k = 0; k < 300000 && !(rest.at_rest() && k > 1000); ++k) rest.step();
  ASSERT_TRUE(rest.at_rest());
  const State bed = rest.state();
  const Model m = model_with({"system.n=150", "system.width=15", "model.theta=0.3",
                              "model.phi_tolerance=0.001"});
  Simulation sim(m, bed);
  const std::int64_t before = sim.phi_cache()->evaluations();
  for (int k = 0; k < 2000; ++k) sim.step();
  const double per_grain_step = static_cast<double>(sim.phi_cache()->evaluations() - before) /
                                (2000.0 * static_cast<double>(bed.size()));
  EXPECT_LT(per_grain_step, 0.1) << per_grain_step;
}

TEST(PhiTolerance, RefusedWhereItsBoundDoesNotHold) {
  EXPECT_THROW(model_with({"model.phi_tolerance=0.001", "model.phi_wall=\"exclude\""}), Error);
  EXPECT_THROW(model_with({"model.phi_tolerance=0.001", "model.fluid_profile=\"mixing_length\""}),
               Error);
  EXPECT_THROW(model_with({"model.phi_tolerance=-0.001"}), Error);
  // A law without φ (b = 0) has nothing to defer: the cache is off.
  const Model flat = model_with({"system.n=20", "model.b=0", "model.phi_tolerance=0.001"});
  Simulation sim(flat, random_placement(flat));
  EXPECT_EQ(sim.phi_cache(), nullptr);
}

TEST(PhiTolerance, InterruptedRunResumesBitForBit) {
  // The checkpoint carries the cached φ and the bounds (section "phi"): stopping and resuming,
  // twice, gives the files of the uninterrupted run.
  namespace fs = std::filesystem;
  using test::read_text;
  const auto cfg = test::config_file(
      "phi_tolerance", "resume",
      "[system]\nn = 150\nwidth = 15.0\n[model]\ntheta = 0.6\nphi_tolerance = 0.002\n[run]\n"
      "t_max = 10.0\n[output]\nprofile_interval = 2.0\n");
  const fs::path whole = test::fresh_dir("phi_tol_whole"), parts = test::fresh_dir("phi_tol_parts");
  ASSERT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --out " + whole.string()), 0);
  ASSERT_EQ(test::shields_cli("run " + cfg.string() + " --quiet --stop-at-step 4321 --out " +
                              parts.string()),
            3);
  ASSERT_EQ(test::shields_cli("run --quiet --resume " + parts.string() + " --stop-at-step 9000"),
            3);
  ASSERT_EQ(test::shields_cli("run --quiet --resume " + parts.string()), 0);
  for (const char* f : {"timeseries.csv", "profiles.csv", "final_state.csv"})
    EXPECT_EQ(read_text(whole / f), read_text(parts / f)) << f;
  fs::remove_all(whole);
  fs::remove_all(parts);
}
