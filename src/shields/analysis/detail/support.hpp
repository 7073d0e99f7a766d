#pragma once
// Internal helpers of shields::analysis: input checks and RAII wrappers around GSL state.
// Not part of the public interface.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_rng.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace shields::analysis::detail {

// Throws std::invalid_argument("<where>: <what>").
[[noreturn]] void fail(std::string_view where, const std::string& what);

void require_min_size(std::string_view where, std::size_t n, std::size_t min_n,
                      std::string_view what = "samples");
void require_same_size(std::string_view where, std::size_t a, std::size_t b);
void require_finite(std::string_view where, std::span<const double> v, std::string_view name);
void require_positive(std::string_view where, std::span<const double> v, std::string_view name);
void require_confidence(std::string_view where, double confidence);

// GSL's default error handler aborts the process; while this guard lives, GSL reports errors
// through return codes instead, which the estimators check. Restores the previous handler.
class GslErrorsAsCodes {
 public:
  GslErrorsAsCodes() : previous_(gsl_set_error_handler_off()) {}
  ~GslErrorsAsCodes() { gsl_set_error_handler(previous_); }
  GslErrorsAsCodes(const GslErrorsAsCodes&) = delete;
  GslErrorsAsCodes& operator=(const GslErrorsAsCodes&) = delete;

 private:
  gsl_error_handler_t* previous_;
};

// A seeded GSL Mersenne-Twister; GSL's generators and samplers give the same stream on every
// platform, unlike std:: distributions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  ~Rng();
  Rng(const Rng&) = delete;
  Rng& operator=(const Rng&) = delete;
  gsl_rng* get() const { return rng_; }

 private:
  gsl_rng* rng_;
};

// A bootstrap resample: n values drawn uniformly with replacement from `data`.
std::vector<double> resample(const std::vector<double>& data, const Rng& rng);

}  // namespace shields::analysis::detail
