#include "shields/engine/simulation.hpp"
#include "shields/engine/periodic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(SHIELDS_NO_CLONES)
#define SHIELDS_CLONES_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define SHIELDS_CLONES_AVX2
#endif

namespace shields {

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
    : model_(model), state_(std::move(initial)) {
  setup_species_tables();
  init_threads();
  rebuild_list(true);
  compute_forces();
  update_fluid_velocity();
  measure();
}

Simulation::Simulation(const Model& model, State internal_state, std::vector<double> list_x,
                       std::vector<double> list_y, std::int64_t step)
    : model_(model), state_(std::move(internal_state)), step_(step) {
  setup_species_tables();
  // The list is rebuilt from the positions it was built at, in the same order: the same list, so
  // the same summation order and the same bits as the uninterrupted run.
  init_threads();
  list_.build(list_x, list_y, state_.species, state_.width, range_, threads_);
  compute_forces();
  update_fluid_velocity();
  measure();
}

void Simulation::setup_species_tables() {
  phi_every_step_ = model_.needs_phi_every_step();
  for (int s = 0; s < 2; ++s) {
    const Species& sp = model_.species[s];
    mass_[s] = sp.mass;
    inv_mass_[s] = 1.0 / sp.mass;
    drag_rate_[s] = sp.drag_rate;
    relax_[s] = std::exp(-sp.drag_rate * 0.5 * model_.dt);
    diameter_[s] = sp.diameter;
    phi_radius_[s] = sp.phi_radius;
    phi_area_[s] = sp.phi_area;
  }
  double largest = 0;
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj) {
      const int p = si * 2 + sj;
      pair_d_[p] = 0.5 * (diameter_[si] + diameter_[sj]);
      const double phi_range = model_.phi_range(si, sj);
      pair_phi2_[p] = phi_range * phi_range;
      const double cut = (phi_every_step_ ? phi_range : pair_d_[p]) + model_.skin;
      range_.cutoff2[p] = cut * cut;
      largest = std::max(largest, cut);
    }
  range_.cell_size = largest;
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
        // the closed form is used (MODEL.md §4 asks for 1e-9 of φ; the tests assume ~1e-14).
        const double small = std::min(R, r);
        if (t.max_fit_error() > 1e-14 * std::numbers::pi * small * small) use_lens_table_ = false;
      }
  }
  const std::size_t n = state_.size();
  fx_.assign(n, 0.0);
  fy_.assign(n, 0.0);
  phi_.assign(n, 0.0);
  fluid_u_.assign(n, 0.0);
  accel2_.assign(n, 0.0);
}

void Simulation::set_gravity(double g) {
  gravity_ = g;
  compute_forces();
  measure();
}

void Simulation::set_theta(double theta) {
  model_.set_theta(theta);
  update_fluid_velocity();
  measure();
}

void Simulation::rebuild_list(bool sort) {
  if (sort) {
    NeighborList::cell_order(state_.x, state_.y, state_.width, range_.cell_size, order_, keys_);
    permute(state_.x, order_, scratch_d_, threads_);
    permute(state_.y, order_, scratch_d_, threads_);
    permute(state_.vx, order_, scratch_d_, threads_);
    permute(state_.vy, order_, scratch_d_, threads_);
    permute(state_.species, order_, scratch_u8_, threads_);
    permute(state_.id, order_, scratch_i64_, threads_);
  }
  list_.build(state_.x, state_.y, state_.species, state_.width, range_, threads_);
}

double Simulation::lens_pair(int si, int sj, double r2) const {
  if (use_lens_table_) return lens_table_[si * 2 + sj](r2);
  return kernels::lens_area(phi_radius_[si], 0.5 * diameter_[sj], std::sqrt(r2));
}

