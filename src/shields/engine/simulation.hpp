#pragma once
// Simulation: one bed and the engine that advances it (docs/model.md §3-§5, "The engine's
// parts"), in the parts OpenMM gives a simulation: the force field (engine/force_field.hpp: the
// laws and tables, made from the const Model), the per-run drive (Θ, v0: model/model.hpp Drive,
// changed by set_theta), the bed state (positions, velocities, spins, contact springs), the
// integrator (the splitting below, engine/integrator.cpp; the fluid coupling,
// engine/fluid_coupling.cpp) and the back end that executes the passes (engine/backend.hpp:
// serial or threaded).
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
#include "shields/kernels/contact.hpp"
#include "shields/kernels/gravity.hpp"
#include "shields/kernels/lens_phi.hpp"
#include "shields/kernels/lens_table.hpp"
#include "shields/kernels/pair_laws.hpp"
#include "shields/kernels/tangential_contact.hpp"
#include "shields/model/model.hpp"
#include "shields/model/observables.hpp"

namespace shields {

// Per-grain force-moment tensor M^i = (1/r_i) Σ_j F^ij ⊗ r^ij (r_i grain radius, r^ij branch
// vector to the contact point), components xx, xy, yx, yy.
using GrainMoment = std::array<double, 4>;

class Simulation {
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
  const State& state() const { return bed_.state; }  // internal order
  double time() const { return static_cast<double>(bed_.step) * model_.dt; }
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
  const LazyPhi* phi_cache() const { return ff_.lazy_phi ? &lazy_ : nullptr; }
  const std::vector<double>& drag_phi() { return ff_.lazy_phi ? bed_.phi : phi(); }
  const std::vector<double>& cached_phi() const { return bed_.phi; }  // with phi_cache() only
  // Restores the φ_i, bounds and mode of a checkpoint (internal order) and the u_i from them.
  void restore_phi_cache(std::vector<double> phi, std::vector<double> bounds,
                         std::int64_t full_steps_left, std::int64_t backoff);
  const std::vector<double>& accel2() const { return bed_.accel2; }
  const std::vector<double>& force_x() const { return bed_.fx; }  // contact + wall + gravity
  const std::vector<double>& force_y() const { return bed_.fy; }
  const std::vector<double>& torque() const { return bed_.torque; }  // empty without friction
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
  const FluidColumn* fluid_column() const { return ff_.coupled ? &column_ : nullptr; }
  // Restores the column of a checkpoint (FluidColumn::restore) and the grains' u_i from it.
  void restore_fluid(std::vector<double> u, std::vector<double> phi, std::vector<double> drag,
                     double tau);
  // Turbulent velocity fluctuations (turbulence.fluctuations = "random_walk", engine/eddies.hpp):
  // the eddies (null when off), the fluctuation u'_i = σ_i ξ_i each grain is dragged with now
  // (internal order; empty when off), and the eddies of a checkpoint restored.
  const Eddies* eddies() const { return model_.turbulence.on ? &eddies_ : nullptr; }
  const std::vector<double>& fluctuation_x() const { return bed_.fluct_x; }
  const std::vector<double>& fluctuation_y() const { return bed_.fluct_y; }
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

  const NeighborList& neighbor_list() const { return list_; }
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
  static int default_threads();
  static constexpr std::size_t parallel_min_n = 4000;
  static constexpr int max_threads = 256;

 private:
  friend class SerialBackend;
  friend class ThreadedBackend;
  using Partial = BlockSums;
  // φ_i from its lens sum, the grain operator's last part where the force pass sums φ
  // (simulation_passes.hpp).
  template <PhiWall W>
  struct PhiOf;
  // The laws a pass runs (a type list of pair laws and grain laws, kernels/pair.hpp and
  // kernels/grain.hpp, composed in with_law_config) and the wall rule of φ's normalisation:
  // with_phi when a law provides the lens areas, rotation when one provides torques (the
  // tangential law and the Coulomb wall, with friction: the torque arrays).
  template <PhiWall Wall, class... Laws>
  struct LawConfig {
    using laws = kernels::TypeList<Laws...>;
    static constexpr PhiWall wall = Wall;
    static constexpr bool with_phi = (((Laws::provides & kernels::kPhi) != 0) || ...);
    static constexpr bool rotation = (((Laws::provides & kernels::kTorque) != 0) || ...);
  };
  // The configurations compiled for the AVX2 clones (forces_full_tabulated and its kin): the
  // contact, the wall and gravity, with the tabulated lens areas and the tangential law.
  template <class... More>
  using Contacts = LawConfig<PhiWall::Empty, kernels::HarmonicContact, kernels::WallContact,
                             kernels::Gravity, More...>;
  using FullTabulated = Contacts<kernels::LensPhi<true>>;
  using FrictionTabulated = Contacts<kernels::LensPhi<true>, kernels::TangentialContact>;
  using CoulombTabulated =
      Contacts<kernels::LensPhi<true>, kernels::TangentialContact, kernels::CoulombWall>;
  using ContactsOnly = Contacts<>;

