// The two-way coupled fluid of the Simulation (docs/model.md, "Coupled fluid"): the column
// (engine/fluid_column.hpp) takes the grains' solid fraction and drag, and the grains feel its
// u(y) at their height in every step (StepData::second_half_rows).
#include <chrono>

#include "shields/engine/simulation.hpp"

namespace shields {

void Simulation::setup_fluid() {
  if (!ff_.coupled) return;
  const CoupledFluid& f = model_.fluid;
  FluidColumnParams p;
  p.spacing = f.spacing;
  p.cells = static_cast<std::size_t>(f.cells);
  p.density = f.density;
  p.viscosity = f.viscosity;
  p.kappa = f.kappa;
  p.phi_max = f.phi_max;
  p.mixing = f.van_driest ? MixingLength::VanDriest : MixingLength::Plain;
  p.van_driest_a = f.van_driest_a;
  p.width = bed_.state.width;
  column_ = FluidColumn(p);
}

void StepData::update_fluid_column() {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = bed_.state.size();
  const double* y = bed_.state.y.data();
  const double* vx = bed_.state.vx.data();
  const double* vy = bed_.state.vy.data();
  const std::uint8_t* sp = bed_.state.species.data();
  column_.begin_grains();
  for (std::size_t i = 0; i < n; ++i) column_.add_solid(y[i], 0.5 * ff_.diameter[sp[i]]);
  column_.finish_solid();
  // Each grain's drag, linear in u at its present slip (exact for the linear law).
  std::visit(
      [&](const auto& drag) {
        for (std::size_t i = 0; i < n; ++i) {
          const int s = sp[i];
          double wx = column_.velocity(y[i]) - vx[i], wy = -vy[i], v = vx[i];
          if (model_.turbulence.on) {
            // The drag toward u + u'_x: the column takes −b (u + u'_x − v_x).
            wx = column_.velocity(y[i]) + bed_.fluct_x[i] - vx[i];
            wy = bed_.fluct_y[i] - vy[i];
            v = vx[i] - bed_.fluct_x[i];
          }
          const double b = ff_.drag[s] * drag.factor(s, wx * wx + wy * wy) *
                           drag.hindrance(column_.solid_fraction(y[i]));
          column_.add_drag(y[i], b, v);
        }
      },
      model_.drag_law);
  column_.solve(drive_.fluid_stress);
  fluid_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++fluid_updates_;
}

void StepData::fluid_velocity_from_column() {
  const std::size_t n = bed_.state.size();
  const double* y = bed_.state.y.data();
  for (std::size_t i = 0; i < n; ++i) bed_.fluid_u[i] = column_.velocity(y[i]);
  if (!ff_.hindered) return;
  std::visit(
      [&](const auto& drag) {
        for (std::size_t i = 0; i < n; ++i)
          bed_.hindrance[i] = drag.hindrance(column_.solid_fraction(y[i]));
      },
      model_.drag_law);
}

bool StepData::fluid_update_after_step() {
  if (bed_.step % model_.fluid.update_interval != 0) return false;
  update_fluid_column();
  fluid_velocity_from_column();
  if (model_.turbulence.on) refresh_fluctuations();  // σ_i of the new column
  return true;
}

void Simulation::restore_fluid(std::vector<double> u, std::vector<double> phi,
                               std::vector<double> drag, double tau) {
  column_.restore(std::move(u), std::move(phi), std::move(drag), tau);
  fluid_velocity_from_column();
  if (model_.turbulence.on) refresh_fluctuations();
  measure();
}

}  // namespace shields
