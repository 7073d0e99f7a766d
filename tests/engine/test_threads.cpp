// Threaded engine (Simulation::set_threads): bitwise reproducible for a given thread count, and
// equal to the one-thread run up to the round-off of a different summation order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <fmt/format.h>

#include "../support/support.hpp"

using namespace shields;

namespace {

constexpr int per_row = 312, rows = 20;
// The contact distance of a mixed pair, (D_s + D_l) / 2: between the small and the large diameter.
const double spacing = 0.5 * (1.0 + test::default_size_ratio());

// A dense bed of 6240 grains on a triangular lattice of that spacing with random species: the large
// pairs overlap, the mixed pairs touch, so the bed rearranges (contacts, list rebuilds) at once.
State lattice_bed(int per_row = ::per_row, int rows = ::rows) {
  State s;
  s.width = per_row * spacing;
  s.resize(static_cast<std::size_t>(per_row) * rows);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> v(-0.05, 0.05);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < per_row; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * per_row + c;
      s.x[i] = (c + 0.5 * (r % 2)) * spacing;
      s.y[i] = 0.7 + r * spacing * 0.8660254037844386;
      s.vx[i] = v(rng);
      s.vy[i] = v(rng);
      s.species[i] = static_cast<std::uint8_t>(rng() % 2);
      s.id[i] = static_cast<std::int64_t>(i);
    }
  return s;
}

struct RunResult {
  State state;
  std::vector<double> phi, fx;
  StepObservables obs;
  std::int64_t builds;
  int threads;
};

RunResult run(const Model& m, const State& start, int threads, int steps) {
  Simulation sim(m, start);
  sim.set_threads(threads);
  for (int k = 0; k < steps; ++k) sim.step();
  return {sim.state().sorted_by_id(), sim.phi(), sim.force_x(), sim.observables(),
          sim.neighbor_list().builds(), sim.threads()};
}

Model bed_model(int per_row = ::per_row, int rows = ::rows) {
  const std::string width = fmt::format("system.width={:.17g}", per_row * spacing);
  return test::model_with({"system.n=" + std::to_string(per_row * rows), width, "model.theta=0.5",
                           "model.gamma=0.25", "model.b=4"});
}

}  // namespace

TEST(Threads, SmallRunsStaySerial) {
  const Model m = test::model_with({"system.n=800", "system.width=50", "model.b=4"});
  Simulation sim(m, random_placement(m));
  sim.set_threads(2);
  EXPECT_EQ(sim.threads(), 1);
  EXPECT_EQ(sim.requested_threads(), 2);
}

TEST(Threads, TwoThreadsBitwiseReproducibleAndCloseToOneThread) {
  const Model m = bed_model();
  const State start = lattice_bed();
  constexpr int steps = 300;
  const RunResult a = run(m, start, 2, steps);
  const RunResult b = run(m, start, 2, steps);
  const RunResult one = run(m, start, 1, steps);
  ASSERT_EQ(a.threads, 2);
  ASSERT_EQ(one.threads, 1);
  EXPECT_GT(a.obs.contacts, 3000);
  EXPECT_GT(a.builds, 1);

  // (1) Two repetitions with two threads: the same bits.
  ASSERT_EQ(a.state.size(), b.state.size());
  EXPECT_EQ(a.state.x, b.state.x);
  EXPECT_EQ(a.state.y, b.state.y);
  EXPECT_EQ(a.state.vx, b.state.vx);
  EXPECT_EQ(a.state.vy, b.state.vy);
  EXPECT_EQ(a.phi, b.phi);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.obs.kinetic_energy, b.obs.kinetic_energy);
  EXPECT_EQ(a.obs.mean_vx, b.obs.mean_vx);
  EXPECT_EQ(a.obs.contacts, b.obs.contacts);
  EXPECT_EQ(a.builds, b.builds);

  // (2) Against one thread: the pair sums are added in another order, so round-off only.
  double worst = 0;
  for (std::size_t i = 0; i < a.state.size(); ++i) {
    double dx = a.state.x[i] - one.state.x[i];
    dx -= start.width * std::nearbyint(dx / start.width);
    const double dy = a.state.y[i] - one.state.y[i];
    worst = std::max(worst, std::abs(dx) / std::max(1.0, std::abs(one.state.x[i])));
    worst = std::max(worst, std::abs(dy) / std::max(1.0, std::abs(one.state.y[i])));
  }
  std::printf("largest relative position difference, 2 vs 1 thread: %.3g (contacts %lld, builds %lld)\n", worst,
              static_cast<long long>(a.obs.contacts), static_cast<long long>(a.builds));
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(a.obs.contacts, one.obs.contacts);
  EXPECT_NEAR(a.obs.kinetic_energy, one.obs.kinetic_energy, 1e-9 * one.obs.kinetic_energy);
}

