#include "shields/analysis/onset.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_rng.h>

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

std::vector<double> sorted(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v;
}

// ---- fit_size_limit ---------------------------------------------------------------------------

struct LimitData {
  std::vector<double> log_w, m, w;  // ln size, mean, weight 1/se²
  double nu_min, nu_max;
};

// χ² at (Θ_∞, ν) with a at its closed-form minimum; `a_out` gets it.
double chi2_at(const LimitData& d, double limit, double nu, double* a_out = nullptr) {
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < d.m.size(); ++i) {
    const double x = std::exp(-nu * d.log_w[i]), y = d.m[i] - limit;
    sxx += d.w[i] * x * x, sxy += d.w[i] * x * y, syy += d.w[i] * y * y;
  }
  if (a_out) *a_out = sxy / sxx;
  return std::max(0.0, syy - sxy * sxy / sxx);
}

// (Θ_∞, a) by weighted least squares at ν; returns χ².
double linear_fit(const LimitData& d, double nu, double& limit, double& a) {
  double s = 0, sx = 0, sxx = 0, sy = 0, sxy = 0;
  for (std::size_t i = 0; i < d.m.size(); ++i) {
    const double x = std::exp(-nu * d.log_w[i]);
    s += d.w[i], sx += d.w[i] * x, sxx += d.w[i] * x * x, sy += d.w[i] * d.m[i],
        sxy += d.w[i] * x * d.m[i];
  }
  const double det = s * sxx - sx * sx;
  limit = (sxx * sy - sx * sxy) / det;
  a = (s * sxy - sx * sy) / det;
  return chi2_at(d, limit, nu);
}

constexpr int kNuGrid = 81;

// The ν in [nu_min, nu_max] minimising g(ν) (a grid in ln ν, then golden-section refinement
// between the best point's neighbours); `at_bound` when the minimum is at an end.
double minimise_nu(const LimitData& d, const detail::Scalar& g, bool& at_bound) {
  const double l0 = std::log(d.nu_min), l1 = std::log(d.nu_max);
  auto nu_of = [&](int i) { return std::exp(l0 + (l1 - l0) * i / (kNuGrid - 1)); };
  int best = 0;
  double best_v = kInf;
  for (int i = 0; i < kNuGrid; ++i) {
    const double v = g(nu_of(i));
    if (v < best_v) best_v = v, best = i;
  }
  at_bound = best == 0 || best == kNuGrid - 1;
  const double lo = std::log(nu_of(std::max(best - 1, 0))),
               hi = std::log(nu_of(std::min(best + 1, kNuGrid - 1)));
  const double t = detail::golden_maximum([&](double u) { return -g(std::exp(u)); }, lo, hi, 1e-10);
  return g(std::exp(t)) < best_v ? std::exp(t) : nu_of(best);
}

double profile_chi2(const LimitData& d, double limit) {
  bool edge = false;
  auto g = [&](double nu) { return chi2_at(d, limit, nu); };
  return g(minimise_nu(d, g, edge));
}

// ---- diagnose_onset ---------------------------------------------------------------------------

double weighted_slope(const std::vector<double>& x, const std::vector<double>& y,
                      const std::vector<double>& w) {
  double sw = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sw += w[i], mx += w[i] * x[i], my += w[i] * y[i];
  mx /= sw, my /= sw;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    sxy += w[i] * (x[i] - mx) * (y[i] - my), sxx += w[i] * (x[i] - mx) * (x[i] - mx);
  return sxy / sxx;
}

std::vector<double> middles(const std::vector<FirstMobile>& runs) {
  std::vector<double> v;
  for (const FirstMobile& r : runs) v.push_back(r.middle());
  return v;
}

}  // namespace

