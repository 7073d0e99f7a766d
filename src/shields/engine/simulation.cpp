#include "shields/engine/simulation.hpp"
#include "shields/engine/simulation_passes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <variant>

#include "shields/kernels/lens.hpp"
#include "shields/kernels/tangential_contact.hpp"
#include "shields/kernels/wall.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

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


Simulation::Simulation(const Model& model, State initial)
    : model_(model), drive_(model.drive()), state_(std::move(initial)) {
  setup_species_tables();
  init_threads();
  rebuild_list(true);
  if (frictional_) history_.clear(list_, state_.size());
  compute_forces();
  if (lazy_phi_) lazy_.evaluate_all(state_, phi_.data(), lazy_geometry());
  if (coupled_) update_fluid_column();
  update_fluid_velocity();
  measure();
}

Simulation::Simulation(const Model& model, State internal_state, std::vector<double> list_x,
                       std::vector<double> list_y, std::int64_t step,
                       const std::vector<KeyedContact>& history)
    : model_(model), drive_(model.drive()), state_(std::move(internal_state)), step_(step) {
  setup_species_tables();
  // The list is rebuilt from the positions it was built at, in the same order: the same list, so
  // the same summation order and the same bits as the uninterrupted run.
  init_threads();
  build_lists(list_x, list_y);
  if (frictional_) history_.from_keyed(history, list_, state_.id);
  compute_forces();
  if (lazy_phi_) lazy_.evaluate_all(state_, phi_.data(), lazy_geometry());
  update_fluid_velocity();
  measure();
}

void Simulation::setup_species_tables() {
  phi_every_step_ = model_.needs_phi_every_step();
  lazy_phi_ = phi_every_step_ && model_.phi_tolerance > 0;
  for (int s = 0; s < 2; ++s) {
    const Species& sp = model_.species[s];
    mass_[s] = sp.mass;
    inv_mass_[s] = 1.0 / sp.mass;
    drag_rate_[s] = sp.drag_rate;
    drag_[s] = sp.drag;
    relax_[s] = std::exp(-sp.drag_rate * 0.5 * model_.dt);
    diameter_[s] = sp.diameter;
    phi_radius_[s] = sp.phi_radius;
    phi_area_[s] = sp.phi_area;
    own_area_[s] = 0.25 * std::numbers::pi * sp.diameter * sp.diameter;
  }
  contact_ = kernels::HarmonicContact(model_.stiffness, diameter_);
  double largest = 0, largest_phi = 0;
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj) {
      const int p = si * 2 + sj;
      const double phi_range = model_.phi_range(si, sj);
      pair_phi2_[p] = phi_range * phi_range;
      // The list reaches the farthest law: φ's range where the pass sums φ, else the contact or
      // an optional law's reach (cohesion: model.cohesion_range caps it at the φ range).
      double reach = contact_.d[p];
      std::apply([&](const auto&... law) { ((law ? void(reach = std::max(reach, law->reach(p))) : void()), ...); },
                 model_.pair_laws);
      const double cut = (phi_in_pass() ? std::max(phi_range, reach) : reach) + model_.skin;
      range_.cutoff2[p] = cut * cut;
      largest = std::max(largest, cut);
      const double phi_cut = phi_range + model_.skin;
      phi_range_.cutoff2[p] = phi_cut * phi_cut;
      largest_phi = std::max(largest_phi, phi_cut);
    }
  // With the φ list beside the contact list both are built from one sort, by the larger cells.
  range_.cell_size = lazy_phi_ ? largest_phi : largest;
  phi_range_.cell_size = largest_phi;
#ifdef SHIELDS_EXACT_LENS
  use_lens_table_ = false;
#else
  const char* lens_env = std::getenv("SHIELDS_LENS");
  use_lens_table_ = !(lens_env && std::strcmp(lens_env, "exact") == 0);
#endif
  if (use_lens_table_) {
    for (int si = 0; si < 2; ++si)
      for (int sj = 0; sj < 2; ++sj) {
        const double R = phi_radius_[si], r = 0.5 * diameter_[sj];
        kernels::LensTable& t = lens_table_[si * 2 + sj];
        t = kernels::LensTable::cached(R, r);
        // The fit reaches ~2e-16 of the small circle's area for any sizes tried; should it not,
        // the closed form is used (docs/model.md §4 asks for 1e-9 of φ; the tests assume ~1e-14).
        const double small = std::min(R, r);
        if (t.max_fit_error() > 1e-14 * std::numbers::pi * small * small) use_lens_table_ = false;
      }
  }
  if (lazy_phi_) lazy_.configure(model_.phi_tolerance, lazy_geometry());
  setup_friction();
  setup_fluid();
  select_laws();
  const std::size_t n = state_.size();
  fx_.assign(n, 0.0);
  fy_.assign(n, 0.0);
  phi_.assign(n, 0.0);
  fluid_u_.assign(n, 0.0);
  hindrance_.assign(n, 1.0);
  accel2_.assign(n, 0.0);
}