// Pair loop over rows [i0, i1) of the half list. Split = false: the serial engine (one block, every
// row finalised in place). Split = true: one block of the threaded engine; pair contributions to
// grains j >= own_end (the next blocks) go to the spill arrays sfx/sfy/sphi (indexed j - own_end),
// and rows below defer_end (which may still receive spill from earlier blocks) are not finalised
// here but in finalize_rows, after every block's pair loop.
template <bool WithPhi, PhiWall Wall, bool Table, bool Split>
std::int64_t Simulation::force_rows(std::size_t i0, std::size_t i1, std::size_t own_end,
                                    std::size_t defer_end, double* sfx, double* sfy,
                                    double* sphi) {
  const double* x = state_.x.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  const std::uint32_t* start = list_.start().data();
  const std::uint32_t* nb = list_.neighbors().data();
  double* fx = fx_.data();
  double* fy = fy_.data();
  double* phi = phi_.data();
  const double W = state_.width, inv_w = 1.0 / W, K = model_.stiffness;
  std::int64_t contacts = 0;
  (void)own_end, (void)defer_end, (void)sfx, (void)sfy, (void)sphi;

  for (std::size_t i = i0; i < i1; ++i) {
    const double xi = x[i], yi = y[i];
    const int si = sp[i];
    double fxi = 0, fyi = 0, phii = 0;
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      const int sj = sp[j];
      const int p = si * 2 + sj;
      double dx = xi - x[j];
      dx = min_image(dx, W, inv_w);
      const double dy = yi - y[j];
      const double r2 = dx * dx + dy * dy;
      const double dij = pair_d_[p];
      if (r2 < dij * dij) {
        const double r = std::sqrt(r2);
        const double f = K * (1.0 / r - 1.0 / dij);  // K (1 - r/D_ij) / r
        fxi += f * dx;
        fyi += f * dy;
        if constexpr (Split) {
          if (j < own_end) {
            fx[j] -= f * dx;
            fy[j] -= f * dy;
          } else {
            sfx[j - own_end] -= f * dx;
            sfy[j - own_end] -= f * dy;
          }
        } else {
          fx[j] -= f * dx;
          fy[j] -= f * dy;
        }
        ++contacts;
      }
      if constexpr (WithPhi) {
        if (r2 < pair_phi2_[p]) {
          // For two grains of the same species both circles see the same lens: compute it once.
          double ai, aj;
          if constexpr (Table) {
            ai = lens_table_[p](r2);
            aj = si == sj ? ai : lens_table_[sj * 2 + si](r2);
          } else {
            const double r = std::sqrt(r2);
            ai = kernels::lens_area(phi_radius_[si], 0.5 * diameter_[sj], r);
            aj = si == sj ? ai : kernels::lens_area(phi_radius_[sj], 0.5 * diameter_[si], r);
          }
          phii += ai;
          if constexpr (Split) {
            if (j < own_end) phi[j] += aj;
            else sphi[j - own_end] += aj;
          } else {
            phi[j] += aj;
          }
        }
      }
    }
    fx[i] += fxi;
    fy[i] += fyi;
    // Row i of the half list is the last to touch grain i (later rows only touch j > their own
    // index), so its totals are final here: wall, gravity and the φ normalisation in the same pass.
    if constexpr (Split) {
      if (i < defer_end) {
        if constexpr (WithPhi) phi[i] += phii;
        continue;
      }
    }
    if constexpr (WithPhi) phi[i] += phii;
    finalize_grain<WithPhi, Wall>(i, contacts);
  }
  return contacts;
}

// Wall force, gravity and the φ normalisation of grain i, once every pair has been added.
template <bool WithPhi, PhiWall Wall>
inline void Simulation::finalize_grain(std::size_t i, std::int64_t& contacts) {
  const int si = state_.species[i];
  const double yi = state_.y[i];
  const double d = diameter_[si];
  if (yi < 0.5 * d) {
    fy_[i] += kernels::wall_force(model_.stiffness, d, yi);
    ++contacts;
  }
  fy_[i] -= mass_[si] * gravity_;
  if constexpr (WithPhi) {
    const double own = 0.25 * std::numbers::pi * d * d;
    const double area = Wall == PhiWall::Empty
                            ? phi_area_[si]
                            : kernels::circle_area_above_wall(phi_radius_[si], yi);
    phi_[i] = (phi_[i] + own) / area;
  }
}

