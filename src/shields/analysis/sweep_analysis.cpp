// `shields analyze`: the derived results of docs/analysis.md from sweep catalogs (docs/analysis.md §6).
// analyze_sweeps runs the steps of sweep_steps.hpp in order; this file holds the grouping, the
// per-run tables, Θ_c, the Re_p crossing and the flow curves; sweep_systems.cpp the profiles, the
// protocol-B systems and the effective sizes; sweep_families.cpp Θ_0, the families' Weibull
// collapse and the power laws on replica means.
#include "shields/analysis/sweep_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "shields/analysis/phase_boundary.hpp"
#include "shields/analysis/stats.hpp"
#include "shields/analysis/sweep_steps.hpp"
#include "shields/model/model.hpp"

namespace shields::analysis {

namespace fs = std::filesystem;

namespace steps {

using detail::CsvTable;

double re_p(double rep_factor, double theta, double gamma) {
  return Model::particle_reynolds(rep_factor, theta, gamma);
}

const char* role_name(StudyRole role) {
  switch (role) {
    case StudyRole::Cessation: return "cessation";
    case StudyRole::Onset: return "onset";
    case StudyRole::None: break;
  }
  return "";
}

std::string Key::label() const {
  if (coupled()) return fmt::format("s{}_Ga{}_n{}_W{}{}", density_ratio, galileo, n, width, variant);
  return fmt::format("G{}_b{}_n{}_W{}{}", gamma, b, n, width, variant);
}
Key key_of(const RunRecord& r) {
  Key k{r.gamma, r.b, r.n, r.width, r.density_ratio, r.galileo};
  // Friction and turbulent fluctuations make other systems, not other samples of one (catalogs
  // written before a column existed have none).
  for (const auto& [name, value] : r.settings) {
    if (name == "friction" && !value.empty() && std::stod(value) > 0)
      k.variant += fmt::format("_mu{}", std::stod(value));
    if (name == "fluctuations" && value == "random_walk") k.variant += "_turb";
  }
  return k;
}

namespace {
const std::vector<std::string> kKeyColumns = {"system", "gamma",         "b",      "n",
                                               "width",  "density_ratio", "galileo"};
std::vector<std::string> key_cells(const Key& k) {
  return {k.label(),
          num(k.gamma),
          num(k.b),
          std::to_string(k.n),
          num(k.width),
          k.coupled() ? num(k.density_ratio) : "",
          k.coupled() ? num(k.galileo) : ""};
}
std::string what(const std::exception& ex) { return ex.what(); }
}  // namespace

std::vector<std::string> cols(std::vector<std::string> extra) {
  std::vector<std::string> c = kKeyColumns;
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}
std::vector<std::string> row(const Key& k, std::vector<std::string> extra) {
  std::vector<std::string> c = key_cells(k);
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

BEvents read_events(const fs::path& dir) {
  BEvents e;
  std::error_code ec;
  if (!fs::exists(dir / "events.csv", ec)) return e;
  CsvTable t = detail::read_csv(dir / "events.csv");
  const int c_th = t.column("theta"), c_k = t.column("kind");
  if (c_th < 0 || c_k < 0) return e;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const std::string& kind = t.rows[i][static_cast<std::size_t>(c_k)];
    if (kind != "temporary" && kind != "permanent") continue;
    const double th = t.number(i, c_th);
    e.marks.emplace_back(th, kind);
    if (!(th >= e.first_mobile_theta)) e.first_mobile_theta = th, e.first_mobile_kind = kind;
  }
  return e;
}

double normal_quantile(double confidence) {
  // A rational approximation of the upper quantile (Abramowitz & Stegun 26.2.23).
  const double p = 0.5 * (1 - confidence);
  const double t = std::sqrt(-2 * std::log(p));
  return t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                 (1 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
}

Report::Report(const std::vector<fs::path>& sweeps, std::size_t done_runs, double confidence)
    : boundaries{cols({"quantity", "value", "std_error", "ci_lo", "ci_hi", "method", "n_runs",
                       "re_p", "note"}),
                 {}},
      power_laws{cols({"quantity", "critical_kind", "exponent", "exponent_se", "exponent_lo",
                       "exponent_hi", "amplitude", "amplitude_lo", "amplitude_hi", "critical",
                       "critical_lo", "critical_hi", "n_points", "dof", "log_residual_rms",
                       "note"}),
                 {}},
      power_law_points{cols({"quantity", "x", "y", "run"}), {}},
      weibull{cols({"location_kind", "location", "alpha", "alpha_lo", "alpha_hi", "beta",
                    "beta_lo", "beta_hi", "location_lo", "location_hi", "weibull_mean",
                    "sample_mean", "sample_std_error", "n_samples", "ks_statistic",
                    "log_likelihood", "n_boot_used", "n_boot_failed", "note"}),
              {}},
      weibull_collapse{cols({"location_kind", "theta_f", "empirical_cdf", "scaled",
                             "scaled_pow_alpha", "minus_log_survival", "model_cdf"}),
                       {}},
      failure_depth{cols({"bin_lo", "bin_hi", "count", "density", "n_inside", "n_outside"}), {}},
      profiles{cols({"state", "protocol", "role", "run", "t", "theta", "y", "depth", "count", "phi",
                     "fluid_velocity", "grain_velocity", "fluid_force", "fluid_force_norm",
                     "pressure"}),
               {}},
      velocity_ratios{cols({"source", "n_profiles", "u_above", "u_surface", "u_bulk",
                            "surface_over_above", "bulk_over_above", "bulk_over_surface",
                            "phi_surface", "phi_bulk", "note"}),
                      {}},
      effective_height{cols({"run", "h_eff", "surface_force"}), {}},
      power_law_means{cols({"scope", "quantity", "critical_kind", "exponent", "exponent_lo",
                            "exponent_hi", "amplitude", "amplitude_lo", "amplitude_hi", "critical",
                            "critical_lo", "critical_hi", "offset", "offset_lo", "offset_hi",
                            "n_points", "n_excluded_points", "n_censored_runs", "dof", "chi2",
                            "error_scale", "n_beds", "same_f", "same_p", "note"}),
                      {}},
      power_law_mean_points{cols({"scope", "quantity", "bed", "x", "mean", "sd", "n",
                                  "n_censored", "used", "note"}),
                            {}},
      weibull_family{cols({"sample", "location_kind", "size_measure", "alpha", "alpha_lo",
                           "alpha_hi", "location", "location_lo", "location_hi", "beta_unit",
                           "n_sizes", "n_samples", "log_likelihood", "free_log_likelihood",
                           "lr_statistic", "lr_dof", "lr_p_value", "note"}),
                     {}},
      weibull_family_collapse{cols({"sample", "location_kind", "size_measure", "theta",
                                    "empirical_cdf", "size", "scaled_pow_alpha",
                                    "minus_log_survival", "model_cdf"}),
                              {}} {
  summary["sweeps"] = json::array();
  for (const auto& d : sweeps) summary["sweeps"].push_back(d.string());
  summary["done_runs"] = done_runs;
  summary["confidence"] = confidence;
  summary["systems"] = json::object();
}

json& Report::system(const Key& k) {
  json& s = summary["systems"][k.label()];
  if (s.is_null()) {
    s = json{{"gamma", k.gamma}, {"b", k.b}, {"n", k.n}, {"width", k.width}};
    if (k.coupled()) s.update(json{{"density_ratio", k.density_ratio}, {"galileo", k.galileo}});
  }
  return s;
}

void Report::add_boundary(const Key& k, const std::string& q, const BoundaryRow& b, double rp) {
  boundaries.rows.push_back(row(k, {q, num(b.value), num(b.se), num(b.lo), num(b.hi), b.method,
                                    num(b.n), num(rp), b.note}));
  system(k)[q] = json{{"value", jnum(b.value)}, {"std_error", jnum(b.se)},
                      {"ci", {jnum(b.lo), jnum(b.hi)}}, {"method", b.method},
                      {"n_runs", b.n}, {"note", b.note}};
}

void Report::add_power_law(const Key& k, const std::string& q, const std::string& kind,
                           const std::optional<PowerLawFit>& f, const std::string& note) {
  if (f) {
    power_laws.rows.push_back(row(
        k, {q, kind, num(f->exponent.value), num(f->exponent.std_error), num(f->exponent.ci.lo),
            num(f->exponent.ci.hi), num(f->amplitude.value), num(f->amplitude.ci.lo),
            num(f->amplitude.ci.hi), num(f->critical.value), num(f->critical.ci.lo),
            num(f->critical.ci.hi), num(f->n_points), num(f->dof), num(f->log_residual_rms),
            note}));
    system(k)["power_laws"][q + "/" + kind] =
        json{{"exponent", f->exponent.value},
             {"exponent_ci", {jnum(f->exponent.ci.lo), jnum(f->exponent.ci.hi)}},
             {"amplitude", f->amplitude.value}, {"critical", f->critical.value},
             {"critical_ci", {jnum(f->critical.ci.lo), jnum(f->critical.ci.hi)}},
             {"n_points", f->n_points}};
  } else {
    std::vector<std::string> c = {q, kind};
    c.resize(15, "");
    c.push_back(note);
    power_laws.rows.push_back(row(k, c));
    system(k)["power_laws"][q + "/" + kind] = json{{"note", note}};
  }
}

namespace {

// The runs of one system are samples of one measurement: they must agree in every setting beyond
// the key (RunRecord::settings), else the analysis would pool, say, two ramp fractions into one
// Weibull fit. Throws std::runtime_error naming the first parameter that differs.
void check_one_measurement(const Key& k, const std::vector<const RunRecord*>& rs) {
  const RunRecord& first = *rs.front();
  for (const RunRecord* r : rs) {
    if (r->settings == first.settings) continue;
    // Same protocol, same catalog columns: the lists differ in a value at one index.
    const auto d = std::mismatch(first.settings.begin(), first.settings.end(), r->settings.begin(),
                                 r->settings.end());
    const std::string name = d.first != first.settings.end() ? d.first->first : "?";
    const std::string va = d.first != first.settings.end() ? d.first->second : "";
    const std::string vb = d.second != r->settings.end() ? d.second->second : "";
    throw std::runtime_error(fmt::format(
        "analyze_sweeps: the protocol-{} runs of system {} differ in {}: '{}' in {} ({}) and '{}' "
        "in {} ({}); they are not samples of one measurement: analyse them separately",
        first.protocol, k.label(), name, va, first.id, first.sweep, vb, r->id, r->sweep));
  }
}

// The columns of timeseries.csv the flow curves read (flow_curves_step).
constexpr const char* flow_columns[] = {"t", "mean_vx"};

// A protocol-A run whose output.timeseries_columns leaves out a column the flow curves read is
// refused by name (std::runtime_error), not left out of flow_curves.csv.
void check_flow_columns(const RunRecord& r) {
  const fs::path p = r.dir / "timeseries.csv";
  std::error_code ec;
  if (!fs::exists(p, ec)) return;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> header;
  for (std::size_t start = 0;;) {
    const std::size_t comma = line.find(',', start);
    header.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  for (const char* need : flow_columns)
    if (std::find(header.begin(), header.end(), need) == header.end())
      throw std::runtime_error(fmt::format(
          "analyze_sweeps: run {} ({}) has no column '{}' in {}: its output.timeseries_columns "
          "leaves it out, and the flow curves (flow_curves.csv) read it from every protocol-A "
          "run; analyse runs that write it (the default columns, or output.timeseries_columns "
          "naming {})",
          r.id, r.sweep, need, p.string(), need));
}

}  // namespace

RunGroups group_runs(const std::vector<RunRecord>& runs) {
  RunGroups g;
  for (const auto& r : runs)
    if (r.role() == StudyRole::Cessation && r.theta == 0 && r.outcome() == RunOutcome::Rest)
      g.ts0[{key_of(r), r.seed}] = r.t_stop;
  for (const auto& r : runs) {
    if (r.role() == StudyRole::Cessation && r.theta > 0) {
      g.a[key_of(r)].push_back(&r);
      check_flow_columns(r);
    }
    if (r.role() == StudyRole::Onset) {
      g.b[key_of(r)].push_back(&r);
      g.events[&r] = read_events(r.dir);
    }
  }
  for (const auto& [k, rs] : g.a) check_one_measurement(k, rs);
  for (const auto& [k, rs] : g.b) check_one_measurement(k, rs);
  return g;
}

std::pair<Table, Table> run_tables(const std::vector<RunRecord>& runs, const RunGroups& g) {
  Table runs_t{{"sweep", "id", "step", "protocol", "role", "status", "gamma", "b", "n", "width", "seed",
                "replica", "theta", "re_p", "t_stop", "t_s0", "t_stop_excess", "theta_failure",
                "theta_first_mobile", "first_mobile_kind", "failure_depth", "mobilization_time",
                "simulated_time", "wall_seconds", "system"},
               {}};
  Table marks_t{cols({"protocol", "theta", "re_p", "kind", "run"}), {}};
  for (const auto& r : runs) {
    const Key k = key_of(r);
    double s0 = kNaN;
    if (r.role() == StudyRole::Cessation) {
      auto it = g.ts0.find({k, r.seed});
      if (it != g.ts0.end()) s0 = it->second;
    }
    const double excess = (r.outcome() == RunOutcome::Rest && r.theta > 0) ? r.t_stop - s0 : kNaN;
    const BEvents* ev = r.role() == StudyRole::Onset ? &g.events.at(&r) : nullptr;
    const double theta_row = r.role() == StudyRole::Onset ? r.theta_failure : r.theta;
    runs_t.rows.push_back({r.sweep, r.id, r.step, r.protocol, role_name(r.role()), r.status,
                           num(r.gamma), num(r.b),
                           std::to_string(r.n), num(r.width), std::to_string(r.seed),
                           std::to_string(r.replica), num(theta_row),
                           num(re_p(r.rep_factor, theta_row, k.gamma)), num(r.t_stop), num(s0),
                           num(excess), num(r.theta_failure),
                           num(ev ? ev->first_mobile_theta : kNaN),
                           ev ? ev->first_mobile_kind : "", num(r.failure_depth),
                           num(r.mobilization_time), num(r.simulated_time), num(r.wall_seconds),
                           k.label()});
    if (r.role() == StudyRole::Cessation && r.theta > 0)
      marks_t.rows.push_back(row(k, {r.protocol, num(r.theta),
                                     num(re_p(r.rep_factor, r.theta, k.gamma)), r.status, r.id}));
    if (ev)
      for (const auto& [th, kind] : ev->marks)
        marks_t.rows.push_back(
            row(k, {r.protocol, num(th), num(re_p(r.rep_factor, th, k.gamma)), kind, r.id}));
  }
  return {runs_t, marks_t};
}

namespace {

// Θ_c of one protocol-A system from its stopped / mobile classification.
BoundaryRow classify_boundary(const std::vector<const RunRecord*>& rs, double zq) {
  std::vector<double> x;
  std::vector<bool> mobile;
  double max_stopped = kNaN, min_mobile = kNaN;
  for (const RunRecord* r : rs) {
    if (r->outcome() != RunOutcome::Rest && r->outcome() != RunOutcome::Mobile) continue;
    x.push_back(r->theta);
    mobile.push_back(r->outcome() == RunOutcome::Mobile);
    if (r->outcome() == RunOutcome::Rest)
      max_stopped = std::isnan(max_stopped) ? r->theta : std::max(max_stopped, r->theta);
    else
      min_mobile = std::isnan(min_mobile) ? r->theta : std::min(min_mobile, r->theta);
  }
  BoundaryRow b;
  b.n = x.size();
  try {
    PhaseBoundary pb = estimate_phase_boundary(x, mobile);
    b.value = pb.location;
    b.se = pb.std_error;
    b.method = to_string(pb.method);
    if (pb.method == BoundaryMethod::gap_midpoint) {
      b.lo = pb.low_side_max;
      b.hi = pb.high_side_min;
      b.note = "the boundary lies in the gap between the largest stopping and smallest mobile Θ";
    } else {
      b.lo = b.value - zq * b.se;
      b.hi = b.value + zq * b.se;
    }
  } catch (const std::exception& ex) {
    b.method = "bound";
    if (std::isnan(min_mobile)) {
      b.lo = max_stopped;
      b.note = "every run stopped: Θ_c is above the largest Θ sampled (ci_lo)";
    } else if (std::isnan(max_stopped)) {
      b.hi = min_mobile;
      b.note = "no run stopped: Θ_c is below the smallest Θ sampled (ci_hi)";
    } else {
      b.note = what(ex);
    }
  }
  return b;
}

// The power law of the excess stopping time t_s − t_s0 below Θ_c: fitted (with its own x_c, a
// boundary estimate "theta_c_power_law") and with x_c = Θ_c.
void stopping_time_power_laws(const Key& k, const std::vector<const RunRecord*>& rs,
                              const RunGroups& g, const BoundaryRow& b, double conf,
                              Report& rep) {
  std::vector<double> px, py;
  for (const RunRecord* r : rs) {
    if (r->outcome() != RunOutcome::Rest) continue;
    auto it = g.ts0.find({k, r->seed});
    if (it == g.ts0.end()) continue;
    const double e = r->t_stop - it->second;
    rep.power_law_points.rows.push_back(row(k, {"t_stop_excess", num(r->theta), num(e), r->id}));
    if (e > 0) px.push_back(r->theta), py.push_back(e);
  }
  const double rf = rs.front()->rep_factor;
  BoundaryRow bp;
  bp.n = px.size();
  bp.method = "power_law_fit";
  std::string note_fit;
  std::optional<PowerLawFit> fit;
  try {
    fit = fit_power_law(px, py, PowerLawSide::below, conf);
    bp.value = fit->critical.value;
    bp.se = fit->critical.std_error;
    bp.lo = fit->critical.ci.lo;
    bp.hi = fit->critical.ci.hi;
    bp.note = "x_c of (t_s - t_s0) = A (x_c - Θ)^-k, fitted beyond the stopping runs";
  } catch (const std::exception& ex) {
    note_fit = what(ex);
    bp.note = "not fitted: " + note_fit;
  }
  rep.add_boundary(k, "theta_c_power_law", bp, re_p(rf, bp.value, k.gamma));
  rep.add_power_law(k, "t_stop_excess", "fitted", fit, fit ? "" : "not fitted: " + note_fit);
  std::optional<PowerLawFit> fixed;
  std::string note_fixed;
  if (std::isfinite(b.value)) {
    try {
      std::vector<double> fx, fy;
      for (std::size_t i = 0; i < px.size(); ++i)
        if (px[i] < b.value) fx.push_back(px[i]), fy.push_back(py[i]);
      fixed = fit_power_law_fixed(fx, fy, b.value, PowerLawSide::below, conf);
    } catch (const std::exception& ex) {
      note_fixed = "not fitted: " + what(ex);
    }
  } else {
    note_fixed = "not fitted: no Θ_c estimate";
  }
  rep.add_power_law(k, "t_stop_excess", "theta_c", fixed, note_fixed);
}

}  // namespace

std::map<Key, BoundaryRow> theta_c_step(const RunGroups& g, double conf, Report& rep) {
  std::map<Key, BoundaryRow> theta_c;
  const double zq = normal_quantile(conf);
  for (const auto& [k, rs] : g.a) {
    const BoundaryRow b = classify_boundary(rs, zq);
    theta_c[k] = b;
    rep.add_boundary(k, "theta_c", b, re_p(rs.front()->rep_factor, b.value, k.gamma));
    stopping_time_power_laws(k, rs, g, b, conf, rep);
  }
  return theta_c;
}

std::optional<std::pair<Key, BoundaryRow>> theta_c_for(const std::map<Key, BoundaryRow>& theta_c,
                                                       const Key& kb) {
  std::optional<std::pair<Key, BoundaryRow>> best;
  for (const auto& [ka, b] : theta_c) {
    if (!ka.same_fluid(kb) || !std::isfinite(b.value)) continue;
    if (ka.n == kb.n && ka.width == kb.width) return std::make_pair(ka, b);
    if (!best || std::tie(ka.n, ka.width) > std::tie(best->first.n, best->first.width))
      best = std::make_pair(ka, b);
  }
  return best;
}

namespace {

// Per (b, Γ): the boundary estimate of the largest system (n, then W).
std::map<std::pair<double, double>, std::pair<Key, double>> largest_system(
    const std::map<Key, BoundaryRow>& boundary) {
  std::map<std::pair<double, double>, std::pair<Key, double>> best;
  for (const auto& [k, b] : boundary)
    if (std::isfinite(b.determined()) && !k.coupled()) {  // lines of constant Γ: the prescribed fluid
      auto& e = best[{k.b, k.gamma}];
      if (e.first.n == 0 || std::tie(k.n, k.width) > std::tie(e.first.n, e.first.width))
        e = {k, b.value};
    }
  return best;
}

}  // namespace

// For each b: Θ_c(Γ) and Θ_0(Γ) (largest system of each Γ), d = ln Θ_0 − ln Θ_c interpolated
// linearly in ln Γ between the sampled Γ where it changes sign.
Table re_p_crossing_step(const std::vector<RunRecord>& runs,
                         const std::map<Key, BoundaryRow>& theta_c,
                         const std::map<Key, BoundaryRow>& theta_0, Report& rep) {
  Table cross_t{{"b", "n_gamma", "gamma_cross", "theta_cross", "re_p_cross", "note"}, {}};
  rep.summary["re_p_crossing"] = json::array();
  const auto best_c = largest_system(theta_c), best_0 = largest_system(theta_0);
  std::map<double, double> rep_of_b;
  std::set<double> bs;
  for (const auto& [bg, v] : best_c) bs.insert(bg.first);
  for (const auto& [bg, v] : best_0) bs.insert(bg.first);
  for (const auto& r : runs) rep_of_b[r.b] = r.rep_factor;
  for (double b : bs) {
    std::vector<std::tuple<double, double, double>> g;  // Γ, Θ_c, Θ_0
    for (const auto& [bg, c] : best_c) {
      if (bg.first != b) continue;
      auto it = best_0.find(bg);
      if (it != best_0.end()) g.emplace_back(bg.second, c.second, it->second.second);
    }
    double gx = kNaN, tx = kNaN;
    std::string note;
    for (std::size_t i = 0; i + 1 < g.size() && std::isnan(gx); ++i) {
      const auto [g1, c1, o1] = g[i];
      const auto [g2, c2, o2] = g[i + 1];
      const double d1 = std::log(o1 / c1), d2 = std::log(o2 / c2);
      if (d1 == 0) {
        gx = g1, tx = c1;
      } else if (d1 * d2 < 0) {
        const double s = d1 / (d1 - d2);
        gx = std::exp(std::log(g1) + s * (std::log(g2) - std::log(g1)));
        tx = std::exp(std::log(c1) + s * (std::log(c2) - std::log(c1)));
      }
    }
    if (std::isnan(gx) && !g.empty() &&
        std::log(std::get<2>(g.back()) / std::get<1>(g.back())) == 0)
      gx = std::get<0>(g.back()), tx = std::get<1>(g.back());
    if (g.size() < 2 && std::isnan(gx))
      note = fmt::format("needs Θ_c and Θ_0 at >= 2 values of Γ (have {})", g.size());
    else if (std::isnan(gx))
      note = "Θ_0 - Θ_c does not change sign over the sampled Γ";
    else
      note = "linear interpolation of ln(Θ_0/Θ_c) and ln Θ_c in ln Γ";
    const double rp = std::isfinite(gx) ? re_p(rep_of_b[b], tx, gx) : kNaN;
    cross_t.rows.push_back({num(b), num(g.size()), num(gx), num(tx), num(rp), note});
    rep.summary["re_p_crossing"].push_back(json{{"b", b}, {"n_gamma", g.size()},
                                                {"gamma", jnum(gx)}, {"theta", jnum(tx)},
                                                {"re_p", jnum(rp)}, {"note", note}});
  }
  return cross_t;
}

// q = v̄_g N D / W (D = D_s) at t_max k / flow_times: the mean of v̄_g over the samples in
// (t − t_max/(2 flow_times), t]; after t_s (the run ended at rest) the last recorded value.
Table flow_curves_step(const RunGroups& g, std::size_t flow_times) {
  Table flow_t{cols({"theta", "re_p", "run", "replica", "t", "mean_vx", "q", "at_rest"}), {}};
  for (const auto& [k, rs] : g.a)
    for (const RunRecord* r : rs) {
      std::error_code ec;
      if (!fs::exists(r->dir / "timeseries.csv", ec)) continue;
      CsvTable ts = detail::read_csv(r->dir / "timeseries.csv");
      const auto t = ts.numbers(flow_columns[0]), v = ts.numbers(flow_columns[1]);
      if (t.empty()) continue;
      for (std::size_t j = 1; j <= flow_times; ++j) {
        const double tt = r->t_max * static_cast<double>(j) / static_cast<double>(flow_times);
        const double half = r->t_max / (2.0 * static_cast<double>(flow_times));
        double sum = 0;
        int cnt = 0;
        for (std::size_t i = 0; i < t.size(); ++i)
          if (t[i] > tt - half && t[i] <= tt + 1e-9 && std::isfinite(v[i])) sum += v[i], ++cnt;
        const bool rest = r->outcome() == RunOutcome::Rest && tt > r->t_stop;
        double vx = cnt ? sum / cnt : kNaN;
        if (rest) vx = v.back();
        if (std::isnan(vx)) continue;
        flow_t.rows.push_back(row(k, {num(r->theta), num(re_p(r->rep_factor, r->theta, k.gamma)),
                                      r->id, std::to_string(r->replica), num(tt), num(vx),
                                      num(vx * static_cast<double>(r->n) / r->width),
                                      rest ? "1" : "0"}));
      }
    }
  return flow_t;
}

}  // namespace steps

namespace {

void boundary_lines(const std::map<steps::Key, steps::BoundaryRow>& theta_c,
                    const std::map<steps::Key, steps::BoundaryRow>& theta_0,
                    std::vector<std::string>& lines) {
  for (const auto& [k, b] : theta_c)
    lines.push_back(std::isfinite(b.value)
                        ? fmt::format("{}: Θ_c = {:.4g} ± {:.2g} ({}, {} runs)", k.label(),
                                      b.value, b.se, b.method, b.n)
                        : fmt::format("{}: Θ_c not located: {}", k.label(), b.note));
  for (const auto& [k, b] : theta_0)
    lines.push_back(std::isfinite(b.value)
                        ? fmt::format("{}: Θ_0 = {:.4g} [{:.4g}, {:.4g}] ({}, {} runs mobilised)",
                                      k.label(), b.value, b.lo, b.hi, b.method, b.n)
                    : std::isfinite(b.hi)
                        ? fmt::format("{}: Θ_0 <= {:.4g}, a bound ({} runs mobilised)", k.label(),
                                      b.hi, b.n)
                        : fmt::format("{}: Θ_0 not located: {}", k.label(), b.note));
}

}  // namespace

SweepAnalysisResult analyze_sweeps(const std::vector<fs::path>& sweep_dirs, const fs::path& out,
                                   const SweepAnalysisOptions& options) {
  using namespace steps;
  SweepAnalysisResult result;
  std::vector<RunRecord> runs;
  for (const auto& d : sweep_dirs) {
    auto r = read_catalog(d);
    runs.insert(runs.end(), r.begin(), r.end());
  }
  result.runs = runs.size();
  if (runs.empty())
    throw std::runtime_error("analyze_sweeps: no done runs in the given sweep directories");
  const RunGroups groups = group_runs(runs);  // refuses mixed measurements before writing
  fs::create_directories(out);
  auto write = [&](const Table& t, const std::string& name) {
    t.write(out / name);
    result.files.push_back(out / name);
  };
  const double conf = options.confidence;
  const auto [runs_t, marks_t] = run_tables(runs, groups);
  write(runs_t, "runs.csv");
  write(marks_t, "phase_marks.csv");
  Report rep(sweep_dirs, runs.size(), conf);
  const auto theta_c = theta_c_step(groups, conf, rep);
  const auto theta_0 = theta_0_step(groups, conf, rep);
  profiles_a_step(groups, rep);
  const auto sizes = systems_b_step(groups, theta_c, theta_0, options, rep);
  stopping_means_step(groups, theta_c, conf, rep);
  const auto families = family_weibull_step(sizes, groups, theta_c, conf, rep);
  mobilization_means_step(sizes, groups, families, conf, rep);
  const FiniteSizeTables fst =
      finite_size_step(sizes, groups, theta_c, families, conf, rep, result.lines);
  write(rep.boundaries, "boundaries.csv");
  write(rep.power_laws, "power_laws.csv");
  write(rep.power_law_points, "power_law_points.csv");
  write(rep.weibull, "weibull.csv");
  write(rep.weibull_collapse, "weibull_collapse.csv");
  write(rep.failure_depth, "failure_depth.csv");
  write(rep.profiles, "profiles.csv");
  write(rep.velocity_ratios, "velocity_ratios.csv");
  write(rep.effective_height, "effective_height.csv");
  write(rep.power_law_means, "power_law_means.csv");
  write(rep.power_law_mean_points, "power_law_mean_points.csv");
  write(rep.weibull_family, "weibull_family.csv");
  write(rep.weibull_family_collapse, "weibull_family_collapse.csv");
  write(fst.effective_size, "effective_size.csv");
  write(fst.joint_fit, "finite_size_fit.csv");
  write(fst.study_fit, "finite_size_study.csv");
  write(fst.zeta, "finite_size_zeta.csv");
  // Θ_0 = Θ_c with each family's large-system Θ_0 where it is resolved, else its largest bed's.
  auto theta_0_cross = theta_0;
  for (auto& [k, b] : theta_0_cross)
    if (auto it = families.find(family_of(k));
        it != families.end() && std::isfinite(it->second.theta_0.determined()))
      b = it->second.theta_0;
  write(re_p_crossing_step(runs, theta_c, theta_0_cross, rep), "re_p_crossing.csv");
  write(flow_curves_step(groups, options.flow_times), "flow_curves.csv");
  boundary_lines(theta_c, theta_0, result.lines);
  for (const auto& [f, fw] : families) {
    const BoundaryRow& b = fw.theta_0;
    result.lines.push_back(
        std::isfinite(b.value)
            ? fmt::format("{}: Θ_0 = {:.4g} [{:.4g}, {:.4g}] ({}; {})", family_label(f), b.value,
                          b.lo, b.hi, b.method, fw.regime)
        : std::isfinite(b.hi)
            ? fmt::format("{}: Θ_0 <= {:.4g}, a bound ({}; {})", family_label(f), b.hi, b.method,
                          fw.regime)
            : fmt::format("{}: Θ_0 not located ({})", family_label(f), fw.regime));
  }
  std::ofstream js(out / "analysis.json");
  js << rep.summary.dump(2) << '\n';
  if (!js) throw std::runtime_error("analyze_sweeps: cannot write analysis.json");
  result.files.push_back(out / "analysis.json");
  return result;
}

}  // namespace shields::analysis
