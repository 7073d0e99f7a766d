#pragma once
// Small value types shared by the estimators of shields::analysis.
#include <cstddef>
#include <cstdint>

namespace shields::analysis {

// A closed interval [lo, hi]; both NaN when no interval was computed (e.g. n_boot == 0).
struct Interval {
  double lo;
  double hi;
  bool contains(double v) const { return lo <= v && v <= hi; }
};

// A point estimate with its standard error and a confidence interval (95% unless stated).
struct Estimate {
  double value;
  double std_error;
  Interval ci;
};

// How bootstrap replicates are drawn.
enum class BootstrapKind {
  parametric,     // new samples from the fitted distribution
  nonparametric,  // resampling the data with replacement
};

struct BootstrapOptions {
  std::size_t n_boot = 1000;  // 0: skip the bootstrap, intervals are NaN
  std::uint64_t seed = 1;     // same seed, same data: identical intervals
  BootstrapKind kind = BootstrapKind::parametric;
  double confidence = 0.95;  // two-sided percentile interval
};

}  // namespace shields::analysis
