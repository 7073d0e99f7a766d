#include "shields/analysis/phase_boundary.hpp"

#include <fmt/format.h>
#include <gsl/gsl_multimin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "shields/analysis/detail/support.hpp"
#include "shields/analysis/stats.hpp"

namespace shields::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::string_view kWhere = "estimate_phase_boundary";

struct ClassRanges {
  double low_min = kInf, low_max = -kInf;    // x with high_side == false
  double high_min = kInf, high_max = -kInf;  // x with high_side == true
  std::size_t n_low = 0, n_high = 0;
};

ClassRanges class_ranges(const std::vector<double>& x, const std::vector<bool>& high_side) {
  ClassRanges r;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (high_side[i]) {
      r.high_min = std::min(r.high_min, x[i]);
      r.high_max = std::max(r.high_max, x[i]);
      ++r.n_high;
    } else {
      r.low_min = std::min(r.low_min, x[i]);
      r.low_max = std::max(r.low_max, x[i]);
      ++r.n_low;
    }
  }
  return r;
}

void require_input(const std::vector<double>& x, const std::vector<bool>& high_side,
                   const ClassRanges& r) {
  detail::require_same_size(kWhere, x.size(), high_side.size());
  detail::require_min_size(kWhere, x.size(), 2, "runs");
  detail::require_finite(kWhere, x, "x");
  if (r.n_low == 0 || r.n_high == 0) {
    detail::fail(kWhere, fmt::format("need runs with both outcomes (got {} false, {} true)",
                                     r.n_low, r.n_high));
  }
  if (std::min(r.low_min, r.high_min) == std::max(r.low_max, r.high_max)) {
    detail::fail(kWhere, "all runs are at the same x: no boundary can be located");
  }
  if (r.high_max <= r.low_min) {
    detail::fail(kWhere,
                 "no true outcome lies above any false one: the outcomes decrease "
                 "with x (swap the classes)");
  }
}

// Half the distance between the nearest sampled x values below and above x0 (one side alone
// where the other has none).
double neighbour_half_gap(const std::vector<double>& x, double x0) {
  double below = -kInf, above = kInf;
  for (double v : x) {
    if (v < x0) below = std::max(below, v);
    if (v > x0) above = std::min(above, v);
  }
  if (std::isfinite(below) && std::isfinite(above)) return 0.5 * (above - below);
  if (std::isfinite(below)) return x0 - below;
  if (std::isfinite(above)) return above - x0;
  return kNaN;  // unreachable: require_input rejects runs all at one x
}

// --- Logistic regression p = σ(b0 + b1 z) on standardised z, negative log-likelihood. ---------

struct LogisticData {
  std::vector<double> z;
  std::vector<double> y;  // 0 or 1
};

double softplus(double eta) {
  return eta > 0.0 ? eta + std::log1p(std::exp(-eta)) : std::log1p(std::exp(eta));
}
double sigmoid(double eta) {
  return 1.0 / (1.0 + std::exp(-eta));
}

double nll(const gsl_vector* b, void* params) {
  const auto& d = *static_cast<const LogisticData*>(params);
  const double b0 = gsl_vector_get(b, 0), b1 = gsl_vector_get(b, 1);
  double f = 0.0;
  for (std::size_t i = 0; i < d.z.size(); ++i) {
    const double eta = b0 + b1 * d.z[i];
    f += softplus(eta) - d.y[i] * eta;
  }
  return f;
}

void nll_gradient(const gsl_vector* b, void* params, gsl_vector* g) {
  const auto& d = *static_cast<const LogisticData*>(params);
  const double b0 = gsl_vector_get(b, 0), b1 = gsl_vector_get(b, 1);
  double g0 = 0.0, g1 = 0.0;
  for (std::size_t i = 0; i < d.z.size(); ++i) {
    const double r = sigmoid(b0 + b1 * d.z[i]) - d.y[i];
    g0 += r;
    g1 += r * d.z[i];
  }
  gsl_vector_set(g, 0, g0);
  gsl_vector_set(g, 1, g1);
}

void nll_both(const gsl_vector* b, void* params, double* f, gsl_vector* g) {
  *f = nll(b, params);
  nll_gradient(b, params, g);
}

// Fisher information Σ p(1 − p) (1, z)(1, z)ᵀ, returned as its inverse (the covariance).
struct Cov2 {
  double c00, c01, c11;
};

Cov2 inverse_fisher(const LogisticData& d, double b0, double b1) {
  double h00 = 0.0, h01 = 0.0, h11 = 0.0;
  for (double z : d.z) {
    const double p = sigmoid(b0 + b1 * z);
    const double w = p * (1.0 - p);
    h00 += w;
    h01 += w * z;
    h11 += w * z * z;
  }
  const double det = h00 * h11 - h01 * h01;
  return {h11 / det, -h01 / det, h00 / det};
}

