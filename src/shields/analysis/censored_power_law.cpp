#include "shields/analysis/censored_power_law.hpp"

#include <fmt/format.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_sf_erf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "shields/analysis/detail/profile.hpp"
#include "shields/analysis/detail/support.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double sign_of(PowerLawSide side) { return side == PowerLawSide::below ? 1.0 : -1.0; }

// ln Φ(t) and φ(t)/Φ(t), accurate far in the lower tail.
double log_cdf(double t) { return std::log(0.5) + gsl_sf_log_erfc(-t / std::sqrt(2.0)); }
double mills(double t) { return std::exp(-0.5 * t * t - 0.5 * std::log(2 * M_PI) - log_cdf(t)); }

// One replica at a fixed x_c: u = ln|x − x_c|, L = ln y or ln h, censored or not.
struct Obs {
  double u, l;
  bool censored;
};

// The Tobit log-likelihood in Olsen's parameters (concave): μ/σ = c0 + c1 u (c1 = 0 when `slope`
// is false), γ = 1/σ, the observation shifted by `shift` u (the fixed-k profile:
// L + k u = ln A + σ ε). Returns ℓ and fills the gradient and Hessian over (c0[, c1], γ).
struct Tobit {
  const std::vector<Obs>& obs;
  bool slope;
  double shift;
  std::size_t dim() const { return slope ? 3 : 2; }

  double eval(const std::array<double, 3>& p, std::array<double, 3>* g,
              std::array<std::array<double, 3>, 3>* h) const {
    const std::size_t n = dim(), gi = n - 1;
    const double gamma = p[gi];
    if (!(gamma > 0)) return -kInf;
    if (g) g->fill(0.0);
    if (h)
      for (auto& r : *h) r.fill(0.0);
    double ll = 0;
    for (const Obs& o : obs) {
      const double l = o.l + shift * o.u;
      std::array<double, 3> x{1.0, o.u, 0.0};
      const double lin = p[0] + (slope ? p[1] * o.u : 0.0);
      if (!o.censored) {
        const double r = gamma * l - lin;
        ll += std::log(gamma) - 0.5 * r * r - 0.5 * std::log(2 * M_PI) - o.l;  // density of ln y
        if (!g) continue;
        for (std::size_t a = 0; a < gi; ++a) (*g)[a] += r * x[a];
        (*g)[gi] += 1 / gamma - r * l;
        if (!h) continue;
        for (std::size_t a = 0; a < gi; ++a) {
          for (std::size_t b = 0; b < gi; ++b) (*h)[a][b] -= x[a] * x[b];
          (*h)[a][gi] += l * x[a], (*h)[gi][a] += l * x[a];
        }
        (*h)[gi][gi] -= 1 / (gamma * gamma) + l * l;
      } else {
        const double t = lin - gamma * l;
        ll += log_cdf(t);
        if (!g) continue;
        const double lam = mills(t), d2 = -lam * (t + lam);
        x[gi] = -l;
        for (std::size_t a = 0; a < n; ++a) (*g)[a] += lam * x[a];
        if (!h) continue;
        for (std::size_t a = 0; a < n; ++a)
          for (std::size_t b = 0; b < n; ++b) (*h)[a][b] += d2 * x[a] * x[b];
      }
    }
    return ll;
  }
};

// Solves H d = −g for a negative-definite H of size n <= 3 (Gaussian elimination).
bool newton_step(std::array<std::array<double, 3>, 3> h, std::array<double, 3> g, std::size_t n,
                 std::array<double, 3>& d) {
  for (std::size_t i = 0; i < n; ++i) g[i] = -g[i];
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t piv = c;
    for (std::size_t r = c + 1; r < n; ++r)
      if (std::abs(h[r][c]) > std::abs(h[piv][c])) piv = r;
    if (!(std::abs(h[piv][c]) > 0)) return false;
    std::swap(h[c], h[piv]), std::swap(g[c], g[piv]);
    for (std::size_t r = c + 1; r < n; ++r) {
      const double f = h[r][c] / h[c][c];
      for (std::size_t k = c; k < n; ++k) h[r][k] -= f * h[c][k];
      g[r] -= f * g[c];
    }
  }
  for (std::size_t c = n; c-- > 0;) {
    double s = g[c];
    for (std::size_t k = c + 1; k < n; ++k) s -= h[c][k] * d[k];
    d[c] = s / h[c][c];
  }
  return true;
}

