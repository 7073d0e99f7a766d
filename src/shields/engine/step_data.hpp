#pragma once
// StepData: everything a back end may touch (docs/model.md, "Where a back end plugs in"): the
// model, the force field, the drive, the bed state, the neighbour lists, the lazy-φ cache, the
// fluid column and the eddies, the observables, and the passes over them that a back end runs:
// the law composition and the force pass of a configuration (members,
// engine/simulation_passes.hpp), and free functions over it (below): the integrator's fused
// per-grain passes (engine/integrator.cpp), the serial force pass, the custom force, the lazy-φ
// advance, the sort and the list builds, φ on demand, the energies and moments
// (engine/host_passes.cpp), the observables' combination. The back ends (engine/backend.hpp)
// take a StepData&, never the Simulation, which holds its StepData as a private base and adds
// the run's interface (construction, checkpoints, the back-end choice) on top.
#include <array>
#include <cstdint>
#include <optional>
#include <tuple>
#include <type_traits>
#include <variant>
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

struct StepData {
  StepData(const Model& model, State state, std::int64_t step)
      : model_(model), ff_(model_), drive_(model.drive()) {
    bed_.state = std::move(state);
    bed_.step = step;
  }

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
  // Coupled fluid: the column.
  FluidColumn column_;
  Eddies eddies_;  // turbulent fluctuations (engine/eddies.hpp)
  // Friction: the step the springs advance by in the next force pass.
  double history_dt_ = 0;
  StepObservables obs_;
  // The custom force (internal order) and the force pass's own force it is added to.
  std::vector<double> custom_fx_, custom_fy_, pass_fx_, pass_fy_;
  // The exact φ on demand under a tolerance (phi_on_demand), and the sort's scratch.
  std::vector<double> phi_exact_;
  struct SortScratch {
    std::vector<std::uint32_t> order;
    std::vector<std::int64_t> keys, i64;
    std::vector<double> d;
    std::vector<std::uint8_t> u8;
  } sort_;
  // Wall seconds spent in column updates so far, and their number (bench).
  double fluid_seconds_ = 0;
  std::int64_t fluid_updates_ = 0;

  double time() const { return static_cast<double>(bed_.step) * model_.dt; }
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
  // The tangential law over this bed's springs, and the Coulomb wall over its grains' (a pass
  // without kAdvance only reads them).
  kernels::TangentialContact tangential_contact() const;
  kernels::CoulombWall coulomb_wall() const;

  bool has_custom_force() const { return !custom_fx_.empty(); }
  void update_fluid_velocity();
  void fluid_velocity_from_column();     // u_i (and the hindrance) of every grain from the column
  // The coupled fluid (engine/fluid_coupling.cpp): φ and drag of the grains, then the column
  // solve; after a step, every fluid.update_interval steps, the solve and the u_i (true: it ran,
  // and the observables are due).
  void update_fluid_column();
  bool fluid_update_after_step();
  // The turbulent fluctuations (engine/turbulence.cpp): σ_i of grain i at its height and fluid
  // velocity u, the lifetime of an eddy it draws now, the first eddies, the renewal at the start
  // of a step and u'_i = σ_i ξ_i of every grain.
  double eddy_sigma(double y, double u) const;
  double eddy_lifetime(std::size_t i) const;
  void renew_eddies();
  void refresh_fluctuation(std::size_t i);
  void refresh_fluctuations();
  // The integrator's fused per-grain passes (free functions over the StepData,
  // engine/integrator.cpp), instantiated per fluid profile and drag law and chosen by
  // Simulation::select_laws: O(dt/2) B(dt/2) A(dt) plus the list displacement test (returns the
  // largest squared displacement), u_i, B(dt/2), O(dt/2) plus the observables, and the
  // observables alone. The back end runs them over its blocks of grains.
  using FirstHalf = double (*)(StepData&, std::size_t, std::size_t, double, bool);
  using SecondHalf = void (*)(StepData&, std::size_t, std::size_t, double, BlockSums&);
  using MeasureRows = void (*)(StepData&, std::size_t, std::size_t, BlockSums&);
  FirstHalf first_half_ = nullptr;
  SecondHalf second_half_ = nullptr;
  MeasureRows measure_rows_ = nullptr;
};

// The passes a back end runs on the host, free functions over the StepData
// (engine/host_passes.cpp). The serial force pass of this model's laws over the neighbour list
// (the configurations the model runs most, AVX2-cloned), and over the rows of `src` (the
// reference back end's every pair) without the clones.
void serial_force_pass(StepData& d);
void force_pass_over(StepData& d, const PairSource& src);
// The custom force added to rows [i0, i1) of the force pass's result (set_custom_force).
void add_custom_force(StepData& d, std::size_t i0, std::size_t i1);
// φ only where it changes (engine/lazy_phi.hpp), after this step's drift by dt: the bounds, then
// φ_i and u_i = v0 f(φ_i) of the grains whose bound passed the tolerance.
void advance_lazy_phi(StepData& d, double dt);
// The grains re-sorted by cell, with everything per grain that follows them (the custom force,
// the lazy φ's cache, the eddies); and the lists built at positions x, y (the contact list, and
// under a tolerance the φ list and the lazy φ's rows).
void sort_by_cell(StepData& d, int threads);
void build_lists(StepData& d, const std::vector<double>& x, const std::vector<double>& y,
                 int threads);
// The exact φ_i at the current positions: bed_.phi, computed over a list of its own where the
// force pass does not keep it; under a tolerance phi_exact_, the cache left as it is.
const std::vector<double>& phi_on_demand(StepData& d);
// Every law's energy (and the springs' alone, engine/friction.cpp) and the grain moments over
// the rows of `src`.
double energy_over(const StepData& d, const PairSource& src);
double tangential_energy_over(const StepData& d, const PairSource& src);
std::vector<GrainMoment> moments_over(const StepData& d, const PairSource& src);

// Whether a grain moved more than half the skin since the list was built (largest squared
// displacement d2max of the first half; engine/integrator.cpp).
bool list_outdated(const StepData& d, double d2max);
// The observables from the blocks' partial sums, added in block order.
void combine_observables(StepData& d, const BlockSums* parts, int count);

}  // namespace shields
