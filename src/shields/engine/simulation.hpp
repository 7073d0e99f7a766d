#pragma once
// Simulation: one bed and the engine that advances it (docs/model.md §3-§5, "The engine's
// parts"), in the parts OpenMM gives a simulation: the force field (engine/force_field.hpp: the
// laws and tables, made from the const Model), the per-run drive (Θ, v0: model/model.hpp Drive,
// changed by set_theta), the bed state (positions, velocities, spins, contact springs), the
// integrator (the splitting below, engine/integrator.cpp; the fluid coupling,
// engine/fluid_coupling.cpp) and the back end that executes whole steps and the passes
// (engine/backend.hpp: serial, threaded or the reference). What a back end may touch, and the
// passes it runs, are the private base StepData (engine/step_data.hpp); the Simulation adds the
// run's interface on top, and syncs the back end before every host read of the bed.
//
// One step (Strang splitting, second order and time-reversible for the conservative part):
//   O(dt/2)  drag relaxation of v toward the fluid velocity u (below)
//   B(dt/2)  half kick with contact + wall + gravity forces
//   A(dt)    drift
//            forces and φ_i at the new positions
//   B(dt/2)  half kick
//   O(dt/2)  drag relaxation with the new u_i = v0 f(φ_i)
// The O step solves dv/dt = (B_i/m_i) c(|u - v|) (u - v) at fixed u. The integrator asks the drag
// law (kernels/drag.hpp) whether it is linear (c = 1): then exactly, v <- u + (v - u) e^{-(B_i/m_i) h};
// otherwise with the exponential midpoint rule: w = v - u keeps its direction, its length
// follows d|w|/dt = -(B_i/m_i) c(|w|) |w|, and w <- w e^{-(B_i/m_i) c(|w*|) h} with |w*| the
// length after a first-order half step, |w| e^{-(B_i/m_i) c(|w|) h/2}: second order (local error
// O(h³)), unconditionally stable, and exact again when c is constant.
// Grains touching the wall (kernels::touches_wall) have v_x set to zero after every velocity
// update, and their horizontal acceleration counts as zero (docs/model.md §1).
//
// Where the physics lives: pair laws (kernels/pair.hpp's contract: contact, lens areas of φ,
// tangential spring, cohesion), grain laws (kernels/grain.hpp, the same contract on one grain:
// the wall, gravity, the Coulomb wall) and the integrator's per-grain operators (fluid profiles,
// drag laws) in kernels/; the one neighbour loop and the passes that consume the laws'
// contributions in engine/pair_loop.hpp; which laws run in engine/simulation_passes.hpp.
#include <array>
#include <cstdint>
#include <optional>
#include <variant>
#include <tuple>
#include <type_traits>
#include <vector>

#include "shields/engine/backend.hpp"
#include "shields/engine/bed_state.hpp"
#include "shields/engine/contact_history.hpp"
#include "shields/engine/eddies.hpp"
#include "shields/engine/fluid_column.hpp"
#include "shields/engine/force_field.hpp"
#include "shields/engine/lazy_phi.hpp"
#include "shields/engine/neighbors.hpp"
#include "shields/engine/pair_loop.hpp"
#include "shields/engine/state.hpp"
#include "shields/engine/step_data.hpp"
#include "shields/kernels/contact.hpp"
#include "shields/kernels/gravity.hpp"
#include "shields/kernels/lens_phi.hpp"
#include "shields/kernels/lens_table.hpp"
#include "shields/kernels/pair_laws.hpp"
#include "shields/kernels/tangential_contact.hpp"
#include "shields/model/model.hpp"
#include "shields/model/observables.hpp"

namespace shields {

// The step's data and passes are the private base StepData (engine/step_data.hpp), all a back
// end sees.
class Simulation : private StepData {
 public:
  // A bed at step `step` (0: a new run), its grains sorted and the lists built afresh; with
  // friction, the springs of `history` (keyed by grain ids, keyed_history()) where those grains
  // are still listed (a changed state: the run's updaters, Python's set_state).
  Simulation(const Model& model, State initial, std::int64_t step = 0,
             const std::vector<KeyedContact>& history = {});
  // Restores a checkpointed simulation bit for bit: state in internal order plus the positions at
  // which the neighbour list was last built.
  // With friction, `history` is the contact history of the checkpoint (keyed_history()).
  Simulation(const Model& model, State internal_state, std::vector<double> list_x,
             std::vector<double> list_y, std::int64_t step,
             const std::vector<KeyedContact>& history = {});

