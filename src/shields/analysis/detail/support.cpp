#include "shields/analysis/detail/support.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace shields::analysis::detail {

void fail(std::string_view where, const std::string& what) {
  throw std::invalid_argument(fmt::format("{}: {}", where, what));
}

void require_min_size(std::string_view where, std::size_t n, std::size_t min_n,
                      std::string_view what) {
  if (n < min_n) fail(where, fmt::format("need at least {} {}, got {}", min_n, what, n));
}

void require_same_size(std::string_view where, std::size_t a, std::size_t b) {
  if (a != b) fail(where, fmt::format("input vectors differ in length ({} vs {})", a, b));
}

void require_finite(std::string_view where, std::span<const double> v, std::string_view name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) fail(where, fmt::format("{}[{}] = {} is not finite", name, i, v[i]));
  }
}

void require_positive(std::string_view where, std::span<const double> v, std::string_view name) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!(v[i] > 0.0)) fail(where, fmt::format("{}[{}] = {} must be positive", name, i, v[i]));
  }
}

void require_confidence(std::string_view where, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    fail(where, fmt::format("confidence level {} must lie in (0, 1)", confidence));
  }
}

Rng::Rng(std::uint64_t seed) : rng_(gsl_rng_alloc(gsl_rng_mt19937)) {
  if (rng_ == nullptr) throw std::bad_alloc();
  // gsl_rng_set takes an unsigned long; fold the high half in so 64-bit seeds stay distinct.
  gsl_rng_set(rng_, static_cast<unsigned long>(seed ^ (seed >> 32)));
}

Rng::~Rng() {
  gsl_rng_free(rng_);
}

std::vector<double> resample(const std::vector<double>& data, const Rng& rng) {
  std::vector<double> out(data.size());
  for (double& v : out) v = data[gsl_rng_uniform_int(rng.get(), data.size())];
  return out;
}

}  // namespace shields::analysis::detail
