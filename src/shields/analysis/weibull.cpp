#include "shields/analysis/weibull.hpp"

#include <fmt/format.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_roots.h>
#include <gsl/gsl_sf_gamma.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "shields/analysis/detail/support.hpp"
#include "shields/analysis/stats.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kMaxIter = 200;

// ---------------------------------------------------------------------------------------------
// Two-parameter ML on z = x − location > 0. For fixed α the MLE of β is closed-form,
// β(α) = (mean z^α)^(1/α); α solves the profile equation
//   g(α) = Σ z^α ln z / Σ z^α − 1/α − mean(ln z) = 0,
// which is strictly increasing in α, so a bracketing root finder is safe.

struct LogSample {
  std::vector<double> w;  // ln z − ln z_max <= 0: z^α / z_max^α = exp(α w) never overflows
  double log_max;
  double mean_w;
};

LogSample make_log_sample(const std::vector<double>& z) {
  LogSample s;
  s.log_max = std::log(*std::max_element(z.begin(), z.end()));
  s.w.reserve(z.size());
  for (double v : z) s.w.push_back(std::log(v) - s.log_max);
  s.mean_w = std::accumulate(s.w.begin(), s.w.end(), 0.0) / static_cast<double>(z.size());
  return s;
}

double mean_power(const LogSample& s, double alpha) {
  double sum = 0.0;
  for (double w : s.w) sum += std::exp(alpha * w);
  return sum / static_cast<double>(s.w.size());
}

// g(α) with α = exp(u), as a gsl_function.
double shape_equation(double u, void* params) {
  const auto& s = *static_cast<const LogSample*>(params);
  const double alpha = std::exp(u);
  double sum = 0.0;
  double weighted = 0.0;
  for (double w : s.w) {
    const double e = std::exp(alpha * w);
    sum += e;
    weighted += e * w;
  }
  return weighted / sum - 1.0 / alpha - s.mean_w;
}

// Widens [lo, hi] (in ln α) until g changes sign; false if it never does (degenerate sample).
bool bracket_shape(gsl_function& g, double& lo, double& hi) {
  for (int i = 0; i < 40 && GSL_FN_EVAL(&g, lo) > 0.0; ++i) lo -= 2.0;
  for (int i = 0; i < 40 && GSL_FN_EVAL(&g, hi) < 0.0; ++i) hi += 2.0;
  return GSL_FN_EVAL(&g, lo) <= 0.0 && GSL_FN_EVAL(&g, hi) >= 0.0;
}

std::optional<double> solve_shape(LogSample& s) {
  gsl_function g{&shape_equation, &s};
  double lo = std::log(0.1);
  double hi = std::log(10.0);
  if (!bracket_shape(g, lo, hi)) return std::nullopt;
  gsl_root_fsolver* solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  if (gsl_root_fsolver_set(solver, &g, lo, hi) != GSL_SUCCESS) {
    gsl_root_fsolver_free(solver);
    return std::nullopt;
  }
  int status = GSL_CONTINUE;
  for (int i = 0; i < kMaxIter && status == GSL_CONTINUE; ++i) {
    if (gsl_root_fsolver_iterate(solver) != GSL_SUCCESS) break;
    status = gsl_root_test_interval(gsl_root_fsolver_x_lower(solver),
                                    gsl_root_fsolver_x_upper(solver), 1e-13, 0.0);
  }
  const double u = gsl_root_fsolver_root(solver);
  gsl_root_fsolver_free(solver);
  if (status != GSL_SUCCESS) return std::nullopt;
  return std::exp(u);
}

double log_likelihood_z(const std::vector<double>& z, double alpha, double beta) {
  const double log_beta = std::log(beta);
  double ll = 0.0;
  for (double v : z) {
    const double t = std::log(v) - log_beta;
    ll += std::log(alpha) - log_beta + (alpha - 1.0) * t - std::exp(alpha * t);
  }
  return ll;
}

