#include "shields/analysis/weibull_collapse.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "shields/analysis/detail/profile.hpp"
#include "shields/analysis/detail/support.hpp"
#include "shields/analysis/stats.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The pooled samples; with weakest_link the scale of group s is β_1 M_s^(−1/α), otherwise free.
// For fixed (α, Θ_loc) every scale has a closed-form maximum, so ℓ is a function of (α, Θ_loc):
//   weakest link: ℓ = n ln α − n ln(S/n) + Σ ln M + (α − 1) Σ ln z − n,  S = Σ M_i z_i^α,
//   free:         ℓ = Σ_s [n_s ln α − n_s ln(S_s/n_s) + (α − 1) Σ_s ln z − n_s],  S_s = Σ_s z^α,
// with z = Θ − Θ_loc; the sums of exponentials are taken with a shift (log-sum-exp).
struct Pooled {
  std::vector<double> x;
  std::vector<std::size_t> g;
  std::vector<double> log_m;  // per group
  std::vector<double> n_g;    // per group
  double x_min = 0, sd = 0;
  bool weakest_link = true;

  double n() const { return static_cast<double>(x.size()); }
  // log-sums per "bin" (one bin for the weakest link, one per group otherwise) of ln M + α ln z.
  std::vector<double> log_sums(const std::vector<double>& lz, double alpha) const {
    const std::size_t nb = weakest_link ? 1 : n_g.size();
    std::vector<double> top(nb, -kInf), sum(nb, 0.0);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::size_t b = weakest_link ? 0 : g[i];
      top[b] = std::max(top[b], term(lz, i, alpha));
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::size_t b = weakest_link ? 0 : g[i];
      sum[b] += std::exp(term(lz, i, alpha) - top[b]);
    }
    for (std::size_t b = 0; b < nb; ++b) sum[b] = top[b] + std::log(sum[b]);
    return sum;
  }
  double term(const std::vector<double>& lz, std::size_t i, double alpha) const {
    return (weakest_link ? log_m[g[i]] : 0.0) + alpha * lz[i];
  }
  bool log_z(double loc, std::vector<double>& lz) const {
    lz.resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!(x[i] - loc > 0.0)) return false;
      lz[i] = std::log(x[i] - loc);
    }
    return true;
  }
};

double loglik(const Pooled& d, double alpha, double loc) {
  std::vector<double> lz;
  if (!(alpha > 0.0) || !d.log_z(loc, lz)) return -kInf;
  const std::vector<double> ls = d.log_sums(lz, alpha);
  double sum_lz = 0.0, sum_lm = 0.0;
  for (std::size_t i = 0; i < d.x.size(); ++i) sum_lz += lz[i], sum_lm += d.log_m[d.g[i]];
  double ll = d.n() * std::log(alpha) + (alpha - 1.0) * sum_lz - d.n();
  if (d.weakest_link) return ll - d.n() * (ls[0] - std::log(d.n())) + sum_lm;
  for (std::size_t s = 0; s < d.n_g.size(); ++s) ll -= d.n_g[s] * (ls[s] - std::log(d.n_g[s]));
  return ll;
}

// dℓ/dα / n: the (weighted) mean of ln z under the weights of the sums, minus 1/α and the plain
// mean of ln z; `slope` gets its derivative in α, the weighted variance of ln z plus 1/α² > 0, so
// the root is unique.
double shape_equation(const Pooled& d, const std::vector<double>& lz, double alpha, double& slope) {
  const std::vector<double> ls = d.log_sums(lz, alpha);
  const std::size_t nb = ls.size();
  std::vector<double> m1(nb, 0.0), m2(nb, 0.0);
  double plain = 0.0;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const std::size_t b = d.weakest_link ? 0 : d.g[i];
    const double p = std::exp(d.term(lz, i, alpha) - ls[b]);
    m1[b] += p * lz[i], m2[b] += p * lz[i] * lz[i];
    plain += lz[i];
  }
  double weighted = 0.0, variance = 0.0;
  for (std::size_t b = 0; b < nb; ++b) {
    const double share = d.weakest_link ? 1.0 : d.n_g[b] / d.n();
    weighted += share * m1[b], variance += share * (m2[b] - m1[b] * m1[b]);
  }
  slope = std::max(variance, 0.0) + 1.0 / (alpha * alpha);
  return weighted - 1.0 / alpha - plain / d.n();
}