OnsetQuantile onset_quantile(const std::vector<FirstMobile>& runs, double p, double confidence) {
  constexpr std::string_view where = "onset_quantile";
  detail::require_min_size(where, runs.size(), 1, "runs");
  detail::require_confidence(where, confidence);
  if (!(p > 0 && p < 1)) detail::fail(where, fmt::format("the quantile {} is not in (0, 1)", p));
  std::vector<double> lo, hi;
  for (const FirstMobile& r : runs) {
    if (!(std::isfinite(r.theta) && r.theta > 0 && std::isfinite(r.ramp_fraction) &&
          r.ramp_fraction >= 0))
      detail::fail(where, fmt::format("a run's lowest mobilising Θ {} with ramp step {} is not "
                                      "a positive finite value and a step >= 0",
                                      r.theta, r.ramp_fraction));
    lo.push_back(r.lower()), hi.push_back(r.theta);
  }
  lo = sorted(lo), hi = sorted(hi);
  OnsetQuantile q;
  q.p = p;
  q.n = runs.size();
  q.minimum = lo.front();
  const unsigned n = static_cast<unsigned>(runs.size());
  const double tail = 0.5 * (1 - confidence);
  // P(X_(k) > q_p) = P(Bin(n, p) <= k − 1): the largest k with that <= tail.
  std::size_t l = 0;
  for (unsigned k = 1; k <= n && gsl_cdf_binomial_P(k - 1, p, n) <= tail; ++k) l = k;
  // P(X_(k) < q_p) = P(Bin(n, p) >= k): the smallest k with that <= tail.
  std::size_t u = n + 1;
  for (unsigned k = n; k >= 1 && gsl_cdf_binomial_Q(k - 1, p, n) <= tail; --k) u = k;
  q.lower_rank = l, q.upper_rank = u;
  q.open_below = l == 0;
  q.open_above = u == n + 1;
  q.ci.lo = q.open_below ? 0.0 : lo[l - 1];  // Θ >= 0: the open end is the physical floor
  q.ci.hi = q.open_above ? kInf : hi[u - 1];
  q.value = q.open_below || q.open_above ? kNaN : quantile(middles(runs), p);
  return q;
}

SizeLimitFit fit_size_limit(const std::vector<SizeLimitPoint>& points, double confidence,
                            double nu_min, double nu_max) {
  constexpr std::string_view where = "fit_size_limit";
  detail::require_min_size(where, points.size(), 4, "sizes");
  detail::require_confidence(where, confidence);
  if (!(nu_min > 0 && nu_max > nu_min && std::isfinite(nu_max)))
    detail::fail(where, fmt::format("the exponent's range [{}, {}] is not 0 < nu_min < nu_max",
                                    nu_min, nu_max));
  LimitData d{{}, {}, {}, nu_min, nu_max};
  for (const SizeLimitPoint& pt : points) {
    if (!(pt.size > 0 && std::isfinite(pt.size) && std::isfinite(pt.mean) && pt.se > 0 &&
          std::isfinite(pt.se)))
      detail::fail(where, fmt::format("the point (size {}, mean {}, se {}) needs a positive size, "
                                      "a finite mean and a positive se",
                                      pt.size, pt.mean, pt.se));
    d.log_w.push_back(std::log(pt.size)), d.m.push_back(pt.mean), d.w.push_back(1 / (pt.se * pt.se));
  }
  if (*std::max_element(d.log_w.begin(), d.log_w.end()) ==
      *std::min_element(d.log_w.begin(), d.log_w.end()))
    detail::fail(where, "every point has the same size: the limit is undetermined");
  SizeLimitFit f;
  f.n_points = points.size();
  f.dof = points.size() - 3;
  f.nu_min = nu_min, f.nu_max = nu_max;
  auto chi2_nu = [&](double nu) {
    double l, a;
    return linear_fit(d, nu, l, a);
  };
  const double nu = minimise_nu(d, chi2_nu, f.exponent_at_bound);
  double limit = 0, a = 0;
  f.chi2 = linear_fit(d, nu, limit, a);
  f.exponent = nu, f.amplitude = a;
  f.error_scale = std::sqrt(std::max(1.0, f.chi2 / static_cast<double>(f.dof)));
  const double level =
      -(f.chi2 + f.error_scale * f.error_scale * gsl_cdf_chisq_Qinv(1.0 - confidence, 1.0));
  auto prof = [&](double t) { return -profile_chi2(d, t); };
  const auto [mlo, mhi] = std::minmax_element(d.m.begin(), d.m.end());
  double se_max = 0;
  for (double w : d.w) se_max = std::max(se_max, 1 / std::sqrt(w));
  const double scale = *mhi - *mlo + se_max;
  const double lo = detail::profile_bound(prof, limit, level, -0.02 * scale, limit - 1e3 * scale,
                                          f.open_below);
  const double hi = detail::profile_bound(prof, limit, level, 0.02 * scale, limit + 1e3 * scale,
                                          f.open_above);
  f.limit.value = limit;
  f.limit.ci = {f.open_below ? -kInf : lo, f.open_above ? kInf : hi};
  f.limit.std_error = f.open_below || f.open_above ? kNaN : 0.5 * (hi - lo);
  return f;
}

