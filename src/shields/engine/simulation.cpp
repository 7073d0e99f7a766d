#include "shields/engine/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens.hpp"

namespace shields {

namespace {

template <class T>
void permute(std::vector<T>& v, const std::vector<std::uint32_t>& order, std::vector<T>& scratch) {
  scratch.resize(v.size());
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[order[k]];
  v.swap(scratch);
}

}  // namespace

Simulation::Simulation(const Model& model, State initial, double time, std::int64_t step)
    : model_(model), state_(std::move(initial)), step_(step) {
  (void)time;  // time is step * dt; the argument documents the call site only
  setup_species_tables();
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
  list_.build(list_x, list_y, state_.species, state_.width, range_);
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
    permute(state_.x, order_, scratch_d_);
    permute(state_.y, order_, scratch_d_);
    permute(state_.vx, order_, scratch_d_);
    permute(state_.vy, order_, scratch_d_);
    permute(state_.species, order_, scratch_u8_);
    permute(state_.id, order_, scratch_i64_);
  }
  list_.build(state_.x, state_.y, state_.species, state_.width, range_);
}

template <bool WithPhi, PhiWall Wall>
void Simulation::compute_forces_impl() {
  const std::size_t n = state_.size();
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

  std::fill(fx_.begin(), fx_.end(), 0.0);
  std::fill(fy_.begin(), fy_.end(), 0.0);
  if constexpr (WithPhi) std::fill(phi_.begin(), phi_.end(), 0.0);

  for (std::size_t i = 0; i < n; ++i) {
    const double xi = x[i], yi = y[i];
    const int si = sp[i];
    double fxi = 0, fyi = 0, phii = 0;
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      const int sj = sp[j];
      const int p = si * 2 + sj;
      double dx = xi - x[j];
      dx -= W * std::nearbyint(dx * inv_w);
      const double dy = yi - y[j];
      const double r2 = dx * dx + dy * dy;
      const double dij = pair_d_[p];
      if (r2 < dij * dij) {
        const double r = std::sqrt(r2);
        const double f = K * (1.0 / r - 1.0 / dij);  // K (1 - r/D_ij) / r
        fxi += f * dx;
        fyi += f * dy;
        fx[j] -= f * dx;
        fy[j] -= f * dy;
        ++contacts;
      }
      if constexpr (WithPhi) {
        if (r2 < pair_phi2_[p]) {
          const double r = std::sqrt(r2);
          phii += kernels::lens_area(phi_radius_[si], 0.5 * diameter_[sj], r);
          phi[j] += kernels::lens_area(phi_radius_[sj], 0.5 * diameter_[si], r);
        }
      }
    }
    fx[i] += fxi;
    fy[i] += fyi;
    if constexpr (WithPhi) phi[i] += phii;
  }

  for (std::size_t i = 0; i < n; ++i) {
    const int s = sp[i];
    const double d = diameter_[s];
    if (y[i] < 0.5 * d) {
      fy[i] += kernels::wall_force(K, d, y[i]);
      ++contacts;
    }
    fy[i] -= mass_[s] * gravity_;
    if constexpr (WithPhi) {
      const double own = 0.25 * std::numbers::pi * d * d;
      const double area = Wall == PhiWall::Empty
                              ? phi_area_[s]
                              : kernels::circle_area_above_wall(phi_radius_[s], y[i]);
      phi[i] = (phi[i] + own) / area;
    }
  }
  obs_.contacts = contacts;
  if constexpr (WithPhi) phi_current_ = true;
}

void Simulation::compute_forces() {
  phi_current_ = false;
  if (phi_every_step_) {
    if (model_.phi_wall == PhiWall::Empty)
      compute_forces_impl<true, PhiWall::Empty>();
    else
      compute_forces_impl<true, PhiWall::Exclude>();
  } else {
    compute_forces_impl<false, PhiWall::Empty>();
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
      dx -= W * std::nearbyint(dx * inv_w);
      const double dy = ys[i] - ys[j];
      const double d = std::sqrt(dx * dx + dy * dy);
      acc[i] += kernels::lens_area(phi_radius_[ss[i]], 0.5 * diameter_[ss[j]], d);
      acc[j] += kernels::lens_area(phi_radius_[ss[j]], 0.5 * diameter_[ss[i]], d);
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

void Simulation::measure() {
  const std::size_t n = state_.size();
  const double* vx = state_.vx.data();
  const double* vy = state_.vy.data();
  const double* y = state_.y.data();
  const std::uint8_t* sp = state_.species.data();
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0;
  for (std::size_t i = 0; i < n; ++i) {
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
  obs_.a_max = std::sqrt(a2max);
  obs_.max_speed = std::sqrt(v2max);
  obs_.mean_vx = n ? sum_vx / static_cast<double>(n) : 0.0;
  obs_.kinetic_energy = ke;
}

void Simulation::step() {
  const double dt = model_.dt;
  relax_toward_fluid();
  kick(0.5 * dt);
  drift(dt);
  if (list_.stale(state_.x, state_.y, state_.width, model_.skin)) rebuild_list(true);
  compute_forces();
  update_fluid_velocity();
  kick(0.5 * dt);
  relax_toward_fluid();
  ++step_;
  measure();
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
