// Friction and rotation in the engine, against closed forms and independent integrations.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include <fmt/format.h>

#include "../support/support.hpp"
#include "shields/kernels/contact.hpp"
#include "shields/kernels/tangential.hpp"

using namespace shields;

namespace {

std::string set(const char* name, double value) { return fmt::format("{}={}", name, value); }

std::size_t internal_index(const State& s, std::int64_t id) {
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.id[i] == id) return i;
  ADD_FAILURE() << "no grain " << id;
  return 0;
}

// Height of a grain of diameter d carrying `load` on the wall: K (1 - 2y/d) = load.
double resting_height(const Model& m, double d, double load) {
  return 0.5 * d * (1.0 - load / m.stiffness);
}

struct Pushed {
  double v, omega, x, y, slip;
};

// One small grain on the Coulomb wall pushed horizontally by the fluid: with b = 0 the fluid
// force is B (v0 - v) = Θ - Γ v (m_s = 1, B = Γ): a constant push Θ and a linear drag.
Pushed pushed_grain(double theta, double mu, double t_end) {
  // A period wider than the distance travelled, so that x needs no unwrapping.
  const Model m = test::model_with({"system.n=2", "system.width=1000", "model.b=0",
                                    "model.gamma=0.01", set("model.theta", theta),
                                    set("model.friction", mu), "model.wall_friction=coulomb",
                                    "model.tangential_damping=1"});
  Simulation sim(m, test::make_state(1000, {{5, resting_height(m, 1.0, 1.0), 0, 0, 0}}));
  while (sim.time() < t_end) sim.step();
  const State& s = sim.state();
  return {s.vx[0], s.omega[0], s.x[0] - 5.0, s.y[0], s.vx[0] + s.omega[0] * s.y[0]};
}

}  // namespace

TEST(FrictionPhysics, DiskOnTheFrictionalWallRollsWithoutSlipping) {
  // Rolling: the contact point at y = 0 rests, v = -ω a with a = y the branch length, and
  // (m + I/a²) dv/dt = Θ - Γ v: v = (Θ/Γ)(1 - exp(-Γ t / M)), M = m + I/a² (≈ 3m/2).
  // It needs the friction F = Θ (I/a²)/M ≈ Θ/3 ≤ μ N = μ: Θ = 0.6 < 3 μ for μ = 0.3.
  const double theta = 0.6, mu = 0.3, gamma = 0.01, t = 20.0;
  const Pushed p = pushed_grain(theta, mu, t);
  const double a = p.y, inertia = 1.0 / 8.0, M = 1.0 + inertia / (a * a);
  const double v = (theta / gamma) * (1.0 - std::exp(-gamma * t / M));
  const double x = (theta / gamma) * (t - (M / gamma) * (1.0 - std::exp(-gamma * t / M)));
  std::printf("rolling: v = %.9f (closed form %.9f), slip %.3g, x = %.7f (%.7f)\n", p.v, v, p.slip,
              p.x, x);
  EXPECT_NEAR(p.v, v, 2e-4 * v);
  EXPECT_NEAR(p.x, x, 2e-4 * x);
  EXPECT_NEAR(p.omega, -p.v / a, 1e-4 * v / a);
  EXPECT_LT(std::abs(p.slip), 1e-5);
  // Without friction the same push accelerates the bare mass: it would be ≈ 1.5 times faster.
  EXPECT_LT(p.v, 0.7 * (theta / gamma) * (1.0 - std::exp(-gamma * t)));
}

TEST(FrictionPhysics, DiskSlidesOnceThePushExceedsWhatFrictionHolds) {
  // Θ = 1.2 > 3 μ: sliding with F_t = μ N (N = m g' = 1): m dv/dt = Θ - μ - Γ v, and the torque
  // μ N a spins the disk up: I dω/dt = -μ N a.
  const double theta = 1.2, mu = 0.3, gamma = 0.01, t = 20.0;
  const Pushed p = pushed_grain(theta, mu, t);
  const double v = ((theta - mu) / gamma) * (1.0 - std::exp(-gamma * t));
  const double omega = -mu * p.y * t / (1.0 / 8.0);
  std::printf("sliding: v = %.7f (closed form %.7f), omega = %.6f (%.6f), slip %.4f\n", p.v, v,
              p.omega, omega, p.slip);
  EXPECT_NEAR(p.v, v, 2e-3 * v);
  EXPECT_NEAR(p.omega, omega, 2e-3 * std::abs(omega));
  EXPECT_NEAR(p.slip, v + omega * p.y, 2e-3 * v);  // the contact point keeps slipping
}