const char* onset_model_name(OnsetModel m) {
  switch (m) {
    case OnsetModel::self_averaging: return "self_averaging";
    case OnsetModel::weakest_link: return "weakest_link";
    case OnsetModel::undecided: break;
  }
  return "undecided";
}

namespace {

// The weighted slopes in ln W of each size's lower quantile (p_trend) and ln sd, weights the
// inverse bootstrap variances of each size's statistic, with their bootstrap standard errors at
// those weights (runs resampled within each size).
void trend_slopes(const std::vector<double>& lw, const std::vector<std::vector<double>>& mid,
                  double p_trend, std::size_t n_boot, std::uint64_t seed, OnsetDiagnosis& dg) {
  auto stats_of = [&](const std::vector<std::vector<double>>& s, std::vector<double>& q,
                      std::vector<double>& l) {
    q.clear(), l.clear();
    for (const auto& v : s)
      q.push_back(quantile(v, p_trend)), l.push_back(std::log(std::max(standard_deviation(v), 1e-300)));
  };
  std::vector<double> q0, l0;
  stats_of(mid, q0, l0);
  std::vector<std::vector<double>> qb, lb;
  {
    detail::Rng rng(seed);
    std::vector<std::vector<double>> s = mid;
    std::vector<double> q, l;
    for (std::size_t b = 0; b < n_boot; ++b) {
      for (std::size_t i = 0; i < mid.size(); ++i)
        for (double& v : s[i]) v = mid[i][gsl_rng_uniform_int(rng.get(), mid[i].size())];
      stats_of(s, q, l);
      qb.push_back(q), lb.push_back(l);
    }
  }
  auto slope_and_se = [&](const std::vector<double>& y0,
                          const std::vector<std::vector<double>>& yb, double& slope, double& se) {
    std::vector<double> w(y0.size(), 1.0);
    if (yb.size() >= 2)
      for (std::size_t i = 0; i < y0.size(); ++i) {
        std::vector<double> c;
        for (const auto& r : yb) c.push_back(r[i]);
        const double sd = standard_deviation(c);
        w[i] = sd > 0 ? 1 / (sd * sd) : 0;
      }
    if (*std::max_element(w.begin(), w.end()) == 0) w.assign(w.size(), 1.0);
    for (double& x : w)
      if (x == 0) x = *std::max_element(w.begin(), w.end());  // a size without spread: the best weight
    slope = weighted_slope(lw, y0, w);
    std::vector<double> reps;
    for (const auto& r : yb) reps.push_back(weighted_slope(lw, r, w));
    se = reps.size() >= 2 ? standard_deviation(reps) : kNaN;
  };
  slope_and_se(q0, qb, dg.trend_slope, dg.trend_se);
  slope_and_se(l0, lb, dg.spread_slope, dg.spread_se);
}

// The decision between the models from the test and the slopes (one-sided: each model predicts
// the direction of its trend), with its reason.
void choose_model(double confidence, double p_trend, OnsetDiagnosis& dg) {
  const double z = gsl_cdf_ugaussian_Pinv(confidence);
  const bool falls = dg.trend_slope < -z * dg.trend_se;
  const bool narrows = dg.spread_slope < -z * dg.spread_se;
  const bool rejected = !dg.collapse || dg.collapse->lr_p_value < 1 - confidence;
  const std::string trend_text = fmt::format(
      "the {:g}-quantile's slope in ln W is {:.3g} ± {:.2g} ({}), the spread's (ln sd) {:.3g} ± "
      "{:.2g} ({})",
      p_trend, dg.trend_slope, dg.trend_se, falls ? "falling" : "not falling", dg.spread_slope,
      dg.spread_se, narrows ? "narrowing" : "not narrowing");
  const std::string lr_text =
      dg.collapse
          ? fmt::format("the weakest-link collapse's likelihood-ratio test gives p = {:.2g} ({})",
                        dg.collapse->lr_p_value, rejected ? "rejected" : "not rejected")
          : "no weakest-link collapse fits (" + dg.collapse_note + ")";
  dg.reason = lr_text + "; " + trend_text;
  if (!rejected && falls) {
    dg.model = OnsetModel::weakest_link;
    dg.reason += ": weakest link";
  } else if (!falls && narrows) {
    dg.model = OnsetModel::self_averaging;
    dg.reason += ": self-averaging";
  } else {
    dg.reason += ": neither model is supported";
  }
}

// Θ_0 from the chosen model: a value only with a closed interval above 0. An interval that
// reaches below 0 is bounded there by the physics (Θ_0 >= 0), not by the data: a bound only.
void theta_0_of(OnsetDiagnosis& dg) {
  if (dg.model == OnsetModel::self_averaging) {
    dg.method = "size_limit_of_means";
    if (!dg.limit) {
      dg.reason += "; no size limit: " + dg.limit_note;
    } else {
      const SizeLimitFit& l = *dg.limit;
      dg.theta_0.ci = {std::max(0.0, l.limit.ci.lo), l.limit.ci.hi};
      dg.resolved = !l.open_below && !l.open_above && l.limit.ci.lo > 0;
      if (dg.resolved) dg.theta_0.value = l.limit.value, dg.theta_0.std_error = l.limit.std_error;
      if (l.exponent_at_bound)
        dg.reason += fmt::format("; ν at an end of [{:g}, {:g}]", l.nu_min, l.nu_max);
    }
  } else if (dg.model == OnsetModel::weakest_link) {
    dg.method = "weakest_link_location";
    const WeibullCollapseFit& c = *dg.collapse;
    dg.theta_0.ci = {std::max(0.0, c.location_ci.lo), c.location_ci.hi};
    dg.resolved = !c.location_open_below && c.location_ci.lo > 0;
    if (dg.resolved)
      dg.theta_0.value = c.location,
      dg.theta_0.std_error = 0.5 * (dg.theta_0.ci.hi - dg.theta_0.ci.lo);
  }
  if (dg.model != OnsetModel::undecided && !dg.resolved)
    dg.reason += "; its Θ_0 is unresolved (an interval open below, or one reaching below 0): a "
                 "bound only";
}

}  // namespace

