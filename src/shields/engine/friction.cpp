// Tangential friction and rotation of the Simulation (docs/model.md, "Friction"): the laws per
// contact type, the tangential evaluator of the force pass, and the springs' energy and keyed form.
#include <cmath>

#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"
#include "shields/kernels/contact.hpp"

namespace shields {

void Simulation::setup_friction() {
  frictional_ = model_.frictional();
  wall_coulomb_ = model_.wall_friction == WallFriction::Coulomb;
  wall_pins_ = !wall_coulomb_;
  spin_ = frictional_ || wall_coulomb_;
  const std::size_t n = state_.size();
  // The frictionless model has no rotation: a state from a frictional run loses its spins.
  if (state_.omega.size() != n || !frictional_) state_.omega.assign(n, 0.0);
  torque_.assign(frictional_ ? n : 0, 0.0);
  const double K = model_.stiffness, ratio = model_.tangential_stiffness_ratio;
  for (int s = 0; s < 2; ++s) {
    inertia_[s] = kernels::disk_inertia(mass_[s], diameter_[s]);
    inv_inertia_[s] = 1.0 / inertia_[s];
  }
  for (int si = 0; si < 2; ++si) {
    for (int sj = 0; sj < 2; ++sj) {
      const int p = si * 2 + sj;
      // Normal stiffness K / D_ij (F = K (1 - r/D_ij)); a disk touched at its rim has
      // 1/m + (d/2)²/I = 3/m.
      const double kt = ratio * K / contact_.d[p];
      const double inv_mt = 3.0 * inv_mass_[si] + 3.0 * inv_mass_[sj];
      pair_law_[p] = {kt, kernels::tangential_damping(model_.tangential_damping, kt, inv_mt),
                      model_.friction};
      arm_fraction_[p] = diameter_[si] / (diameter_[si] + diameter_[sj]);
    }
    // The wall: normal stiffness 2K / D_i (F = K (1 - 2y/D_i)), an immovable partner.
    const double kt = ratio * 2.0 * K / diameter_[si];
    wall_law_[si] = {kt,
                     kernels::tangential_damping(model_.tangential_damping, kt, 3.0 * inv_mass_[si]),
                     model_.friction};
  }
}

kernels::TangentialContact Simulation::tangential_contact() const {
  kernels::TangentialContact t;
  t.vx = state_.vx.data();
  t.vy = state_.vy.data();
  t.omega = state_.omega.data();
  // Written only by the force pass (kAdvance), which runs in the non-const step.
  t.history = const_cast<kernels::TangentialHistory*>(history_.pairs());
  t.dt = history_dt_;
  t.K = contact_.K;
  for (int p = 0; p < 4; ++p) {
    t.d[p] = contact_.d[p];
    t.d2[p] = contact_.d2[p];
    t.arm[p] = arm_fraction_[p];
    t.law[p] = pair_law_[p];
  }
  return t;
}

std::vector<KeyedContact> Simulation::keyed_history() const {
  if (!frictional_) return {};
  return history_.to_keyed(list_, state_.id);
}

// The tangential law's share of potential_energy(): its springs and the Coulomb wall's.
double Simulation::tangential_energy() const {
  if (!frictional_) return 0.0;
  const GrainTerms<true> terms{*this};
  EnergyPass pass{terms, std::tuple{tangential_contact()}};
  for_each_row(pair_source(), 0, state_.size(), pass);
  return pass.total();
}

}  // namespace shields
