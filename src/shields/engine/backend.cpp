// Which back end a Simulation runs on (engine/backend.hpp), what the host back ends share (the
// whole step, and the host passes over the rows they run on) and the serial back end.
#include <algorithm>
#include <cstdlib>

#include "shields/engine/backend.hpp"
#include "shields/engine/simulation.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shields {

int Simulation::default_threads() {
  // Threads are opt-in: SHIELDS_THREADS, else OMP_NUM_THREADS when it is set explicitly (then
  // omp_get_max_threads(), which follows it), else one. Several runs often share the machine (the
  // sweep driver runs one per core), and libgomp's spinning waits make an oversubscribed threaded
  // run several times slower than a serial one (docs/performance.md).
  static const int t = [] {
    auto positive = [](const char* e) -> long {
      if (!e) return 0;
      char* end = nullptr;
      const long v = std::strtol(e, &end, 10);
      return end != e && (*end == '\0' || *end == ',') && v > 0 ? v : 0;
    };
    if (const long v = positive(std::getenv("SHIELDS_THREADS")))
      return static_cast<int>(std::min<long>(v, max_threads));
#ifdef _OPENMP
    if (positive(std::getenv("OMP_NUM_THREADS")))
      return std::clamp(omp_get_max_threads(), 1, max_threads);
#endif
    return 1;
  }();
  return t;
}

int Simulation::effective_threads(int requested) const {
  int eff = requested > 0 ? requested : default_threads();
#ifndef _OPENMP
  eff = 1;
#endif
  const std::size_t n = bed_.state.size();
  if (n < parallel_min_n) return 1;
  // At least ~1000 grains a block: below that the spill and the fork cost more than they save.
  const std::size_t cap = std::min<std::size_t>(max_threads, std::max<std::size_t>(1, n / 1000));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(eff, 1)), cap));
}

void Simulation::choose_backend(int threads) {
  if (reference_) backend_.emplace<ReferenceBackend>(static_cast<const StepData&>(*this));
  else if (threads > 1) backend_.emplace<ThreadedBackend>(threads);
  else backend_.emplace<SerialBackend>();
  lazy_.set_threads(threads);
}

void Simulation::set_threads(int t) {
  requested_threads_ = t > 0 ? t : 0;
  const int eff = effective_threads(requested_threads_);
  if (eff == threads()) return;
  choose_backend(eff);
  recompute_for_backend();
}

// Forces, φ and observables as a run on this back end from the start would have them, so that a
// restored run that sets its count after construction continues bit for bit.
void Simulation::recompute_for_backend() {
  compute_forces();
  update_fluid_velocity();
  measure();
}

void Simulation::use_reference_backend() {
  // The springs go to the reference's rows through their keyed form.
  const std::vector<KeyedContact> keyed = keyed_history();
  reference_ = true;
  choose_backend(1);
  if (ff_.frictional) on_backend([&](auto& backend) { backend.take_springs(*this, keyed); });
  recompute_for_backend();
}

// One whole step (engine/simulation.hpp's splitting) from the back end's passes: the eddies'
// renewal, the first half, the list rebuilt where a grain moved too far, the force pass with the
// springs advancing by dt (docs/model.md, "Friction") and the second half, then the coupled
// fluid's column where its update is due.
template <class Self>
void HostBackend<Self>::step(StepData& sim, double dt) {
  if (sim.model_.turbulence.on) sim.renew_eddies();
  if (self().first_half(sim, dt)) self().rebuild_list(sim, true);
  sim.history_dt_ = dt;
  self().forces_and_second_half(sim, dt);
  sim.history_dt_ = 0;
  ++sim.bed_.step;
  if (sim.ff_.coupled && sim.fluid_update_after_step()) self().measure(sim);
}

// The springs go through their keyed form: the rows and the grains' order change.
template <class Self>
void HostBackend<Self>::rebuild_list(StepData& sim, bool sort) {
  std::vector<KeyedContact> keyed;
  if (sim.ff_.frictional) keyed = keyed_springs(sim);
  if (sort) sort_by_cell(sim, self().threads());
  build_lists(sim, sim.bed_.state.x, sim.bed_.state.y, self().threads());
  if (sim.ff_.frictional) take_springs(sim, keyed);
}

template <class Self>
void HostBackend<Self>::advance_phi(StepData& sim, double dt) {
  advance_lazy_phi(sim, dt);
}

template <class Self>
const std::vector<double>& HostBackend<Self>::phi(StepData& sim) {
  return phi_on_demand(sim);
}

template <class Self>
double HostBackend<Self>::potential_energy(const StepData& sim) const {
  return energy_over(sim, self().pair_rows(sim));
}

template <class Self>
double HostBackend<Self>::tangential_energy(const StepData& sim) const {
  return tangential_energy_over(sim, self().pair_rows(sim));
}

template <class Self>
std::vector<GrainMoment> HostBackend<Self>::grain_moments(const StepData& sim) const {
  return moments_over(sim, self().pair_rows(sim));
}

template <class Self>
std::vector<KeyedContact> HostBackend<Self>::keyed_springs(const StepData& sim) const {
  return sim.bed_.history.to_keyed(self().spring_rows(sim), sim.bed_.state.id);
}

template <class Self>
void HostBackend<Self>::take_springs(StepData& sim, const std::vector<KeyedContact>& keyed) {
  sim.bed_.history.from_keyed(keyed, self().spring_rows(sim), sim.bed_.state.id);
}

template <class Self>
PairSource HostBackend<Self>::pair_rows(const StepData& sim) const {
  return sim.pair_source();
}

template <class Self>
SlotRows HostBackend<Self>::spring_rows(const StepData& sim) const {
  return sim.list_;
}

template <class Self>
bool OneThread<Self>::first_half(StepData& sim, double dt) {
  const bool have_ref = sim.list_.x_ref().size() == sim.bed_.state.size();
  const double d2max = sim.first_half_(sim, 0, sim.bed_.state.size(), dt, have_ref);
  return !have_ref || list_outdated(sim, d2max);
}

template <class Self>
void OneThread<Self>::forces_and_second_half(StepData& sim, double dt) {
  sim.phi_current_ = false;
  this->self().forces(sim);
  if (sim.has_custom_force()) add_custom_force(sim, 0, sim.bed_.state.size());
  if (sim.ff_.lazy_phi) this->self().advance_phi(sim, dt);
  BlockSums p;
  sim.second_half_(sim, 0, sim.bed_.state.size(), dt, p);
  combine_observables(sim, &p, 1);
}

template <class Self>
void OneThread<Self>::measure(StepData& sim) {
  BlockSums p;
  sim.measure_rows_(sim, 0, sim.bed_.state.size(), p);
  combine_observables(sim, &p, 1);
}

void SerialBackend::forces(StepData& sim) { serial_force_pass(sim); }

template class HostBackend<SerialBackend>;
template class HostBackend<ThreadedBackend>;
template class HostBackend<ReferenceBackend>;
template class OneThread<SerialBackend>;
template class OneThread<ReferenceBackend>;

}  // namespace shields