struct Coefficients {
  double b0, b1;
};

Coefficients minimise_nll(LogisticData& data) {
  const detail::GslErrorsAsCodes guard;
  gsl_multimin_function_fdf fdf{&nll, &nll_gradient, &nll_both, 2, &data};
  gsl_vector* start = gsl_vector_alloc(2);
  gsl_vector_set(start, 0, 0.0);
  gsl_vector_set(start, 1, 1.0);
  gsl_multimin_fdfminimizer* m =
      gsl_multimin_fdfminimizer_alloc(gsl_multimin_fdfminimizer_vector_bfgs2, 2);
  gsl_multimin_fdfminimizer_set(m, &fdf, start, 0.1, 0.1);
  int status = GSL_CONTINUE;
  for (int it = 0; it < 1000 && status == GSL_CONTINUE; ++it) {
    if (gsl_multimin_fdfminimizer_iterate(m) != GSL_SUCCESS) break;
    status = gsl_multimin_test_gradient(gsl_multimin_fdfminimizer_gradient(m), 1e-9);
  }
  // A stalled line search at a vanishing gradient is still the optimum; check the gradient.
  const bool converged =
      gsl_multimin_test_gradient(gsl_multimin_fdfminimizer_gradient(m), 1e-6) == GSL_SUCCESS;
  const Coefficients c{gsl_vector_get(m->x, 0), gsl_vector_get(m->x, 1)};
  gsl_multimin_fdfminimizer_free(m);
  gsl_vector_free(start);
  if (!converged) {
    throw std::runtime_error(
        fmt::format("{}: the logistic-regression fit did not converge", kWhere));
  }
  return c;
}

void logistic_boundary(const std::vector<double>& x, const std::vector<bool>& high_side,
                       PhaseBoundary& out) {
  const double centre = mean(x);
  const double scale = standard_deviation(x);  // standardising keeps BFGS well conditioned
  LogisticData data;
  for (std::size_t i = 0; i < x.size(); ++i) {
    data.z.push_back((x[i] - centre) / scale);
    data.y.push_back(high_side[i] ? 1.0 : 0.0);
  }
  const Coefficients c = minimise_nll(data);
  if (!(c.b1 > 0.0)) {
    detail::fail(kWhere, "the fitted probability of the true outcome decreases with x");
  }
  const Cov2 cov = inverse_fisher(data, c.b0, c.b1);
  // z50 = −b0/b1; gradient (−1/b1, b0/b1²) for the delta method.
  const double g0 = -1.0 / c.b1, g1 = c.b0 / (c.b1 * c.b1);
  const double var_z50 = g0 * g0 * cov.c00 + 2.0 * g0 * g1 * cov.c01 + g1 * g1 * cov.c11;
  out.method = BoundaryMethod::logistic;
  out.location = centre + scale * (-c.b0 / c.b1);
  out.std_error = scale * std::sqrt(var_z50);
  out.logistic_width = scale / c.b1;
  out.logistic_width_se = scale * std::sqrt(cov.c11) / (c.b1 * c.b1);
}

}  // namespace

const char* to_string(BoundaryMethod method) {
  switch (method) {
    case BoundaryMethod::gap_midpoint:
      return "gap_midpoint";
    case BoundaryMethod::tie:
      return "tie";
    case BoundaryMethod::logistic:
      return "logistic";
  }
  return "unknown";
}

PhaseBoundary estimate_phase_boundary(const std::vector<double>& x,
                                      const std::vector<bool>& high_side) {
  const ClassRanges r = class_ranges(x, high_side);
  require_input(x, high_side, r);
  PhaseBoundary out{};
  out.low_side_max = r.low_max;
  out.high_side_min = r.high_min;
  out.logistic_width = out.logistic_width_se = kNaN;
  out.n_low = r.n_low;
  out.n_high = r.n_high;
  if (r.low_max < r.high_min) {
    out.method = BoundaryMethod::gap_midpoint;
    out.location = 0.5 * (r.low_max + r.high_min);
    out.std_error = 0.5 * (r.high_min - r.low_max);
  } else if (r.low_max == r.high_min) {
    // Quasi-separation: the logistic MLE would have infinite slope.
    out.method = BoundaryMethod::tie;
    out.location = r.low_max;
    out.std_error = neighbour_half_gap(x, r.low_max);
  } else {
    logistic_boundary(x, high_side, out);
  }
  return out;
}

}  // namespace shields::analysis