// The maximum of a Tobit likelihood by Newton steps with backtracking, from least squares on the
// ended replicas; −inf when it does not exist (e.g. every replica censored).
double maximise(const Tobit& t, std::array<double, 3>* out = nullptr) {
  const std::size_t n = t.dim();
  // Start: ln y (shifted) on u by least squares over the ended replicas.
  double s = 0, su = 0, sl = 0, suu = 0, sul = 0;
  for (const Obs& o : t.obs)
    if (!o.censored) {
      const double l = o.l + t.shift * o.u;
      s += 1, su += o.u, sl += l, suu += o.u * o.u, sul += o.u * l;
    }
  if (s < 2) return -kInf;
  double b = 0, a = sl / s;
  if (t.slope && s * suu - su * su > 0) b = (s * sul - su * sl) / (s * suu - su * su), a = (sl - b * su) / s;
  double rss = 0;
  for (const Obs& o : t.obs)
    if (!o.censored) rss += std::pow(o.l + t.shift * o.u - a - b * o.u, 2);
  const double sigma = std::max(std::sqrt(rss / s), 1e-3);
  std::array<double, 3> p{a / sigma, b / sigma, 1 / sigma};
  if (!t.slope) p = {a / sigma, 1 / sigma, 0.0};
  std::array<double, 3> g{}, d{};
  std::array<std::array<double, 3>, 3> h{};
  double ll = t.eval(p, &g, &h);
  for (int it = 0; it < 200 && std::isfinite(ll); ++it) {
    if (!newton_step(h, g, n, d)) break;
    double step = 1, gain = 0;
    for (std::size_t i = 0; i < n; ++i) gain += g[i] * d[i];
    if (gain < 1e-13) break;
    std::array<double, 3> q = p;
    double lq = -kInf;
    for (int bt = 0; bt < 60; ++bt, step *= 0.5) {
      for (std::size_t i = 0; i < n; ++i) q[i] = p[i] + step * d[i];
      lq = t.eval(q, nullptr, nullptr);
      if (lq >= ll) break;
    }
    if (!(lq >= ll)) break;
    p = q;
    ll = t.eval(p, &g, &h);
  }
  if (out) *out = p;
  return ll;
}

struct Data {
  std::vector<double> x;  // per replica
  std::vector<double> l;
  std::vector<bool> censored;
  double x_edge = 0, range = 0;  // the data's end toward x_c, and its span
};

std::vector<Obs> at(const Data& d, double xc, PowerLawSide side) {
  std::vector<Obs> o;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    const double dist = sign_of(side) * (xc - d.x[i]);
    if (!(dist > 0)) return {};
    o.push_back({std::log(dist), d.l[i], d.censored[i]});
  }
  return o;
}

// ℓ at x_c, maximised over (ln A, k, σ), or with k fixed over (ln A, σ).
double ll_at(const Data& d, double xc, PowerLawSide side, std::optional<double> k = std::nullopt,
             std::array<double, 3>* p = nullptr) {
  const std::vector<Obs> o = at(d, xc, side);
  if (o.empty()) return -kInf;
  return maximise(Tobit{o, !k.has_value(), k.value_or(0.0)}, p);
}

// x_c beyond the data: x_edge + sign s e^v over a grid in v.
constexpr double kVLo = -9.2, kVHi = 6.9;
constexpr int kVN = 60;
double xc_of(const Data& d, PowerLawSide side, double v) {
  return d.x_edge + sign_of(side) * d.range * std::exp(v);
}

// The v of the best interior maximum of f on the grid, refined (NaN when there is none).
double best_v(const detail::Scalar& f) {
  int best = -1;
  std::vector<double> val(kVN);
  for (int i = 0; i < kVN; ++i) val[i] = f(kVLo + (kVHi - kVLo) * i / (kVN - 1));
  for (int i = 1; i + 1 < kVN; ++i)
    if (std::isfinite(val[i]) && val[i] >= val[i - 1] && val[i] >= val[i + 1] &&
        (best < 0 || val[i] > val[best]))
      best = i;
  if (best < 0) return kNaN;
  const double step = (kVHi - kVLo) / (kVN - 1);
  const double v0 = kVLo + step * best;
  return detail::golden_maximum(f, v0 - step, v0 + step, 1e-10);
}

// The profile interval of k at a fixed x_c (or over x_c near v_hat when `fitted`).
Interval k_interval(const Data& d, PowerLawSide side, double xc, double k_hat, double level,
                    bool fitted, double v_hat) {
  auto prof = [&](double k) {
    if (!fitted) return ll_at(d, xc, side, k);
    auto f = [&](double v) { return ll_at(d, xc_of(d, side, v), side, k); };
    return f(detail::golden_maximum(f, v_hat - 3, std::min(kVHi + 2, v_hat + 3), 1e-8));
  };
  const double step = 0.05 * std::max(1.0, std::abs(k_hat));
  bool open_lo = false, open_hi = false;
  const double lo = detail::profile_bound(prof, k_hat, level, -step, k_hat - 100 * step, open_lo);
  const double hi = detail::profile_bound(prof, k_hat, level, step, k_hat + 100 * step, open_hi);
  return {open_lo ? -kInf : lo, open_hi ? kInf : hi};
}

}  // namespace