std::optional<WeibullParams> fit_shape_scale(const std::vector<double>& x, double location) {
  std::vector<double> z;
  z.reserve(x.size());
  for (double v : x) {
    if (!(v - location > 0.0)) return std::nullopt;
    z.push_back(v - location);
  }
  LogSample s = make_log_sample(z);
  const std::optional<double> alpha = solve_shape(s);
  if (!alpha) return std::nullopt;
  const double beta = std::exp(s.log_max + std::log(mean_power(s, *alpha)) / *alpha);
  return WeibullParams{*alpha, beta, location};
}

double log_likelihood_unchecked(const std::vector<double>& x, const WeibullParams& p) {
  std::vector<double> z;
  z.reserve(x.size());
  for (double v : x) z.push_back(v - p.location);
  return log_likelihood_z(z, p.alpha, p.beta);
}

// ---------------------------------------------------------------------------------------------
// Three-parameter ML: maximise the profile likelihood ℓ_p(location), with the location written
// as min(x) − scale · exp(u) so that the constraint location < min(x) holds for every u.

struct Profile {
  const std::vector<double>* x;
  double x_min;
  double scale;
};

double location_of(const Profile& p, double u) {
  return p.x_min - p.scale * std::exp(u);
}

// −ℓ_p(u), as a gsl_function for the minimiser; +inf where no 2-parameter MLE exists.
double negative_profile(double u, void* params) {
  const auto& p = *static_cast<const Profile*>(params);
  const std::optional<WeibullParams> fit = fit_shape_scale(*p.x, location_of(p, u));
  if (!fit) return std::numeric_limits<double>::infinity();
  return -log_likelihood_unchecked(*p.x, *fit);
}

// Grid in u covering location offsets from 1e-6 to 1e3 sample standard deviations.
constexpr double kGridLo = -13.8;
constexpr double kGridHi = 6.9;
constexpr int kGridN = 64;

// Index of the best interior local minimum of −ℓ_p on the grid, if any.
std::optional<int> best_interior_minimum(const std::vector<double>& f) {
  std::optional<int> best;
  for (int i = 1; i + 1 < static_cast<int>(f.size()); ++i) {
    const bool local = f[i] <= f[i - 1] && f[i] <= f[i + 1] && (f[i] < f[i - 1] || f[i] < f[i + 1]);
    if (local && std::isfinite(f[i]) && (!best || f[i] < f[*best])) best = i;
  }
  return best;
}

double grid_u(int i) {
  return kGridLo + (kGridHi - kGridLo) * i / (kGridN - 1);
}

// Brent refinement of the grid minimum at i; falls back to the grid point if GSL refuses the
// bracket (e.g. equal values at the ends).
double refine_minimum(gsl_function& f, int i, const std::vector<double>& values) {
  const double a = grid_u(i - 1);
  const double b = grid_u(i + 1);
  double m = grid_u(i);
  if (!(values[i] < values[i - 1] && values[i] < values[i + 1])) return m;
  gsl_min_fminimizer* solver = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
  if (gsl_min_fminimizer_set_with_values(solver, &f, m, values[i], a, values[i - 1], b,
                                         values[i + 1]) == GSL_SUCCESS) {
    int status = GSL_CONTINUE;
    for (int it = 0; it < kMaxIter && status == GSL_CONTINUE; ++it) {
      if (gsl_min_fminimizer_iterate(solver) != GSL_SUCCESS) break;
      status = gsl_min_test_interval(gsl_min_fminimizer_x_lower(solver),
                                     gsl_min_fminimizer_x_upper(solver), 1e-10, 0.0);
    }
    m = gsl_min_fminimizer_x_minimum(solver);
  }
  gsl_min_fminimizer_free(solver);
  return m;
}

