#include "shields/analysis/effective_size.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "shields/analysis/detail/least_squares.hpp"
#include "shields/analysis/detail/profile.hpp"
#include "shields/analysis/detail/support.hpp"

namespace shields::analysis {

namespace {

void require_profile(std::string_view where, const std::vector<double>& depth,
                     const std::vector<double>& force) {
  detail::require_same_size(where, depth.size(), force.size());
  detail::require_min_size(where, depth.size(), 2, "bins");
  detail::require_finite(where, depth, "depth");
  detail::require_finite(where, force, "force");
  for (std::size_t i = 1; i < depth.size(); ++i) {
    if (!(depth[i] > depth[i - 1])) detail::fail(where, "depths must be strictly increasing");
  }
  if (!(depth.back() > 0.0))
    detail::fail(where, "the deepest bin must lie below the surface (depth > 0)");
}

// Linear interpolation on segment i (between bins i and i + 1), also beyond its ends.
double on_segment(const std::vector<double>& d, const std::vector<double>& f, std::size_t i,
                  double y) {
  const double t = (y - d[i]) / (d[i + 1] - d[i]);
  return f[i] + t * (f[i + 1] - f[i]);
}

double surface_value_unchecked(const std::vector<double>& d, const std::vector<double>& f) {
  // The first segment whose far end is at or below the surface; extrapolates when d[0] > 0.
  std::size_t i = 0;
  while (i + 2 < d.size() && d[i + 1] < 0.0) ++i;
  return on_segment(d, f, i, 0.0);
}

void require_point(std::string_view where, const FiniteSizePoint& p, std::size_t i) {
  if (!(p.width > 0.0 && p.effective_height > 0.0 && p.std_error > 0.0) ||
      !std::isfinite(p.width) || !std::isfinite(p.effective_height) ||
      !std::isfinite(p.mean_failure) || !std::isfinite(p.std_error)) {
    detail::fail(where, fmt::format("point {} (W = {}, H_eff = {}, mean = {}, se = {}): W, H_eff "
                                    "and se must be positive and all values finite",
                                    i, p.width, p.effective_height, p.mean_failure, p.std_error));
  }
}

void require_positive_scalar(std::string_view where, double v, std::string_view name) {
  if (!(v > 0.0 && std::isfinite(v)))
    detail::fail(where, fmt::format("{} = {} must be positive", name, v));
}

struct ScalingModel {
  const std::vector<FiniteSizePoint>* points;
  double alpha, location, diameter;

  // M_eff^(−1/α) of point i for a given ξ (ξ = 0: the limit W_eff = W). Unchecked (no throw):
  // it runs inside GSL callbacks.
  double shape(std::size_t i, double xi) const {
    const FiniteSizePoint& p = (*points)[i];
    const double w_eff = xi > 0.0 ? -p.width * std::expm1(-p.width / (xi * diameter)) : p.width;
    return std::pow(w_eff * p.effective_height / (diameter * diameter), -1.0 / alpha);
  }
  double excess(std::size_t i) const { return (*points)[i].mean_failure - location; }
  double weight(std::size_t i) const {
    return 1.0 / ((*points)[i].std_error * (*points)[i].std_error);
  }
};

// C at given ξ by weighted linear least squares, C = Σ w e s / Σ w s², and Σ w s² (its
// standard error is 1 / sqrt of that).
struct LinearC {
  double c, den;
};
LinearC linear_c(const ScalingModel& m, double xi) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < m.points->size(); ++i) {
    num += m.weight(i) * m.excess(i) * m.shape(i, xi);
    den += m.weight(i) * m.shape(i, xi) * m.shape(i, xi);
  }
  return {num / den, den};
}

// χ²(ξ) with C at its weighted least-squares value for each ξ, on a log grid spanning
// 1e-3 min(W/D) .. 1e3 max(W/D); +inf where that C is not positive.
struct Profile {
  std::vector<double> log_xi, log_c, chi2;
  std::size_t best = 0;  // the grid point of least χ²
};