// The fused per-grain passes for the model's fluid profile and drag law (every law on the same
// fast path: a law added to a registry is instantiated here by std::visit).
void Simulation::select_laws() {
  std::visit(
      [this](const auto& fluid, const auto& drag) {
        using F = std::decay_t<decltype(fluid)>;
        using D = std::decay_t<decltype(drag)>;
        if (spin_) {
          first_half_ = &Simulation::first_half_rows<D, true>;
          second_half_ = &Simulation::second_half_rows<F, D, true>;
          measure_rows_ = &Simulation::measure_rows<D, true>;
        } else {
          first_half_ = &Simulation::first_half_rows<D, false>;
          second_half_ = &Simulation::second_half_rows<F, D, false>;
          measure_rows_ = &Simulation::measure_rows<D, false>;
        }
      },
      model_.fluid_profile, model_.drag_law);
}

void Simulation::set_gravity(double g) {
  gravity_ = g;
  compute_forces();
  measure();
}

void Simulation::set_theta(double theta) {
  drive_ = model_.drive_at(theta);
  if (coupled_) update_fluid_column();
  update_fluid_velocity();
  measure();
}

void Simulation::rebuild_list(bool sort) {
  // The springs go through their keyed form: the list and the grains' order change.
  std::vector<KeyedContact> keyed;
  if (frictional_) keyed = history_.to_keyed(list_, state_.id);
  if (sort) {
    NeighborList::cell_order(state_.x, state_.y, state_.width, range_.cell_size, order_, keys_);
    permute(state_.x, order_, scratch_d_, threads_);
    permute(state_.y, order_, scratch_d_, threads_);
    permute(state_.vx, order_, scratch_d_, threads_);
    permute(state_.vy, order_, scratch_d_, threads_);
    permute(state_.species, order_, scratch_u8_, threads_);
    permute(state_.id, order_, scratch_i64_, threads_);
    if (frictional_) permute(state_.omega, order_, scratch_d_, threads_);
    if (lazy_phi_) {  // the cache follows its grains
      permute(phi_, order_, scratch_d_, threads_);
      permute(fluid_u_, order_, scratch_d_, threads_);
      lazy_.permute(order_);
    }
  }
  build_lists(state_.x, state_.y);
  if (frictional_) history_.from_keyed(keyed, list_, state_.id);
}

void Simulation::build_lists(const std::vector<double>& x, const std::vector<double>& y) {
  if (!lazy_phi_) {
    list_.build(x, y, state_.species, state_.width, range_, threads_);
    return;
  }
  phi_list_.build(x, y, state_.species, state_.width, phi_range_, threads_);
  list_.build_subset(phi_list_, x, y, state_.species, state_.width, range_);
  lazy_.set_rows(phi_list_, state_.size());
}

LazyPhi::Geometry Simulation::lazy_geometry() const {
  LazyPhi::Geometry g;
  g.tables = lens_phi<true>();
  g.exact = lens_phi<false>();
  g.use_tables = use_lens_table_;
  for (int s = 0; s < 2; ++s) {
    g.phi_area[s] = phi_area_[s];
    g.own_area[s] = own_area_[s];
  }
  return g;
}

// The bounds after this step's drift, φ_i and u_i = v0 f(φ_i) of the grains whose bound passed the
// tolerance (engine/lazy_phi.hpp).
void Simulation::advance_phi(double dt) {
  lazy_.advance(state_, dt, phi_.data(), lazy_geometry(), pair_source(phi_list_));
  if (lazy_.all_updated()) {
    update_fluid_velocity();
    return;
  }
  const double v0 = drive_.v0;
  std::visit(
      [&](const auto& f) {
        if constexpr (!kernels::is_coupled_fluid<std::decay_t<decltype(f)>>)
          for (const std::uint32_t i : lazy_.updated()) fluid_u_[i] = v0 * f(phi_[i]);
      },
      model_.fluid_profile);
}

