// Which back end a Simulation runs on (engine/backend.hpp), and the serial back end.
#include <algorithm>
#include <cstdlib>

#include "shields/engine/backend.hpp"
#include "shields/engine/simulation.hpp"
#include "shields/base/error.hpp"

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
  if (reference_) backend_.emplace<ReferenceBackend>();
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
  if (ff_.frictional || ff_.wall_coulomb)
    throw Error("the reference back end keeps no contact springs: frictionless models only");
  reference_ = true;
  choose_backend(1);
  recompute_for_backend();
}

void SerialBackend::forces(StepData& sim) { sim.serial_forces_dispatch(); }

bool SerialBackend::first_half(StepData& sim, double dt) {
  const bool have_ref = sim.list_.x_ref().size() == sim.bed_.state.size();
  const double d2max = sim.first_half_(sim, 0, sim.bed_.state.size(), dt, have_ref);
  return !have_ref || list_outdated(sim, d2max);
}

void SerialBackend::forces_and_second_half(StepData& sim, double dt) {
  sim.phi_current_ = false;
  forces(sim);
  serial_after_forces(sim, dt);
}

void serial_after_forces(StepData& sim, double dt) {
  if (sim.has_custom_force()) sim.add_custom_force(0, sim.bed_.state.size());
  if (sim.ff_.lazy_phi) sim.advance_phi(dt);
  BlockSums p;
  sim.second_half_(sim, 0, sim.bed_.state.size(), dt, p);
  combine_observables(sim, &p, 1);
}

void SerialBackend::measure(StepData& sim) {
  BlockSums p;
  sim.measure_rows_(sim, 0, sim.bed_.state.size(), p);
  combine_observables(sim, &p, 1);
}

}  // namespace shields
