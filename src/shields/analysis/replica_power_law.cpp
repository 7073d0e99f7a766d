#include "shields/analysis/replica_power_law.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "shields/analysis/detail/least_squares.hpp"
#include "shields/analysis/detail/profile.hpp"
#include "shields/analysis/detail/support.hpp"
#include "shields/analysis/stats.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double sign_of(PowerLawSide side) { return side == PowerLawSide::below ? 1.0 : -1.0; }

// Weighted straight line v = a + b u: the closed form, its unscaled covariance and χ².
struct Line {
  double a = kNaN, b = kNaN, var_a = kNaN, var_b = kNaN, cov = kNaN, chi2 = kInf;
};

Line weighted_line(const std::vector<double>& u, const std::vector<double>& v,
                   const std::vector<double>& w) {
  double s = 0, su = 0, sv = 0, suu = 0, suv = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    s += w[i], su += w[i] * u[i], sv += w[i] * v[i];
    suu += w[i] * u[i] * u[i], suv += w[i] * u[i] * v[i];
  }
  const double det = s * suu - su * su;
  Line l;
  if (!(det > 0.0)) return l;
  l.b = (s * suv - su * sv) / det;
  l.a = (suu * sv - su * suv) / det;
  l.var_a = suu / det, l.var_b = s / det, l.cov = -su / det;
  l.chi2 = 0;
  for (std::size_t i = 0; i < u.size(); ++i) l.chi2 += w[i] * std::pow(v[i] - l.a - l.b * u[i], 2);
  return l;
}

// The usable means in log space.
struct LogMeans {
  std::vector<double> x, v, w;
  std::vector<std::size_t> group;
};

// ln(m) = ln A − k ln d(x_c): the line in u = ln d at x_c, over the points of `only` (all if
// npos); χ² = inf where a point is not beyond x_c.
Line line_at(const LogMeans& m, double xc, PowerLawSide side,
             std::size_t only = static_cast<std::size_t>(-1)) {
  std::vector<double> u, v, w;
  for (std::size_t i = 0; i < m.x.size(); ++i) {
    if (only != static_cast<std::size_t>(-1) && m.group[i] != only) continue;
    const double d = sign_of(side) * (xc - m.x[i]);
    if (!(d > 0.0)) return Line{};
    u.push_back(std::log(d)), v.push_back(m.v[i]), w.push_back(m.w[i]);
  }
  return weighted_line(u, v, w);
}

std::vector<ReplicaMean> replica_means(const std::vector<ReplicaPoint>& points) {
  std::vector<ReplicaMean> out;
  for (const ReplicaPoint& p : points) {
    ReplicaMean m{p.x, kNaN, kNaN, p.y.size(), p.censored, p.group, false, ""};
    if (!p.y.empty()) m.mean = mean(p.y);
    if (p.y.size() >= 2) m.sd = standard_deviation(p.y);
    if (p.censored > 0)
      m.why = fmt::format("{} of {} replicas did not end: the mean is only a lower bound",
                          p.censored, p.censored + p.y.size());
    else if (p.y.size() < 2)
      m.why = "fewer than 2 replicas: no standard deviation";
    else if (!(m.mean > 0.0))
      m.why = "mean not positive";
    else if (!(m.sd > 0.0))
      m.why = "no spread among the replicas";
    else
      m.used = true;
    out.push_back(m);
  }
  return out;
}

LogMeans log_means(const std::vector<ReplicaMean>& means, const std::optional<Interval>& beyond,
                   PowerLawSide side) {
  LogMeans m;
  for (const ReplicaMean& r : means) {
    if (!r.used) continue;
    if (beyond && !(sign_of(side) * ((side == PowerLawSide::below ? beyond->lo : beyond->hi) -
                                     r.x) > 0.0))
      continue;
    const double sigma = r.sd / (r.mean * std::sqrt(static_cast<double>(r.n)));
    m.x.push_back(r.x), m.v.push_back(std::log(r.mean)), m.w.push_back(1.0 / (sigma * sigma));
    m.group.push_back(r.group);
  }
  return m;
}

// x_c = edge + sign · span · e^c beyond the data.
struct Gap {
  double edge, sign, span;
  double at(double c) const { return edge + sign * span * std::exp(c); }
};

Gap gap_of(const LogMeans& m, PowerLawSide side) {
  const auto [lo, hi] = std::minmax_element(m.x.begin(), m.x.end());
  return {side == PowerLawSide::below ? *hi : *lo, sign_of(side), std::max(*hi - *lo, 1e-12)};
}

