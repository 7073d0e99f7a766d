// The turbulent velocity fluctuations of the Simulation (docs/model.md "Turbulent fluctuations";
// the eddies: engine/eddies.hpp). Grain i is dragged toward u_i x̂ + u'_i, u'_i = σ_i ξ_i, in both
// O(dt/2) steps of the splitting (engine/integrator.cpp), with ξ_i held for an eddy's lifetime.
#include "shields/engine/simulation.hpp"

namespace shields {

// σ_i: I u_i for the prescribed profiles; c ℓ_m |du/dy| of the coupled column at the grain.
double StepData::eddy_sigma(double y, double u) const {
  const Turbulence& t = model_.turbulence;
  if (!ff_.coupled) return t.intensity * u;
  double shear, mixing;
  column_.shear_at(y, shear, mixing);
  return t.stress_factor * mixing * shear;
}

// τ_e for the prescribed profiles; ℓ_m/σ_i = 1/(c |du/dy|) for the coupled fluid, at most
// turbulence.max_lifetime (where the shear vanishes).
double StepData::eddy_lifetime(std::size_t i) const {
  const Turbulence& t = model_.turbulence;
  if (!ff_.coupled) return t.lifetime;
  double shear, mixing;
  column_.shear_at(bed_.state.y[i], shear, mixing);
  const double rate = t.stress_factor * shear;
  return rate * t.max_lifetime > 1.0 ? 1.0 / rate : t.max_lifetime;
}

void Simulation::start_eddies() {
  if (!model_.turbulence.on) return;
  eddies_ = Eddies(model_.seed);
  eddies_.start(bed_.state.id, time(), [this](std::size_t i) { return eddy_lifetime(i); });
}

// The other grains' u'_i are those of the last second half (or refresh), at the same σ_i.
void StepData::renew_eddies() {
  eddies_.renew(
      bed_.state.id, time(), [this](std::size_t i) { return eddy_lifetime(i); },
      [this](std::size_t i) { refresh_fluctuation(i); });
}

void StepData::refresh_fluctuation(std::size_t i) {
  const double sigma = eddy_sigma(bed_.state.y[i], bed_.fluid_u[i]);
  bed_.fluct_x[i] = sigma * eddies_.xi_x()[i];
  bed_.fluct_y[i] = sigma * eddies_.xi_y()[i];
}

void StepData::refresh_fluctuations() {
  const std::size_t n = bed_.state.size();
  if (eddies_.index().size() != n) return;  // the constructor starts them after its first sort
  for (std::size_t i = 0; i < n; ++i) refresh_fluctuation(i);
}

void Simulation::restore_eddies(std::vector<std::int64_t> index, std::vector<double> end) {
  eddies_.restore(bed_.state.id, std::move(index), std::move(end));
  refresh_fluctuations();
  measure();
}

void Simulation::take_eddies_of(const Simulation& other) {
  const Eddies* e = other.eddies();
  if (!model_.turbulence.on || !e) return;
  const auto rows = rows_of_same_grains(other.state(), bed_.state);
  std::vector<std::int64_t> index(rows.size());
  std::vector<double> end(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    index[k] = e->index()[rows[k]];
    end[k] = e->end()[rows[k]];
  }
  restore_eddies(std::move(index), std::move(end));
}

}  // namespace shields