template <bool WithPhi, PhiWall Wall, bool Table>
void Simulation::compute_forces_impl() {
  const std::size_t n = state_.size();
  std::fill(fx_.begin(), fx_.end(), 0.0);
  std::fill(fy_.begin(), fy_.end(), 0.0);
  if constexpr (WithPhi) std::fill(phi_.begin(), phi_.end(), 0.0);
  obs_.contacts = force_rows<WithPhi, Wall, Table, false>(0, n, n, 0, nullptr, nullptr, nullptr);
  if constexpr (WithPhi) phi_current_ = true;
}

// The default full model (φ every step, lens tables, empty wall), serial: compiled for the x86-64
// baseline and, on x86-64 with GCC, for AVX2 as well, picked at load time by the CPU (flatten
// inlines the whole pair loop into each version). Without FMA contraction (CMakeLists.txt:
// -ffp-contract=off) both give the same bits.
SHIELDS_CLONES_AVX2 __attribute__((flatten)) void Simulation::forces_full_tabulated() {
  compute_forces_impl<true, PhiWall::Empty, true>();
}

void Simulation::compute_forces() {
  phi_current_ = false;
  if (parallel()) {
    threaded_forces_dispatch(false, 0.0);
    return;
  }
  if (phi_every_step_) {
    const bool empty = model_.phi_wall == PhiWall::Empty;
    if (use_lens_table_) {
      if (empty) forces_full_tabulated();
      else compute_forces_impl<true, PhiWall::Exclude, true>();
    } else {
      if (empty) compute_forces_impl<true, PhiWall::Empty, false>();
      else compute_forces_impl<true, PhiWall::Exclude, false>();
    }
  } else {
    compute_forces_impl<false, PhiWall::Empty, false>();
  }
}

// φ on demand when the fluid law does not need it every step: a separate list with the φ range.
void Simulation::compute_phi_brute_list() {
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
  const double W = state_.width, inv_w = 1.0 / W;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = phi_list.start()[i]; k < phi_list.start()[i + 1]; ++k) {
      const std::uint32_t j = phi_list.neighbors()[k];
      double dx = xs[i] - xs[j];
      dx = min_image(dx, W, inv_w);
      const double dy = ys[i] - ys[j];
      const double r2 = dx * dx + dy * dy;
      const double ai = lens_pair(ss[i], ss[j], r2);
      acc[i] += ai;
      acc[j] += ss[i] == ss[j] ? ai : lens_pair(ss[j], ss[i], r2);
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    const int s = ss[k];
    const double d = diameter_[s];
    const double area = model_.phi_wall == PhiWall::Empty
                            ? phi_area_[s]
                            : kernels::circle_area_above_wall(phi_radius_[s], ys[k]);
    phi_[order[k]] = (acc[k] + 0.25 * std::numbers::pi * d * d) / area;
  }
  phi_current_ = true;
}

const std::vector<double>& Simulation::phi() {
  if (!phi_current_) compute_phi_brute_list();
  return phi_;
}

const std::vector<double>& Simulation::fluid_velocity() { return fluid_u_; }

void Simulation::update_fluid_velocity() {
  const std::size_t n = state_.size();
  const double v0 = model_.v0, b = model_.b;
  if (!phi_every_step_) {
    // The law does not depend on φ here (e.g. b = 0): f is the same for every grain.
    const double u = v0 * kernels::fluid_profile(model_.fluid_profile, 0.5, b);
    std::fill(fluid_u_.begin(), fluid_u_.end(), u);
    return;
  }
  switch (model_.fluid_profile) {
    case kernels::FluidProfile::Exponential:
      for (std::size_t i = 0; i < n; ++i)
        fluid_u_[i] = v0 * kernels::fluid_profile<kernels::FluidProfile::Exponential>(phi_[i], b);
      break;
  }
}

