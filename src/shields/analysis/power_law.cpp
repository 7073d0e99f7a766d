#include "shields/analysis/power_law.hpp"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "shields/analysis/detail/least_squares.hpp"
#include "shields/analysis/detail/support.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// +1 when the data lie below x_c, −1 when above: the distance is sign · (x_c − x) > 0.
double side_sign(PowerLawSide side) {
  return side == PowerLawSide::below ? 1.0 : -1.0;
}

const char* side_name(PowerLawSide side) {
  return side == PowerLawSide::below ? "below" : "above";
}

struct LogLine {
  double intercept;  // ln A
  double slope;      // −k
  double cov00, cov01, cov11;
  double sumsq;
};

LogLine fit_log_line(const std::vector<double>& log_d, const std::vector<double>& log_y) {
  LogLine l{};
  gsl_fit_linear(log_d.data(), 1, log_y.data(), 1, log_d.size(), &l.intercept, &l.slope, &l.cov00,
                 &l.cov01, &l.cov11, &l.sumsq);
  return l;
}

std::vector<double> log_distances(const std::vector<double>& x, double critical,
                                  PowerLawSide side) {
  std::vector<double> out;
  out.reserve(x.size());
  for (double v : x) out.push_back(std::log(side_sign(side) * (critical - v)));
  return out;
}

std::vector<double> logs(const std::vector<double>& y) {
  std::vector<double> out;
  out.reserve(y.size());
  for (double v : y) out.push_back(std::log(v));
  return out;
}

Estimate exp_estimate(double log_value, double log_se, double t) {
  const double value = std::exp(log_value);
  return {
      value, value * log_se, {std::exp(log_value - t * log_se), std::exp(log_value + t * log_se)}};
}

Estimate linear_estimate(double value, double se, double t) {
  return {value, se, {value - t * se, value + t * se}};
}

void require_data(std::string_view where, const std::vector<double>& x,
                  const std::vector<double>& y, std::size_t min_n, double confidence) {
  detail::require_same_size(where, x.size(), y.size());
  detail::require_min_size(where, x.size(), min_n, "points");
  detail::require_finite(where, x, "x");
  detail::require_finite(where, y, "y");
  detail::require_positive(where, y, "y");
  detail::require_confidence(where, confidence);
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  if (*lo == *hi) detail::fail(where, "all x are equal: the exponent is undetermined");
}

void require_side(std::string_view where, const std::vector<double>& x, double critical,
                  PowerLawSide side) {
  if (!std::isfinite(critical)) detail::fail(where, "x_c must be finite");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(side_sign(side) * (critical - x[i]) > 0.0)) {
      detail::fail(where, fmt::format("x[{}] = {} is not strictly {} x_c = {}", i, x[i],
                                      side_name(side), critical));
    }
  }
}

// x_c = edge + sign · span · exp(c): beyond the data for every real c.
struct CriticalMap {
  double edge;
  double sign;
  double span;
  double at(double c) const { return edge + sign * span * std::exp(c); }
};

CriticalMap make_critical_map(const std::vector<double>& x, PowerLawSide side) {
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  return {side == PowerLawSide::below ? *hi : *lo, side_sign(side), *hi - *lo};
}

// The c (ln of the gap to the data, in units of the x span) with the least log-space residual,
// searched on a grid from 1e-4 to 1e2 spans: a start the local solver cannot miss by much.
double grid_start(const std::vector<double>& x, const std::vector<double>& log_y,
                  const CriticalMap& map, PowerLawSide side) {
  constexpr int n = 121;
  constexpr double lo = -9.2;
  constexpr double hi = 4.6;
  double best_c = lo;
  double best_ss = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double c = lo + (hi - lo) * i / (n - 1);
    const double ss = fit_log_line(log_distances(x, map.at(c), side), log_y).sumsq;
    if (ss < best_ss) {
      best_ss = ss;
      best_c = c;
    }
  }
  return best_c;
}

}  // namespace

double power_law(double x, double amplitude, double exponent, double critical, PowerLawSide side) {
  const double d = side_sign(side) * (critical - x);
  if (!(d > 0.0)) return kNaN;
  return amplitude * std::pow(d, -exponent);
}

double power_law(const PowerLawFit& fit, double x) {
  return power_law(x, fit.amplitude.value, fit.exponent.value, fit.critical.value, fit.side);
}

PowerLawFit fit_power_law_fixed(const std::vector<double>& x, const std::vector<double>& y,
                                double critical, PowerLawSide side, double confidence) {
  constexpr std::string_view where = "fit_power_law_fixed";
  require_data(where, x, y, 3, confidence);
  require_side(where, x, critical, side);
  const LogLine line = fit_log_line(log_distances(x, critical, side), logs(y));
  PowerLawFit fit{};
  fit.n_points = x.size();
  fit.dof = x.size() - 2;
  const double t = detail::t_quantile(confidence, fit.dof);
  // gsl_fit_linear's covariance is already scaled by the residual variance sumsq / (n − 2).
  fit.amplitude = exp_estimate(line.intercept, std::sqrt(line.cov00), t);
  fit.exponent = linear_estimate(-line.slope, std::sqrt(line.cov11), t);
  fit.critical = {critical, 0.0, {critical, critical}};
  fit.critical_fitted = false;
  fit.side = side;
  fit.log_residual_rms = std::sqrt(line.sumsq / static_cast<double>(fit.dof));
  fit.confidence = confidence;
  return fit;
}

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          PowerLawSide side, double confidence) {
  constexpr std::string_view where = "fit_power_law";
  require_data(where, x, y, 4, confidence);
  const std::vector<double> log_y = logs(y);
  const CriticalMap map = make_critical_map(x, side);
  const double c0 = grid_start(x, log_y, map, side);
  const LogLine line0 = fit_log_line(log_distances(x, map.at(c0), side), log_y);

  // Parameters (ln A, k, c); residuals of ln y.
  const detail::Residuals residuals = [&](const std::vector<double>& p, std::vector<double>& r) {
    const double critical = map.at(p[2]);
    for (std::size_t i = 0; i < x.size(); ++i) {
      r[i] = log_y[i] - (p[0] - p[1] * std::log(map.sign * (critical - x[i])));
    }
  };
  const auto ls =
      detail::nonlinear_least_squares(residuals, {line0.intercept, -line0.slope, c0}, x.size());
  if (!ls) throw std::runtime_error(fmt::format("{}: the least-squares solver failed", where));

  PowerLawFit fit{};
  fit.n_points = x.size();
  fit.dof = x.size() - 3;
  const double s2 = ls->chi2 / static_cast<double>(fit.dof);
  const auto se = [&](std::size_t i) { return std::sqrt(s2 * ls->covariance[i * 3 + i]); };
  const double t = detail::t_quantile(confidence, fit.dof);
  const double c = ls->params[2];
  fit.amplitude = exp_estimate(ls->params[0], se(0), t);
  fit.exponent = linear_estimate(ls->params[1], se(1), t);
  const double a = map.at(c - t * se(2));
  const double b = map.at(c + t * se(2));
  fit.critical = {map.at(c), map.span * std::exp(c) * se(2), {std::min(a, b), std::max(a, b)}};
  fit.critical_fitted = true;
  fit.side = side;
  fit.log_residual_rms = std::sqrt(s2);
  fit.confidence = confidence;
  return fit;
}

}  // namespace shields::analysis
