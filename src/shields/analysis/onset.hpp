#pragma once
// The onset threshold Θ_0 (docs/analysis.md §1c): the boundary below which protocol B never
// mobilises a bed. Each protocol-B run gives one draw of its lowest mobilising Θ, known to within
// the ramp step below it. Three estimators, each with a stated model, and the diagnostic that
// picks between them:
//   - per system, a low quantile of the draws with a distribution-free interval (onset_quantile);
//   - per family whose draws are self-averaging (their distribution narrows with the width from
//     both sides), the large-system limit of the per-size means, m(W) = Θ_∞ + a W^(−ν)
//     (fit_size_limit);
//   - per family whose draws follow weakest-link statistics, the location of their Weibull
//     collapse (weibull_collapse.hpp);
// diagnose_onset says which model the runs support, and why.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "shields/analysis/common.hpp"
#include "shields/analysis/weibull_collapse.hpp"

namespace shields::analysis {

// One run's lowest mobilising Θ: the bed was at rest at Θ/(1 + r) (the ramp step below) and
// mobile at Θ, so its own threshold lies in (Θ/(1 + r), Θ]. r = 0: known exactly.
struct FirstMobile {
  double theta;
  double ramp_fraction;
  double lower() const { return theta / (1 + ramp_fraction); }
  double middle() const { return 0.5 * (lower() + theta); }
};

// The p-quantile of the runs' thresholds. The value is the quantile (Hyndman–Fan type 7) of the
// middles of the runs' ramp steps. The interval is distribution-free: the order statistics
// [X_(l), X_(u)] with binomial coverage >= confidence for any continuous law, taken on the lower
// ends of the steps for l and the upper ends for u, so it covers the quantile of the thresholds
// whatever their place inside their step. With too few runs for a lower end (the least l has
// (1 − p)^n > (1 − c)/2) the interval is open below: the value is NaN and hi is a bound
// (Θ_0 <= hi); open above likewise (hi = +inf).
struct OnsetQuantile {
  double p = 0;
  double value = 0;
  Interval ci{};
  bool open_below = false, open_above = false;
  double minimum = 0;  // the smallest lower end: a bound, which only falls as runs are added
  std::size_t n = 0;
  std::size_t lower_rank = 0, upper_rank = 0;  // l and u (1-based; 0 and n + 1 when open)
};
OnsetQuantile onset_quantile(const std::vector<FirstMobile>& runs, double p,
                             double confidence = 0.95);

// The large-system limit of a per-size mean: m(W) = Θ_∞ + a W^(−ν) with ν in [nu_min, nu_max],
// weighted least squares on the sizes' means (weights 1/se²). Θ_∞'s interval is the profile-χ²
// one: {Θ_∞ : χ²_p(Θ_∞) − χ²_min <= s² χ²_1(c)}, s² = max(1, χ²_min/dof), χ²_p minimised over a and
// ν; an end that does not come within the walk is open (±inf). Needs >= 4 sizes with finite,
// positive se and distinct sizes.
struct SizeLimitPoint {
  double size, mean, se;
};
struct SizeLimitFit {
  Estimate limit{};  // Θ_∞; std_error = half the interval's width (NaN when open)
  bool open_below = false, open_above = false;
  double amplitude = 0, exponent = 0;  // a and ν at the estimate
  bool exponent_at_bound = false;      // ν̂ at an end of [nu_min, nu_max]
  double chi2 = 0, error_scale = 1;
  std::size_t dof = 0, n_points = 0;
  double nu_min = 0, nu_max = 0;
};
SizeLimitFit fit_size_limit(const std::vector<SizeLimitPoint>& points, double confidence = 0.95,
                            double nu_min = 0.25, double nu_max = 2.0);

// One size of a family: its runs' first mobilisations, its width W (the self-averaging limit is
// taken in W) and its size M (the weakest-link collapse's, e.g. W H_eff).
struct OnsetGroup {
  std::vector<FirstMobile> runs;
  double width;
  double size;
};

enum class OnsetModel { self_averaging, weakest_link, undecided };
const char* onset_model_name(OnsetModel m);

// Which model the family's first mobilisations support, and Θ_0 from it:
//   - the weakest-link collapse of the middles of the ramp steps (location fitted), and its
//     likelihood-ratio test against a free scale per size;
//   - the slopes against ln W of the per-size lower quantile (p_trend) and of the spread (ln of
//     the standard deviation), with bootstrap standard errors (runs resampled within each size,
//     seeded);
// weakest_link when the test does not reject at 1 − confidence and the lower quantile falls
// significantly (slope < −z se: a larger bed finds a weaker spot, as the weakest link predicts);
// self_averaging when the lower quantile does not fall significantly and the spread narrows
// significantly; otherwise undecided. Θ_0 is then the size limit of the means (self_averaging)
// or the collapse's location (weakest_link); it is `resolved` only when its interval is closed
// and its value >= 0 (Θ_0 >= 0: a negative estimate or an interval open below gives only the
// bound hi). `reason` says in one line what decided, with the numbers.
struct OnsetDiagnosis {
  OnsetModel model = OnsetModel::undecided;
  std::string reason;
  double trend_slope = 0, trend_se = 0;    // d q_{p_trend} / d ln W and its bootstrap se
  double spread_slope = 0, spread_se = 0;  // d ln sd / d ln W and its bootstrap se
  std::optional<WeibullCollapseFit> collapse;
  std::string collapse_note;  // why there is none
  std::optional<SizeLimitFit> limit;
  std::string limit_note;
  Estimate theta_0{};  // from the chosen model; value NaN unless resolved
  bool resolved = false;
  std::string method;  // "size_limit_of_means", "weakest_link_location" or ""
};
OnsetDiagnosis diagnose_onset(const std::vector<OnsetGroup>& groups, double confidence = 0.95,
                              double p_trend = 0.1, std::size_t n_boot = 400,
                              std::uint64_t seed = 1);

}  // namespace shields::analysis