void Simulation::relax_toward_fluid() {
  const std::size_t n = state_.size();
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  for (std::size_t i = 0; i < n; ++i) {
    const int s = sp[i];
    const double e = relax_[s], u = fluid_u_[i];
    vx[i] = y[i] < 0.5 * diameter_[s] ? 0.0 : u + (vx[i] - u) * e;
    vy[i] *= e;
  }
}

void Simulation::kick(double h) {
  const std::size_t n = state_.size();
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  for (std::size_t i = 0; i < n; ++i) {
    const int s = sp[i];
    const double c = inv_mass_[s] * h;
    vx[i] = y[i] < 0.5 * diameter_[s] ? 0.0 : vx[i] + fx_[i] * c;
    vy[i] += fy_[i] * c;
  }
}

void Simulation::drift(double dt) {
  const std::size_t n = state_.size();
  const double W = state_.width;
  double* x = state_.x.data();
  double* y = state_.y.data();
  for (std::size_t i = 0; i < n; ++i) {
    double xi = x[i] + state_.vx[i] * dt;
    if (xi >= W) xi -= W;
    else if (xi < 0.0) xi += W;
    x[i] = xi;
    y[i] += state_.vy[i] * dt;
  }
}

void Simulation::measure_rows(std::size_t i0, std::size_t i1, Partial& part) {
  const double* vx = state_.vx.data();
  const double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    const double g = drag_rate_[s];
    double ax = fx_[i] * inv_mass_[s] + g * (fluid_u_[i] - vx[i]);
    const double ay = fy_[i] * inv_mass_[s] - g * vy[i];
    if (y[i] < 0.5 * diameter_[s]) ax = 0.0;
    const double a2 = ax * ax + ay * ay;
    accel2_[i] = a2;
    a2max = std::max(a2max, a2);
    const double v2 = vx[i] * vx[i] + vy[i] * vy[i];
    v2max = std::max(v2max, v2);
    sum_vx += vx[i];
    ke += 0.5 * mass_[s] * v2;
  }
  part.a2max = a2max;
  part.v2max = v2max;
  part.sum_vx = sum_vx;
  part.ke = ke;
}

// The observables of the current state. Threaded runs sum each block separately and add the
// blocks in order, as step() does, so that a restored run reports the same bits.
void Simulation::measure() {
  if (!parallel()) {
    Partial p;
    measure_rows(0, state_.size(), p);
    combine_observables(&p, 1);
    return;
  }
  update_partition();
  const std::int64_t contacts = obs_.contacts;
  for (int b = 0; b < threads_; ++b) {
    partial_[b] = Partial{};
    measure_rows(block_[b], block_[b + 1], partial_[b]);
  }
  combine_observables(partial_.data(), threads_);
  obs_.contacts = contacts;
}

void Simulation::combine_observables(const Partial* parts, int count) {
  const std::size_t n = state_.size();
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0;
  for (int b = 0; b < count; ++b) {
    a2max = std::max(a2max, parts[b].a2max);
    v2max = std::max(v2max, parts[b].v2max);
    sum_vx += parts[b].sum_vx;
    ke += parts[b].ke;
  }
  obs_.a_max = std::sqrt(a2max);
  obs_.max_speed = std::sqrt(v2max);
  obs_.mean_vx = n ? sum_vx / static_cast<double>(n) : 0.0;
  obs_.kinetic_energy = ke;
}

