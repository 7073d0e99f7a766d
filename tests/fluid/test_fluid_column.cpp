// The mixing-length fluid column (engine/fluid_column.hpp) against closed forms and its own
// momentum budget.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "shields/engine/fluid_column.hpp"

using shields::FluidColumn;
using shields::FluidColumnParams;
using shields::MixingLength;

namespace {

FluidColumnParams column(double h, std::size_t cells, double nu, double kappa = 0.41) {
  FluidColumnParams p;
  p.spacing = h;
  p.cells = cells;
  p.density = 0.5;
  p.viscosity = nu;
  p.kappa = kappa;
  p.width = 10;
  return p;
}

// Simpson's rule for ∫_0^Y du⁺/dy⁺ dy⁺ of the plain mixing length, independent of the closed form.
double simpson_plain(double Y, double kappa, int n) {
  auto f = [&](double y) { return 2.0 / (1.0 + std::sqrt(1.0 + 4.0 * kappa * kappa * y * y)); };
  const double h = Y / n;
  double s = f(0) + f(Y);
  for (int i = 1; i < n; ++i) s += f(i * h) * (i % 2 ? 4.0 : 2.0);
  return s * h / 3.0;
}

// A bed of static grains (rows of disks of radius 0.5 on a square lattice up to `top`), plus
// `movers` grains above it moving at speed 2.
void add_bed(FluidColumn& c, double top, int movers, double b) {
  const double W = c.params().width;
  c.begin_grains();
  std::vector<std::pair<double, double>> grains;  // (y, v)
  for (double y = 0.5; y < top; y += 1.0)
    for (double x = 0.5; x < W; x += 1.0) grains.emplace_back(y, 0.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(top + 0.5, top + 6.0);
  for (int i = 0; i < movers; ++i) grains.emplace_back(U(rng), 2.0);
  for (auto [y, v] : grains) c.add_solid(y, 0.5);
  c.finish_solid();
  for (auto [y, v] : grains) c.add_drag(y, b, v);
}

}  // namespace

TEST(FluidColumn, ViscousFlowIsLinear) {
  // κ = 0: no mixing length, u = τ y / (ρ ν) exactly.
  FluidColumn c(column(0.1, 200, 0.05, 0.0));
  c.begin_grains();
  c.finish_solid();
  const double tau = 0.3;
  c.solve(tau);
  for (double y : {0.05, 1.0, 7.3, 19.99})
    EXPECT_NEAR(c.velocity(y), tau * y / (0.5 * 0.05), 1e-12 * tau * y / (0.5 * 0.05)) << y;
  // A mixing length far below the viscous length ν/u*: still linear to l²|du/dy|/ν.
  FluidColumn d(column(0.01, 100, 10.0));
  d.begin_grains();
  d.finish_solid();
  d.solve(tau);
  const double exact = tau * 1.0 / (0.5 * 10.0);
  EXPECT_NEAR(d.velocity(1.0), exact, 2e-3 * exact);
  EXPECT_LT(d.velocity(1.0), exact);  // the mixing length only ever adds resistance
}

TEST(FluidColumn, PlainMixingLengthClosedFormMatchesQuadrature) {
  for (double Y : {0.5, 3.0, 30.0, 1000.0})
    EXPECT_NEAR(shields::plain_mixing_length_velocity(Y, 0.41), simpson_plain(Y, 0.41, 200000),
                1e-9 * (1 + Y))
        << Y;
}

TEST(FluidColumn, LogLawInTheTurbulentLimit) {
  // Wall units: u* = sqrt(τ/ρ) = 1, ν = 1, so y⁺ = y; cells of h⁺ = 0.25 up to y⁺ = 2e4.
  const double kappa = 0.41;
  FluidColumnParams p = column(0.25, 80000, 1.0, kappa);
  p.density = 1.0;
  FluidColumn c(p);
  c.begin_grains();
  c.finish_solid();
  c.solve(1.0);
  // The discrete column against the closed form u⁺(y⁺) (midpoint rule: second order in h).
  for (double y : {1.0, 10.0, 100.0, 1e3, 1e4})
    EXPECT_NEAR(c.velocity(y), shields::plain_mixing_length_velocity(y, kappa), 1e-3) << y;
  // The log law u⁺ = (1/κ) ln y⁺ + B with B = (ln 4κ − 1)/κ for the undamped mixing length.
  const double slope = (c.velocity(1e4) - c.velocity(1e3)) / std::log(10.0);
  EXPECT_NEAR(slope, 1.0 / kappa, 1e-3 / kappa);
  const double B = c.velocity(1e4) - std::log(1e4) / kappa;
  EXPECT_NEAR(B, (std::log(4.0 * kappa) - 1.0) / kappa, 2e-3);
  // Above the column the closed-form extension continues the same profile.
  EXPECT_NEAR(c.velocity(5e4), shields::plain_mixing_length_velocity(5e4, kappa), 1e-3);
}

TEST(FluidColumn, VanDriestDampingGivesTheSmoothWallLogLaw) {
  const double kappa = 0.41;
  FluidColumnParams p = column(0.25, 40000, 1.0, kappa);
  p.density = 1.0;
  p.mixing = MixingLength::VanDriest;
  FluidColumn c(p);
  c.begin_grains();
  c.finish_solid();
  c.solve(1.0);
  const double slope = (c.velocity(5e3) - c.velocity(5e2)) / std::log(10.0);
  EXPECT_NEAR(slope, 1.0 / kappa, 2e-3 / kappa);
  // Smooth-wall intercept: B ≈ 5.0-5.5 for A⁺ = 26 (van Driest 1956; Pope, Turbulent Flows §7.1).
  const double B = c.velocity(5e3) - std::log(5e3) / kappa;
  EXPECT_GT(B, 4.9);
  EXPECT_LT(B, 5.6);
  EXPECT_NEAR(c.velocity(2.0), 2.0, 0.01);  // viscous sublayer u⁺ = y⁺
}

TEST(FluidColumn, SolidFractionConservesGrainArea) {
  FluidColumn c(column(0.1, 100, 0.01));
  c.begin_grains();
  c.add_solid(3.37, 0.7);
  c.finish_solid();
  double area = 0;
  for (double f : c.cell_solid_fraction()) area += f * 10 * 0.1;
  EXPECT_NEAR(area, std::numbers::pi * 0.49, 1e-13);
  EXPECT_EQ(c.solid_fraction(2.55), 0.0);
  EXPECT_GT(c.solid_fraction(3.37), 0.0);
  // Square lattice of disks of diameter 1 with spacing 1: the layer fraction averages to π/4.
  FluidColumn d(column(0.1, 100, 0.01));
  add_bed(d, 6.0, 0, 1.0);
  double mean = 0;
  for (std::size_t k = 0; k < 60; ++k) mean += d.cell_solid_fraction()[k] / 60;
  EXPECT_NEAR(mean, std::numbers::pi / 4, 1e-12);
}

TEST(FluidColumn, MomentumBudgetHoldsAtEveryHeight) {
  FluidColumn c(column(0.1, 300, 0.01));
  add_bed(c, 8.0, 40, 0.8);
  const double tau = 0.4;
  const int iterations = c.solve(tau);
  EXPECT_GT(iterations, 0);
  for (std::size_t k = 0; k < 300; ++k)
    EXPECT_NEAR(c.fluid_stress(k) + c.grain_stress_above(k + 1), tau, 1e-11) << k;
  // The fluid gives the grains what they take: Σ_k F_k = Σ_i b_i (u(y_i) − v_i) / W.
  double taken = 0;
  for (double y = 0.5; y < 8.0; y += 1.0) taken += 10 * 0.8 * c.velocity(y) / 10;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(8.5, 14.0);
  for (int i = 0; i < 40; ++i) taken += 0.8 * (c.velocity(U(rng)) - 2.0) / 10;
  EXPECT_NEAR(c.grain_stress_above(0), taken, 1e-12);
  // The wall takes the rest: τ = Σ F + τ_f(0) within the bottom half cell.
  EXPECT_NEAR(c.grain_stress_above(1) + c.fluid_stress(0), tau, 1e-11);
}

TEST(FluidColumn, StaticBedDampsTheFlowAndTakesTheStressAtItsSurface) {
  FluidColumn c(column(0.05, 600, 0.01));
  add_bed(c, 10.0, 0, 2.0);
  const double tau = 0.5;
  c.solve(tau);
  // Above the top grain (y = 9.5 + 0.5) the fluid carries all of τ.
  EXPECT_NEAR(c.fluid_stress(static_cast<std::size_t>(10.05 / 0.05)), tau, 1e-12);
  // Inside the bed u decays: a few Brinkman lengths down it is a tiny fraction of its surface
  // value, and the fluid stress there has gone to the grains.
  const double u_surface = c.velocity(10.0);
  EXPECT_GT(u_surface, 0.0);
  EXPECT_LT(c.velocity(7.0), 1e-3 * u_surface);
  EXPECT_LT(c.velocity(4.0), 1e-8 * u_surface);
  EXPECT_LT(std::abs(c.fluid_stress(static_cast<std::size_t>(5.0 / 0.05))), 1e-6 * tau);
  for (double y = 4.0; y < 10.0; y += 0.5) EXPECT_LE(c.velocity(y), c.velocity(y + 0.5)) << y;
}

TEST(FluidColumn, WarmAndColdStartsReachTheSameSolution) {
  FluidColumn cold(column(0.1, 300, 0.01));
  add_bed(cold, 8.0, 40, 0.8);
  cold.solve(0.4);
  FluidColumn warm(column(0.1, 300, 0.01));
  add_bed(warm, 8.0, 40, 0.8);
  warm.solve(0.2);
  warm.solve(0.4);
  for (double y = 0.3; y < 30; y += 0.7)
    EXPECT_NEAR(warm.velocity(y), cold.velocity(y), 1e-11 * (1 + cold.velocity(y))) << y;
  // With the drag fixed at the solution's value the closed form gives the same profile back.
  std::vector<double> stress(300);
  for (std::size_t k = 0; k < 300; ++k) stress[k] = 0.4 - cold.grain_stress_above(k + 1);
  FluidColumn closed(column(0.1, 300, 0.01));
  add_bed(closed, 8.0, 40, 0.8);  // the same φ, so the same mixing length
  closed.solve(0.0);
  closed.integrate_given_stress(stress);
  for (double y = 0.3; y < 30; y += 0.7)
    EXPECT_NEAR(closed.velocity(y), cold.velocity(y), 1e-9 * (1 + cold.velocity(y))) << y;
}

TEST(FluidColumn, RestoreGivesTheSameBits) {
  FluidColumn a(column(0.1, 300, 0.01));
  add_bed(a, 8.0, 40, 0.8);
  a.solve(0.4);
  FluidColumn b(column(0.1, 300, 0.01));
  b.restore(a.face_velocity(), a.cell_solid_fraction(), a.face_drag(), 0.4);
  for (double y = 0.3; y < 60; y += 0.7) EXPECT_EQ(a.velocity(y), b.velocity(y));
  for (std::size_t k = 0; k < 300; ++k) EXPECT_EQ(a.fluid_stress(k), b.fluid_stress(k));
  EXPECT_THROW(b.restore({1.0}, {}, {}, 0.4), std::exception);
}
