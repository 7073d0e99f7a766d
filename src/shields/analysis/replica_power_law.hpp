#pragma once
// Power-law divergences on per-Θ means over replicas (docs/analysis.md §2b), as the study fits
// them: the mean of the replicas at each x with its standard deviation, runs that never ended
// (censored at t_max) handled by a stated rule, x_c fitted with a profile interval or taken from
// a boundary with its interval propagated, several beds fitted together with a test that their
// curves are the same; and the pooled fit y = y_0 + A |x − x_c|^(−k) with the offset y_0 fitted.
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "shields/analysis/common.hpp"
#include "shields/analysis/power_law.hpp"

namespace shields::analysis {

// The replicas at one x of one bed (`group`): the values of the runs that ended, and how many
// did not end by the run's horizon (censored: their value is only known to exceed it).
struct ReplicaPoint {
  double x;
  std::vector<double> y;
  std::size_t censored = 0;
  std::size_t group = 0;
};

// The per-x mean and what the fit made of it.
struct ReplicaMean {
  double x, mean, sd;
  std::size_t n, censored, group;
  bool used;
  std::string why;  // why not used; empty when used
};

struct ReplicaPowerLawFit {
  Estimate amplitude;  // A (ci from the profile region, as k)
  Estimate exponent;   // k: the profile interval over x_c (fitted) or the hull over x_c's interval
  Estimate critical;   // x_c: profile interval when fitted; the given value and interval otherwise
  bool critical_fitted;
  bool critical_open;  // fitted x_c whose interval is open away from the data (ci.hi or lo = ±inf)
  PowerLawSide side;
  double chi2;          // Σ ((ln mean − model) / σ)², σ = sd / (mean √n)
  std::size_t dof;      // points − 2 (− 1 with x_c fitted)
  double error_scale;   // sqrt(max(1, χ² / dof))
  std::size_t n_points;          // means used
  std::size_t n_excluded_points; // means left out (censored replicas, < 2 replicas, no spread)
  std::size_t n_censored_runs;   // replicas that never ended, over all x
  std::vector<ReplicaMean> means;
  // Beds fitted together: F test of one (A, k) for all against an (A, k) per bed at the joint x_c.
  std::size_t n_groups;
  double same_f, same_p;  // NaN with one bed
  std::size_t same_dof1, same_dof2;
  double confidence;
};

// Weighted least squares of ln(mean) = ln A − k ln|x − x_c| over the usable means (weights 1/σ²,
// σ = the standard error of ln mean by the delta method). Rule for censored replicas: an x at
// which any replica did not end is left out (its mean would be a lower bound) and counted; an x
// with fewer than two ended replicas or no spread is left out too. `critical`: nullopt = x_c
// fitted beyond the data (profile χ² over x_c); an Estimate with ci.lo == ci.hi = x_c given; with
// ci.lo < ci.hi its interval is propagated: the fit uses the points beyond the whole interval,
// the exponent's interval is the hull of the fixed-x_c intervals over x_c in ci. The χ² is
// scaled by max(1, χ²/dof); q is the normal quantile without rescaling, Student's t with it.
// Needs >= 3 usable means (>= 4 with x_c fitted).
ReplicaPowerLawFit fit_replica_power_law(const std::vector<ReplicaPoint>& points,
                                         PowerLawSide side, std::optional<Estimate> critical,
                                         double confidence = 0.95);

// y = y_0 + A |x − x_c|^(−k) with x_c given, weighted by 1/se² (e.g. per-system means of t_m
// against the mean Θ_f, pooled over sizes, y_0 = t_m0). k's interval from the profile χ² (the
// model is linear in y_0 and A at fixed k), y_0's and A's from that region projected (the hull
// over k of the fixed-k intervals, as for fit_replica_power_law); scaled as above.
// Needs >= 4 points, se > 0, every x strictly on `side` of x_c.
struct OffsetPowerLawFit {
  Estimate offset, amplitude, exponent;
  double critical;
  PowerLawSide side;
  double chi2;
  std::size_t dof;
  double error_scale;
  std::size_t n_points;
  double confidence;
};
OffsetPowerLawFit fit_offset_power_law(const std::vector<double>& x, const std::vector<double>& y,
                                       const std::vector<double>& se, double critical,
                                       PowerLawSide side, double confidence = 0.95);

}  // namespace shields::analysis