constexpr double kCLo = -9.2, kCHi = 4.6;

void fill_scale(ReplicaPowerLawFit& f, double chi2_min) {
  f.chi2 = chi2_min;
  f.error_scale = std::sqrt(std::max(1.0, chi2_min / static_cast<double>(f.dof)));
}

double quantile_for(const ReplicaPowerLawFit& f) {
  return f.error_scale > 1.0 ? detail::t_quantile(f.confidence, f.dof)
                             : detail::normal_quantile(f.confidence);
}

// The region {(x_c, k) : χ² <= χ²_min + Δ} projected on k and on ln A, over x_c at the c values
// given: at fixed x_c χ² is exactly quadratic in (ln A, k).
void project(const LogMeans& m, PowerLawSide side, const Gap& gap, const std::vector<double>& cs,
             double chi2_min, double delta, Interval& k_ci, Interval& la_ci) {
  k_ci = {kInf, -kInf}, la_ci = {kInf, -kInf};
  for (double c : cs) {
    const Line l = line_at(m, gap.at(c), side);
    const double room = chi2_min + delta - l.chi2;
    if (!(room >= 0.0)) continue;
    const double hk = std::sqrt(room * l.var_b), ha = std::sqrt(room * l.var_a);
    k_ci = {std::min(k_ci.lo, -l.b - hk), std::max(k_ci.hi, -l.b + hk)};
    la_ci = {std::min(la_ci.lo, l.a - ha), std::max(la_ci.hi, l.a + ha)};
  }
}

void set_line_estimates(ReplicaPowerLawFit& f, const Line& l, double q) {
  const double s = f.error_scale;
  f.exponent = {-l.b, s * std::sqrt(l.var_b), {-l.b - q * s * std::sqrt(l.var_b),
                                                -l.b + q * s * std::sqrt(l.var_b)}};
  const double sa = s * std::sqrt(l.var_a);
  f.amplitude = {std::exp(l.a), std::exp(l.a) * sa, {std::exp(l.a - q * sa), std::exp(l.a + q * sa)}};
}

void fit_fitted_critical(ReplicaPowerLawFit& f, const LogMeans& m) {
  const Gap gap = gap_of(m, f.side);
  auto neg = [&](double c) { return -line_at(m, gap.at(c), f.side).chi2; };
  constexpr int kN = 161;
  int best = 0;
  double best_v = -kInf;
  for (int i = 0; i < kN; ++i) {
    const double v = neg(kCLo + (kCHi - kCLo) * i / (kN - 1));
    if (v > best_v) best_v = v, best = i;
  }
  const double step = (kCHi - kCLo) / (kN - 1);
  const double c0 = detail::golden_maximum(neg, std::max(kCLo, kCLo + (best - 1) * step),
                                           std::min(kCHi, kCLo + (best + 1) * step));
  const Line l0 = line_at(m, gap.at(c0), f.side);
  fill_scale(f, l0.chi2);
  const double q = quantile_for(f), delta = q * q * f.error_scale * f.error_scale;
  bool open_far = false, open_near = false;
  const double c_hi = detail::profile_bound(neg, c0, -(l0.chi2 + delta), 0.1, kCHi + 4.6, open_far);
  const double c_lo = detail::profile_bound(neg, c0, -(l0.chi2 + delta), -0.1, kCLo, open_near);
  const double xa = gap.at(c_lo), xb = open_far ? gap.sign * kInf : gap.at(c_hi);
  f.critical = {gap.at(c0), kNaN, {std::min(xa, xb), std::max(xa, xb)}};
  f.critical.std_error = 0.5 * (f.critical.ci.hi - f.critical.ci.lo);
  f.critical_open = open_far;
  std::vector<double> cs;
  for (int i = 0; i <= 400; ++i) cs.push_back(c_lo + (std::min(c_hi, kCHi + 4.6) - c_lo) * i / 400);
  cs.push_back(c0);
  Interval k_ci, la_ci;
  project(m, f.side, gap, cs, l0.chi2, delta, k_ci, la_ci);
  set_line_estimates(f, l0, q);
  f.exponent.ci = k_ci;
  f.amplitude.ci = {std::exp(la_ci.lo), std::exp(la_ci.hi)};
}

