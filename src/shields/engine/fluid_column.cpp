#include "shields/engine/fluid_column.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "shields/base/error.hpp"

namespace shields {

namespace {

// du/dy of the mixing-length closure at kinematic stress S: the root of (ν + l²|g|) g = S with the
// sign of S, written without cancellation.
inline double shear_rate(double S, double l, double nu) {
  return 2.0 * S / (nu + std::sqrt(nu * nu + 4.0 * l * l * std::abs(S)));
}

// Antiderivative of the plain mixing length at constant stress, in a = 2 l sqrt(S)/ν:
// du = (sqrt(S)/κ) dΦ, Φ(a) = asinh(a) − a / (1 + sqrt(1 + a²)).
inline double mixing_antiderivative(double a) {
  return std::asinh(a) - a / (1.0 + std::sqrt(1.0 + a * a));
}

// Area of a disk of radius r centred at 0 below the line at height z (exact circular segment).
inline double disk_area_below(double z, double r) {
  const double t = std::clamp(z / r, -1.0, 1.0);
  return r * r * (0.5 * std::numbers::pi + std::asin(t) + t * std::sqrt(1.0 - t * t));
}

}  // namespace

double plain_mixing_length_velocity(double y_plus, double kappa) {
  return mixing_antiderivative(2.0 * kappa * y_plus) / kappa;
}

FluidColumn::FluidColumn(const FluidColumnParams& p) : p_(p) {
  const std::size_t n = p_.cells;
  u_.assign(n + 1, 0.0);
  drag_.assign(n + 1, 0.0);
  phi_.assign(n, 0.0);
  area_.assign(n, 0.0);
  l_.assign(n, 0.0);
  gd_.assign(n + 1, 0.0);
  go_.assign(n + 1, 0.0);
  pv_.assign(n + 1, 0.0);
  update_mixing_length(0.0);
}

void FluidColumn::begin_grains() {
  std::fill(area_.begin(), area_.end(), 0.0);
  std::fill(gd_.begin(), gd_.end(), 0.0);
  std::fill(go_.begin(), go_.end(), 0.0);
  std::fill(pv_.begin(), pv_.end(), 0.0);
}

void FluidColumn::add_solid(double y, double radius) {
  const double h = p_.spacing, top = height();
  if (y - radius >= top) return;
  const double lo = std::max(0.0, y - radius), hi = std::min(top, y + radius);
  if (hi <= lo) return;
  const std::size_t c0 = static_cast<std::size_t>(lo / h);
  const std::size_t c1 = std::min(p_.cells - 1, static_cast<std::size_t>(hi / h));
  double below = disk_area_below(static_cast<double>(c0) * h - y, radius);
  for (std::size_t c = c0; c <= c1; ++c) {
    const double next = disk_area_below(static_cast<double>(c + 1) * h - y, radius);
    area_[c] += next - below;
    below = next;
  }
}

void FluidColumn::finish_solid() {
  const double inv = 1.0 / (p_.width * p_.spacing);
  for (std::size_t c = 0; c < p_.cells; ++c) phi_[c] = area_[c] * inv;
}

void FluidColumn::add_drag(double y, double b, double v) {
  const double h = p_.spacing;
  if (y >= height() || !(b > 0)) return;
  const double s = std::max(0.0, y) / h;
  const std::size_t j = std::min(p_.cells - 1, static_cast<std::size_t>(s));
  const double w = std::clamp(s - static_cast<double>(j), 0.0, 1.0);
  const double bw = b / p_.width;
  gd_[j] += (1.0 - w) * (1.0 - w) * bw;
  go_[j] += (1.0 - w) * w * bw;
  gd_[j + 1] += w * w * bw;
  pv_[j] += (1.0 - w) * bw * v;
  pv_[j + 1] += w * bw * v;
}

void FluidColumn::update_mixing_length(double tau) {
  const double h = p_.spacing, k = p_.kappa;
  const double u_star = std::sqrt(std::max(0.0, tau) / p_.density);
  auto damped = [&](double L) {
    if (p_.mixing != MixingLength::VanDriest) return L;
    const double y_plus = (L / k) * u_star / p_.viscosity;
    return L * (1.0 - std::exp(-y_plus / p_.van_driest_a));
  };
  double L = 0;  // undamped mixing length at the lower face of the cell
  for (std::size_t c = 0; c < p_.cells; ++c) {
    const double free = std::max(0.0, 1.0 - phi_[c] / p_.phi_max);
    l_[c] = damped(L + 0.5 * k * h * free);
    L += k * h * free;
  }
  l_top_ = damped(L);
}

double FluidColumn::cell_stress(std::size_t c, double g) const {
  return p_.density * (p_.viscosity + l_[c] * l_[c] * std::abs(g)) * g;
}

double FluidColumn::fluid_stress(std::size_t c) const {
  return cell_stress(c, (u_[c + 1] - u_[c]) / p_.spacing);
}

double FluidColumn::residual(const std::vector<double>& u, std::vector<double>& r,
                             std::size_t top) const {
  const double inv_h = 1.0 / p_.spacing;
  double worst = 0, below = cell_stress(0, (u[1] - u[0]) * inv_h);
  for (std::size_t k = 1; k <= top; ++k) {
    const double above = k < top ? cell_stress(k, (u[k + 1] - u[k]) * inv_h) : tau_;
    double f = gd_[k] * u[k] + go_[k - 1] * u[k - 1] - pv_[k];
    if (k < top) f += go_[k] * u[k + 1];
    r[k] = above - below - f;
    worst = std::max(worst, std::abs(r[k]));
    below = above;
  }
  return worst;
}

void FluidColumn::integrate_given_stress(const std::vector<double>& stress) {
  const double h = p_.spacing;
  u_[0] = 0.0;
  for (std::size_t c = 0; c < p_.cells; ++c)
    u_[c + 1] = u_[c] + h * shear_rate(stress[c] / p_.density, l_[c], p_.viscosity);
}

// The Newton direction du for rows 1..top at u_ (r_ holds the residual; overwritten).
void FluidColumn::newton_direction(std::size_t top) {
  const double inv_h = 1.0 / p_.spacing;
  // Jacobian rows k = 1..top: a_c = dτ_c/du_c+1 = ρ (ν + 2 l_c² |g_c|) / h.
  auto slope = [&](std::size_t c) {
    return p_.density * (p_.viscosity + 2.0 * l_[c] * l_[c] * std::abs(u_[c + 1] - u_[c]) * inv_h) *
           inv_h;
  };
  double a_below = slope(0);
  for (std::size_t k = 1; k <= top; ++k) {
    const double a_above = k < top ? slope(k) : 0.0;
    diag_[k] = -a_below - a_above - gd_[k];
    sup_[k] = k < top ? a_above - go_[k] : 0.0;
    sub_[k] = a_below - go_[k - 1];
    a_below = a_above;
  }
  // Thomas algorithm for J du = -R (J is minus a symmetric positive definite matrix).
  for (std::size_t k = 2; k <= top; ++k) {
    const double m = sub_[k] / diag_[k - 1];
    diag_[k] -= m * sup_[k - 1];
    r_[k] -= m * r_[k - 1];
  }
  du_[top] = -r_[top] / diag_[top];
  for (std::size_t k = top - 1; k >= 1; --k) du_[k] = (-r_[k] - sup_[k] * du_[k + 1]) / diag_[k];
  du_[0] = 0.0;
}

int FluidColumn::solve(double tau) {
  const std::size_t n = p_.cells;
  tau_ = tau;
  update_mixing_length(tau);
  for (auto* v : {&r_, &trial_, &sub_, &diag_, &sup_, &du_}) v->resize(n + 1);
  if (std::all_of(u_.begin(), u_.end(), [](double v) { return v == 0.0; }))
    integrate_given_stress(std::vector<double>(n, tau));  // grain-free closed form
  // Newton on faces 1..top, the highest face a grain couples to: above it the stress is τ in
  // every cell and u follows by the closed form (the same discrete equations, solved exactly).
  std::size_t top = 1;
  for (std::size_t k = n; k >= 1; --k)
    if (gd_[k] != 0 || pv_[k] != 0 || go_[k - 1] != 0) {
      top = k;
      break;
    }
  // Stress scale of the balance at u: the applied stress and the largest drag terms.
  auto stress_scale = [&](const std::vector<double>& u) {
    double scale = std::max(std::abs(tau), 1e-300);
    for (std::size_t k = 0; k <= top; ++k)
      scale = std::max(scale, std::abs(pv_[k]) + gd_[k] * std::abs(u[k]));
    return scale;
  };
  double res = residual(u_, r_, top), scale = stress_scale(u_);
  int it = 0;
  constexpr int max_iterations = 100;
  for (; it < max_iterations && res > 1e-14 * scale; ++it) {
    newton_direction(top);
    // A step at the round-off level of u ends the iteration: the residual cannot fall further.
    double step = 0, size = 0;
    for (std::size_t k = 1; k <= top; ++k) {
      step = std::max(step, std::abs(du_[k]));
      size = std::max(size, std::abs(u_[k]));
    }
    if (step <= 1e-13 * size) break;
    // Backtracking on max |R|.
    double t = 1.0, trial_res = 0;
    bool accepted = false;
    for (int halving = 0; halving < 30 && !accepted; ++halving, t *= 0.5) {
      for (std::size_t k = 0; k <= top; ++k) trial_[k] = u_[k] + t * du_[k];
      trial_res = residual(trial_, r_, top);
      accepted = trial_res < res;
    }
    if (!accepted) break;  // round-off floor: no step lowers the residual
    std::copy(trial_.begin(), trial_.begin() + static_cast<std::ptrdiff_t>(top) + 1, u_.begin());
    res = trial_res;
    scale = stress_scale(u_);
  }
  if (!(res <= 1e-9 * scale))
    throw NumericalError(fmt::format(
        "fluid column: Newton solve did not converge (residual {:.3g} of stress scale {:.3g} "
        "after {} iterations); check fluid.grid_spacing and the flow parameters",
        res, scale, it));
  for (std::size_t c = top; c < n; ++c)
    u_[c + 1] = u_[c] + p_.spacing * shear_rate(tau / p_.density, l_[c], p_.viscosity);
  // The face drag of the solution, for the grain-borne stress.
  for (std::size_t k = 0; k <= n; ++k) {
    double f = gd_[k] * u_[k] - pv_[k];
    if (k > 0) f += go_[k - 1] * u_[k - 1];
    if (k < n) f += go_[k] * u_[k + 1];
    drag_[k] = f;
  }
  return it;
}

double FluidColumn::velocity(double y) const {
  if (!(y > 0)) return 0.0;
  const double h = p_.spacing, s = y / h;
  if (s < static_cast<double>(p_.cells)) {
    const std::size_t j = static_cast<std::size_t>(s);
    const double w = s - static_cast<double>(j);
    return u_[j] + w * (u_[j + 1] - u_[j]);
  }
  // Above the column: stress τ, no grains, l = l_top + κ (y − H).
  const double S = tau_ / p_.density;
  if (!(S > 0)) return u_[p_.cells];
  const double rs = std::sqrt(S), nu = p_.viscosity;
  const double l = l_top_ + p_.kappa * (y - height());
  return u_[p_.cells] + (rs / p_.kappa) * (mixing_antiderivative(2.0 * l * rs / nu) -
                                           mixing_antiderivative(2.0 * l_top_ * rs / nu));
}

void FluidColumn::shear_at(double y, double& shear, double& mixing) const {
  shear = mixing = 0.0;
  if (!(y > 0)) return;
  const double h = p_.spacing, s = y / h;
  if (s < static_cast<double>(p_.cells)) {
    const std::size_t j = static_cast<std::size_t>(s);
    shear = std::abs(u_[j + 1] - u_[j]) / h;
    mixing = l_[j];
    return;
  }
  const double S = tau_ / p_.density, nu = p_.viscosity;
  mixing = l_top_ + p_.kappa * (y - height());
  if (S > 0) shear = 2.0 * S / (nu + std::sqrt(nu * nu + 4.0 * mixing * mixing * S));
}

double FluidColumn::solid_fraction(double y) const {
  if (!(y >= 0) || y >= height()) return 0.0;
  return phi_[std::min(p_.cells - 1, static_cast<std::size_t>(y / p_.spacing))];
}

double FluidColumn::grain_stress_above(std::size_t k) const {
  double s = 0;
  for (std::size_t m = p_.cells + 1; m-- > k;) s += drag_[m];
  return s;
}

double FluidColumn::fluid_stress_at(double y) const {
  if (y >= height()) return tau_;
  return fluid_stress(
      std::min(p_.cells - 1, static_cast<std::size_t>(std::max(0.0, y) / p_.spacing)));
}

double FluidColumn::grain_stress_at(double y) const {
  if (y >= height()) return 0.0;
  return grain_stress_above(
      std::min(p_.cells - 1, static_cast<std::size_t>(std::max(0.0, y) / p_.spacing)) + 1);
}

void FluidColumn::restore(std::vector<double> u, std::vector<double> phi, std::vector<double> drag,
                          double tau) {
  if (u.size() != p_.cells + 1 || phi.size() != p_.cells || drag.size() != p_.cells + 1)
    throw Error(
        fmt::format("fluid column state has {} faces and {} cells, the configuration {} "
                    "and {}",
                    u.size(), phi.size(), p_.cells + 1, p_.cells));
  u_ = std::move(u);
  phi_ = std::move(phi);
  drag_ = std::move(drag);
  tau_ = tau;
  update_mixing_length(tau);
}

}  // namespace shields