OnsetDiagnosis diagnose_onset(const std::vector<OnsetGroup>& groups, double confidence,
                              double p_trend, std::size_t n_boot, std::uint64_t seed) {
  constexpr std::string_view where = "diagnose_onset";
  detail::require_confidence(where, confidence);
  OnsetDiagnosis dg;
  dg.theta_0 = {kNaN, kNaN, {kNaN, kNaN}};
  std::vector<const OnsetGroup*> used;  // sizes with two runs or more
  for (const OnsetGroup& g : groups)
    if (g.runs.size() >= 2) used.push_back(&g);
  if (used.size() < 3) {
    dg.reason = fmt::format("{} sizes with two mobilised runs or more: fewer than the 3 that "
                            "tell how the distribution moves with the size",
                            used.size());
    return dg;
  }
  // The weakest-link collapse of the middles of the ramp steps (the upper ends would place the
  // location half a step high), location fitted.
  std::vector<WeibullGroup> wg;
  for (const OnsetGroup* g : used) wg.push_back({middles(g->runs), g->size});
  try {
    dg.collapse = fit_weibull_collapse(wg, std::nullopt, confidence);
  } catch (const std::exception& ex) {
    dg.collapse_note = ex.what();
  }
  std::vector<double> lw;
  std::vector<std::vector<double>> mid;
  for (const OnsetGroup* g : used) lw.push_back(std::log(g->width)), mid.push_back(middles(g->runs));
  trend_slopes(lw, mid, p_trend, n_boot, seed, dg);
  // The size limit of the means.
  std::vector<SizeLimitPoint> pts;
  for (std::size_t i = 0; i < used.size(); ++i) {
    const double se = standard_error(mid[i]);
    if (se > 0) pts.push_back({used[i]->width, mean(mid[i]), se});
  }
  try {
    dg.limit = fit_size_limit(pts, confidence);
  } catch (const std::exception& ex) {
    dg.limit_note = ex.what();
  }
  choose_model(confidence, p_trend, dg);
  theta_0_of(dg);
  return dg;
}

}  // namespace shields::analysis