CensoredPowerLawFit fit_censored_power_law(const std::vector<CensoredReplicas>& points,
                                           PowerLawSide side, std::optional<Estimate> critical,
                                           double confidence) {
  constexpr std::string_view where = "fit_censored_power_law";
  detail::require_confidence(where, confidence);
  if (critical && !(std::isfinite(critical->value)))
    detail::fail(where, "the critical point must be finite");
  // The replicas beyond the whole of x_c's interval when it is given.
  const double beyond =
      critical ? (side == PowerLawSide::below ? std::min(critical->value, critical->ci.lo)
                                              : std::max(critical->value, critical->ci.hi))
               : kNaN;
  Data d;
  std::size_t xs_with_ended = 0;
  double xmin = kInf, xmax = -kInf;
  for (const CensoredReplicas& p : points) {
    if (!std::isfinite(p.x)) detail::fail(where, "an x is not finite");
    for (double v : p.y)
      if (!(v > 0 && std::isfinite(v)))
        detail::fail(where, fmt::format("at x = {} a value {} is not positive and finite", p.x, v));
    for (double h : p.horizons)
      if (!(h > 0 && std::isfinite(h)))
        detail::fail(where, fmt::format("at x = {} a horizon {} is not positive and finite", p.x, h));
    if (critical && !(sign_of(side) * (beyond - p.x) > 0)) continue;
    // With x_c fitted, an x where no replica ended may lie past x_c (never ending): not used.
    if (!critical && p.y.empty()) continue;
    if (!p.y.empty()) ++xs_with_ended;
    for (double v : p.y) d.x.push_back(p.x), d.l.push_back(std::log(v)), d.censored.push_back(false);
    for (double h : p.horizons)
      d.x.push_back(p.x), d.l.push_back(std::log(h)), d.censored.push_back(true);
    if (!p.y.empty() || !p.horizons.empty()) xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x);
  }
  CensoredPowerLawFit f;
  f.side = side;
  f.confidence = confidence;
  f.critical_fitted = !critical;
  for (bool c : d.censored) ++(c ? f.n_censored : f.n_ended);
  f.n_x = xs_with_ended;
  const std::size_t need_x = critical ? 3 : 4;
  if (xs_with_ended < need_x || f.n_ended < 4)
    detail::fail(where, fmt::format("needs >= {} values of x with an ended replica and >= 4 ended "
                                    "replicas beyond x_c, got {} and {}",
                                    need_x, xs_with_ended, f.n_ended));
  d.x_edge = side == PowerLawSide::below ? xmax : xmin;
  d.range = std::max(xmax - xmin, 1e-12 * std::max(1.0, std::abs(xmax)));
  const double level_drop = 0.5 * gsl_cdf_chisq_Qinv(1.0 - confidence, 1.0);
  std::array<double, 3> p{};
  double xc = kNaN, v_hat = kNaN;
  if (critical) {
    xc = critical->value;
    f.log_likelihood = ll_at(d, xc, side, std::nullopt, &p);
  } else {
    v_hat = best_v([&](double v) { return ll_at(d, xc_of(d, side, v), side); });
    if (!std::isfinite(v_hat))
      throw std::runtime_error(fmt::format("{}: the likelihood has no maximum in x_c beyond the "
                                           "data; give x_c",
                                           where));
    xc = xc_of(d, side, v_hat);
    f.log_likelihood = ll_at(d, xc, side, std::nullopt, &p);
  }
  if (!std::isfinite(f.log_likelihood))
    throw std::runtime_error(fmt::format("{}: the likelihood has no maximum", where));
  const double sigma = 1 / p[2], k_hat = -p[1] * sigma, ln_a = p[0] * sigma;
  f.amplitude = {std::exp(ln_a), kNaN, {kNaN, kNaN}};
  f.scatter = {sigma, kNaN, {kNaN, kNaN}};
  const double level = f.log_likelihood - level_drop;
  Interval kci = k_interval(d, side, xc, k_hat, level, !critical, v_hat);
  if (critical && critical->ci.lo < critical->ci.hi) {
    // x_c's interval propagated: the hull of k's intervals at its ends.
    for (double end : {critical->ci.lo, critical->ci.hi}) {
      std::array<double, 3> q{};
      const double le = ll_at(d, end, side, std::nullopt, &q);
      if (!std::isfinite(le)) continue;
      const double ke = -q[1] / q[2];
      const Interval e = k_interval(d, side, end, ke, le - level_drop, false, kNaN);
      kci.lo = std::min(kci.lo, e.lo), kci.hi = std::max(kci.hi, e.hi);
    }
  }
  f.exponent = {k_hat, std::isfinite(kci.lo) && std::isfinite(kci.hi) ? 0.5 * (kci.hi - kci.lo) : kNaN,
                kci};
  if (critical) {
    f.critical = *critical;
  } else {
    auto prof = [&](double v) { return ll_at(d, xc_of(d, side, v), side); };
    bool open_far = false, open_near = false;
    const double v_far = detail::profile_bound(prof, v_hat, level, 0.1, kVHi + 4.6, open_far);
    const double v_near = detail::profile_bound(prof, v_hat, level, -0.1, kVLo - 4.6, open_near);
    f.critical_open = open_far;
    const double far = open_far ? sign_of(side) * kInf : xc_of(d, side, v_far);
    const double near = xc_of(d, side, v_near);
    f.critical = {xc, kNaN, {std::min(far, near), std::max(far, near)}};
    if (!open_far) f.critical.std_error = 0.5 * (f.critical.ci.hi - f.critical.ci.lo);
  }
  return f;
}

}  // namespace shields::analysis
