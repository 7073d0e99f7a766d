// The Simulation (engine/simulation.hpp): construction of a bed over its force field, and the
// run's interface over its back end (engine/backend.hpp), which runs the steps and the passes.
#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"

#include <variant>

#include "shields/base/error.hpp"

namespace shields {

Simulation::Simulation(const Model& model, State initial, std::int64_t step,
                       const std::vector<KeyedContact>& history)
    : StepData(model, std::move(initial), step) {
  setup_bed();
  choose_backend(effective_threads(requested_threads_));
  on_backend([&](auto& backend) {
    backend.rebuild_list(*this, true);
    if (ff_.frictional) backend.take_springs(*this, history);
  });
  compute_forces();
  if (ff_.lazy_phi) lazy_.evaluate_all(bed_.state, bed_.phi.data(), ff_.lazy_geometry());
  if (ff_.coupled) update_fluid_column();
  start_eddies();
  update_fluid_velocity();
  measure();
}

Simulation::Simulation(const Model& model, State internal_state, std::vector<double> list_x,
                       std::vector<double> list_y, std::int64_t step,
                       const std::vector<KeyedContact>& history)
    : StepData(model, std::move(internal_state), step) {
  setup_bed();
  // The list is rebuilt from the positions it was built at, in the same order: the same list, so
  // the same summation order and the same bits as the uninterrupted run (on the host, before the
  // back end's first call).
  choose_backend(effective_threads(requested_threads_));
  build_lists(*this, list_x, list_y, threads());
  if (ff_.frictional) on_backend([&](auto& backend) { backend.take_springs(*this, history); });
  compute_forces();
  if (ff_.lazy_phi) lazy_.evaluate_all(bed_.state, bed_.phi.data(), ff_.lazy_geometry());
  start_eddies();  // a checkpoint's eddies replace them (restore_eddies)
  update_fluid_velocity();
  measure();
}

// The parts of the run that follow the bed (the force field is made before it): the φ cache,
// spins and torques, the fluid column, the integrator's passes, the per-grain arrays.
void Simulation::setup_bed() {
  if (ff_.lazy_phi) lazy_.configure(model_.phi_tolerance, ff_.lazy_geometry());
  setup_friction();
  setup_fluid();
  select_laws();
  const std::size_t n = bed_.state.size();
  bed_.fx.assign(n, 0.0);
  bed_.fy.assign(n, 0.0);
  bed_.phi.assign(n, 0.0);
  bed_.fluid_u.assign(n, 0.0);
  bed_.hindrance.assign(n, 1.0);
  bed_.accel2.assign(n, 0.0);
  if (model_.turbulence.on) {
    bed_.fluct_x.assign(n, 0.0);
    bed_.fluct_y.assign(n, 0.0);
  }
}

void Simulation::set_gravity(double g) {
  gravity_ = g;
  compute_forces();
  measure();
}

void Simulation::set_theta(double theta) {
  drive_ = model_.drive_at(theta);
  if (ff_.coupled) update_fluid_column();
  update_fluid_velocity();
  measure();
}

void Simulation::restore_phi_cache(std::vector<double> phi, std::vector<double> bounds,
                                   std::int64_t full_steps_left, std::int64_t backoff) {
  if (!ff_.lazy_phi) return;
  bed_.phi = std::move(phi);
  lazy_.set_bounds(std::move(bounds));
  lazy_.set_mode(full_steps_left, backoff);
  update_fluid_velocity();
  measure();
}

void Simulation::compute_forces() {
  phi_current_ = false;
  on_backend([this](auto& backend) { backend.forces(*this); });
  if (has_custom_force()) add_custom_force(*this, 0, bed_.state.size());
}

void Simulation::set_custom_force(std::vector<double> fx, std::vector<double> fy) {
  const std::size_t n = bed_.state.size();
  if (!fx.empty() && (fx.size() != n || fy.size() != n))
    throw Error("set_custom_force: one force per grain");
  if (!has_custom_force()) {  // the force now is the pass's own
    pass_fx_ = bed_.fx;
    pass_fy_ = bed_.fy;
  }
  custom_fx_ = std::move(fx);
  custom_fy_ = std::move(fy);
  for (std::size_t i = 0; i < n; ++i) {
    bed_.fx[i] = has_custom_force() ? pass_fx_[i] + custom_fx_[i] : pass_fx_[i];
    bed_.fy[i] = has_custom_force() ? pass_fy_[i] + custom_fy_[i] : pass_fy_[i];
  }
  if (!has_custom_force()) pass_fx_.clear(), pass_fy_.clear();
  measure();
}

const std::vector<double>& Simulation::phi() {
  sync();
  return on_backend([this](auto& backend) -> const std::vector<double>& {
    return backend.phi(*this);
  });
}

const std::vector<double>& Simulation::fluid_velocity() {
  sync();
  return bed_.fluid_u;
}

void StepData::update_fluid_velocity() {
  const double v0 = drive_.v0;
  std::visit(
      [&](const auto& f) {
        if constexpr (kernels::is_coupled_fluid<std::decay_t<decltype(f)>>) {
          fluid_velocity_from_column();
          return;
        } else if (!ff_.phi_every_step) {
          // The law does not depend on φ here (e.g. b = 0): f is the same for every grain.
          std::fill(bed_.fluid_u.begin(), bed_.fluid_u.end(), v0 * f(0.5));
          return;
        }
        else for (std::size_t i = 0; i < bed_.state.size(); ++i) bed_.fluid_u[i] = v0 * f(bed_.phi[i]);
      },
      model_.fluid_profile);
  if (model_.turbulence.on) refresh_fluctuations();
}

double Simulation::drag_force_x(std::size_t i) const {
  sync();
  const int s = bed_.state.species[i];
  double wx = bed_.fluid_u[i] - bed_.state.vx[i], wy = -bed_.state.vy[i];
  if (model_.turbulence.on) {
    wx = bed_.fluid_u[i] + bed_.fluct_x[i] - bed_.state.vx[i];
    wy = bed_.fluct_y[i] - bed_.state.vy[i];
  }
  return std::visit(
      [&](const auto& drag) {
        return ff_.drag[s] * drag.factor(s, wx * wx + wy * wy) * bed_.hindrance[i] * wx;
      },
      model_.drag_law);
}

// The observables of the current state (threaded: block by block, as in a step).
void Simulation::measure() {
  on_backend([this](auto& backend) { backend.measure(*this); });
}

// One step (header): the back end runs it whole (engine/backend.hpp).
void Simulation::step() {
  on_backend([this](auto& backend) { backend.step(*this, model_.dt); });
}

double Simulation::potential_energy() const {
  sync();
  return on_backend([this](const auto& backend) { return backend.potential_energy(*this); });
}

std::vector<GrainMoment> Simulation::grain_moments() const {
  sync();
  return on_backend([this](const auto& backend) { return backend.grain_moments(*this); });
}

}  // namespace shields