Profile chi2_profile(const ScalingModel& m) {
  double w_min = std::numeric_limits<double>::infinity(), w_max = 0.0;
  for (const FiniteSizePoint& p : *m.points) {
    w_min = std::min(w_min, p.width / m.diameter);
    w_max = std::max(w_max, p.width / m.diameter);
  }
  const double lo = std::log(1e-3 * w_min), hi = std::log(1e3 * w_max);
  constexpr int n = 401;
  Profile pr;
  for (int k = 0; k < n; ++k) {
    const double log_xi = lo + (hi - lo) * k / (n - 1), xi = std::exp(log_xi);
    const double c = linear_c(m, xi).c;
    double chi2 = std::numeric_limits<double>::infinity();
    if (c > 0.0) {
      chi2 = 0.0;
      for (std::size_t i = 0; i < m.points->size(); ++i) {
        chi2 += m.weight(i) * std::pow(m.excess(i) - c * m.shape(i, xi), 2);
      }
    }
    pr.log_xi.push_back(log_xi);
    pr.log_c.push_back(c > 0.0 ? std::log(c) : std::nan(""));
    pr.chi2.push_back(chi2);
    if (chi2 < pr.chi2[pr.best]) pr.best = pr.log_xi.size() - 1;
  }
  return pr;
}

// Where χ²(ξ) first exceeds `level`, walking from the best grid point in direction `step`
// (±1), interpolated linearly in ln ξ; nullopt when it stays below to the end of the grid.
std::optional<double> profile_crossing(const Profile& pr, double level, int step) {
  for (std::size_t k = pr.best;;) {
    const std::size_t next = k + static_cast<std::size_t>(step);
    if ((step < 0 && k == 0) || next >= pr.chi2.size()) return std::nullopt;
    if (pr.chi2[next] > level) {
      if (!std::isfinite(pr.chi2[next])) return pr.log_xi[next];
      const double t = (level - pr.chi2[k]) / (pr.chi2[next] - pr.chi2[k]);
      return pr.log_xi[k] + t * (pr.log_xi[next] - pr.log_xi[k]);
    }
    k = next;
  }
}

Estimate log_estimate(double log_value, double log_se, double q) {
  const double v = std::exp(log_value);
  return {v, v * log_se, {std::exp(log_value - q * log_se), std::exp(log_value + q * log_se)}};
}

}  // namespace

double profile_surface_value(const std::vector<double>& depth, const std::vector<double>& force) {
  require_profile("profile_surface_value", depth, force);
  return surface_value_unchecked(depth, force);
}

double effective_height(const std::vector<double>& depth, const std::vector<double>& force) {
  constexpr std::string_view where = "effective_height";
  require_profile(where, depth, force);
  const double f0 = surface_value_unchecked(depth, force);
  if (!(f0 > 0.0)) {
    detail::fail(where,
                 fmt::format("the surface value of the profile is {}; it must be positive", f0));
  }
  double integral = 0.0;
  double prev_d = 0.0, prev_f = f0;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (depth[i] <= 0.0) continue;
    integral += 0.5 * (force[i] + prev_f) * (depth[i] - prev_d);
    prev_d = depth[i];
    prev_f = force[i];
  }
  return integral / f0;
}

double effective_width(double width, double xi, double diameter) {
  constexpr std::string_view where = "effective_width";
  require_positive_scalar(where, width, "W");
  require_positive_scalar(where, xi, "xi");
  require_positive_scalar(where, diameter, "D");
  return -width * std::expm1(-width / (xi * diameter));
}

double effective_size(double width, double effective_height, double xi, double diameter) {
  require_positive_scalar("effective_size", effective_height, "H_eff");
  return effective_width(width, xi, diameter) * effective_height / (diameter * diameter);
}