// x_c given, or its interval propagated: the hull over x_c in ci of the fixed-x_c intervals.
void fit_given_critical(ReplicaPowerLawFit& f, const LogMeans& m, const Estimate& xc) {
  const Line l0 = line_at(m, xc.value, f.side);
  if (!std::isfinite(l0.chi2))
    throw std::runtime_error("fit_replica_power_law: the weighted line at x_c has no solution");
  fill_scale(f, l0.chi2);
  const double q = quantile_for(f);
  set_line_estimates(f, l0, q);
  f.critical = xc;
  if (xc.ci.hi > xc.ci.lo) {
    for (int i = 0; i <= 100; ++i) {
      const double x = xc.ci.lo + (xc.ci.hi - xc.ci.lo) * i / 100;
      const Line l = line_at(m, x, f.side);
      if (!std::isfinite(l.chi2)) continue;
      const double h = q * f.error_scale * std::sqrt(l.var_b);
      const double ha = q * f.error_scale * std::sqrt(l.var_a);
      f.exponent.ci = {std::min(f.exponent.ci.lo, -l.b - h), std::max(f.exponent.ci.hi, -l.b + h)};
      f.amplitude.ci = {std::min(f.amplitude.ci.lo, std::exp(l.a - ha)),
                        std::max(f.amplitude.ci.hi, std::exp(l.a + ha))};
    }
  }
}

// One (A, k) for every bed against one per bed, at the joint x_c: extra-sum-of-squares F test.
void sameness_test(ReplicaPowerLawFit& f, const LogMeans& m) {
  std::vector<std::size_t> groups(m.group);
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  f.n_groups = groups.size();
  f.same_f = f.same_p = kNaN;
  f.same_dof1 = f.same_dof2 = 0;
  if (groups.size() < 2) return;
  double chi2_sep = 0;
  for (std::size_t g : groups) {
    const Line l = line_at(m, f.critical.value, f.side, g);
    if (!std::isfinite(l.chi2)) return;  // a bed with fewer than 2 points at this x_c
    chi2_sep += l.chi2;
  }
  const std::size_t p_sep = 2 * groups.size() + (f.critical_fitted ? 1 : 0);
  if (m.x.size() <= p_sep) return;
  f.same_dof1 = 2 * (groups.size() - 1);
  f.same_dof2 = m.x.size() - p_sep;
  const double num = std::max(0.0, f.chi2 - chi2_sep) / static_cast<double>(f.same_dof1);
  const double den = chi2_sep / static_cast<double>(f.same_dof2);
  f.same_f = den > 0 ? num / den : kInf;
  f.same_p = gsl_cdf_fdist_Q(f.same_f, static_cast<double>(f.same_dof1),
                             static_cast<double>(f.same_dof2));
}

}  // namespace

ReplicaPowerLawFit fit_replica_power_law(const std::vector<ReplicaPoint>& points,
                                         PowerLawSide side, std::optional<Estimate> critical,
                                         double confidence) {
  constexpr std::string_view where = "fit_replica_power_law";
  detail::require_confidence(where, confidence);
  for (const ReplicaPoint& p : points) {
    detail::require_finite(where, p.y, "replica values");
    if (!std::isfinite(p.x)) detail::fail(where, "x must be finite");
  }
  if (critical && !(std::isfinite(critical->value) && critical->ci.lo <= critical->value &&
                    critical->value <= critical->ci.hi && std::isfinite(critical->ci.lo) &&
                    std::isfinite(critical->ci.hi)))
    detail::fail(where, "x_c and its interval must be finite with lo <= x_c <= hi");
  ReplicaPowerLawFit f{};
  f.side = side;
  f.confidence = confidence;
  f.critical_fitted = !critical;
  f.means = replica_means(points);
  for (const ReplicaMean& r : f.means) {
    f.n_censored_runs += r.censored;
    f.n_excluded_points += !r.used;
  }
  const LogMeans m = log_means(
      f.means, critical ? std::optional<Interval>(critical->ci) : std::nullopt, side);
  f.n_points = m.x.size();
  const std::size_t params = critical ? 2 : 3;
  detail::require_min_size(where, f.n_points, params + 1, "usable means");
  f.dof = f.n_points - params;
  const double x0 = m.x.front();
  if (std::all_of(m.x.begin(), m.x.end(), [&](double v) { return v == x0; }))
    detail::fail(where, "all x are equal: the exponent is undetermined");
  const detail::GslErrorsAsCodes guard;
  if (critical)
    fit_given_critical(f, m, *critical);
  else
    fit_fitted_critical(f, m);
  sameness_test(f, m);
  return f;
}

