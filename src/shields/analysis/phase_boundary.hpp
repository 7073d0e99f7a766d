#pragma once
// The boundary between two classes of runs along one control parameter (docs/analysis.md), e.g. Θ_c
// between beds that stop (false) and beds that never stop (true) under protocol A, or Θ_0 from
// protocol B. `high_side[i]` is true when run i shows the outcome expected at large x.
#include <cstddef>
#include <vector>

namespace shields::analysis {

enum class BoundaryMethod {
  gap_midpoint,  // classes separated: midpoint of the gap, uncertainty = half the gap
  tie,           // classes meet at one x (both outcomes there): that x, uncertainty = half the
                 // distance between its sampled neighbours
  logistic,      // classes overlap: 50% point of a logistic-regression fit, delta-method error
};

const char* to_string(BoundaryMethod method);

struct PhaseBoundary {
  double location;
  double std_error;  // the uncertainty of the method used (see BoundaryMethod)
  BoundaryMethod method;
  double low_side_max;    // largest x with high_side == false
  double high_side_min;   // smallest x with high_side == true
  double logistic_width;  // s in p(x) = 1 / (1 + exp(−(x − location) / s)); NaN unless logistic
  double logistic_width_se;
  std::size_t n_low;   // runs with high_side == false
  std::size_t n_high;  // runs with high_side == true
};

// Chooses the method from the data: gap_midpoint if low_side_max < high_side_min, tie if they
// are equal, logistic otherwise (maximum likelihood with gsl_multimin BFGS; the standard error
// of the 50% point comes from the inverse Fisher information). Throws std::invalid_argument if
// a class is empty, the sizes differ, or the outcomes decrease with x.
PhaseBoundary estimate_phase_boundary(const std::vector<double>& x,
                                      const std::vector<bool>& high_side);

}  // namespace shields::analysis