  // The model as configured: it does not change during a run (its theta is model.theta).
  const Model& model() const { return model_; }
  // What drives the bed now: Θ, v0 and the coupled fluid's τ (set_theta changes it).
  const Drive& drive() const { return drive_; }
  double theta() const { return drive_.theta; }
  const State& state() const {  // internal order
    sync();
    return bed_.state;
  }
  using StepData::time;
  std::int64_t step_count() const { return bed_.step; }
  const StepObservables& observables() const { return obs_; }
  bool at_rest() const {
    return obs_.a_max < model_.a_thresh && obs_.max_speed < model_.v_thresh;
  }

  void step();
  void set_theta(double theta);

  // φ_i, fluid velocity u_i = v0 f(φ_i) and |a_i|² at the current positions (internal order).
  // φ is kept current every step when the fluid law needs it; otherwise it is computed on demand.
  // With model.phi_tolerance > 0, phi() is the exact φ (on demand) and fluid_velocity() the u_i
  // the drag uses, from the φ_i of each grain's last evaluation (drag_phi(), engine/lazy_phi.hpp).
  const std::vector<double>& phi();
  const std::vector<double>& fluid_velocity();
  // φ only where it changes (model.phi_tolerance > 0, engine/lazy_phi.hpp): the φ_i the drag
  // uses, within the tolerance of phi(); null cache and phi() itself otherwise.
  const LazyPhi* phi_cache() const {
    sync();
    return ff_.lazy_phi ? &lazy_ : nullptr;
  }
  const std::vector<double>& drag_phi() { return ff_.lazy_phi ? cached_phi() : phi(); }
  const std::vector<double>& cached_phi() const {  // with phi_cache() only
    sync();
    return bed_.phi;
  }
  // Restores the φ_i, bounds and mode of a checkpoint (internal order) and the u_i from them.
  void restore_phi_cache(std::vector<double> phi, std::vector<double> bounds,
                         std::int64_t full_steps_left, std::int64_t backoff);
  const std::vector<double>& accel2() const { return synced(bed_.accel2); }
  const std::vector<double>& force_x() const { return synced(bed_.fx); }  // contact + wall + gravity
  const std::vector<double>& force_y() const { return synced(bed_.fy); }
  const std::vector<double>& torque() const { return synced(bed_.torque); }  // empty without friction
  // Tangential springs of the touching contacts, keyed by grain ids (checkpoints).
  std::vector<KeyedContact> keyed_history() const;
  // Σ ½ k_t ξ² over the contacts (part of potential_energy()).
  double tangential_energy() const;
  // Horizontal fluid (drag) force on grain i by the model's drag law: B_i c h (u_i - v_i), h the
  // hindrance of a hindered Dallavalle drag in the coupled fluid (else 1).
  double drag_force_x(std::size_t i) const;

  // The coupled fluid (model.fluid_profile = "mixing_length"; engine/fluid_coupling.cpp): the
  // column, solved at construction, on every change of Θ and after every fluid.update_interval-th
  // step from the grains' solid fraction and drag; null for the other fluid laws.
  const FluidColumn* fluid_column() const {
    sync();
    return ff_.coupled ? &column_ : nullptr;
  }
  // Restores the column of a checkpoint (FluidColumn::restore) and the grains' u_i from it.
  void restore_fluid(std::vector<double> u, std::vector<double> phi, std::vector<double> drag,
                     double tau);
  // Turbulent velocity fluctuations (turbulence.fluctuations = "random_walk", engine/eddies.hpp):
  // the eddies (null when off), the fluctuation u'_i = σ_i ξ_i each grain is dragged with now
  // (internal order; empty when off), and the eddies of a checkpoint restored.
  const Eddies* eddies() const {
    sync();
    return model_.turbulence.on ? &eddies_ : nullptr;
  }
  const std::vector<double>& fluctuation_x() const { return synced(bed_.fluct_x); }
  const std::vector<double>& fluctuation_y() const { return synced(bed_.fluct_y); }
  void restore_eddies(std::vector<std::int64_t> index, std::vector<double> end);
  // The eddies of the same grains in `other` (matched by id, any order): a changed state of the
  // same run continues its fluctuations. No-op without them.
  void take_eddies_of(const Simulation& other);
  // Wall seconds spent in column updates so far, and their number (bench).
  double fluid_seconds() const { return fluid_seconds_; }
  std::int64_t fluid_updates() const { return fluid_updates_; }