void Simulation::restore_phi_cache(std::vector<double> phi, std::vector<double> bounds,
                                   std::int64_t full_steps_left, std::int64_t backoff) {
  if (!lazy_phi_) return;
  phi_ = std::move(phi);
  lazy_.set_bounds(std::move(bounds));
  lazy_.set_mode(full_steps_left, backoff);
  update_fluid_velocity();
  measure();
}

PairSource Simulation::pair_source(const NeighborList& list) const {
  return PairSource{state_.x.data(),       state_.y.data(),
                    state_.species.data(), list.start().data(),
                    list.neighbors().data(), state_.width,
                    1.0 / state_.width,     images_of(list)};
}

// φ_i from the lens sum of grain i (docs/model.md §4): (own disk + lenses) / area of its φ circle, the
// wall region counted as empty or excluded from the area.
double Simulation::normalised_phi(PhiWall wall, double lens_sum, int s, double y) const {
  const double area = wall == PhiWall::Empty
                          ? phi_area_[s]
                          : kernels::circle_area_above_wall(phi_radius_[s], y);
  return (lens_sum + own_area_[s]) / area;
}

template <class Config>
void Simulation::serial_forces() {
  std::fill(fx_.begin(), fx_.end(), 0.0);
  std::fill(fy_.begin(), fy_.end(), 0.0);
  if constexpr (Config::with_phi) std::fill(phi_.begin(), phi_.end(), 0.0);
  if constexpr (Config::friction) std::fill(torque_.begin(), torque_.end(), 0.0);
  const PairSource src = pair_source();
  double* tq = Config::friction ? torque_.data() : nullptr;
  with_force_pass<Config>(DirectSink{{fx_.data(), fy_.data(), phi_.data(), tq}}, 0,
                          [&](auto& pass) {
                            for_each_row(src, 0, state_.size(), pass);
                            obs_.contacts = pass.contacts;
                          });
  if constexpr (Config::with_phi) phi_current_ = true;
}

// The default full model (φ every step, lens tables, empty wall), serial: compiled for the x86-64
// baseline and, on x86-64 with GCC, for AVX2 as well, picked at load time by the CPU (flatten
// inlines the whole pair loop into each version). Without FMA contraction (CMakeLists.txt:
// -ffp-contract=off) both give the same bits.
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void Simulation::forces_full_tabulated() {
  serial_forces<FullTabulated>();
}

// The frictional full model, and the contacts alone (no φ in the pass: b = 0, or φ only where it
// changes), cloned the same way.
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void Simulation::forces_friction_tabulated() {
  serial_forces<FrictionTabulated>();
}
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void Simulation::forces_contacts() {
  serial_forces<ContactsOnly>();
}

void Simulation::compute_forces() {
  phi_current_ = false;
  if (parallel()) {
    threaded_forces_dispatch(false, 0.0);
    return;
  }
  with_pair_config([this](auto config) {
    using C = decltype(config);
    if constexpr (std::is_same_v<C, FullTabulated>) forces_full_tabulated();
    else if constexpr (std::is_same_v<C, FrictionTabulated>) forces_friction_tabulated();
    else if constexpr (std::is_same_v<C, ContactsOnly>) forces_contacts();
    else serial_forces<C>();
  });
}

// φ on demand when the fluid law does not need it every step: a separate list with the φ range.
template <bool Table>
void Simulation::compute_phi_on_demand() {
  PairRange r = range_;
  double largest = 0;
  for (int p = 0; p < 4; ++p) {
    const double cut = std::sqrt(pair_phi2_[p]);
    r.cutoff2[p] = cut * cut * (1.0 + 1e-12);
    largest = std::max(largest, cut);
  }
  r.cell_size = largest;
  // Grains must be in cell order for the list; work on sorted copies, then scatter back.
  std::vector<std::uint32_t> order;
  std::vector<std::int64_t> keys;
  NeighborList::cell_order(state_.x, state_.y, state_.width, r.cell_size, order, keys);
  const std::size_t n = state_.size();
  std::vector<double> xs(n), ys(n);
  std::vector<std::uint8_t> ss(n);
  for (std::size_t k = 0; k < n; ++k) {
    xs[k] = state_.x[order[k]];
    ys[k] = state_.y[order[k]];
    ss[k] = state_.species[order[k]];
  }
  NeighborList phi_list;
  phi_list.build(xs, ys, ss, state_.width, r);
  std::vector<double> acc(n, 0.0);
  const PairSource src{xs.data(), ys.data(), ss.data(), phi_list.start().data(),
                       phi_list.neighbors().data(), state_.width, 1.0 / state_.width,
                       images_of(phi_list)};
  PhiPass<kernels::LensPhi<Table>> pass{{lens_phi<Table>()}, acc.data()};
  for_each_row(src, 0, n, pass);
  for (std::size_t k = 0; k < n; ++k)
    phi_[order[k]] = normalised_phi(model_.phi_wall, acc[k], ss[k], ys[k]);
  phi_current_ = true;
}