// α̂(Θ_loc): bracket the root in u = ln α, then Newton steps kept inside the bracket (bisection
// where a step would leave it); NaN when there is no root.
double best_alpha(const Pooled& d, double loc) {
  std::vector<double> lz;
  if (!d.log_z(loc, lz)) return kNaN;
  double slope = 0;
  auto h = [&](double u) { return shape_equation(d, lz, std::exp(u), slope); };
  double lo = std::log(0.1), hi = std::log(10.0);
  for (int i = 0; i < 40 && h(lo) > 0.0; ++i) lo -= 2.0;
  for (int i = 0; i < 40 && h(hi) < 0.0; ++i) hi += 2.0;
  if (!(h(lo) <= 0.0 && h(hi) >= 0.0)) return kNaN;
  double u = 0.5 * (lo + hi);
  for (int i = 0; i < 100 && hi - lo > 1e-12; ++i) {
    const double v = h(u);
    if (v == 0.0) break;
    (v < 0.0 ? lo : hi) = u;
    const double next = u - v / (std::exp(u) * slope);
    const double stepped = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
    if (std::abs(stepped - u) < 1e-13) break;
    u = stepped;
  }
  return std::exp(u);
}

// Θ_loc = min(x) − sd · e^u on a grid of offsets from 1e-6 to 1e3 sample standard deviations, as
// fit_weibull (weibull.cpp).
constexpr double kGridLo = -13.8, kGridHi = 6.9;
constexpr int kGridN = 64;
double grid_u(int i) { return kGridLo + (kGridHi - kGridLo) * i / (kGridN - 1); }
double location_at(const Pooled& d, double u) { return d.x_min - d.sd * std::exp(u); }

// The u of the best interior local maximum of f on the grid, refined; NaN when there is none.
// With `edge_high`, a maximum at the upper end of the grid (the location far below the data) is
// taken too: the profile over α uses it, the point estimate does not.
double best_interior(const detail::Scalar& f, bool edge_high = false) {
  std::vector<double> v(kGridN);
  for (int i = 0; i < kGridN; ++i) v[i] = f(grid_u(i));
  int best = -1;
  for (int i = 1; i + 1 < kGridN; ++i) {
    const bool local = v[i] >= v[i - 1] && v[i] >= v[i + 1] && (v[i] > v[i - 1] || v[i] > v[i + 1]);
    if (local && std::isfinite(v[i]) && (best < 0 || v[i] > v[best])) best = i;
  }
  if (edge_high && std::isfinite(v.back()) && v.back() > v[kGridN - 2] &&
      (best < 0 || v.back() > v[best]))
    return grid_u(kGridN - 1);
  if (best < 0) return kNaN;
  return detail::golden_maximum(f, grid_u(best - 1), grid_u(best + 1), 1e-10);
}

struct Optimum {
  double alpha, loc, ll;
};

// The maximum of ℓ over α (and Θ_loc when `fixed` is NaN).
Optimum maximise(const Pooled& d, double fixed) {
  if (std::isfinite(fixed)) {
    const double a = best_alpha(d, fixed);
    return {a, fixed, std::isfinite(a) ? loglik(d, a, fixed) : -kInf};
  }
  auto prof = [&](double u) {
    const double loc = location_at(d, u), a = best_alpha(d, loc);
    return std::isfinite(a) ? loglik(d, a, loc) : -kInf;
  };
  const double u = best_interior(prof);
  if (!std::isfinite(u)) return {kNaN, kNaN, -kInf};
  const double loc = location_at(d, u), a = best_alpha(d, loc);
  return {a, loc, loglik(d, a, loc)};
}

Pooled pool(const std::vector<WeibullGroup>& groups, bool weakest_link) {
  Pooled d;
  d.weakest_link = weakest_link;
  for (std::size_t s = 0; s < groups.size(); ++s) {
    d.log_m.push_back(std::log(groups[s].size));
    d.n_g.push_back(static_cast<double>(groups[s].samples.size()));
    for (double v : groups[s].samples) d.x.push_back(v), d.g.push_back(s);
  }
  d.x_min = *std::min_element(d.x.begin(), d.x.end());
  d.sd = standard_deviation(d.x);
  return d;
}