double Simulation::first_half_rows(std::size_t i0, std::size_t i1, double dt, bool have_ref) {
  double* x = state_.x.data();
  double* y = state_.y.data();
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const std::uint8_t* sp = state_.species.data();
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  const double* fu = fluid_u_.data();
  const double W = state_.width, inv_w = 1.0 / W, h = 0.5 * dt;
  const double* xr = list_.x_ref().data();
  const double* yr = list_.y_ref().data();
  double d2max = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    const bool wall = y[i] < 0.5 * diameter_[s];
    // O(dt/2): exact relaxation toward the fluid (relax_toward_fluid).
    const double e = relax_[s], u = fu[i];
    double vxi = wall ? 0.0 : u + (vx[i] - u) * e;
    double vyi = vy[i] * e;
    // B(dt/2): half kick (kick).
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
    // Displacement since the last list build (NeighborList::stale).
    if (have_ref) {
      double dx = xi - xr[i];
      dx = min_image(dx, W, inv_w);
      const double dy = yi - yr[i];
      d2max = std::max(d2max, dx * dx + dy * dy);
    }
  }
  return d2max;
}

bool Simulation::first_half_and_drift(double dt) {
  const bool have_ref = list_.x_ref().size() == state_.size();
  const double d2max = first_half_rows(0, state_.size(), dt, have_ref);
  return !have_ref || d2max > 0.25 * model_.skin * model_.skin;
}

void Simulation::second_half_rows(std::size_t i0, std::size_t i1, double dt, Partial& part) {
  double* vx = state_.vx.data();
  double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  const double* fx = fx_.data();
  const double* fy = fy_.data();
  const double* phi = phi_.data();
  double* fu = fluid_u_.data();
  double* acc2 = accel2_.data();
  const double h = 0.5 * dt, v0 = model_.v0, b = model_.b;
  // update_fluid_velocity: only the laws that depend on φ change u_i from step to step.
  const bool phi_law = phi_every_step_ && model_.fluid_profile == kernels::FluidProfile::Exponential;
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    const bool wall = y[i] < 0.5 * diameter_[s];
    double u;
    if (phi_law) {
      u = v0 * kernels::fluid_profile<kernels::FluidProfile::Exponential>(phi[i], b);
      fu[i] = u;
    } else {
      u = fu[i];
    }
    // B(dt/2) then O(dt/2).
    const double c = inv_mass_[s] * h;
    double vxi = wall ? 0.0 : vx[i] + fx[i] * c;
    double vyi = vy[i] + fy[i] * c;
    const double e = relax_[s];
    vxi = wall ? 0.0 : u + (vxi - u) * e;
    vyi *= e;
    vx[i] = vxi;
    vy[i] = vyi;
    // measure().
    const double g = drag_rate_[s];
    double ax = fx[i] * inv_mass_[s] + g * (u - vxi);
    const double ay = fy[i] * inv_mass_[s] - g * vyi;
    if (wall) ax = 0.0;
    const double a2 = ax * ax + ay * ay;
    acc2[i] = a2;
    a2max = std::max(a2max, a2);
    const double v2 = vxi * vxi + vyi * vyi;
    v2max = std::max(v2max, v2);
    sum_vx += vxi;
    ke += 0.5 * mass_[s] * v2;
  }
  part.a2max = a2max;
  part.v2max = v2max;
  part.sum_vx = sum_vx;
  part.ke = ke;
}


void Simulation::second_half_and_measure(double dt) {
  Partial p;
  second_half_rows(0, state_.size(), dt, p);
  combine_observables(&p, 1);
}

void Simulation::step() {
  // The same operations as relax_toward_fluid, kick, drift, stale, rebuild, compute_forces,
  // update_fluid_velocity, kick, relax_toward_fluid, measure, in two fused per-grain passes.
  const double dt = model_.dt;
  const bool separate_u =
      phi_every_step_ && model_.fluid_profile != kernels::FluidProfile::Exponential;
  if (parallel()) {
    if (threaded_first_half(dt)) rebuild_list(true);
    if (separate_u) {
      compute_forces();
      update_fluid_velocity();
      threaded_second_half(dt);
    } else {
      phi_current_ = false;
      threaded_forces_dispatch(true, dt);
    }
    ++step_;
    return;
  }
  if (first_half_and_drift(dt)) rebuild_list(true);
  compute_forces();
  if (separate_u) update_fluid_velocity();
  second_half_and_measure(dt);
  ++step_;
}