const std::vector<double>& Simulation::phi() {
  if (lazy_phi_) {
    if (!phi_current_) {
      phi_exact_.resize(state_.size());
      lazy_.exact(state_, phi_exact_.data(), lazy_geometry());
      phi_current_ = true;
    }
    return phi_exact_;
  }
  if (!phi_current_) {
    if (use_lens_table_) compute_phi_on_demand<true>();
    else compute_phi_on_demand<false>();
  }
  return phi_;
}

const std::vector<double>& Simulation::fluid_velocity() { return fluid_u_; }

void Simulation::update_fluid_velocity() {
  const double v0 = drive_.v0;
  std::visit(
      [&](const auto& f) {
        if constexpr (kernels::is_coupled_fluid<std::decay_t<decltype(f)>>) {
          fluid_velocity_from_column();
          return;
        } else if (!phi_every_step_) {
          // The law does not depend on φ here (e.g. b = 0): f is the same for every grain.
          std::fill(fluid_u_.begin(), fluid_u_.end(), v0 * f(0.5));
          return;
        }
        else for (std::size_t i = 0; i < state_.size(); ++i) fluid_u_[i] = v0 * f(phi_[i]);
      },
      model_.fluid_profile);
}

double Simulation::drag_force_x(std::size_t i) const {
  const int s = state_.species[i];
  const double wx = fluid_u_[i] - state_.vx[i], wy = -state_.vy[i];
  return std::visit(
      [&](const auto& drag) {
        return drag_[s] * drag.factor(s, wx * wx + wy * wy) * hindrance_[i] * wx;
      },
      model_.drag_law);
}

// O(h) for one grain: relaxation of (vx, vy) toward (u, 0) under the drag law (header).
template <class Drag>
inline void Simulation::relax(const Drag& drag, int s, double u, double hind, bool wall, double h,
                              double& vx, double& vy) const {
  if constexpr (Drag::linear) {
    const double e = relax_[s];  // e^{-(B_i/m_i) dt/2}
    (void)drag, (void)h, (void)hind;
    vx = wall ? 0.0 : u + (vx - u) * e;
    vy *= e;
  } else {
    const double wx = vx - u, wy = vy, w2 = wx * wx + wy * wy, g = drag_rate_[s] * h * hind;
    const double e_half = std::exp(-0.5 * g * drag.factor(s, w2));
    const double e = std::exp(-g * drag.factor(s, w2 * e_half * e_half));
    vx = wall ? 0.0 : u + wx * e;
    vy = wy * e;
  }
}

template <class Drag, bool Spin>
double Simulation::first_half_rows(std::size_t i0, std::size_t i1, double dt, bool have_ref) {
  const Drag& drag = std::get<Drag>(model_.drag_law);
  double* x = state_.x.data();
  double* y = state_.y.data();
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const std::uint8_t* sp = state_.species.data();
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  const double* fu = fluid_u_.data();
  const double* hind = hindrance_.data();
  const double W = state_.width, inv_w = 1.0 / W, h = 0.5 * dt;
  const double* xr = list_.x_ref().data();
  const double* yr = list_.y_ref().data();
  double d2max = 0;
  [[maybe_unused]] double* w = state_.omega.data();
  [[maybe_unused]] const double* tq = torque_.data();
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(diameter_[s], y[i]);
    if constexpr (Spin) {
      // The wall pins v_x (and the spin) only in the infinite-friction mode; B(dt/2) for ω.
      wall = wall && wall_pins_;
      if (frictional_) w[i] = wall ? 0.0 : w[i] + tq[i] * inv_inertia_[s] * h;
    }
    // O(dt/2).
    double vxi = vx[i], vyi = vy[i];
    relax(drag, s, fu[i], hind[i], wall, h, vxi, vyi);
    // B(dt/2).
    const double c = inv_mass_[s] * h;
    vxi = wall ? 0.0 : vxi + fx[i] * c;
    vyi += fy[i] * c;
    vx[i] = vxi;
    vy[i] = vyi;
    // A(dt): drift, x wrapped into [0, W).
    double xi = x[i] + vxi * dt;
    if (xi >= W) xi -= W;
    else if (xi < 0.0) xi += W;
    x[i] = xi;
    const double yi = y[i] + vyi * dt;
    y[i] = yi;
    // Displacement since the last list build.
    if (have_ref) {
      const double dx = min_image(xi - xr[i], W, inv_w);
      const double dy = yi - yr[i];
      d2max = std::max(d2max, dx * dx + dy * dy);
    }
  }
  return d2max;
}