void require_groups(std::string_view where, const std::vector<WeibullGroup>& groups,
                    std::optional<double> location, double confidence) {
  detail::require_min_size(where, groups.size(), 1, "groups");
  detail::require_confidence(where, confidence);
  std::size_t n = 0;
  for (std::size_t s = 0; s < groups.size(); ++s) {
    const WeibullGroup& gr = groups[s];
    detail::require_min_size(where, gr.samples.size(), 2, fmt::format("samples in group {}", s));
    detail::require_finite(where, gr.samples, fmt::format("samples of group {}", s));
    if (!(gr.size > 0.0 && std::isfinite(gr.size)))
      detail::fail(where, fmt::format("group {} has size {}: sizes must be positive", s, gr.size));
    for (double v : gr.samples)
      if (location && !(v - *location > 0.0))
        detail::fail(where, fmt::format("sample {} of group {} is not above the location {}", v, s,
                                        *location));
    n += gr.samples.size();
  }
  detail::require_min_size(where, n, location ? 3 : 5);
  if (location && !std::isfinite(*location)) detail::fail(where, "the location must be finite");
}

// α's profile interval: ℓ_p(α) = max over Θ_loc (or at the given one) within χ²_1/2 of ℓ_max.
Interval alpha_interval(const Pooled& d, const Optimum& best, double fixed, double level) {
  const double u_best = std::isfinite(fixed) ? 0.0 : std::log((d.x_min - best.loc) / d.sd);
  auto prof = [&](double t) {
    const double a = std::exp(t);
    if (std::isfinite(fixed)) return loglik(d, a, fixed);
    auto at = [&](double u) { return loglik(d, a, location_at(d, u)); };
    // Near the estimate the maximum over Θ_loc lies close to the estimate's: a local search,
    // and the whole grid only when it ends at the edge of its window.
    double u = detail::golden_maximum(at, u_best - 3.0, u_best + 3.0, 1e-9);
    if (std::abs(u - u_best) > 2.99) u = best_interior(at, true);
    return at(u);
  };
  const double t0 = std::log(best.alpha);
  bool open_lo = false, open_hi = false;
  const double lo = detail::profile_bound(prof, t0, level, -0.05, t0 - std::log(100.0), open_lo);
  const double hi = detail::profile_bound(prof, t0, level, 0.05, t0 + std::log(100.0), open_hi);
  return {open_lo ? 0.0 : std::exp(lo), open_hi ? kInf : std::exp(hi)};
}

// Θ_loc's profile interval: ℓ_p(Θ_loc) = max over α, walked in u from the estimate.
Interval location_interval(const Pooled& d, const Optimum& best, double level, bool& open_below) {
  auto prof = [&](double u) {
    const double loc = location_at(d, u), a = best_alpha(d, loc);
    return std::isfinite(a) ? loglik(d, a, loc) : -kInf;
  };
  const double u0 = std::log((d.x_min - best.loc) / d.sd);
  bool open_top = false;
  const double u_lo = detail::profile_bound(prof, u0, level, 0.1, kGridHi + 4.6, open_below);
  const double u_hi = detail::profile_bound(prof, u0, level, -0.1, kGridLo, open_top);
  return {open_below ? -kInf : location_at(d, u_lo), open_top ? d.x_min : location_at(d, u_hi)};
}

}  // namespace

WeibullCollapseFit fit_weibull_collapse(const std::vector<WeibullGroup>& groups,
                                        std::optional<double> location, double confidence) {
  constexpr std::string_view where = "fit_weibull_collapse";
  require_groups(where, groups, location, confidence);
  const Pooled d = pool(groups, true);
  if (!(d.sd > 0.0)) detail::fail(where, "all samples are equal: the shape is undetermined");
  const double fixed = location ? *location : kNaN;
  const Optimum best = maximise(d, fixed);
  if (!std::isfinite(best.alpha)) {
    throw std::runtime_error(fmt::format(
        "{}: the likelihood has no interior maximum{} (shape < 1, or the location runs off far "
        "below the data); give the location",
        where, location ? "" : " in the location"));
  }
  WeibullCollapseFit f{};
  f.confidence = confidence;
  f.n_groups = groups.size();
  f.n_samples = d.x.size();
  f.alpha = best.alpha;
  f.location = best.loc;
  f.location_fitted = !location;
  f.log_likelihood = best.ll;
  const double level = best.ll - 0.5 * gsl_cdf_chisq_Qinv(1.0 - confidence, 1.0);
  f.alpha_ci = alpha_interval(d, best, fixed, level);
  f.location_ci = location ? Interval{*location, *location}
                           : location_interval(d, best, level, f.location_open_below);
  // β_1^α = S / n with S = Σ M z^α.
  std::vector<double> lz;
  d.log_z(best.loc, lz);
  f.beta_unit = std::exp((d.log_sums(lz, best.alpha)[0] - std::log(d.n())) / best.alpha);
  for (const WeibullGroup& gr : groups)
    f.group_beta.push_back(f.beta_unit * std::pow(gr.size, -1.0 / best.alpha));
  // The free-β model, nested around it: ℓ_free >= ℓ at its own maximum.
  const Optimum free = maximise(pool(groups, false), fixed);
  f.free_log_likelihood = std::max(free.ll, loglik(pool(groups, false), best.alpha, best.loc));
  f.lr_statistic = std::max(0.0, 2.0 * (f.free_log_likelihood - f.log_likelihood));
  f.lr_dof = groups.size() - 1;
  f.lr_p_value = f.lr_dof ? gsl_cdf_chisq_Q(f.lr_statistic, static_cast<double>(f.lr_dof)) : kNaN;
  return f;
}