// ---------------------------------------------------------------------------------------------
// Threads. The grains (in list order) are cut into threads_ contiguous blocks. A block's rows of
// the half list write to its own grains and to grains of later blocks (j > i); the latter go to a
// private spill buffer, added in block order once every pair loop is done. Blocks, spill extents
// and the order of every sum depend only on n, the list and threads_, never on scheduling: the
// results are bitwise reproducible for a given thread count.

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
  const std::size_t n = state_.size();
  if (n < parallel_min_n) return 1;
  // At least ~1000 grains a block: below that the spill and the fork cost more than they save.
  const std::size_t cap = std::min<std::size_t>(max_threads, std::max<std::size_t>(1, n / 1000));
  return static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(eff, 1)), cap));
}

void Simulation::init_threads() {
  threads_ = effective_threads(requested_threads_);
  partition_builds_ = -1;
}

void Simulation::set_threads(int t) {
  requested_threads_ = t > 0 ? t : 0;
  const int eff = effective_threads(requested_threads_);
  if (eff == threads_) return;
  threads_ = eff;
  partition_builds_ = -1;
  // Forces, φ and observables as a run with this count from the start would have them, so that a
  // restored run that sets its count after construction continues bit for bit.
  compute_forces();
  update_fluid_velocity();
  measure();
}

void Simulation::update_partition() {
  const int T = threads_;
  if (partition_builds_ == list_.builds() && block_.size() == static_cast<std::size_t>(T) + 1)
    return;
  const std::size_t n = state_.size();
  const std::uint32_t* st = list_.start().data();
  const std::uint32_t* nb = list_.neighbors().data();
  // Blocks of equal work rather than equal grain counts: the bed is sorted bottom to top, and the
  // loose top rows have fewer neighbours than the dense bottom. A grain costs its list row plus
  // about `grain_weight` pairs' worth of per-grain work (the two per-grain passes, f(φ)).
  constexpr std::size_t grain_weight = 6;
  const std::size_t total = st[n] + grain_weight * n;
  block_.resize(T + 1);
  block_[0] = 0;
  block_[T] = n;
  for (int b = 1; b < T; ++b) {
    const std::size_t target = total * static_cast<std::size_t>(b) / static_cast<std::size_t>(T);
    std::size_t lo = block_[b - 1], hi = n;  // first i with st[i] + w i >= target
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (st[mid] + grain_weight * mid < target) lo = mid + 1;
      else hi = mid;
    }
    block_[b] = lo;
  }
  reach_.assign(T, 0);
  defer_end_.assign(T, 0);
  spill_off_.assign(T + 1, 0);
  std::size_t earlier_reach = 0;
  for (int b = 0; b < T; ++b) {
    std::size_t r = block_[b + 1];
    for (std::size_t i = block_[b]; i < block_[b + 1]; ++i)
      if (st[i + 1] > st[i]) r = std::max<std::size_t>(r, nb[st[i + 1] - 1] + 1u);  // rows ascend
    reach_[b] = r;
    spill_off_[b + 1] = spill_off_[b] + (r - block_[b + 1]);
    defer_end_[b] = std::clamp(earlier_reach, block_[b], block_[b + 1]);
    earlier_reach = std::max(earlier_reach, r);
  }
  spill_fx_.resize(spill_off_[T]);
  spill_fy_.resize(spill_off_[T]);
  spill_phi_.resize(spill_off_[T]);
  partial_.resize(T);
  partition_builds_ = list_.builds();
}