std::optional<WeibullParams> fit_three_parameter(const std::vector<double>& x) {
  const double sd = standard_deviation(x);
  if (!(sd > 0.0)) return std::nullopt;
  Profile profile{&x, *std::min_element(x.begin(), x.end()), sd};
  gsl_function f{&negative_profile, &profile};
  std::vector<double> values(kGridN);
  for (int i = 0; i < kGridN; ++i) values[i] = GSL_FN_EVAL(&f, grid_u(i));
  const std::optional<int> best = best_interior_minimum(values);
  if (!best) return std::nullopt;
  const double u = refine_minimum(f, *best, values);
  return fit_shape_scale(x, location_of(profile, u));
}

// ---------------------------------------------------------------------------------------------
// Validation and bootstrap.

void require_params(std::string_view where, const WeibullParams& p) {
  if (!(p.alpha > 0.0 && std::isfinite(p.alpha)) || !(p.beta > 0.0 && std::isfinite(p.beta)) ||
      !std::isfinite(p.location)) {
    detail::fail(where, fmt::format("invalid Weibull parameters (alpha = {}, beta = {}, location "
                                    "= {}): alpha and beta must be positive, all finite",
                                    p.alpha, p.beta, p.location));
  }
}

void require_above_location(std::string_view where, const std::vector<double>& x, double location) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] - location > 0.0)) {
      detail::fail(where, fmt::format("sample x[{}] = {} is not above the location {}: samples "
                                      "minus location must be positive",
                                      i, x[i], location));
    }
  }
}

void require_spread(std::string_view where, const std::vector<double>& x) {
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  if (*lo == *hi) detail::fail(where, "all samples are equal: the shape is undetermined");
}

void require_bootstrap(std::string_view where, const BootstrapOptions& o) {
  if (o.n_boot != 0 && o.n_boot < 20) {
    detail::fail(where, fmt::format("n_boot = {} is too small for a percentile interval (use 0 "
                                    "to skip the bootstrap, or >= 20)",
                                    o.n_boot));
  }
  detail::require_confidence(where, o.confidence);
}

void require_samples(std::string_view where, const std::vector<double>& x, std::size_t min_n) {
  detail::require_min_size(where, x.size(), min_n);
  detail::require_finite(where, x, "samples");
}

std::vector<double> draw(const WeibullParams& p, std::size_t n, const detail::Rng& rng) {
  std::vector<double> out(n);
  for (double& v : out) v = p.location + gsl_ran_weibull(rng.get(), p.beta, p.alpha);
  return out;
}

template <class Refit>
void bootstrap(WeibullFit& fit, const std::vector<double>& x, const BootstrapOptions& o,
               std::string_view where, Refit refit) {
  const Interval none{kNaN, kNaN};
  fit.alpha_ci = fit.beta_ci = none;
  fit.location_ci =
      fit.location_fitted ? none : Interval{fit.estimate.location, fit.estimate.location};
  if (o.n_boot == 0) return;
  const detail::Rng rng(o.seed);
  std::vector<double> alphas, betas, locations;
  for (std::size_t b = 0; b < o.n_boot; ++b) {
    const std::vector<double> replicate = o.kind == BootstrapKind::parametric
                                              ? draw(fit.estimate, x.size(), rng)
                                              : detail::resample(x, rng);
    const std::optional<WeibullParams> p = refit(replicate);
    if (!p) continue;
    alphas.push_back(p->alpha);
    betas.push_back(p->beta);
    locations.push_back(p->location);
  }
  fit.n_boot_used = alphas.size();
  fit.n_boot_failed = o.n_boot - alphas.size();
  if (2 * fit.n_boot_used < o.n_boot) {
    throw std::runtime_error(
        fmt::format("{}: only {} of {} bootstrap replicates gave an estimate; "
                    "the intervals would be meaningless",
                    where, fit.n_boot_used, o.n_boot));
  }
  fit.alpha_ci = percentile_interval(alphas, o.confidence);
  fit.beta_ci = percentile_interval(betas, o.confidence);
  if (fit.location_fitted) fit.location_ci = percentile_interval(locations, o.confidence);
}