  // The bed's per-grain arrays and the parts that need it (the force field is made first).
  void setup_bed();
  void select_laws();
  void rebuild_list(bool sort);
  void build_lists(const std::vector<double>& x, const std::vector<double>& y);
  void advance_phi(double dt);
  PairSource pair_source() const { return pair_source(list_); }
  PairSource pair_source(const NeighborList& list) const;  // the grains over `list`
  template <class Fn>
  void with_law_config(Fn&& fn, bool with_phi = true) const;
  template <class Config, class Sink, class Fn>
  void with_force_pass(Sink sink, std::size_t defer_end, Fn&& fn);
  // The grain operator that ends a row of Config's force pass (engine/pair_loop.hpp GrainFinish).
  template <class Config>
  auto grain_finish();
  template <class Config>
  auto energy_pass() const;
  template <class Config>
  auto moment_pass(GrainMoment* m) const;
  // The law objects of a type list, made for one pass (simulation_passes.hpp); advancing: for the
  // force pass of a step, the laws with history given their stores writable (make_advancing).
  template <class... L>
  std::tuple<L...> laws_of(kernels::TypeList<L...>) const;
  template <class... L>
  std::tuple<L...> advancing_laws_of(kernels::TypeList<L...>);
  template <class L>
  static void make_advancing(L&) {}  // a law without history
  void make_advancing(kernels::TangentialContact& law);  // engine/friction.cpp
  void make_advancing(kernels::CoulombWall& law);
  const kernels::HarmonicContact& law_of(std::type_identity<kernels::HarmonicContact>) const {
    return ff_.contact;
  }
  const kernels::WallContact& law_of(std::type_identity<kernels::WallContact>) const {
    return ff_.wall;
  }
  kernels::Gravity law_of(std::type_identity<kernels::Gravity>) const {
    return kernels::Gravity(ff_.mass, gravity_);
  }
  template <bool Table>
  kernels::LensPhi<Table> law_of(std::type_identity<kernels::LensPhi<Table>>) const {
    return ff_.lens_phi<Table>();
  }
  kernels::TangentialContact law_of(std::type_identity<kernels::TangentialContact>) const {
    return tangential_contact();
  }
  kernels::CoulombWall law_of(std::type_identity<kernels::CoulombWall>) const {
    return coulomb_wall();
  }
  template <class L>  // an optional law of the model (kernels/pair_laws.hpp)
  const L& law_of(std::type_identity<L>) const {
    return *std::get<std::optional<L>>(model_.pair_laws);
  }
  // Friction (engine/friction.cpp, docs/model.md "Friction"): the spins and torques of the bed.
  void setup_friction();
  // The tangential law over this bed's springs, and the Coulomb wall over its grains' (a pass
  // without kAdvance only reads them).
  kernels::TangentialContact tangential_contact() const;
  kernels::CoulombWall coulomb_wall() const;

  void compute_forces();
  // The custom force added to rows [i0, i1) of the force pass's result (set_custom_force).
  bool has_custom_force() const { return !custom_fx_.empty(); }
  void add_custom_force(std::size_t i0, std::size_t i1);
  void serial_forces_dispatch();     // the serial back end's force pass for this model
  void forces_full_tabulated();      // serial_forces<FullTabulated>, per ISA
  void forces_friction_tabulated();  // serial_forces<FrictionTabulated>, per ISA
  void forces_coulomb_tabulated();   // serial_forces<CoulombTabulated>, per ISA
  void forces_contacts();            // serial_forces<ContactsOnly> (b = 0, φ tolerance)
  template <class Config>
  void serial_forces();
  template <bool Table>
  void compute_phi_on_demand();
  void update_fluid_velocity();
  void measure();
  // The coupled fluid (engine/fluid_coupling.cpp).
  void setup_fluid();
  void update_fluid_column();            // φ and drag of the grains, then the column solve
  void fluid_velocity_from_column();     // u_i (and the hindrance) of every grain from the column
  void fluid_update_after_step();        // every fluid.update_interval steps: solve, u_i, observables

