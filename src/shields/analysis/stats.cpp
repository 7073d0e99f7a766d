#include "shields/analysis/stats.hpp"

#include <fmt/format.h>
#include <gsl/gsl_statistics_double.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "shields/analysis/detail/support.hpp"

namespace shields::analysis {

namespace {

void require_samples(std::string_view where, const std::vector<double>& x, std::size_t min_n) {
  detail::require_min_size(where, x.size(), min_n);
  detail::require_finite(where, x, "x");
}

std::vector<double> sorted_copy(const std::vector<double>& x) {
  std::vector<double> s = x;
  std::sort(s.begin(), s.end());
  return s;
}

void require_probability(std::string_view where, double p) {
  if (!(p >= 0.0 && p <= 1.0)) detail::fail(where, fmt::format("p = {} must lie in [0, 1]", p));
}

void require_edges(std::string_view where, const std::vector<double>& edges) {
  detail::require_min_size(where, edges.size(), 2, "bin edges");
  detail::require_finite(where, edges, "edges");
  for (std::size_t i = 1; i < edges.size(); ++i) {
    if (!(edges[i] > edges[i - 1])) detail::fail(where, "bin edges must be strictly increasing");
  }
}

// Index of the bin holding v, or npos when v lies outside the edges.
std::size_t bin_index(const std::vector<double>& edges, double v) {
  if (v < edges.front() || v > edges.back()) return std::numeric_limits<std::size_t>::max();
  if (v == edges.back()) return edges.size() - 2;
  auto it = std::upper_bound(edges.begin(), edges.end(), v);
  return static_cast<std::size_t>(it - edges.begin()) - 1;
}

}  // namespace

double mean(const std::vector<double>& x) {
  require_samples("mean", x, 1);
  return gsl_stats_mean(x.data(), 1, x.size());
}

double standard_deviation(const std::vector<double>& x) {
  require_samples("standard_deviation", x, 2);
  return gsl_stats_sd(x.data(), 1, x.size());
}

double standard_error(const std::vector<double>& x) {
  require_samples("standard_error", x, 2);
  return gsl_stats_sd(x.data(), 1, x.size()) / std::sqrt(static_cast<double>(x.size()));
}

double quantile(const std::vector<double>& x, double p) {
  require_samples("quantile", x, 1);
  require_probability("quantile", p);
  const std::vector<double> s = sorted_copy(x);
  return gsl_stats_quantile_from_sorted_data(s.data(), 1, s.size(), p);
}

std::vector<double> quantiles(const std::vector<double>& x, const std::vector<double>& ps) {
  require_samples("quantiles", x, 1);
  const std::vector<double> s = sorted_copy(x);
  std::vector<double> out;
  out.reserve(ps.size());
  for (double p : ps) {
    require_probability("quantiles", p);
    out.push_back(gsl_stats_quantile_from_sorted_data(s.data(), 1, s.size(), p));
  }
  return out;
}

Interval percentile_interval(const std::vector<double>& replicates, double confidence) {
  require_samples("percentile_interval", replicates, 2);
  detail::require_confidence("percentile_interval", confidence);
  const std::vector<double> s = sorted_copy(replicates);
  const double tail = 0.5 * (1.0 - confidence);
  return {gsl_stats_quantile_from_sorted_data(s.data(), 1, s.size(), tail),
          gsl_stats_quantile_from_sorted_data(s.data(), 1, s.size(), 1.0 - tail)};
}

Histogram histogram_density(const std::vector<double>& x, const std::vector<double>& edges) {
  require_edges("histogram_density", edges);
  detail::require_finite("histogram_density", x, "x");
  Histogram h;
  h.edges = edges;
  h.counts.assign(edges.size() - 1, 0);
  h.density.assign(edges.size() - 1, 0.0);
  for (double v : x) {
    const std::size_t i = bin_index(edges, v);
    if (i < h.counts.size()) {
      ++h.counts[i];
      ++h.n_inside;
    } else {
      ++h.n_outside;
    }
  }
  if (h.n_inside == 0) return h;  // nothing to normalise: an all-zero density
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double width = edges[i + 1] - edges[i];
    h.density[i] = static_cast<double>(h.counts[i]) / (static_cast<double>(h.n_inside) * width);
  }
  return h;
}

}  // namespace shields::analysis
