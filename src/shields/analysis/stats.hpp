#pragma once
// Summary statistics on plain samples: mean, standard error, quantiles, percentile intervals and
// probability-density histograms (e.g. the failure-depth distribution p_f(y_f), docs/analysis.md).
#include <cstddef>
#include <vector>

#include "shields/analysis/common.hpp"

namespace shields::analysis {

// Arithmetic mean; throws std::invalid_argument on empty or non-finite input.
double mean(const std::vector<double>& x);

// Sample standard deviation (n - 1 in the denominator); needs n >= 2.
double standard_deviation(const std::vector<double>& x);

// Standard error of the mean, s / sqrt(n); needs n >= 2.
double standard_error(const std::vector<double>& x);

// Quantile p in [0, 1] with linear interpolation between order statistics (Hyndman-Fan type 7,
// as gsl_stats_quantile_from_sorted_data, R's default and numpy's "linear").
double quantile(const std::vector<double>& x, double p);
std::vector<double> quantiles(const std::vector<double>& x, const std::vector<double>& ps);

// Two-sided percentile interval [q((1-c)/2), q((1+c)/2)] of bootstrap replicates.
Interval percentile_interval(const std::vector<double>& replicates, double confidence = 0.95);

// A histogram on given bin edges, normalised as a probability density: the sum over bins of
// density * width is 1 over the samples that fall inside [edges.front(), edges.back()].
// Bins are [e_i, e_{i+1}) except the last, which also holds e_back (numpy's convention).
struct Histogram {
  std::vector<double> edges;        // n_bins + 1, strictly increasing
  std::vector<std::size_t> counts;  // n_bins
  std::vector<double> density;      // n_bins; counts / (n_inside * width)
  std::size_t n_inside = 0;
  std::size_t n_outside = 0;  // samples outside the edges, not in the normalisation
};
Histogram histogram_density(const std::vector<double>& x, const std::vector<double>& edges);

}  // namespace shields::analysis