FiniteSizeFit fit_finite_size(const std::vector<FiniteSizePoint>& points, double alpha,
                              double location, double diameter, double confidence) {
  constexpr std::string_view where = "fit_finite_size";
  detail::require_min_size(where, points.size(), 3, "points");
  for (std::size_t i = 0; i < points.size(); ++i) require_point(where, points[i], i);
  require_positive_scalar(where, alpha, "alpha");
  require_positive_scalar(where, diameter, "D");
  if (!std::isfinite(location)) detail::fail(where, "the location must be finite");
  detail::require_confidence(where, confidence);

  const ScalingModel model{&points, alpha, location, diameter};
  const Profile profile = chi2_profile(model);
  if (!std::isfinite(profile.chi2[profile.best])) {
    throw std::runtime_error(
        fmt::format("{}: no positive prefactor C fits the data (are the mean "
                    "failure numbers above the location?)",
                    where));
  }
  const detail::Residuals residuals = [&](const std::vector<double>& p, std::vector<double>& r) {
    const double xi = std::exp(p[0]), c = std::exp(p[1]);
    for (std::size_t i = 0; i < points.size(); ++i) {
      r[i] = (model.excess(i) - c * model.shape(i, xi)) / points[i].std_error;
    }
  };
  const auto ls = detail::nonlinear_least_squares(
      residuals, {profile.log_xi[profile.best], profile.log_c[profile.best]}, points.size());

  FiniteSizeFit fit{};
  fit.chi2 = ls ? std::min(ls->chi2, profile.chi2[profile.best]) : profile.chi2[profile.best];
  fit.dof = points.size() - 2;
  const double reduced = fit.chi2 / static_cast<double>(fit.dof);
  fit.error_scale = std::sqrt(std::max(1.0, reduced));
  const double q =
      reduced > 1.0 ? detail::t_quantile(confidence, fit.dof) : detail::normal_quantile(confidence);
  fit.confidence = confidence;

  // ξ's interval from the profile: every ξ whose best χ² is within (q · error_scale)² of the
  // least. A side on which the profile stays flat to the grid's end (W_eff = W there, or
  // W_eff ≪ W with C absorbing ξ) is unbounded: ξ is then not resolved by these widths.
  const double level = fit.chi2 + q * q * fit.error_scale * fit.error_scale;
  const auto lo = profile_crossing(profile, level, -1);
  const auto hi = profile_crossing(profile, level, +1);
  fit.xi_resolved = lo.has_value() && hi.has_value();
  if (ls) {
    const double se0 = fit.error_scale * std::sqrt(ls->covariance[0]);
    const double se1 = fit.error_scale * std::sqrt(ls->covariance[3]);
    fit.xi = log_estimate(ls->params[0], se0, q);
    fit.prefactor = log_estimate(ls->params[1], se1, q);
  } else if (!fit.xi_resolved) {
    // A flat direction (ξ not resolved) is what makes the solver fail: the profile's best grid
    // point stands for the optimum, without standard errors.
    const double nan = std::nan("");
    fit.xi = {std::exp(profile.log_xi[profile.best]), nan, {nan, nan}};
    fit.prefactor = {std::exp(profile.log_c[profile.best]), nan, {nan, nan}};
  } else {
    throw std::runtime_error(fmt::format("{}: the least-squares solver failed", where));
  }
  // The least-χ² ξ, before an unresolved side replaces the estimate by its limit.
  const double best_xi = fit.xi.value;
  const double best_gain = profile.chi2.front() - fit.chi2;  // against the grid's smallest ξ
  fit.xi.ci = {lo ? std::exp(*lo) : 0.0,
               hi ? std::exp(*hi) : std::numeric_limits<double>::infinity()};
  if (!lo) {
    // ξ → 0 fits as well as any ξ: report that limit, W_eff = W, with C by weighted linear
    // least squares on M = W H_eff / D² (its standard error scaled like the fit's; the
    // interval exp(ln C ± q se/C), as for a resolved C). C > 0: every excess is.
    const LinearC limit = linear_c(model, 0.0);
    const double se = fit.error_scale / std::sqrt(limit.den);
    fit.xi.value = 0.0;
    fit.xi.std_error = std::nan("");
    fit.prefactor = log_estimate(std::log(limit.c), se / limit.c, q);  // positive, like a resolved C
  }
  const int percent = static_cast<int>(std::lround(100.0 * confidence));
  if (!lo && !hi) {
    fit.note = fmt::format(
        "ξ not resolved: every ξ from 0 to ∞ lies within the {} % interval (these widths and "
        "errors do not constrain it); C at ξ → 0 (W_eff = W)",
        percent);
  } else if (!lo) {
    fit.note = fmt::format(
        "ξ not resolved: every ξ below {:.3g} lies within the {} % interval (W_eff ≈ W at the "
        "sampled widths): an upper bound only; C at ξ → 0 (W_eff = W)",
        fit.xi.ci.hi, percent);
    // A minimum inside the interval is worth knowing (a first estimate that more samples may
    // resolve); on a flat profile there is none.
    if (best_gain > 1e-6 * std::max(1.0, fit.chi2))
      fit.note += fmt::format("; the least χ², {:.3g}, lies at ξ = {:.3g} (χ² {:.3g} at ξ → 0)",
                              fit.chi2, best_xi, profile.chi2.front());
  } else if (!hi) {
    fit.note = fmt::format(
        "ξ not resolved: every ξ above {:.3g} lies within the {} % interval (W_eff ≪ W at every "
        "sampled width): a lower bound only",
        fit.xi.ci.lo, percent);
  }
  return fit;
}

