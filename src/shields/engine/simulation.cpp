// The Simulation (engine/simulation.hpp): construction of a bed over its force field, the
// neighbour lists, the force pass and φ, and the step that its back end runs.
#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

#include "shields/kernels/tangential_contact.hpp"
#include "shields/base/error.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(SHIELDS_NO_CLONES)
#define SHIELDS_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define SHIELDS_CLONES_AVX2
#endif

namespace shields {

using engine_detail::images_of;

namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& order, std::vector<T>& scratch,
             int threads) {
  scratch.resize(v.size());
  const auto n = static_cast<std::ptrdiff_t>(order.size());
  if (threads > 1) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) scratch[k] = v[order[k]];
  } else {
    for (std::ptrdiff_t k = 0; k < n; ++k) scratch[k] = v[order[k]];
  }
  v.swap(scratch);
}

}  // namespace

Simulation::Simulation(const Model& model, State initial, std::int64_t step,
                       const std::vector<KeyedContact>& history)
    : StepData(model, std::move(initial), step) {
  setup_bed();
  choose_backend(effective_threads(requested_threads_));
  rebuild_list(true);
  if (ff_.frictional) bed_.history.from_keyed(history, list_, bed_.state.id);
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
  // the same summation order and the same bits as the uninterrupted run.
  choose_backend(effective_threads(requested_threads_));
  build_lists(list_x, list_y);
  if (ff_.frictional) bed_.history.from_keyed(history, list_, bed_.state.id);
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

void Simulation::rebuild_list(bool sort) {
  // The springs go through their keyed form: the list and the grains' order change.
  std::vector<KeyedContact> keyed;
  if (ff_.frictional) keyed = bed_.history.to_keyed(list_, bed_.state.id);
  if (sort) {
    NeighborList::cell_order(bed_.state.x, bed_.state.y, bed_.state.width, ff_.range.cell_size, order_, keys_);
    permute(bed_.state.x, order_, scratch_d_, threads());
    permute(bed_.state.y, order_, scratch_d_, threads());
    permute(bed_.state.vx, order_, scratch_d_, threads());
    permute(bed_.state.vy, order_, scratch_d_, threads());
    permute(bed_.state.species, order_, scratch_u8_, threads());
    permute(bed_.state.id, order_, scratch_i64_, threads());
    if (ff_.frictional) permute(bed_.state.omega, order_, scratch_d_, threads());
    if (has_custom_force()) {  // the custom force follows its grains
      permute(custom_fx_, order_, scratch_d_, threads());
      permute(custom_fy_, order_, scratch_d_, threads());
    }
    if (ff_.lazy_phi) {  // the cache follows its grains
      permute(bed_.phi, order_, scratch_d_, threads());
      permute(bed_.fluid_u, order_, scratch_d_, threads());
      lazy_.permute(order_);
    }
    if (model_.turbulence.on) {  // the eddies follow their grains
      eddies_.permute(order_);
      permute(bed_.fluct_x, order_, scratch_d_, threads());
      permute(bed_.fluct_y, order_, scratch_d_, threads());
    }
  }
  build_lists(bed_.state.x, bed_.state.y);
  if (ff_.frictional) bed_.history.from_keyed(keyed, list_, bed_.state.id);
}

void Simulation::build_lists(const std::vector<double>& x, const std::vector<double>& y) {
  if (!ff_.lazy_phi) {
    list_.build(x, y, bed_.state.species, bed_.state.width, ff_.range, threads());
    return;
  }
  phi_list_.build(x, y, bed_.state.species, bed_.state.width, ff_.phi_range, threads());
  list_.build_subset(phi_list_, x, y, bed_.state.species, bed_.state.width, ff_.range);
  lazy_.set_rows(phi_list_, bed_.state.size());
}

// The bounds after this step's drift, φ_i and u_i = v0 f(φ_i) of the grains whose bound passed the
// tolerance (engine/lazy_phi.hpp).
void StepData::advance_phi(double dt) {
  lazy_.advance(bed_.state, dt, bed_.phi.data(), ff_.lazy_geometry(), pair_source(phi_list_));
  if (lazy_.all_updated()) {
    update_fluid_velocity();
    return;
  }
  const double v0 = drive_.v0;
  std::visit(
      [&](const auto& f) {
        if constexpr (!kernels::is_coupled_fluid<std::decay_t<decltype(f)>>)
          for (const std::uint32_t i : lazy_.updated()) bed_.fluid_u[i] = v0 * f(bed_.phi[i]);
      },
      model_.fluid_profile);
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

PairSource StepData::pair_source(const NeighborList& list) const {
  return PairSource{bed_.state.x.data(),       bed_.state.y.data(),
                    bed_.state.species.data(), list.start().data(),
                    list.neighbors().data(), bed_.state.width,
                    1.0 / bed_.state.width,     images_of(list)};
}

template <class Config>
void StepData::serial_forces(const PairSource& src) {
  std::fill(bed_.fx.begin(), bed_.fx.end(), 0.0);
  std::fill(bed_.fy.begin(), bed_.fy.end(), 0.0);
  if constexpr (Config::with_phi) std::fill(bed_.phi.begin(), bed_.phi.end(), 0.0);
  if constexpr (Config::rotation) std::fill(bed_.torque.begin(), bed_.torque.end(), 0.0);
  double* tq = Config::rotation ? bed_.torque.data() : nullptr;
  with_force_pass<Config>(DirectSink{{bed_.fx.data(), bed_.fy.data(), bed_.phi.data(), tq}}, 0,
                          [&](auto& pass) {
                            for_each_row(src, 0, bed_.state.size(), pass);
                            obs_.contacts = pass.contacts;
                          });
  if constexpr (Config::with_phi) phi_current_ = true;
}

// The default full model (φ every step, lens tables, empty wall), serial: compiled for the x86-64
// baseline and, on x86-64 with GCC, for AVX2 as well, picked at load time by the CPU (flatten
// inlines the whole pair loop into each version). Without FMA contraction (CMakeLists.txt:
// -ffp-contract=off) both give the same bits.
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void StepData::forces_full_tabulated() {
  serial_forces<FullTabulated>();
}

// The frictional full model (with the Coulomb wall or the pinning one), and the contacts alone (no
// φ in the pass: b = 0, or φ only where it changes), cloned the same way.
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void StepData::forces_friction_tabulated() {
  serial_forces<FrictionTabulated>();
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void StepData::forces_coulomb_tabulated() {
  serial_forces<CoulombTabulated>();
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void StepData::forces_contacts() {
  serial_forces<ContactsOnly>();
}

void Simulation::compute_forces() {
  phi_current_ = false;
  on_backend([this](auto& backend) { backend.forces(*this); });
  if (has_custom_force()) add_custom_force(0, bed_.state.size());
}

// The force pass's force of rows [i0, i1) kept, the custom force added (docs/python.md).
void StepData::add_custom_force(std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) {
    pass_fx_[i] = bed_.fx[i];
    pass_fy_[i] = bed_.fy[i];
    bed_.fx[i] = pass_fx_[i] + custom_fx_[i];
    bed_.fy[i] = pass_fy_[i] + custom_fy_[i];
  }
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

// The serial back end's force pass: the AVX2-cloned configurations, or the one of this model.
void StepData::forces_over(const PairSource& src) {
  with_law_config([&](auto config) { serial_forces<decltype(config)>(src); });
}

void StepData::serial_forces_dispatch() {
  with_law_config([this](auto config) {
    using C = decltype(config);
    if constexpr (std::is_same_v<C, FullTabulated>) forces_full_tabulated();
    else if constexpr (std::is_same_v<C, FrictionTabulated>) forces_friction_tabulated();
    else if constexpr (std::is_same_v<C, CoulombTabulated>) forces_coulomb_tabulated();
    else if constexpr (std::is_same_v<C, ContactsOnly>) forces_contacts();
    else serial_forces<C>();
  });
}

// φ on demand when the fluid law does not need it every step: a separate list with the φ range.
template <bool Table>
void Simulation::compute_phi_on_demand() {
  PairRange r = ff_.range;
  double largest = 0;
  for (int p = 0; p < 4; ++p) {
    const double cut = std::sqrt(ff_.pair_phi2[p]);
    r.cutoff2[p] = cut * cut * (1.0 + 1e-12);
    largest = std::max(largest, cut);
  }
  r.cell_size = largest;
  // Grains must be in cell order for the list; work on sorted copies, then scatter back.
  std::vector<std::uint32_t> order;
  std::vector<std::int64_t> keys;
  NeighborList::cell_order(bed_.state.x, bed_.state.y, bed_.state.width, r.cell_size, order, keys);
  const std::size_t n = bed_.state.size();
  std::vector<double> xs(n), ys(n);
  std::vector<std::uint8_t> ss(n);
  for (std::size_t k = 0; k < n; ++k) {
    xs[k] = bed_.state.x[order[k]];
    ys[k] = bed_.state.y[order[k]];
    ss[k] = bed_.state.species[order[k]];
  }
  NeighborList phi_list;
  phi_list.build(xs, ys, ss, bed_.state.width, r);
  std::vector<double> acc(n, 0.0);
  const PairSource src{xs.data(), ys.data(), ss.data(), phi_list.start().data(),
                       phi_list.neighbors().data(), bed_.state.width, 1.0 / bed_.state.width,
                       images_of(phi_list)};
  PhiPass<kernels::LensPhi<Table>> pass{{ff_.lens_phi<Table>()}, acc.data()};
  for_each_row(src, 0, n, pass);
  for (std::size_t k = 0; k < n; ++k)
    bed_.phi[order[k]] = ff_.normalised_phi(model_.phi_wall, acc[k], ss[k], ys[k]);
  phi_current_ = true;
}

const std::vector<double>& Simulation::phi() {
  if (ff_.lazy_phi) {
    if (!phi_current_) {
      phi_exact_.resize(bed_.state.size());
      lazy_.exact(bed_.state, phi_exact_.data(), ff_.lazy_geometry());
      phi_current_ = true;
    }
    return phi_exact_;
  }
  if (!phi_current_) {
    if (ff_.use_lens_table) compute_phi_on_demand<true>();
    else compute_phi_on_demand<false>();
  }
  return bed_.phi;
}

const std::vector<double>& Simulation::fluid_velocity() { return bed_.fluid_u; }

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

// One step (header): the back end runs the integrator's passes and the force pass over the bed.
void Simulation::step() {
  const double dt = model_.dt;
  if (model_.turbulence.on) renew_eddies();
  // The springs advance by dt in this step's force pass only (docs/model.md, "Friction").
  const bool rebuild = on_backend([&](auto& backend) { return backend.first_half(*this, dt); });
  if (rebuild) rebuild_list(true);
  history_dt_ = dt;
  on_backend([&](auto& backend) { backend.forces_and_second_half(*this, dt); });
  history_dt_ = 0;
  ++bed_.step;
  if (ff_.coupled) fluid_update_after_step();
}

// Every law's pair energies and grain parts (EnergyPass), added law by law.
double Simulation::potential_energy() const {
  double u = 0;
  with_law_config(
      [&](auto config) {
        auto pass = energy_pass<decltype(config)>();
        for_each_row(pair_source(), 0, bed_.state.size(), pass);
        u = pass.total();
      },
      false);
  return u;
}

std::vector<GrainMoment> Simulation::grain_moments() const {
  std::vector<GrainMoment> m(bed_.state.size(), GrainMoment{0, 0, 0, 0});
  with_law_config(
      [&](auto config) {
        auto pass = moment_pass<decltype(config)>(m.data());
        for_each_row(pair_source(), 0, bed_.state.size(), pass);
      },
      false);
  return m;
}

}  // namespace shields