TEST(FrictionPhysics, TangentialForceSaturatesAtMuTimesNormalForceInADrivenContact) {
  // A spinning small disk resting on another one that stands on the (infinitely frictional)
  // wall: the lower disk cannot move sideways or turn, so the upper one slips on it; while it
  // slips, the contact force is μ F_n at every step, F_n = K (1 - r/D) from the positions.
  const double mu = 0.4, omega0 = 6.0;
  const Model m = test::model_with({"system.n=2", "system.width=20", "model.theta=0",
                                    "model.gamma=0", set("model.friction", mu)});
  const double y0 = resting_height(m, 1.0, 2.0), r0 = 1.0 - 1.0 / m.stiffness;
  State s0 = test::make_state(20, {{5, y0, 0, 0, 0}, {5, y0 + r0, 0, 0, 0}});
  s0.omega = {0.0, omega0};
  Simulation sim(m, s0);
  int sliding_steps = 0;
  double omega_half = 0;
  for (int k = 0; k < 400; ++k) {
    sim.step();
    const State& s = sim.state();
    const auto keyed = sim.keyed_history();
    ASSERT_EQ(keyed.size(), 1u) << "step " << k;
    const std::size_t a = internal_index(s, 0), b = internal_index(s, 1);
    const double r = std::hypot(s.x[b] - s.x[a], s.y[b] - s.y[a]);
    const double fn = kernels::contact_force(m.stiffness, 1.0, r);
    const double ft = keyed[0].history.force;
    EXPECT_LE(std::abs(ft), mu * fn * (1 + 1e-12)) << "step " << k;
    if (k >= 5) {  // after the spring has loaded (a fraction of a collision time)
      EXPECT_NEAR(std::abs(ft), mu * fn, 1e-12 * fn) << "step " << k;
      ++sliding_steps;
    }
    if (k == 199) omega_half = s.omega[b];
  }
  EXPECT_EQ(sliding_steps, 395);
  // The spin falls as I dω/dt = -μ F_n a (a ≈ 1/2, F_n ≈ 1): Δω ≈ 4 μ t for t = 200 dt.
  const double t = 200 * m.dt;
  EXPECT_NEAR(omega_half, omega0 - 4.0 * mu * t, 0.01 * 4.0 * mu * t);
  EXPECT_EQ(sim.state().omega[internal_index(sim.state(), 0)], 0.0);  // the wall grain is pinned
}

namespace {

// An independent integration of two disks in contact with the Cundall–Strack law: classical RK4
// on (x, y, v, ω) of both and the spring ξ (ξ' = v_t), with the Coulomb cut applied after every
// step. Written from the equations, not from the engine: n̂ from j to i, t̂ = ẑ × n̂, branch
// lengths a = r D/(D_i + D_j), torque b × F.
struct TwoDisks {
  double K, kt, mu, di, dj, mi, mj;
  using Y = std::array<double, 11>;  // xi yi xj yj vxi vyi vxj vyj wi wj xi_spring