namespace {

// χ²(ξ) of ζ against 1 − exp(−W/(ξD)), as a function of t = ln ξ.
double quantile_for_scale(double confidence, std::size_t dof, double scale) {
  return scale > 1.0 ? detail::t_quantile(confidence, dof) : detail::normal_quantile(confidence);
}

// ζ of each point below the largest width against 1 − exp(−W/(ξD)), for t = ln ξ and a prefactor
// c. C is a nuisance parameter known from the large systems, Ĉ ± se_C: its term ((c − Ĉ)/se_C)²
// joins the χ², and the profile over c carries C's uncertainty into ξ's interval.
struct ZetaModel {
  const std::vector<FiniteSizePoint>* rest;
  double alpha, location, diameter, c_hat, c_se;

  double zeta(const FiniteSizePoint& p, double c) const {
    return std::pow(c / (p.mean_failure - location), alpha) * diameter * diameter /
           (p.effective_height * p.width);
  }
  double zeta_se(const FiniteSizePoint& p, double c) const {
    return zeta(p, c) * alpha * p.std_error / (p.mean_failure - location);
  }
  // In ln ζ, whose error α se/(Θ̄_f − Θ_loc) is taken at the model's excess c M_eff^(−1/α)
  // rather than the observed one, so that a low mean does not buy itself weight.
  double chi2(double t, double c) const {
    double x = 0;
    for (const FiniteSizePoint& p : *rest) {
      const double model = -std::expm1(-p.width / (std::exp(t) * diameter));
      const double excess =
          c * std::pow(model * p.width * p.effective_height / (diameter * diameter), -1 / alpha);
      x += std::pow((std::log(zeta(p, c)) - std::log(model)) / (alpha * p.std_error / excess), 2);
    }
    return x;
  }
  // min over c of χ²(t, c) + ((c − Ĉ)/se_C)².
  double profile(double t) const {
    auto neg = [&](double c) { return -(chi2(t, c) + std::pow((c - c_hat) / c_se, 2)); };
    const double c = detail::golden_maximum(neg, std::max(1e-3 * c_hat, c_hat - 6 * c_se),
                                            c_hat + 6 * c_se, 1e-8);
    return -neg(c);
  }
};

}  // namespace

