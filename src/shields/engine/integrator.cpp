// The integrator of the Simulation (header of engine/simulation.hpp, docs/model.md §5): the
// fused per-grain passes of a step, free functions over the step's data (StepData,
// engine/step_data.hpp) instantiated per fluid profile and drag law, and the observables they
// measure. The back ends (engine/backend.hpp) run them over blocks of grains, through the
// pointers Simulation::select_laws sets.
#include <algorithm>
#include <cmath>
#include <variant>

#include "shields/engine/simulation.hpp"
#include "shields/kernels/wall.hpp"

namespace shields {

namespace {

// O(h) for one grain: relaxation of (vx, vy) toward (u, 0) under the drag law (header), or with
// the turbulent fluctuations toward (u, uy), u then the mean flow plus the fluctuation's x part.
template <class Drag, bool Turb = false>
inline void relax(const StepData& d, const Drag& drag, int s, double u, double hind, bool wall,
                  double h, double& vx, double& vy, double uy = 0.0) {
  if constexpr (Drag::linear) {
    const double e = d.ff_.relax[s];  // e^{-(B_i/m_i) dt/2}
    (void)drag, (void)h, (void)hind;
    vx = wall ? 0.0 : u + (vx - u) * e;
    if constexpr (Turb) vy = uy + (vy - uy) * e;
    else vy *= e, (void)uy;
  } else {
    const double wx = vx - u, wy = Turb ? vy - uy : vy, w2 = wx * wx + wy * wy,
                 g = d.ff_.drag_rate[s] * h * hind;
    const double e_half = std::exp(-0.5 * g * drag.factor(s, w2));
    const double e = std::exp(-g * drag.factor(s, w2 * e_half * e_half));
    vx = wall ? 0.0 : u + wx * e;
    if constexpr (Turb) vy = uy + wy * e;
    else vy = wy * e, (void)uy;
  }
}

// Spin: the frictional model (rotation, and the wall rule of model.wall_friction); Turb: the
// turbulent fluctuations; false compiles to the passes without them.
template <class Drag, bool Spin, bool Turb>
double first_half_rows(StepData& d, std::size_t i0, std::size_t i1, double dt, bool have_ref) {
  const Drag& drag = std::get<Drag>(d.model_.drag_law);
  double* x = d.bed_.state.x.data();
  double* y = d.bed_.state.y.data();
  double* vx = d.bed_.state.vx.data();
  double* vy = d.bed_.state.vy.data();
  const std::uint8_t* sp = d.bed_.state.species.data();
  const double* fx = d.bed_.fx.data();
  const double* fy = d.bed_.fy.data();
  const double* fu = d.bed_.fluid_u.data();
  const double* hind = d.bed_.hindrance.data();
  const double W = d.bed_.state.width, inv_w = 1.0 / W, h = 0.5 * dt;
  const double* xr = d.list_.x_ref().data();
  const double* yr = d.list_.y_ref().data();
  double d2max = 0;
  [[maybe_unused]] double* w = d.bed_.state.omega.data();
  [[maybe_unused]] const double* tq = d.bed_.torque.data();
  [[maybe_unused]] const double* ex = d.bed_.fluct_x.data();
  [[maybe_unused]] const double* ey = d.bed_.fluct_y.data();
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(d.ff_.diameter[s], y[i]);
    if constexpr (Spin) {
      // The wall pins v_x (and the spin) only in the infinite-friction mode; B(dt/2) for ω.
      wall = wall && d.ff_.wall_pins;
      if (d.ff_.frictional) w[i] = wall ? 0.0 : w[i] + tq[i] * d.ff_.inv_inertia[s] * h;
    }
    // O(dt/2).
    double vxi = vx[i], vyi = vy[i];
    if constexpr (Turb) relax<Drag, true>(d, drag, s, fu[i] + ex[i], hind[i], wall, h, vxi, vyi, ey[i]);
    else relax(d, drag, s, fu[i], hind[i], wall, h, vxi, vyi);
    // B(dt/2).
    const double c = d.ff_.inv_mass[s] * h;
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

}  // namespace

bool list_outdated(const StepData& d, double d2max) {
  return d2max > 0.25 * d.model_.skin * d.model_.skin;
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

// Drag acceleration of grain i, (B_i/m_i) c h (u - v_x, -v_y) with h the hindrance (1 but for a
// hindered Dallavalle drag), returned as (dax, g c h v_y).
template <class Drag>
inline void drag_acceleration(const StepData& d, const Drag& drag, int s, double u, double hind,
                              double vx, double vy, double& dax, double& day) {
  const double g = d.ff_.drag_rate[s];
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

template <class Fluid, class Drag, bool Spin, bool Turb>
void second_half_rows(StepData& d, std::size_t i0, std::size_t i1, double dt, BlockSums& part) {
  const Fluid& fluid = std::get<Fluid>(d.model_.fluid_profile);
  const Drag& drag = std::get<Drag>(d.model_.drag_law);
  double* vx = d.bed_.state.vx.data();
  double* vy = d.bed_.state.vy.data();
  const double* y = d.bed_.state.y.data();
  const std::uint8_t* sp = d.bed_.state.species.data();
  const double* fx = d.bed_.fx.data();
  const double* fy = d.bed_.fy.data();
  [[maybe_unused]] const double* phi = d.bed_.phi.data();
  double* fu = d.bed_.fluid_u.data();
  double* hind = d.bed_.hindrance.data();
  double* acc2 = d.bed_.accel2.data();
  [[maybe_unused]] const double h = 0.5 * dt, v0 = d.drive_.v0;
  // Only a law that depends on φ changes u_i from step to step (update_fluid_velocity).
  const bool phi_law = d.ff_.phi_in_pass();
  [[maybe_unused]] double* ex = d.bed_.fluct_x.data();
  [[maybe_unused]] double* ey = d.bed_.fluct_y.data();
  [[maybe_unused]] const double* xi_x = d.eddies_.xi_x();
  [[maybe_unused]] const double* xi_y = d.eddies_.xi_y();
  ObservableSums sums;
  [[maybe_unused]] double* w = d.bed_.state.omega.data();
  [[maybe_unused]] const double* tq = d.bed_.torque.data();
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(d.ff_.diameter[s], y[i]);
    if constexpr (Spin) {
      wall = wall && d.ff_.wall_pins;
      if (d.ff_.frictional) {
        const double wi = wall ? 0.0 : w[i] + tq[i] * d.ff_.inv_inertia[s] * h;
        w[i] = wi;
        sums.rke += 0.5 * d.ff_.inertia[s] * wi * wi;
      }
    }
    double u;
    if constexpr (kernels::is_coupled_fluid<Fluid>) {
      // The coupled fluid: u of the column at the grain's height (fluid_coupling.cpp).
      (void)fluid, (void)phi_law;
      u = d.column_.velocity(y[i]);
      fu[i] = u;
      if (d.ff_.hindered) hind[i] = drag.hindrance(d.column_.solid_fraction(y[i]));
    } else if (phi_law) {
      u = v0 * fluid(phi[i]);
      fu[i] = u;
    } else {
      u = fu[i];
    }
    // B(dt/2) then O(dt/2).
    const double c = d.ff_.inv_mass[s] * h;
    double vxi = wall ? 0.0 : vx[i] + fx[i] * c;
    double vyi = vy[i] + fy[i] * c;
    double dax, day;
    if constexpr (Turb) {
      // u'_i = σ_i ξ_i at the grain's new height and fluid velocity (engine/turbulence.cpp).
      const double sigma = d.eddy_sigma(y[i], u);
      ex[i] = sigma * xi_x[i];
      ey[i] = sigma * xi_y[i];
      relax<Drag, true>(d, drag, s, u + ex[i], hind[i], wall, h, vxi, vyi, ey[i]);
      drag_acceleration(d, drag, s, u + ex[i], hind[i], vxi, vyi - ey[i], dax, day);
    } else {
      relax(d, drag, s, u, hind[i], wall, h, vxi, vyi);
      drag_acceleration(d, drag, s, u, hind[i], vxi, vyi, dax, day);
    }
    vx[i] = vxi;
    vy[i] = vyi;
    sums.add(fx[i] * d.ff_.inv_mass[s] + dax, fy[i] * d.ff_.inv_mass[s] - day, wall, vxi, vyi, d.ff_.mass[s],
             acc2[i]);
  }
  sums.store(part);
}

template <class Drag, bool Spin, bool Turb>
void measure_rows(StepData& d, std::size_t i0, std::size_t i1, BlockSums& part) {
  const Drag& drag = std::get<Drag>(d.model_.drag_law);
  const double* vx = d.bed_.state.vx.data();
  const double* vy = d.bed_.state.vy.data();
  const double* y = d.bed_.state.y.data();
  const std::uint8_t* sp = d.bed_.state.species.data();
  const double* fx = d.bed_.fx.data();
  const double* fy = d.bed_.fy.data();
  double* acc2 = d.bed_.accel2.data();
  ObservableSums sums;
  for (std::size_t i = i0; i < i1; ++i) {
    const int s = sp[i];
    bool wall = kernels::touches_wall(d.ff_.diameter[s], y[i]);
    if constexpr (Spin) {
      wall = wall && d.ff_.wall_pins;
      sums.rke += 0.5 * d.ff_.inertia[s] * d.bed_.state.omega[i] * d.bed_.state.omega[i];
    }
    double dax, day;
    if constexpr (Turb)
      drag_acceleration(d, drag, s, d.bed_.fluid_u[i] + d.bed_.fluct_x[i], d.bed_.hindrance[i], vx[i],
                        vy[i] - d.bed_.fluct_y[i], dax, day);
    else
      drag_acceleration(d, drag, s, d.bed_.fluid_u[i], d.bed_.hindrance[i], vx[i], vy[i], dax, day);
    sums.add(fx[i] * d.ff_.inv_mass[s] + dax, fy[i] * d.ff_.inv_mass[s] - day, wall, vx[i], vy[i],
             d.ff_.mass[s], acc2[i]);
  }
  sums.store(part);
}

}  // namespace

void combine_observables(StepData& d, const BlockSums* parts, int count) {
  const std::size_t n = d.bed_.state.size();
  double a2max = 0, v2max = 0, sum_vx = 0, ke = 0, rke = 0;
  for (int b = 0; b < count; ++b) {
    a2max = std::max(a2max, parts[b].a2max);
    v2max = std::max(v2max, parts[b].v2max);
    sum_vx += parts[b].sum_vx;
    ke += parts[b].ke;
    rke += parts[b].rke;
  }
  d.obs_.rotational_energy = rke;
  d.obs_.a_max = std::sqrt(a2max);
  d.obs_.max_speed = std::sqrt(v2max);
  d.obs_.mean_vx = n ? sum_vx / static_cast<double>(n) : 0.0;
  d.obs_.kinetic_energy = ke;
}

// The fused per-grain passes for the model's fluid profile and drag law (every law on the same
// fast path: a law added to a registry is instantiated here by std::visit).
void Simulation::select_laws() {
  std::visit(
      [this](const auto& fluid, const auto& drag) {
        using F = std::decay_t<decltype(fluid)>;
        using D = std::decay_t<decltype(drag)>;
        const bool turb = model_.turbulence.on;
        if (ff_.spin) {
          if (turb) select_passes<F, D, true, true>();
          else select_passes<F, D, true, false>();
        } else {
          if (turb) select_passes<F, D, false, true>();
          else select_passes<F, D, false, false>();
        }
      },
      model_.fluid_profile, model_.drag_law);
}

template <class Fluid, class Drag, bool Spin, bool Turb>
void Simulation::select_passes() {
  first_half_ = &first_half_rows<Drag, Spin, Turb>;
  second_half_ = &second_half_rows<Fluid, Drag, Spin, Turb>;
  measure_rows_ = &measure_rows<Drag, Spin, Turb>;
}

}  // namespace shields