OffsetPowerLawFit fit_offset_power_law(const std::vector<double>& x, const std::vector<double>& y,
                                       const std::vector<double>& se, double critical,
                                       PowerLawSide side, double confidence) {
  constexpr std::string_view where = "fit_offset_power_law";
  detail::require_same_size(where, x.size(), y.size());
  detail::require_same_size(where, x.size(), se.size());
  detail::require_min_size(where, x.size(), 4, "points");
  detail::require_finite(where, x, "x");
  detail::require_finite(where, y, "y");
  detail::require_positive(where, se, "se");
  detail::require_confidence(where, confidence);
  if (!std::isfinite(critical)) detail::fail(where, "x_c must be finite");
  std::vector<double> d;
  for (std::size_t i = 0; i < x.size(); ++i) {
    d.push_back(sign_of(side) * (critical - x[i]));
    if (!(d.back() > 0.0))
      detail::fail(where, fmt::format("x[{}] = {} is not strictly on the data side of x_c = {}", i,
                                      x[i], critical));
  }
  std::vector<double> w;
  for (double s : se) w.push_back(1.0 / (s * s));
  // At fixed k the model y = y_0 + A d^−k is a weighted straight line in d^−k.
  auto at_k = [&](double k) {
    std::vector<double> u;
    for (double v : d) u.push_back(std::pow(v, -k));
    return weighted_line(u, y, w);
  };
  auto neg = [&](double t) { return -at_k(std::exp(t)).chi2; };
  double best_t = std::log(0.05), best_v = -kInf;
  for (int i = 0; i <= 120; ++i) {
    const double t = std::log(0.01) + (std::log(20.0) - std::log(0.01)) * i / 120;
    if (neg(t) > best_v) best_v = neg(t), best_t = t;
  }
  const double step = (std::log(20.0) - std::log(0.01)) / 120;
  const double t0 = detail::golden_maximum(neg, best_t - step, best_t + step);
  const Line l = at_k(std::exp(t0));
  OffsetPowerLawFit f{};
  f.critical = critical;
  f.side = side;
  f.confidence = confidence;
  f.n_points = x.size();
  f.dof = x.size() - 3;
  f.chi2 = l.chi2;
  f.error_scale = std::sqrt(std::max(1.0, l.chi2 / static_cast<double>(f.dof)));
  const double q = f.error_scale > 1.0 ? detail::t_quantile(confidence, f.dof)
                                       : detail::normal_quantile(confidence);
  const double delta = q * q * f.error_scale * f.error_scale;
  bool open_lo = false, open_hi = false;
  const double tlo = detail::profile_bound(neg, t0, -(l.chi2 + delta), -0.05, std::log(1e-3), open_lo);
  const double thi = detail::profile_bound(neg, t0, -(l.chi2 + delta), 0.05, std::log(50.0), open_hi);
  const double k = std::exp(t0);
  f.exponent = {k, kNaN, {open_lo ? 0.0 : std::exp(tlo), open_hi ? kInf : std::exp(thi)}};
  f.exponent.std_error = 0.5 * (f.exponent.ci.hi - f.exponent.ci.lo);
  const double s = f.error_scale;
  f.offset = {l.a, s * std::sqrt(l.var_a), {kInf, -kInf}};
  f.amplitude = {l.b, s * std::sqrt(l.var_b), {kInf, -kInf}};
  // y_0's and A's intervals: the region {χ² <= χ²_min + Δ} projected, as in project() (χ² is
  // quadratic in (y_0, A) at fixed k), over k across its interval.
  const double ka = open_lo ? 1e-3 : std::exp(tlo), kb = open_hi ? 50.0 : std::exp(thi);
  for (int i = 0; i <= 200; ++i) {
    const Line li = at_k(ka * std::pow(kb / ka, i / 200.0));
    const double room = l.chi2 + delta - li.chi2;
    if (!(room >= 0.0)) continue;
    const double h0 = std::sqrt(room * li.var_a), ha = std::sqrt(room * li.var_b);
    f.offset.ci = {std::min(f.offset.ci.lo, li.a - h0), std::max(f.offset.ci.hi, li.a + h0)};
    f.amplitude.ci = {std::min(f.amplitude.ci.lo, li.b - ha), std::max(f.amplitude.ci.hi, li.b + ha)};
  }
  return f;
}

}  // namespace shields::analysis