  struct Contact {
    double nx, ny, r, fn, ai, aj, vt;
  };
  Contact contact(const Y& s) const {
    const double dx = s[0] - s[2], dy = s[1] - s[3], r = std::hypot(dx, dy);
    const double nx = dx / r, ny = dy / r, dij = 0.5 * (di + dj);
    const double ai = r * di / (di + dj), aj = r - ai;
    const double tx = -ny, ty = nx;
    const double vt = (s[4] - s[6]) * tx + (s[5] - s[7]) * ty - (s[8] * ai + s[9] * aj);
    return {nx, ny, r, r < dij ? K * (1 - r / dij) : 0.0, ai, aj, vt};
  }
  double tangential(const Y& s, const Contact& c) const {
    return std::clamp(-kt * s[10], -mu * c.fn, mu * c.fn);
  }
  Y rate(const Y& s) const {
    const Contact c = contact(s);
    Y d{};
    d[0] = s[4], d[1] = s[5], d[2] = s[6], d[3] = s[7];
    if (c.fn > 0) {
      const double ft = tangential(s, c);
      const double fx = c.fn * c.nx - ft * c.ny, fy = c.fn * c.ny + ft * c.nx;
      d[4] = fx / mi, d[5] = fy / mi, d[6] = -fx / mj, d[7] = -fy / mj;
      // τ = b × F: b_i = -a_i n̂ with F on i, b_j = a_j n̂ with -F on j.
      d[8] = (-c.ai * (c.nx * fy - c.ny * fx)) / (mi * di * di / 8);
      d[9] = (c.aj * (c.nx * (-fy) - c.ny * (-fx))) / (mj * dj * dj / 8);
      d[10] = c.vt;
    }
    return d;
  }
  void step(Y& s, double h) const {
    auto add = [](const Y& a, const Y& b, double f) {
      Y o;
      for (std::size_t k = 0; k < a.size(); ++k) o[k] = a[k] + f * b[k];
      return o;
    };
    const Y k1 = rate(s), k2 = rate(add(s, k1, h / 2)), k3 = rate(add(s, k2, h / 2)),
            k4 = rate(add(s, k3, h));
    for (std::size_t k = 0; k < s.size(); ++k)
      s[k] += h / 6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
    const Contact c = contact(s);
    if (c.fn <= 0) s[10] = 0;  // an open contact forgets its spring
    else s[10] = std::clamp(s[10], -mu * c.fn / kt, mu * c.fn / kt);
  }
};

}  // namespace

TEST(FrictionPhysics, ObliqueCollisionMatchesAnIndependentIntegration) {
  for (double mu : {0.05, 0.5, 3.0}) {
    const double dt_fraction = 1.0 / 200.0;
    const Model m = test::model_with({"system.n=2", "system.width=20", "model.theta=0",
                                      "model.gamma=0", set("model.friction", mu),
                                      set("run.dt_fraction", dt_fraction)});
    // A large grain hits a spinning small one off-centre.
    State s0 = test::make_state(20, {{8, 10, 0, 0, 0}, {6.4, 10.45, 1.0, -0.1, 1}});
    s0.omega = {2.0, -0.5};
    Simulation sim(m, s0);
    sim.set_gravity(0.0);
    const double t_end = 2.0;
    while (sim.time() < t_end - 1e-12) sim.step();

    const TwoDisks ode{m.stiffness, m.tangential_stiffness_ratio * m.stiffness / 1.2, mu, 1.0,
                       m.species[1].diameter, m.species[0].mass, m.species[1].mass};
    TwoDisks::Y y = {8, 10, 6.4, 10.45, 0, 0, 1.0, -0.1, 2.0, -0.5, 0};
    const int substeps = 20;
    const double h = m.dt / substeps;
    for (std::int64_t k = 0; k < sim.step_count() * substeps; ++k) ode.step(y, h);
    ASSERT_EQ(ode.contact(y).fn, 0.0) << "the disks must have separated";

    const State& s = sim.state();
    const std::size_t i = internal_index(s, 0), j = internal_index(s, 1);
    const double got[6] = {s.vx[i], s.vy[i], s.vx[j], s.vy[j], s.omega[i], s.omega[j]};
    const double want[6] = {y[4], y[5], y[6], y[7], y[8], y[9]};
    for (int c = 0; c < 6; ++c) {
      std::printf("mu %.2f component %d: engine %.8f, RK4 %.8f\n", mu, c, got[c], want[c]);
      EXPECT_NEAR(got[c], want[c], 2e-3) << "mu " << mu << " component " << c;
    }
    // The collision did exchange spin (the test would pass trivially otherwise).
    EXPECT_GT(std::abs(want[4] - 2.0), 0.05) << mu;
  }
}

namespace {

double total_energy(const Simulation& sim) {
  return sim.observables().kinetic_energy + sim.observables().rotational_energy +
         sim.potential_energy();
}

// A settled bed lifted off the wall and stirred, gravity and fluid off: only contacts act.
Simulation stirred_packing(double mu) {
  const Model settle = test::model_with({"system.n=200", "system.width=20", "model.theta=0"});
  State s = test::settled_bed(settle, 60000);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.y[i] += 500.0;
    s.vx[i] = g(rng);
    s.vy[i] = g(rng);
  }
  s.omega.assign(s.size(), 0.0);
  for (std::size_t i = 0; i < s.size(); ++i) s.omega[i] = 4 * g(rng);
  const Model dry = test::model_with({"system.n=200", "system.width=20", "model.theta=0",
                                      "model.gamma=0", set("model.friction", mu)});
  Simulation sim(dry, s);
  sim.set_gravity(0.0);
  return sim;
}

}  // namespace