bool Simulation::first_half_and_drift(double dt) {
  const bool have_ref = list_.x_ref().size() == state_.size();
  const double d2max = (this->*first_half_)(0, state_.size(), dt, have_ref);
  return !have_ref || d2max > 0.25 * model_.skin * model_.skin;
}

namespace {

// The observables' partial sums over a range of grains.
struct ObservableSums {
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0, rke = 0;
  // One grain: acceleration (a_x counts as zero on the wall), velocity, mass.
  void add(double ax, double ay, bool wall, double vx, double vy, double mass, double& a2_out) {
    if (wall) ax = 0.0;
    const double a2 = ax * ax + ay * ay;
    a2_out = a2;
    a2max = std::max(a2max, a2);
    const double v2 = vx * vx + vy * vy;
    v2max = std::max(v2max, v2);
    sum_vx += vx;
    ke += 0.5 * mass * v2;
  }
  template <class P>
  void store(P& p) const {
    p.a2max = a2max;
    p.v2max = v2max;
    p.sum_vx = sum_vx;
    p.ke = ke;
    p.rke = rke;
  }
};

}  // namespace

// Drag acceleration of grain i, (B_i/m_i) c h (u - v_x, -v_y) with h the hindrance (1 but for a
// hindered Dallavalle drag), returned as (dax, g c h v_y).
template <class Drag>
inline void Simulation::drag_acceleration(const Drag& drag, int s, double u, double hind,
                                          double vx, double vy, double& dax, double& day) const {
  const double g = drag_rate_[s];
  if constexpr (Drag::linear) {
    (void)drag, (void)hind;
    dax = g * (u - vx);
    day = g * vy;
  } else {
    const double wx = u - vx, gc = g * drag.factor(s, wx * wx + vy * vy) * hind;
    dax = gc * wx;
    day = gc * vy;
  }
}

template <class Fluid, class Drag, bool Spin>
void Simulation::second_half_rows(std::size_t i0, std::size_t i1, double dt, Partial& part) {
  const Fluid& fluid = std::get<Fluid>(model_.fluid_profile);
  const Drag& drag = std::get<Drag>(model_.drag_law);
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  [[maybe_unused]] const double* phi = phi_.data();
  double* fu = fluid_u_.data();
  double* hind = hindrance_.data();
  double* acc2 = accel2_.data();
  [[maybe_unused]] const double h = 0.5 * dt, v0 = drive_.v0;
  // Only a law that depends on φ changes u_i from step to step (update_fluid_velocity).
  const bool phi_law = phi_in_pass();
  ObservableSums sums;
  [[maybe_unused]] double* w = state_.omega.data();
  [[maybe_unused]] const double* tq = torque_.data();
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(diameter_[s], y[i]);
    if constexpr (Spin) {
      wall = wall && wall_pins_;
      if (frictional_) {
        const double wi = wall ? 0.0 : w[i] + tq[i] * inv_inertia_[s] * h;
        w[i] = wi;
        sums.rke += 0.5 * inertia_[s] * wi * wi;
      }
    }
    double u;
    if constexpr (kernels::is_coupled_fluid<Fluid>) {
      // The coupled fluid: u of the column at the grain's height (fluid_coupling.cpp).
      (void)fluid, (void)phi_law;
      u = column_.velocity(y[i]);
      fu[i] = u;
      if (hindered_) hind[i] = drag.hindrance(column_.solid_fraction(y[i]));
    } else if (phi_law) {
      u = v0 * fluid(phi[i]);
      fu[i] = u;
    } else {
      u = fu[i];
    }
    // B(dt/2) then O(dt/2).
    const double c = inv_mass_[s] * h;
    double vxi = wall ? 0.0 : vx[i] + fx[i] * c;
    double vyi = vy[i] + fy[i] * c;
    relax(drag, s, u, hind[i], wall, h, vxi, vyi);
    vx[i] = vxi;
    vy[i] = vyi;
    double dax, day;
    drag_acceleration(drag, s, u, hind[i], vxi, vyi, dax, day);
    sums.add(fx[i] * inv_mass_[s] + dax, fy[i] * inv_mass_[s] - day, wall, vxi, vyi, mass_[s],
             acc2[i]);
  }
  sums.store(part);
}