XiCollapseFit fit_weibull_collapse_xi(const std::vector<WeibullGroup>& groups,
                                      const std::vector<double>& widths,
                                      std::optional<double> location, double confidence) {
  constexpr std::string_view where = "fit_weibull_collapse_xi";
  require_groups(where, groups, location, confidence);
  if (widths.size() != groups.size()) detail::fail(where, "one width per group");
  for (double w : widths)
    if (!(w > 0 && std::isfinite(w))) detail::fail(where, fmt::format("a width {} is not positive", w));
  const auto [wmin, wmax] = std::minmax_element(widths.begin(), widths.end());
  if (!(*wmax > *wmin)) detail::fail(where, "every width is the same: ξ is undetermined");
  const double fixed = location ? *location : kNaN;
  auto sized = [&](double xi) {
    std::vector<WeibullGroup> g = groups;
    for (std::size_t s = 0; s < g.size(); ++s)
      g[s].size = -std::expm1(-widths[s] / xi) * widths[s] * groups[s].size;
    return g;
  };
  auto prof = [&](double u) {
    const std::vector<WeibullGroup> g = sized(std::exp(u));
    for (const auto& gr : g)
      if (!(gr.size > 0)) return -kInf;
    return maximise(pool(g, true), fixed).ll;
  };
  const double u0 = std::log(0.01 * *wmin), u1 = std::log(100 * *wmax);
  constexpr int n = 48;
  auto u_of = [&](int i) { return u0 + (u1 - u0) * i / (n - 1); };
  int best = 0;
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) {
    v[i] = prof(u_of(i));
    if (v[i] > v[best]) best = i;
  }
  if (!std::isfinite(v[best]))
    throw std::runtime_error(fmt::format("{}: the collapse has no maximum at any ξ", where));
  double u_best = u_of(best);
  if (best > 0 && best + 1 < n) u_best = detail::golden_maximum(prof, u_of(best - 1), u_of(best + 1), 1e-9);
  const double level = prof(u_best) - 0.5 * gsl_cdf_chisq_Qinv(1.0 - confidence, 1.0);
  bool open_lo = false, open_hi = false;
  const double step = (u1 - u0) / (n - 1);
  const double lo = detail::profile_bound(prof, u_best, level, -step, u0, open_lo);
  const double hi = detail::profile_bound(prof, u_best, level, step, u1, open_hi);
  XiCollapseFit f{};
  f.xi_ci = {open_lo ? 0.0 : std::exp(lo), open_hi ? kInf : std::exp(hi)};
  f.xi_resolved = !open_lo && !open_hi;
  f.xi = f.xi_resolved ? std::exp(u_best) : kNaN;
  f.fit = fit_weibull_collapse(sized(std::exp(u_best)), location, confidence);
  return f;
}

OnsetThreshold estimate_onset_threshold(const std::vector<WeibullGroup>& groups,
                                        double confidence) {
  OnsetThreshold t{};
  t.fit = fit_weibull_collapse(groups, std::nullopt, confidence);
  t.sample_minimum = kInf;
  for (const WeibullGroup& g : groups)
    for (double v : g.samples) t.sample_minimum = std::min(t.sample_minimum, v);
  const Interval ci = t.fit.location_ci;
  t.theta_0 = {t.fit.location, std::isfinite(ci.lo) ? 0.5 * (ci.hi - ci.lo) : kNaN, ci};
  return t;
}

}  // namespace shields::analysis