TEST(FrictionPhysics, TotalEnergyNeverIncreasesWithFriction) {
  // E = translational + rotational kinetic + normal and tangential elastic energy. Friction only
  // takes energy out; what may rise is Verlet's bounded O(dt²) oscillation, which the
  // frictionless conservation test (Dynamics.EnergyConservedWithoutGravityAndDrag) bounds at
  // 2.5e-5 relative.
  Simulation sim = stirred_packing(0.5);
  const double e0 = total_energy(sim);
  ASSERT_GT(sim.observables().contacts, 150);
  ASSERT_GT(sim.observables().rotational_energy, 0.1 * e0);
  double highest = e0, last = e0;
  for (int k = 1; k <= 20000; ++k) {
    sim.step();
    if (k % 10) continue;
    last = total_energy(sim);
    highest = std::max(highest, last);
  }
  std::printf("E0 = %.6f, highest %.6f (%.2e relative), final %.6f\n", e0, highest,
              highest / e0 - 1, last);
  EXPECT_LT(highest, e0 * (1 + 2.5e-5));
  EXPECT_LT(last, 0.9 * e0);  // and it does take energy out
}

TEST(FrictionPhysics, FrictionlessRunsKeepEnergyAndHaveNoRotation) {
  Simulation sim = stirred_packing(0.0);  // spins given, but the frictionless model has none
  for (double w : sim.state().omega) ASSERT_EQ(w, 0.0);
  const double e0 = total_energy(sim);
  for (int k = 0; k < 5000; ++k) sim.step();
  EXPECT_NEAR(total_energy(sim), e0, 5e-5 * e0);
  EXPECT_EQ(sim.observables().rotational_energy, 0.0);
  EXPECT_TRUE(sim.keyed_history().empty());
}

namespace {

// Bulk mean φ_i of a bed settled from random placement (grains more than 4 D_s from the wall
// and from the top, as Dynamics.SettledBedIsDenseAndJammed).
double settled_packing(double mu, int seed) {
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0",
                                    set("model.friction", mu), set("system.seed", seed)});
  Simulation sim(m, random_placement(m));
  while (!sim.at_rest() && sim.time() < 300) sim.step();
  EXPECT_TRUE(sim.at_rest()) << "mu " << mu << " seed " << seed;
  const auto [bulk, count] = test::bulk_phi(sim.state(), sim.phi());
  EXPECT_GT(count, 40);
  return bulk;
}

}  // namespace

TEST(FrictionPhysics, SettledBedIsLooserWithMoreFriction) {
  // 2D frictional jamming: the packing fraction of a bed poured under gravity falls from the
  // frictionless (random close) value toward random loose packing as μ grows. Three seeds of
  // 200 grains; the whole curve (μ = 0, 0.1, 0.5, 1) is in docs/model.md, "Friction".
  const double mus[3] = {0.0, 0.5, 1.0};
  double mean[3];
  for (int k = 0; k < 3; ++k) {
    mean[k] = 0;
    for (int seed = 1; seed <= 3; ++seed) {
      const double phi = settled_packing(mus[k], seed);
      std::printf("mu = %.1f seed %d: bulk phi = %.4f\n", mus[k], seed, phi);
      mean[k] += phi / 3;
    }
    std::printf("mu = %.1f: mean bulk phi = %.4f\n", mus[k], mean[k]);
  }
  EXPECT_GT(mean[0], mean[1] + 0.007);
  EXPECT_GT(mean[0], mean[2] + 0.010);
  EXPECT_GT(mean[1], mean[2] - 0.003);
}