FixedPrefactorXiFit fit_xi_fixed_prefactor(const std::vector<FiniteSizePoint>& points,
                                           double alpha, double location, double diameter,
                                           double confidence) {
  constexpr std::string_view where = "fit_xi_fixed_prefactor";
  for (std::size_t i = 0; i < points.size(); ++i) require_point(where, points[i], i);
  require_positive_scalar(where, alpha, "alpha");
  require_positive_scalar(where, diameter, "D");
  if (!std::isfinite(location)) detail::fail(where, "the location must be finite");
  detail::require_confidence(where, confidence);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!(points[i].mean_failure > location))
      detail::fail(where, fmt::format("point {}: the mean {} is not above the location {}", i,
                                      points[i].mean_failure, location));
  double w_big = 0;
  for (const FiniteSizePoint& p : points) w_big = std::max(w_big, p.width);
  std::vector<FiniteSizePoint> big, rest;
  for (const FiniteSizePoint& p : points) (p.width == w_big ? big : rest).push_back(p);
  detail::require_min_size(where, rest.size(), 2, "points below the largest width");

  FixedPrefactorXiFit f{};
  f.confidence = confidence;
  f.prefactor_width = w_big;
  f.n_prefactor = big.size();
  // C on the large systems, W_eff = W: the ξ → 0 limit of the scaling model.
  const ScalingModel large{&big, alpha, location, diameter};
  const LinearC lc = linear_c(large, 0.0);
  double chi2_c = 0;
  for (std::size_t i = 0; i < big.size(); ++i)
    chi2_c += large.weight(i) * std::pow(large.excess(i) - lc.c * large.shape(i, 0.0), 2);
  const double scale_c =
      big.size() > 1 ? std::sqrt(std::max(1.0, chi2_c / static_cast<double>(big.size() - 1))) : 1.0;
  const double se_c = scale_c / std::sqrt(lc.den);
  const double q_c = big.size() > 1 ? quantile_for_scale(confidence, big.size() - 1, scale_c)
                                    : detail::normal_quantile(confidence);
  f.prefactor = {lc.c, se_c, {lc.c - q_c * se_c, lc.c + q_c * se_c}};

  const ZetaModel zm{&rest, alpha, location, diameter, lc.c, se_c};
  // The study's estimate: ξ at C = Ĉ, from a grid of 401 ln ξ (10⁻³ min W … 10³ max W) refined.
  double w_min = std::numeric_limits<double>::infinity(), w_max = 0;
  for (const FiniteSizePoint& p : rest)
    w_min = std::min(w_min, p.width / diameter), w_max = std::max(w_max, p.width / diameter);
  const double t_lo = std::log(1e-3 * w_min), t_hi = std::log(1e3 * w_max);
  constexpr int kN = 401;
  const double step = (t_hi - t_lo) / (kN - 1);
  auto refine = [&](const detail::Scalar& neg) {
    int best = 0;
    for (int k = 1; k < kN; ++k)
      if (neg(t_lo + k * step) > neg(t_lo + best * step)) best = k;
    return detail::golden_maximum(neg, std::max(t_lo, t_lo + (best - 1) * step),
                                  std::min(t_hi, t_lo + (best + 1) * step));
  };
  auto at_c = [&](double t) { return -zm.chi2(t, lc.c); };
  auto prof = [&](double t) { return -zm.profile(t); };
  const double t0 = refine(at_c);
  f.chi2 = zm.chi2(t0, lc.c);
  f.dof = rest.size() - 1;
  f.error_scale = std::sqrt(std::max(1.0, f.chi2 / static_cast<double>(f.dof)));
  const double q = quantile_for_scale(confidence, f.dof, f.error_scale);
  // ξ's interval: the profile over C within (q · error_scale)² of its least.
  const double tp = detail::golden_maximum(prof, std::max(t_lo, t0 - 20 * step),
                                           std::min(t_hi, t0 + 20 * step), 1e-9);
  const double level = prof(tp) - q * q * f.error_scale * f.error_scale;
  bool open_lo = false, open_hi = false;
  double lo = detail::profile_bound(prof, tp, level, -step, t_lo, open_lo);
  double hi = detail::profile_bound(prof, tp, level, step, t_hi, open_hi);
  if (open_lo) lo = -std::numeric_limits<double>::infinity();
  if (open_hi) hi = std::numeric_limits<double>::infinity();
  f.xi = {std::exp(t0), 0.5 * (std::exp(hi) - std::exp(lo)), {std::exp(lo), std::exp(hi)}};
  f.xi_resolved = std::isfinite(lo) && std::isfinite(hi);
  if (!f.xi_resolved) f.xi.std_error = std::nan("");
  for (const FiniteSizePoint& p : points) {
    const bool sets_c = p.width == w_big;
    f.zeta.push_back(sets_c ? std::nan("") : zm.zeta(p, lc.c));
    f.zeta_se.push_back(sets_c ? std::nan("") : zm.zeta_se(p, lc.c));
  }
  if (!std::isfinite(lo) && !std::isfinite(hi))
    f.note = "ξ not resolved: the interval is open on both sides";
  else if (!std::isfinite(lo))
    f.note = fmt::format("ξ not resolved: an upper bound only (ξ < {:.3g})", f.xi.ci.hi);
  else if (!std::isfinite(hi))
    f.note = fmt::format("ξ not resolved: a lower bound only (ξ > {:.3g})", f.xi.ci.lo);
  return f;
}

}  // namespace shields::analysis