template <class Drag, bool Spin>
void Simulation::measure_rows(std::size_t i0, std::size_t i1, Partial& part) {
  const Drag& drag = std::get<Drag>(model_.drag_law);
  const double* vx = state_.vx.data();
  const double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  double* acc2 = accel2_.data();
  ObservableSums sums;
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(diameter_[s], y[i]);
    if constexpr (Spin) {
      wall = wall && wall_pins_;
      sums.rke += 0.5 * inertia_[s] * state_.omega[i] * state_.omega[i];
    }
    double dax, day;
    drag_acceleration(drag, s, fluid_u_[i], hindrance_[i], vx[i], vy[i], dax, day);
    sums.add(fx[i] * inv_mass_[s] + dax, fy[i] * inv_mass_[s] - day, wall, vx[i], vy[i],
             mass_[s], acc2[i]);
  }
  sums.store(part);
}

// The observables of the current state. Threaded runs sum each block separately and add the
// blocks in order, as step() does, so that a restored run reports the same bits.
void Simulation::measure() {
  if (!parallel()) {
    Partial p;
    (this->*measure_rows_)(0, state_.size(), p);
    combine_observables(&p, 1);
    return;
  }
  update_partition();
  const std::int64_t contacts = obs_.contacts;
  for (int b = 0; b < threads_; ++b) {
    partial_[b] = Partial{};
    (this->*measure_rows_)(block_[b], block_[b + 1], partial_[b]);
  }
  combine_observables(partial_.data(), threads_);
  obs_.contacts = contacts;
}

void Simulation::combine_observables(const Partial* parts, int count) {
  const std::size_t n = state_.size();
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0, rke = 0;
  for (int b = 0; b < count; ++b) {
    a2max = std::max(a2max, parts[b].a2max);
    v2max = std::max(v2max, parts[b].v2max);
    sum_vx += parts[b].sum_vx;
    ke += parts[b].ke;
    rke += parts[b].rke;
  }
  obs_.rotational_energy = rke;
  obs_.a_max = std::sqrt(a2max);
  obs_.max_speed = std::sqrt(v2max);
  obs_.mean_vx = n ? sum_vx / static_cast<double>(n) : 0.0;
  obs_.kinetic_energy = ke;
}

void Simulation::second_half_and_measure(double dt) {
  Partial p;
  (this->*second_half_)(0, state_.size(), dt, p);
  combine_observables(&p, 1);
}

void Simulation::step() {
  const double dt = model_.dt;
  // The springs advance by dt in this step's force pass only (docs/model.md, "Friction").
  if (parallel()) {
    if (threaded_first_half(dt)) rebuild_list(true);
    phi_current_ = false;
    history_dt_ = dt;
    threaded_forces_dispatch(true, dt);
    history_dt_ = 0;
    ++step_;
    if (coupled_) fluid_update_after_step();
    return;
  }
  if (first_half_and_drift(dt)) rebuild_list(true);
  history_dt_ = dt;
  compute_forces();
  history_dt_ = 0;
  if (lazy_phi_) advance_phi(dt);
  second_half_and_measure(dt);
  ++step_;
  if (coupled_) fluid_update_after_step();
}

// Every law's pair energies and per-grain parts (EnergyPass), added law by law.
double Simulation::potential_energy() const {
  double u = 0;
  with_pair_config(
      [&](auto config) {
        using C = decltype(config);
        const GrainTerms<C::friction> terms{*this};
        EnergyPass pass{terms, laws_of(typename C::laws{})};
        for_each_row(pair_source(), 0, state_.size(), pass);
        u = pass.total();
      },
      false);
  return u;
}

std::vector<GrainMoment> Simulation::grain_moments() const {
  std::vector<GrainMoment> m(state_.size(), GrainMoment{0, 0, 0, 0});
  with_pair_config(
      [&](auto config) {
        using C = decltype(config);
        const GrainTerms<C::friction> terms{*this};
        MomentPass pass{terms, laws_of(typename C::laws{}), diameter_, m.data()};
        for_each_row(pair_source(), 0, state_.size(), pass);
      },
      false);
  return m;
}

}  // namespace shields