WeibullFit make_fit(const std::vector<double>& x, const WeibullParams& p, bool location_fitted) {
  WeibullFit fit{};
  fit.estimate = p;
  fit.log_likelihood = log_likelihood_unchecked(x, p);
  fit.location_fitted = location_fitted;
  fit.n_samples = x.size();
  return fit;
}

}  // namespace

double weibull_cdf(double x, const WeibullParams& p) {
  require_params("weibull_cdf", p);
  if (x <= p.location) return 0.0;
  return -std::expm1(-std::pow((x - p.location) / p.beta, p.alpha));
}

double weibull_mean(const WeibullParams& p) {
  require_params("weibull_mean", p);
  const detail::GslErrorsAsCodes guard;  // Γ overflows for tiny α; report, do not abort
  gsl_sf_result gamma;
  if (gsl_sf_gamma_e(1.0 + 1.0 / p.alpha, &gamma) != GSL_SUCCESS) {
    throw std::range_error(fmt::format("weibull_mean: Γ(1 + 1/α) overflows for α = {}", p.alpha));
  }
  return p.location + p.beta * gamma.val;
}

double weibull_log_likelihood(const std::vector<double>& samples, const WeibullParams& p) {
  constexpr std::string_view where = "weibull_log_likelihood";
  require_params(where, p);
  require_samples(where, samples, 1);
  require_above_location(where, samples, p.location);
  return log_likelihood_unchecked(samples, p);
}

std::vector<double> sample_weibull(const WeibullParams& p, std::size_t n, std::uint64_t seed) {
  require_params("sample_weibull", p);
  return draw(p, n, detail::Rng(seed));
}

WeibullFit fit_weibull_fixed_location(const std::vector<double>& samples, double location,
                                      const BootstrapOptions& options) {
  constexpr std::string_view where = "fit_weibull_fixed_location";
  require_samples(where, samples, 3);
  if (!std::isfinite(location)) detail::fail(where, "the location must be finite");
  require_above_location(where, samples, location);
  require_spread(where, samples);
  require_bootstrap(where, options);
  const detail::GslErrorsAsCodes guard;
  const std::optional<WeibullParams> p = fit_shape_scale(samples, location);
  if (!p) throw std::runtime_error(fmt::format("{}: the shape equation has no root", where));
  WeibullFit fit = make_fit(samples, *p, false);
  bootstrap(fit, samples, options, where,
            [location](const std::vector<double>& r) { return fit_shape_scale(r, location); });
  return fit;
}

WeibullFit fit_weibull(const std::vector<double>& samples, const BootstrapOptions& options) {
  constexpr std::string_view where = "fit_weibull";
  require_samples(where, samples, 5);
  require_spread(where, samples);
  require_bootstrap(where, options);
  const detail::GslErrorsAsCodes guard;
  const std::optional<WeibullParams> p = fit_three_parameter(samples);
  if (!p) {
    throw std::runtime_error(fmt::format(
        "{}: the likelihood has no interior maximum in the location (shape < 1, or the location "
        "runs off far below the data); give the location with fit_weibull_fixed_location",
        where));
  }
  WeibullFit fit = make_fit(samples, *p, true);
  bootstrap(fit, samples, options, where, fit_three_parameter);
  return fit;
}

EmpiricalCdf empirical_cdf(const std::vector<double>& samples) {
  require_samples("empirical_cdf", samples, 1);
  EmpiricalCdf cdf{samples, {}};
  std::sort(cdf.x.begin(), cdf.x.end());
  const double n = static_cast<double>(samples.size());
  cdf.probability.reserve(samples.size());
  for (std::size_t i = 1; i <= samples.size(); ++i) {
    cdf.probability.push_back((static_cast<double>(i) - 0.3) / (n + 0.4));
  }
  return cdf;
}

double ks_statistic(const std::vector<double>& samples, const WeibullParams& p) {
  require_samples("ks_statistic", samples, 1);
  require_params("ks_statistic", p);
  std::vector<double> x = samples;
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double c = weibull_cdf(x[i], p);
    d = std::max({d, c - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - c});
  }
  return d;
}

}  // namespace shields::analysis