  // Contact + wall elastic energy plus gravitational energy (gravity as configured).
  double potential_energy() const;
  std::vector<GrainMoment> grain_moments() const;

  const NeighborList& neighbor_list() const {  // its build positions go into checkpoints
    sync();
    return list_;
  }
  // Whether φ uses the fast lens tables (false: the closed form; model.lens = "exact").
  bool uses_lens_tables() const { return ff_.use_lens_table; }

  // A custom force per grain (docs/python.md, "Custom forces"), internal order: added to the
  // force pass's contact + wall + gravity force after every force pass until cleared (empty
  // vectors), and at once to the force the next half kick uses; it follows its grains when the
  // list re-sorts them. Without one, the force pass is as it was (one test of an empty vector).
  void set_custom_force(std::vector<double> fx, std::vector<double> fy);
  const std::vector<double>& custom_force_x() const { return custom_fx_; }
  const std::vector<double>& custom_force_y() const { return custom_fy_; }

  // For tests: switch gravity off (its acceleration in units of g').
  void set_gravity(double g);

  // OpenMP threads within this run (docs/performance.md, "OpenMP threads"). `t` <= 0 selects the
  // default, default_threads(): the environment variable SHIELDS_THREADS (read once per process)
  // if it is a positive integer, else omp_get_max_threads() if OMP_NUM_THREADS is set, else 1
  // (threads are opt-in); 1 without OpenMP. Runs with fewer than `parallel_min_n` grains always
  // use one thread (the serial back end); at most one thread per 1000 grains. Results are bitwise
  // reproducible for a given thread count; different counts add the pair forces in a different
  // order (round-off differences, ~1e-14 relative after a few hundred steps). The neighbour list
  // is the same for any count. Changing the count recomputes the forces, φ and observables at the
  // current positions, so a restored run that sets the count after construction continues bit
  // for bit like the run it resumes (same count).
  void set_threads(int t);
  // Threads actually used by step() (1 below the threshold: the serial back end).
  int threads() const {
    return std::visit([](const auto& b) { return b.threads(); }, backend_);
  }
  int requested_threads() const { return requested_threads_; }
  // The reference back end (engine/backend.hpp), a test oracle: every pair instead of the
  // neighbour list, one thread; the springs go to its rows through their keyed form. Recomputes
  // forces, φ and observables as set_threads does.
  void use_reference_backend();
  static int default_threads();
  static constexpr std::size_t parallel_min_n = 4000;
  static constexpr int max_threads = 256;

 private:
  // The bed's per-grain arrays and the parts that need it (the force field is made first).
  void setup_bed();
  void select_laws();
  // Friction (engine/friction.cpp, docs/model.md "Friction"): the spins and torques of the bed.
  void setup_friction();
  void compute_forces();
  void measure();
  // The coupled fluid (engine/fluid_coupling.cpp).
  void setup_fluid();

  template <class Fluid, class Drag, bool Spin, bool Turb>
  void select_passes();
  void start_eddies();
  // The back end (engine/backend.hpp): serial, or threaded from parallel_min_n grains.
  int effective_threads(int requested) const;
  void choose_backend(int threads);
  void recompute_for_backend();  // forces, φ, u and observables after a change of back end

  int requested_threads_ = 0;  // 0: default_threads()
  std::variant<SerialBackend, ThreadedBackend, ReferenceBackend> backend_;
  bool reference_ = false;
  template <class F>
  decltype(auto) on_backend(F&& f) {
    return std::visit([&](auto& b) -> decltype(auto) { return f(b); }, backend_);
  }
  template <class F>
  decltype(auto) on_backend(F&& f) const {
    return std::visit([&](const auto& b) -> decltype(auto) { return f(b); }, backend_);
  }
  // Before every host read of the bed (state, per-grain fields, φ, springs, energies, moments,
  // checkpoints): the back end's sync, which makes the StepData's arrays current (a no-op on the
  // host back ends, which work on them; a device back end's copy back). The arrays are then a
  // cache of the back end's bed, and refreshing them does not change the Simulation's value,
  // which is why a const read may.
  void sync() const {
    auto& d = const_cast<StepData&>(static_cast<const StepData&>(*this));
    on_backend([&d](const auto& backend) { backend.sync(d); });
  }
  const std::vector<double>& synced(const std::vector<double>& field) const {
    sync();
    return field;
  }
};

}  // namespace shields