// Rows [i0, i1) of block b that may have received spill: add it in block order, then finalise.
template <bool WithPhi, PhiWall Wall>
std::int64_t Simulation::finalize_rows(std::size_t i0, std::size_t i1, std::size_t b) {
  std::int64_t contacts = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    double sx = 0, sy = 0, sphi = 0;
    for (std::size_t t = 0; t < b; ++t) {
      if (i >= reach_[t]) continue;
      const std::size_t k = spill_off_[t] + (i - block_[t + 1]);
      sx += spill_fx_[k];
      sy += spill_fy_[k];
      if constexpr (WithPhi) sphi += spill_phi_[k];
    }
    fx_[i] += sx;
    fy_[i] += sy;
    if constexpr (WithPhi) phi_[i] += sphi;
    finalize_grain<WithPhi, Wall>(i, contacts);
  }
  return contacts;
}

namespace {
inline int team_rank() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
inline int team_size() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}
}  // namespace

// Forces and φ with threads_ blocks; with then_second_half also u_i, B(dt/2), O(dt/2) and the
// observables of each block (its grains are final once its own deferred rows are done).
// Blocks are dealt to the team round-robin, so a smaller team than asked for gives the same bits.
template <bool WithPhi, PhiWall Wall, bool Table>
void Simulation::threaded_forces(bool then_second_half, double dt) {
  update_partition();
  const int T = threads_;
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) {
      const std::size_t lo = block_[b], hi = block_[b + 1];
      std::fill(fx_.begin() + lo, fx_.begin() + hi, 0.0);
      std::fill(fy_.begin() + lo, fy_.begin() + hi, 0.0);
      if constexpr (WithPhi) std::fill(phi_.begin() + lo, phi_.begin() + hi, 0.0);
      const std::size_t so = spill_off_[b], se = spill_off_[b + 1];
      std::fill(spill_fx_.begin() + so, spill_fx_.begin() + se, 0.0);
      std::fill(spill_fy_.begin() + so, spill_fy_.begin() + se, 0.0);
      if constexpr (WithPhi) std::fill(spill_phi_.begin() + so, spill_phi_.begin() + se, 0.0);
      partial_[b] = Partial{};
      partial_[b].contacts = force_rows<WithPhi, Wall, Table, true>(
          lo, hi, hi, defer_end_[b], spill_fx_.data() + so, spill_fy_.data() + so,
          spill_phi_.data() + so);
    }
#pragma omp barrier
    for (int b = rank; b < T; b += size) {
      partial_[b].contacts += finalize_rows<WithPhi, Wall>(block_[b], defer_end_[b], b);
      if (then_second_half) second_half_rows(block_[b], block_[b + 1], dt, partial_[b]);
    }
  }
  std::int64_t contacts = 0;
  for (int b = 0; b < T; ++b) contacts += partial_[b].contacts;
  if (then_second_half) combine_observables(partial_.data(), T);
  obs_.contacts = contacts;
  if constexpr (WithPhi) phi_current_ = true;
}

void Simulation::threaded_forces_dispatch(bool then_second_half, double dt) {
  if (phi_every_step_) {
    const bool empty = model_.phi_wall == PhiWall::Empty;
    if (use_lens_table_) {
      if (empty) threaded_forces<true, PhiWall::Empty, true>(then_second_half, dt);
      else threaded_forces<true, PhiWall::Exclude, true>(then_second_half, dt);
    } else {
      if (empty) threaded_forces<true, PhiWall::Empty, false>(then_second_half, dt);
      else threaded_forces<true, PhiWall::Exclude, false>(then_second_half, dt);
    }
  } else {
    threaded_forces<false, PhiWall::Empty, false>(then_second_half, dt);
  }
}

