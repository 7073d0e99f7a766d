#include "shields/analysis/detail/least_squares.hpp"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <cmath>

#include "shields/analysis/detail/support.hpp"

namespace shields::analysis::detail {

namespace {

struct Problem {
  const Residuals* residuals;
  std::vector<double> p;
  std::vector<double> r;
};

int residual_callback(const gsl_vector* x, void* data, gsl_vector* f) {
  auto& problem = *static_cast<Problem*>(data);
  for (std::size_t i = 0; i < problem.p.size(); ++i) problem.p[i] = gsl_vector_get(x, i);
  (*problem.residuals)(problem.p, problem.r);
  for (std::size_t i = 0; i < problem.r.size(); ++i) {
    if (!std::isfinite(problem.r[i])) return GSL_EDOM;  // tells LM to shrink the step
    gsl_vector_set(f, i, problem.r[i]);
  }
  return GSL_SUCCESS;
}

LeastSquaresResult collect(gsl_multifit_nlinear_workspace* w, std::size_t n_params) {
  LeastSquaresResult out;
  const gsl_vector* x = gsl_multifit_nlinear_position(w);
  const gsl_vector* f = gsl_multifit_nlinear_residual(w);
  for (std::size_t i = 0; i < n_params; ++i) out.params.push_back(gsl_vector_get(x, i));
  double chi2 = 0.0;
  for (std::size_t i = 0; i < f->size; ++i) chi2 += gsl_vector_get(f, i) * gsl_vector_get(f, i);
  out.chi2 = chi2;
  gsl_matrix* covar = gsl_matrix_alloc(n_params, n_params);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, covar);
  for (std::size_t i = 0; i < n_params; ++i) {
    for (std::size_t j = 0; j < n_params; ++j)
      out.covariance.push_back(gsl_matrix_get(covar, i, j));
  }
  gsl_matrix_free(covar);
  return out;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

std::optional<LeastSquaresResult> nonlinear_least_squares(const Residuals& residuals,
                                                          std::vector<double> p0, std::size_t n) {
  const GslErrorsAsCodes guard;
  Problem problem{&residuals, p0, std::vector<double>(n)};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = &residual_callback;
  fdf.df = nullptr;  // finite differences: the models are cheap and smooth
  fdf.n = n;
  fdf.p = p0.size();
  fdf.params = &problem;
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace* w =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p0.size());
  gsl_vector_view start = gsl_vector_view_array(p0.data(), p0.size());
  std::optional<LeastSquaresResult> out;
  if (gsl_multifit_nlinear_init(&start.vector, &fdf, w) == GSL_SUCCESS) {
    int info = 0;
    const int status =
        gsl_multifit_nlinear_driver(500, 1e-12, 1e-12, 0.0, nullptr, nullptr, &info, w);
    // ENOPROG: no step lowers χ² any further, i.e. already at the minimum to round-off.
    if (status == GSL_SUCCESS || status == GSL_ENOPROG) out = collect(w, p0.size());
  }
  gsl_multifit_nlinear_free(w);
  if (out && !(all_finite(out->params) && all_finite(out->covariance))) out.reset();
  return out;
}

double t_quantile(double confidence, std::size_t dof) {
  return gsl_cdf_tdist_Pinv(0.5 * (1.0 + confidence), static_cast<double>(dof));
}

double normal_quantile(double confidence) {
  return gsl_cdf_ugaussian_Pinv(0.5 * (1.0 + confidence));
}

}  // namespace shields::analysis::detail
