#pragma once
// The steps of analyze_sweeps (sweep_analysis.hpp), each callable on its own (internal; tests use
// them): group the runs into systems, the per-run tables, the phase boundaries Θ_c (protocol A)
// and Θ_0 (protocol B), protocol-A profiles, the per-system protocol-B analysis (samples and
// profiles, power laws of t_m, Weibull fits of Θ_f, failure depths), effective sizes and ξ, the
// Re_p crossing, flow curves. Every step appends rows to the tables of a Report and keys to its
// JSON summary.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "shields/analysis/power_law.hpp"
#include "shields/analysis/sweep_analysis.hpp"
#include "shields/analysis/sweep_io.hpp"
#include "shields/analysis/weibull_collapse.hpp"

namespace shields::analysis::steps {

using json = nlohmann::ordered_json;
using detail::Table;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string num(double v) { return detail::format_number(v); }
inline std::string num(std::size_t v) { return std::to_string(v); }
inline json jnum(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A collapse of the runs' lowest mobilising Θ (docs/analysis.md §1b) is fitted from this many runs
// or more.
inline constexpr std::size_t kMinOnsetRuns = 10;
// Θ_0 of one bed (docs/analysis.md §1c): this quantile of its runs' lowest mobilising Θ, the lower
// quartile, whose distribution-free 95 % interval closes from 13 runs on.
inline constexpr double kOnsetQuantile = 0.25;

// What a run measures for the study (its protocol row's role): "cessation", "onset" or "" (the
// role column of runs.csv and profiles.csv, which the figures dispatch on).
const char* role_name(StudyRole role);

// Re_p at Θ of a system with drag rate Γ (Model::particle_reynolds).
double re_p(double rep_factor, double theta, double gamma);

// A system, one set of comparable runs: its fluid (Γ and b of the prescribed profile; with the coupled fluid also s and Ga,
// from which Γ is derived; s = Ga = 0 for the prescribed profile) and its size.
struct Key {
  double gamma, b;
  std::int64_t n;
  double width;
  double density_ratio = 0, galileo = 0;
  // The physics beyond the study's model (docs/factors.md): "" for it, else "_mu<μ>" with
  // friction and "_turb" with turbulent fluctuations, in the label after the size.
  std::string variant = {};
  bool operator<(const Key& o) const {
    return std::tie(gamma, b, density_ratio, galileo, variant, n, width) <
           std::tie(o.gamma, o.b, o.density_ratio, o.galileo, o.variant, o.n, o.width);
  }
  // Same fluid, grains and physics, any size.
  bool same_fluid(const Key& o) const {
    return gamma == o.gamma && b == o.b && density_ratio == o.density_ratio &&
           galileo == o.galileo && variant == o.variant;
  }
  bool coupled() const { return density_ratio > 0; }
  std::string label() const;
};
Key key_of(const RunRecord& r);

// Protocol B events of a run: the lowest Θ of a temporary or permanent event, and every mark.
struct BEvents {
  double first_mobile_theta = kNaN;
  std::string first_mobile_kind;
  std::vector<std::pair<double, std::string>> marks;  // (Θ, temporary | permanent)
};
BEvents read_events(const std::filesystem::path& dir);

struct RunGroups {
  // t_s0: the Θ = 0 protocol-A run with the same system and seed (plans use seeds = "shared").
  std::map<std::tuple<Key, std::int64_t>, double> ts0;
  std::map<Key, std::vector<const RunRecord*>> a;  // protocol A at Θ > 0
  std::map<Key, std::vector<const RunRecord*>> b;  // protocol B
  std::map<const RunRecord*, BEvents> events;      // of every protocol-B run (events.csv)
};
RunGroups group_runs(const std::vector<RunRecord>& runs);

struct BoundaryRow {
  double value = kNaN, se = kNaN, lo = kNaN, hi = kNaN;
  std::string method, note;
  std::size_t n = 0;
  // The value where it can serve as a location or critical point of another fit: NaN when its
  // interval is open (a Weibull location the data leave undetermined, lo = −inf) or the value is
  // negative (a Shields number is not).
  double determined() const { return std::isinf(lo) || std::isinf(hi) || !(value >= 0) ? kNaN : value; }
};

// What a protocol-B system contributes to the effective-size fit.
struct SizeData {
  Key k;
  double h_eff = kNaN, h_eff_se = kNaN, mean_f = kNaN, se_f = kNaN;
  std::size_t n_f = 0, n_h = 0;
};

// The tables and the JSON summary being written.
class Report {
 public:
  Report(const std::vector<std::filesystem::path>& sweeps, std::size_t done_runs,
         double confidence);
  json summary;
  Table boundaries, power_laws, power_law_points, weibull, weibull_collapse, failure_depth,
      profiles, velocity_ratios, effective_height;
  // The study's estimators (docs/analysis.md §6, "Families"): power laws on replica means, the
  // Weibull collapse of each (Γ, b) family.
  Table power_law_means, power_law_mean_points, weibull_family, weibull_family_collapse;
  json& system(const Key& k);  // summary["systems"][label], created with the key's parameters
  void add_boundary(const Key& k, const std::string& quantity, const BoundaryRow& b, double re_p);
  void add_power_law(const Key& k, const std::string& quantity, const std::string& kind,
                     const std::optional<PowerLawFit>& f, const std::string& note);
};

// Column lists and rows that start with the system's key columns.
std::vector<std::string> cols(std::vector<std::string> extra);
std::vector<std::string> row(const Key& k, std::vector<std::string> extra);

// A family: one fluid (Γ, b), every size. Its rows start with the same key columns, `system`
// holding the family's label (G<Γ>_b<b>) and n, width empty.
// A family: the systems of one fluid, grains and physics, every size: (Γ, b) and the Key's
// variant (the factor study's arms, docs/factors.md).
struct FamilyKey {
  double first = 0, second = 0;  // Γ, b
  std::string variant = {};
  bool operator<(const FamilyKey& o) const {
    return std::tie(first, second, variant) < std::tie(o.first, o.second, o.variant);
  }
  bool operator==(const FamilyKey& o) const = default;
};
inline FamilyKey family_of(const Key& k) { return {k.gamma, k.b, k.variant}; }
std::string family_label(const FamilyKey& f);
std::vector<std::string> family_row(const FamilyKey& f, std::vector<std::string> extra);

// Why a collapse fit cannot give numbers to a table or to a later fit (docs/analysis.md §1c), or
// "" when it can.
std::string collapse_unresolved(const WeibullCollapseFit& fit, double conf);

// What a family's Weibull collapse (family_weibull_step) gives the later steps.
struct FamilyWeibull {
  BoundaryRow theta_0;  // Θ_0 as the study means it (docs/analysis.md §1c), method says which
  std::string regime;   // high_re_p, low_re_p or undecided
  std::map<std::string, double> alpha;  // α of the Θ_f collapse, per location kind
  std::map<std::string, double> location;
};

// Interval half-width factor at `confidence` (normal quantile).
double normal_quantile(double confidence);

// runs.csv and phase_marks.csv.
std::pair<Table, Table> run_tables(const std::vector<RunRecord>& runs, const RunGroups& g);
// Θ_c of every protocol-A system (classification), with the power laws of t_s − t_s0.
std::map<Key, BoundaryRow> theta_c_step(const RunGroups& g, double confidence, Report& rep);
// Θ_0 of every protocol-B system: the lowest Θ at which a bed was ever mobilised.
std::map<Key, BoundaryRow> theta_0_step(const RunGroups& g, double confidence, Report& rep);
// Θ_c for a protocol-B system: that of the A system with the same Γ and b, the largest n (then W).
std::optional<std::pair<Key, BoundaryRow>> theta_c_for(const std::map<Key, BoundaryRow>& theta_c,
                                                       const Key& kb);
// Static and mobile final profiles and velocity ratios of the protocol-A systems.
void profiles_a_step(const RunGroups& g, Report& rep);
// Per protocol-B system: profiles, power laws of t_m, Weibull fits of Θ_f, failure depths, H_eff.
std::vector<SizeData> systems_b_step(const RunGroups& g, const std::map<Key, BoundaryRow>& theta_c,
                                     const std::map<Key, BoundaryRow>& theta_0,
                                     const SweepAnalysisOptions& options, Report& rep);
// Per (Γ, b) family of protocol-B systems (sizes with an H_eff): the Weibull collapse of the
// lowest mobilising Θ (the family's Θ_0, a theta_0_family row of boundaries.csv) and of Θ_f at
// Θ_loc = Θ_c, Θ_0 and fitted, sizes M = W H_eff: weibull_family.csv, weibull_family_collapse.csv.
std::map<FamilyKey, FamilyWeibull> family_weibull_step(const std::vector<SizeData>& sizes,
                                                       const RunGroups& g,
                                                       const std::map<Key, BoundaryRow>& theta_c,
                                                       double confidence, Report& rep);
// The Θ_f collapse of one family at one location with given sizes per system (the second pass,
// M_eff with the study's ξ); rows as above with `size_measure`. Returns α (NaN if not fitted).
double family_collapse(const FamilyKey& f, const std::vector<std::pair<Key, double>>& sizes,
                       const RunGroups& g, const std::string& kind, double location,
                       const std::string& size_measure, double confidence, Report& rep);
// Power laws on replica means (replica_power_law.hpp): t_s − t_s0 per A system and per family of
// beds (with the test that their curves are the same), x_c fitted and from Θ_c with its interval;
// t_m − t_m0 on the per-system means of a B family against Θ̄_f, x_c = the family's Θ_0.
void stopping_means_step(const RunGroups& g, const std::map<Key, BoundaryRow>& theta_c,
                         double confidence, Report& rep);
void mobilization_means_step(const std::vector<SizeData>& sizes, const RunGroups& g,
                             const std::map<FamilyKey, FamilyWeibull>& families, double confidence,
                             Report& rep);
// Effective sizes and ξ per (Γ, b) family: effective_size.csv, finite_size_fit.csv (C and ξ
// fitted together), finite_size_study.csv and finite_size_zeta.csv (C from the large systems,
// then ξ from ζ(W), as the study).
struct FiniteSizeTables {
  Table effective_size, joint_fit, study_fit, zeta;
};
FiniteSizeTables finite_size_step(const std::vector<SizeData>& sizes, const RunGroups& g,
                                  const std::map<Key, BoundaryRow>& theta_c,
                                  const std::map<FamilyKey, FamilyWeibull>& families,
                                  double confidence, Report& rep, std::vector<std::string>& lines);
// Re_p where Θ_0 = Θ_c, per b: re_p_crossing.csv.
Table re_p_crossing_step(const std::vector<RunRecord>& runs,
                         const std::map<Key, BoundaryRow>& theta_c,
                         const std::map<Key, BoundaryRow>& theta_0, Report& rep);
// Flow curves of the protocol-A runs: flow_curves.csv.
Table flow_curves_step(const RunGroups& g, std::size_t flow_times);

}  // namespace shields::analysis::steps