TEST(Threads, RestoredRunContinuesBitForBit) {
  const Model m = bed_model();
  const State start = lattice_bed();
  Simulation sim(m, start);
  sim.set_threads(2);
  for (int k = 0; k < 50; ++k) sim.step();
  // Checkpoint: internal state plus the positions of the last list build.
  Simulation resumed(m, sim.state(), sim.neighbor_list().x_ref(), sim.neighbor_list().y_ref(),
                     sim.step_count());
  resumed.set_threads(2);
  ASSERT_EQ(resumed.threads(), 2);
  EXPECT_EQ(resumed.force_x(), sim.force_x());
  for (int k = 0; k < 100; ++k) {
    sim.step();
    resumed.step();
  }
  EXPECT_EQ(resumed.state().x, sim.state().x);
  EXPECT_EQ(resumed.state().vy, sim.state().vy);
  EXPECT_EQ(resumed.observables().kinetic_energy, sim.observables().kinetic_energy);
}

// A narrow column (W = 3.6 < 6.2: pairs listed once per image in reach, engine/neighbors.hpp) deep
// enough to be threaded: the same guarantees as the wide bed.
TEST(Threads, NarrowBedTwoThreadsBitwiseReproducibleAndCloseToOneThread) {
  const Model m = bed_model(3, 1400);
  const State start = lattice_bed(3, 1400);
  const RunResult a = run(m, start, 2, 200), b = run(m, start, 2, 200), one = run(m, start, 1, 200);
  ASSERT_EQ(a.threads, 2);
  EXPECT_EQ(a.state.x, b.state.x);
  EXPECT_EQ(a.state.y, b.state.y);
  EXPECT_EQ(a.phi, b.phi);
  EXPECT_EQ(a.fx, b.fx);
  double worst = 0;
  for (std::size_t i = 0; i < a.state.size(); ++i) {
    double dx = a.state.x[i] - one.state.x[i];
    dx -= start.width * std::nearbyint(dx / start.width);
    worst = std::max({worst, std::abs(dx), std::abs(a.state.y[i] - one.state.y[i])});
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(a.obs.contacts, one.obs.contacts);
  EXPECT_GT(a.obs.contacts, 4000);
}

// φ only where it changes (model.phi_tolerance, engine/lazy_phi.hpp) on the threaded back end:
// the same guarantees, and at every step the φ the drag uses within its bound of the exact φ.
TEST(Threads, TolerantRunTwoThreadsBitwiseReproducibleWithinItsBoundAndRestoredBitForBit) {
  const std::string width = fmt::format("system.width={:.17g}", per_row * spacing);
  const Model m = test::model_with({"system.n=" + std::to_string(per_row * rows), width,
                                    "model.theta=0.5", "model.gamma=0.25", "model.b=4",
                                    "model.phi_tolerance=0.001"});
  const State start = lattice_bed();
  int violations = 0;
  auto run_checked = [&](int steps, bool check) -> Simulation {
    Simulation sim(m, start);
    sim.set_threads(2);
    EXPECT_EQ(sim.threads(), 2);
    for (int k = 0; k < steps; ++k) {
      sim.step();
      if (!check || k % 10 != 0) continue;
      const std::vector<double> used = sim.drag_phi();
      const std::vector<double>& exact = sim.phi();
      const std::vector<double>& bound = sim.phi_cache()->bounds();
      for (std::size_t i = 0; i < used.size(); ++i)
        if (!(std::abs(used[i] - exact[i]) <= bound[i] + 1e-13 && bound[i] <= 0.001)) ++violations;
    }
    return sim;
  };
  Simulation a = run_checked(200, true);
  const Simulation b = run_checked(200, false);
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().vy, b.state().vy);
  EXPECT_EQ(a.cached_phi(), b.cached_phi());
  EXPECT_EQ(a.observables().kinetic_energy, b.observables().kinetic_energy);
  EXPECT_GT(a.phi_cache()->evaluations(), 0);
  // A checkpoint's content: the state, the list's positions and the φ cache.
  const LazyPhi& cache = *a.phi_cache();
  Simulation resumed(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(),
                     a.step_count());
  resumed.set_threads(2);
  resumed.restore_phi_cache(a.cached_phi(), cache.bounds(), cache.full_steps_left(),
                            cache.backoff());
  for (int k = 0; k < 100; ++k) {
    a.step();
    resumed.step();
  }
  EXPECT_EQ(resumed.state().x, a.state().x);
  EXPECT_EQ(resumed.state().vy, a.state().vy);
  EXPECT_EQ(resumed.cached_phi(), a.cached_phi());
}