bool Simulation::threaded_first_half(double dt) {
  update_partition();
  const int T = threads_;
  const bool have_ref = list_.x_ref().size() == state_.size();
  double d2[max_threads];
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) d2[b] = first_half_rows(block_[b], block_[b + 1], dt, have_ref);
  }
  double d2max = 0;
  for (int b = 0; b < T; ++b) d2max = std::max(d2max, d2[b]);
  return !have_ref || d2max > 0.25 * model_.skin * model_.skin;
}

void Simulation::threaded_second_half(double dt) {
  update_partition();
  const int T = threads_;
#pragma omp parallel num_threads(T)
  {
    const int rank = team_rank(), size = team_size();
    for (int b = rank; b < T; b += size) {
      const std::int64_t c = partial_[b].contacts;
      partial_[b] = Partial{};
      partial_[b].contacts = c;
      second_half_rows(block_[b], block_[b + 1], dt, partial_[b]);
    }
  }
  combine_observables(partial_.data(), T);
}

double Simulation::potential_energy() const {
  const std::size_t n = state_.size();
  const double W = state_.width, K = model_.stiffness;
  double u = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::uint32_t k = list_.start()[i]; k < list_.start()[i + 1]; ++k) {
      const std::uint32_t j = list_.neighbors()[k];
      double dx = state_.x[i] - state_.x[j];
      dx -= W * std::nearbyint(dx / W);
      const double dy = state_.y[i] - state_.y[j];
      u += kernels::contact_energy(K, pair_d_[state_.species[i] * 2 + state_.species[j]],
                                   std::sqrt(dx * dx + dy * dy));
    }
    const int s = state_.species[i];
    u += kernels::wall_energy(K, diameter_[s], state_.y[i]);
    u += mass_[s] * gravity_ * state_.y[i];
  }
  return u;
}

std::vector<GrainMoment> Simulation::grain_moments() const {
  const std::size_t n = state_.size();
  const double W = state_.width, K = model_.stiffness;
  std::vector<GrainMoment> m(n, GrainMoment{0, 0, 0, 0});
  for (std::size_t i = 0; i < n; ++i) {
    const int si = state_.species[i];
    for (std::uint32_t k = list_.start()[i]; k < list_.start()[i + 1]; ++k) {
      const std::uint32_t j = list_.neighbors()[k];
      const int sj = state_.species[j];
      double dx = state_.x[i] - state_.x[j];
      dx -= W * std::nearbyint(dx / W);
      const double dy = state_.y[i] - state_.y[j];
      const double r = std::sqrt(dx * dx + dy * dy);
      const double dij = pair_d_[si * 2 + sj];
      if (r >= dij) continue;
      const double f = kernels::contact_force(K, dij, r) / r;  // F^ij = f (dx, dy)
      const double fx = f * dx, fy = f * dy;
      // Contact point divides the centre line in the ratio of the radii.
      const double wi = diameter_[si] / (diameter_[si] + diameter_[sj]);
      const double wj = 1.0 - wi;
      const double bix = -wi * dx, biy = -wi * dy;  // branch vector of i
      const double bjx = wj * dx, bjy = wj * dy;    // branch vector of j (force on j is -F)
      const double inv_ri = 2.0 / diameter_[si], inv_rj = 2.0 / diameter_[sj];
      m[i][0] += inv_ri * fx * bix;
      m[i][1] += inv_ri * fx * biy;
      m[i][2] += inv_ri * fy * bix;
      m[i][3] += inv_ri * fy * biy;
      m[j][0] += inv_rj * (-fx) * bjx;
      m[j][1] += inv_rj * (-fx) * bjy;
      m[j][2] += inv_rj * (-fy) * bjx;
      m[j][3] += inv_rj * (-fy) * bjy;
    }
    // Wall: the contact point is y = 0 (midway to the mirror image), straight below the centre.
    const double fw = kernels::wall_force(K, diameter_[si], state_.y[i]);
    if (fw > 0) m[i][3] += (2.0 / diameter_[si]) * fw * (-state_.y[i]);
  }
  return m;
}

}  // namespace shields
