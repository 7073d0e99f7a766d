// Tangential friction and rotation of the Simulation (docs/model.md, "Friction"): the bed's spins
// and torques, the tangential law over its springs, and the springs' energy and keyed form.
#include <cmath>

#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"
#include "shields/kernels/contact.hpp"

namespace shields {

// The bed's side of friction (the laws are the force field's, engine/force_field.cpp).
void Simulation::setup_friction() {
  const std::size_t n = bed_.state.size();
  // The frictionless model has no rotation: a state from a frictional run loses its spins.
  if (bed_.state.omega.size() != n || !ff_.frictional) bed_.state.omega.assign(n, 0.0);
  bed_.torque.assign(ff_.frictional ? n : 0, 0.0);
}

kernels::TangentialContact StepData::tangential_contact() const {
  kernels::TangentialContact t;
  t.vx = bed_.state.vx.data();
  t.vy = bed_.state.vy.data();
  t.omega = bed_.state.omega.data();
  t.history = bed_.history.pairs();  // read only: the force pass sets `advance` (advancing)
  t.dt = history_dt_;
  t.K = ff_.contact.K;
  for (int p = 0; p < 4; ++p) {
    t.d[p] = ff_.contact.d[p];
    t.d2[p] = ff_.contact.d2[p];
    t.arm[p] = ff_.contact.arm[p];
    t.law[p] = ff_.pair_law[p];
  }
  return t;
}

kernels::CoulombWall StepData::coulomb_wall() const {
  kernels::CoulombWall w;
  w.vx = bed_.state.vx.data();
  w.vy = bed_.state.vy.data();
  w.omega = bed_.state.omega.data();
  w.history = bed_.history.walls();
  w.dt = history_dt_;
  w.K = ff_.contact.K;
  for (int s = 0; s < 2; ++s) {
    w.d[s] = ff_.diameter[s];
    w.law[s] = ff_.wall_law[s];
  }
  return w;
}

// The force pass of a step writes the springs (kAdvance): the stores made writable here alone.
void StepData::make_advancing(kernels::TangentialContact& law) {
  law.advance = bed_.history.pairs();
}
void StepData::make_advancing(kernels::CoulombWall& law) { law.advance = bed_.history.walls(); }

// The springs as the back end keeps them (on the rows of its passes), by grain ids.
std::vector<KeyedContact> Simulation::keyed_history() const {
  if (!ff_.frictional) return {};
  sync();
  return on_backend([this](const auto& backend) { return backend.keyed_springs(*this); });
}

double Simulation::tangential_energy() const {
  sync();
  return on_backend([this](const auto& backend) { return backend.tangential_energy(*this); });
}

// The tangential law's share of the potential energy over the rows of `src`: its springs and the
// Coulomb wall's.
double tangential_energy_over(const StepData& d, const PairSource& src) {
  if (!d.ff_.frictional) return 0.0;
  const auto sum = [&](auto pass) {
    for_each_row(src, 0, d.bed_.state.size(), pass);
    return pass.total();
  };
  const double* y = d.bed_.state.y.data();
  const std::uint8_t* species = d.bed_.state.species.data();
  if (d.ff_.wall_coulomb)
    return sum(EnergyPass{std::tuple{d.tangential_contact(), d.coulomb_wall()}, y, species});
  return sum(EnergyPass{std::tuple{d.tangential_contact()}, y, species});
}

}  // namespace shields