TEST(FrictionPhysics, RestoredRunContinuesBitForBit) {
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0.4",
                                    "model.friction=0.5", "model.wall_friction=coulomb",
                                    "model.tangential_damping=0.2"});
  Simulation a(m, test::settled_bed(m, 20000));
  for (int k = 0; k < 1000; ++k) a.step();
  ASSERT_GT(a.keyed_history().size(), 50u);
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count(),
               a.keyed_history());
  EXPECT_EQ(b.force_x(), a.force_x());
  EXPECT_EQ(b.torque(), a.torque());
  for (int k = 0; k < 2000; ++k) {
    a.step();
    b.step();
  }
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().vx, b.state().vx);
  EXPECT_EQ(a.state().omega, b.state().omega);
  EXPECT_EQ(a.keyed_history(), b.keyed_history());
  EXPECT_EQ(a.observables().rotational_energy, b.observables().rotational_energy);
}

TEST(FrictionPhysics, ForceMomentTensorIncludesTheTangentialForces) {
  // The antisymmetric part of M^i = (1/r_i) Σ F ⊗ b is the torque: r_i (M_yx − M_xy) = Σ (b × F)_z
  // = τ_i, which the force pass accumulates independently. Normal forces alone give a symmetric M.
  const Model m = test::model_with({"system.n=200", "system.width=20", "model.theta=0.6",
                                    "model.friction=0.4", "model.wall_friction=coulomb"});
  Simulation sim(m, test::settled_bed(m, 8000));
  int spinning = 0;
  for (int round = 0; round < 3; ++round) {
    for (int k = 0; k < 500; ++k) sim.step();
    const auto moments = sim.grain_moments();
    const State& s = sim.state();
    double largest = 0;
    for (double t : sim.torque()) largest = std::max(largest, std::abs(t));
    ASSERT_GT(largest, 0.05);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double r = 0.5 * m.species[s.species[i]].diameter;
      EXPECT_NEAR(r * (moments[i][2] - moments[i][1]), sim.torque()[i], 1e-12 * (1 + largest))
          << "grain " << s.id[i];
      if (std::abs(sim.torque()[i]) > 1e-3) ++spinning;
    }
  }
  EXPECT_GT(spinning, 100);
}

namespace {

// 4800 grains: a settled frictional 200-grain bed tiled 24 times (above the engine's threading
// threshold), driven so that contacts slide and roll.
State tiled_frictional_bed(const Model& m200) { return tile_side_by_side(test::settled_bed(m200, 6000), 24); }

}  // namespace

TEST(FrictionPhysics, ThreadedFrictionIsReproducibleAndMatchesOneThread) {
  const char* common[] = {"model.theta=0.6", "model.friction=0.5", "model.wall_friction=coulomb"};
  const Model m200 = test::model_with({"system.n=200", "system.width=20", common[0], common[1],
                                       common[2]});
  const Model m = test::model_with({"system.n=4800", "system.width=480", common[0], common[1],
                                    common[2]});
  const State start = tiled_frictional_bed(m200);
  auto run = [&](int threads, int steps) {
    Simulation sim(m, start);
    sim.set_threads(threads);
    EXPECT_EQ(sim.threads(), threads);
    for (int k = 0; k < steps; ++k) sim.step();
    return sim;
  };
  const Simulation one = run(1, 300), two = run(2, 300), again = run(2, 300);
  EXPECT_EQ(two.state().x, again.state().x);
  EXPECT_EQ(two.state().omega, again.state().omega);
  EXPECT_EQ(two.keyed_history(), again.keyed_history());
  // One thread and two add the pair forces in another order: round-off only, this early.
  double dx = 0, dw = 0, wmax = 0;
  for (std::size_t i = 0; i < one.state().size(); ++i) {
    dx = std::max(dx, std::abs(one.state().y[i] - two.state().y[i]));
    dw = std::max(dw, std::abs(one.state().omega[i] - two.state().omega[i]));
    wmax = std::max(wmax, std::abs(one.state().omega[i]));
  }
  EXPECT_EQ(one.state().id, two.state().id);
  EXPECT_LT(dx, 1e-9);
  EXPECT_LT(dw, 1e-7 * wmax);
  EXPECT_GT(wmax, 0.01);
  // A restored two-thread run continues bit for bit.
  Simulation a = run(2, 200);
  Simulation b(m, a.state(), a.neighbor_list().x_ref(), a.neighbor_list().y_ref(), a.step_count(),
               a.keyed_history());
  b.set_threads(2);
  for (int k = 0; k < 100; ++k) a.step(), b.step();
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().omega, b.state().omega);
}