  // The integrator's fused per-grain passes (engine/integrator.cpp), instantiated per fluid
  // profile and drag law: O(dt/2) B(dt/2) A(dt) plus the list displacement test (returns the
  // largest squared displacement), and u_i, B(dt/2), O(dt/2) plus the observables. The back end
  // runs them over its blocks of grains.
  // relax: toward (u, 0), or with Turb toward (u, uy) (u then holds the fluctuation's x part).
  template <class Drag, bool Turb = false>
  void relax(const Drag& drag, int s, double u, double hind, bool wall, double h, double& vx,
             double& vy, double uy = 0.0) const;
  template <class Drag>
  void drag_acceleration(const Drag& drag, int s, double u, double hind, double vx, double vy,
                         double& dax, double& day) const;
  template <class Fluid, class Drag, bool Spin, bool Turb>
  void select_passes();
  // Spin: the frictional model (rotation, and the wall rule of model.wall_friction); Turb: the
  // turbulent fluctuations; false compiles to the passes without them.
  template <class Drag, bool Spin, bool Turb>
  double first_half_rows(std::size_t i0, std::size_t i1, double dt, bool have_ref);
  template <class Fluid, class Drag, bool Spin, bool Turb>
  void second_half_rows(std::size_t i0, std::size_t i1, double dt, Partial& p);
  template <class Drag, bool Spin, bool Turb>
  void measure_rows(std::size_t i0, std::size_t i1, Partial& p);
  // The turbulent fluctuations (engine/turbulence.cpp): σ_i of grain i at its height and fluid
  // velocity u, the lifetime of an eddy it draws now, the first eddies, the renewal at the start
  // of a step and u'_i = σ_i ξ_i of every grain.
  double eddy_sigma(double y, double u) const;
  double eddy_lifetime(std::size_t i) const;
  void start_eddies();
  void renew_eddies();
  void refresh_fluctuation(std::size_t i);
  void refresh_fluctuations();
  using FirstHalf = double (Simulation::*)(std::size_t, std::size_t, double, bool);
  using SecondHalf = void (Simulation::*)(std::size_t, std::size_t, double, Partial&);
  using MeasureRows = void (Simulation::*)(std::size_t, std::size_t, Partial&);
  FirstHalf first_half_ = nullptr;
  SecondHalf second_half_ = nullptr;
  MeasureRows measure_rows_ = nullptr;
  // Whether a grain moved more than half the skin since the list was built (largest squared
  // displacement d2max of the first half).
  bool list_outdated(double d2max) const;
  void combine_observables(const Partial* parts, int count);

  // The back end (engine/backend.hpp): serial, or threaded from parallel_min_n grains.
  int effective_threads(int requested) const;
  void choose_backend(int threads);

  Model model_;     // as configured, never changed (the run's Θ is drive_)
  ForceField ff_;   // made from model_, never changed (engine/force_field.hpp)
  Drive drive_;
  BedState bed_;    // the grains, the step, the springs, the per-grain fields (engine/bed_state.hpp)
  double gravity_ = 1.0;
  bool phi_current_ = false;
  NeighborList list_;
  // φ only where it changes: the φ list (range + skin) beside the contact list_, the cache.
  NeighborList phi_list_;
  LazyPhi lazy_;
  std::vector<double> phi_exact_;

  // Coupled fluid: the column.
  FluidColumn column_;
  double fluid_seconds_ = 0;
  std::int64_t fluid_updates_ = 0;
  Eddies eddies_;  // turbulent fluctuations (engine/eddies.hpp)
  // Friction: the step the springs advance by in the next force pass.
  double history_dt_ = 0;
  StepObservables obs_;
  // The custom force (internal order) and the force pass's own force it is added to.
  std::vector<double> custom_fx_, custom_fy_, pass_fx_, pass_fy_;

  int requested_threads_ = 0;  // 0: default_threads()
  std::variant<SerialBackend, ThreadedBackend> backend_;
  template <class F>
  decltype(auto) on_backend(F&& f) {
    return std::visit([&](auto& b) -> decltype(auto) { return f(b); }, backend_);
  }

  // Scratch for the spatial sort.
  std::vector<std::uint32_t> order_;
  std::vector<std::int64_t> keys_;
  std::vector<double> scratch_d_;
  std::vector<std::uint8_t> scratch_u8_;
  std::vector<std::int64_t> scratch_i64_;
};

}  // namespace shields
