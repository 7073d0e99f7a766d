// Steps of analyze_sweeps (sweep_steps.hpp) that estimate as the study does (docs/analysis.md §6,
// "Families"): Θ_0 of each protocol-B system, the Weibull collapse of each (Γ, b) family of
// protocol-B systems (its Θ_0 from the lowest mobilising Θ, its α from Θ_f), and the power laws
// on replica means (t_s − t_s0 per protocol-A bed and per family of beds; t_m − t_m0 pooled over
// the sizes of a family).
#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "shields/analysis/censored_power_law.hpp"
#include "shields/analysis/onset.hpp"
#include "shields/analysis/replica_power_law.hpp"
#include "shields/analysis/rescaled_shape.hpp"
#include "shields/analysis/stats.hpp"
#include "shields/analysis/sweep_steps.hpp"
#include "shields/analysis/weibull.hpp"
#include "shields/analysis/weibull_collapse.hpp"

namespace shields::analysis::steps {

std::string family_label(const FamilyKey& f) {
  return fmt::format("G{}_b{}{}", f.first, f.second, f.variant);
}

std::vector<std::string> family_row(const FamilyKey& f, std::vector<std::string> extra) {
  std::vector<std::string> c = {family_label(f), num(f.first), num(f.second), "", "", "", ""};
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

// Why a collapse fit cannot give numbers to a table or to a later fit, or "" when it can: a
// weakest-link scaling its likelihood-ratio test rejects, a fitted location whose interval is open
// below, an α whose interval is open.
std::string collapse_unresolved(const WeibullCollapseFit& fit, double conf) {
  if (fit.n_groups > 1 && fit.lr_p_value < 1 - conf)
    return fmt::format("rejected: the likelihood-ratio test of the weakest-link scaling gives "
                       "p = {:.2g} < {:g}",
                       fit.lr_p_value, 1 - conf);
  if (fit.location_fitted && fit.location_open_below)
    return fmt::format("unresolved: Θ_loc's interval is open below (Θ_loc <= {:.4g}), so is α's",
                       fit.location_ci.hi);
  if (!std::isfinite(fit.alpha_ci.hi) || !(fit.alpha_ci.lo > 0))
    return fmt::format("unresolved: α's interval [{:.3g}, {:.3g}] is open", fit.alpha_ci.lo,
                       fit.alpha_ci.hi);
  return "";
}

namespace {

std::string what(const std::exception& ex) { return ex.what(); }

// Sets the cell of column `name` in `row`, a row of `t`.
void set_cell(const detail::Table& t, std::vector<std::string>& row, const std::string& name,
              std::string value) {
  const auto c = std::find(t.columns.begin(), t.columns.end(), name);
  if (c == t.columns.end()) throw std::logic_error("set_cell: no column " + name);
  row.at(static_cast<std::size_t>(c - t.columns.begin())) = std::move(value);
}

std::vector<double> failures_of(const std::vector<const RunRecord*>& rs) {
  std::vector<double> v;
  for (const RunRecord* r : rs)
    if (r->outcome() == RunOutcome::Failed && std::isfinite(r->theta_failure)) v.push_back(r->theta_failure);
  return v;
}

std::vector<FirstMobile> first_mobilisations(const std::vector<const RunRecord*>& rs,
                                             const RunGroups& g) {
  std::vector<FirstMobile> v;
  for (const RunRecord* r : rs)
    if (const double f = g.events.at(r).first_mobile_theta; std::isfinite(f) && f > 0)
      v.push_back({f, r->ramp_fraction});
  return v;
}

// One collapse fit and its rows. `samples` per system with its size. A location given with an
// interval (`location_ci`, e.g. Θ_c's) is propagated: α's interval is the union of those at the
// location's ends. Returns the fit only when it is resolved (unresolved() is ""); otherwise the
// row says why and carries no α or Θ_loc.
std::optional<WeibullCollapseFit> collapse_rows(
    const FamilyKey& f, const std::vector<std::tuple<Key, std::vector<double>, double>>& systems,
    const std::string& sample, const std::string& kind, double location,
    const std::string& size_measure, double conf, Report& rep,
    Interval location_ci = {kNaN, kNaN}) {
  std::vector<WeibullGroup> groups;
  std::string note;
  for (const auto& [k, smp, m] : systems)
    if (smp.size() >= 2) groups.push_back({smp, m});
  std::optional<WeibullCollapseFit> fit;
  std::size_t n = 0;
  for (const auto& gr : groups) n += gr.samples.size();
  auto fit_at = [&](double loc) {
    return fit_weibull_collapse(groups, kind == "fitted" ? std::nullopt : std::optional<double>(loc),
                                conf);
  };
  if (kind != "fitted" && !std::isfinite(location)) {
    note = "not fitted: no location of this kind (or one that is unresolved)";
  } else if (sample == "first_mobile" && n < kMinOnsetRuns) {
    note = fmt::format("not fitted: {} mobilised runs, fewer than the {} a Weibull location needs",
                       n, kMinOnsetRuns);
  } else {
    try {
      fit = fit_at(location);
    } catch (const std::exception& ex) {
      note = "not fitted: " + what(ex);
    }
  }
  if (fit && std::isfinite(location_ci.lo) && std::isfinite(location_ci.hi)) {
    // The location's uncertainty: α at each end of its interval that lies below every sample.
    for (double end : {location_ci.lo, location_ci.hi}) {
      try {
        const WeibullCollapseFit e = fit_at(end);
        fit->alpha_ci.lo = std::min(fit->alpha_ci.lo, e.alpha_ci.lo);
        fit->alpha_ci.hi = std::max(fit->alpha_ci.hi, e.alpha_ci.hi);
      } catch (const std::exception&) {
        note = fmt::format("the location's interval end {:.4g} is not below every sample: α's "
                           "interval propagates the rest of it",
                           end);
      }
    }
    fit->location_ci = location_ci;
    if (note.empty())
      note = fmt::format("α's interval propagates the location's [{:.4g}, {:.4g}]", location_ci.lo,
                         location_ci.hi);
  }
  if (fit) {
    if (const std::string why = collapse_unresolved(*fit, conf); !why.empty()) {
      rep.weibull_family.rows.push_back(family_row(
          f, {sample, kind, size_measure, "", "", "", "", "", num(fit->location_ci.hi), "",
              num(fit->n_groups), num(fit->n_samples), num(fit->log_likelihood),
              num(fit->free_log_likelihood), num(fit->lr_statistic), num(fit->lr_dof),
              num(fit->lr_p_value), why}));
      rep.summary["families"][family_label(f)][sample][kind] = json{{"resolved", false}, {"why", why}};
      return std::nullopt;
    }
  }
  if (!fit) {
    rep.weibull_family.rows.push_back(family_row(
        f, {sample, kind, size_measure, "", "", "", num(location), "", "", "", num(groups.size()),
            num(n), "", "", "", "", "", note}));
    return fit;
  }
  rep.weibull_family.rows.push_back(family_row(
      f, {sample, kind, size_measure, num(fit->alpha), num(fit->alpha_ci.lo), num(fit->alpha_ci.hi),
          num(fit->location), num(fit->location_ci.lo), num(fit->location_ci.hi),
          num(fit->beta_unit), num(fit->n_groups), num(fit->n_samples), num(fit->log_likelihood),
          num(fit->free_log_likelihood), num(fit->lr_statistic), num(fit->lr_dof),
          num(fit->lr_p_value), note}));
  rep.summary["families"][family_label(f)][sample][kind] =
      json{{"alpha", fit->alpha}, {"alpha_ci", {jnum(fit->alpha_ci.lo), jnum(fit->alpha_ci.hi)}},
           {"location", fit->location},
           {"location_ci", {jnum(fit->location_ci.lo), jnum(fit->location_ci.hi)}},
           {"lr_p_value", jnum(fit->lr_p_value)}, {"size_measure", size_measure}};
  // Every sample against the family fit: −ln(1 − C) = M ((Θ − Θ_loc)/β_1)^α for all sizes.
  for (const auto& [k, smp, m] : systems) {
    if (smp.size() < 2) continue;
    const EmpiricalCdf e = empirical_cdf(smp);
    for (std::size_t i = 0; i < e.x.size(); ++i) {
      const double z = m * std::pow((e.x[i] - fit->location) / fit->beta_unit, fit->alpha);
      rep.weibull_family_collapse.rows.push_back(
          row(k, {sample, kind, size_measure, num(e.x[i]), num(e.probability[i]), num(m), num(z),
                  num(-std::log(1 - e.probability[i])), num(-std::expm1(-z))}));
    }
  }
  return fit;
}

std::map<FamilyKey, std::vector<const SizeData*>> families_of(const std::vector<SizeData>& sizes) {
  std::map<FamilyKey, std::vector<const SizeData*>> fam;
  for (const auto& s : sizes) fam[family_of(s.k)].push_back(&s);
  return fam;
}

}  // namespace

namespace {

// The regime of a family (docs/analysis.md §1c): high Re_p when the fitted location of the Θ_f
// collapse lies above Θ_c with both intervals (beds fail at their first mobilisation, above the
// cessation threshold), low Re_p when the two are consistent; `why` says what decided.
std::string regime_of(const std::optional<WeibullCollapseFit>& fitted,
                      const std::optional<std::pair<Key, BoundaryRow>>& tc, std::string& why) {
  if (!fitted) {
    why = "no resolved fitted location of the Θ_f collapse";
    return "undecided";
  }
  if (!tc || !std::isfinite(tc->second.lo) || !std::isfinite(tc->second.hi)) {
    why = "no Θ_c with an interval for this Γ and b";
    return "undecided";
  }
  const Interval l = fitted->location_ci;
  const BoundaryRow& c = tc->second;
  const std::string both = fmt::format("the Θ_f collapse's location {:.4g} [{:.4g}, {:.4g}] against "
                                       "Θ_c {:.4g} [{:.4g}, {:.4g}]",
                                       fitted->location, l.lo, l.hi, c.value, c.lo, c.hi);
  if (l.lo > c.hi) {
    why = both + ": above it, beds fail where they first move";
    return "high_re_p";
  }
  if (l.hi < c.lo) {
    why = both + ": below it, which neither regime predicts";
    return "undecided";
  }
  why = both + ": consistent, beds fail at the cessation threshold";
  return "low_re_p";
}

// Rows of weibull_family.csv at a family's regime location (docs/analysis.md §1d): α as the
// shape of the pooled rescaled Θ_f (size_measure pooled_rescaled) and from the across-size
// scaling of the means (mean_scaling), with whether the two agree; and the joint collapse
// without the widths W <= 12.5 (size_measure "W H_eff, W > 12.5").
void regime_location_readings(
    const FamilyKey& f, const std::vector<std::tuple<Key, std::vector<double>, double>>& fails,
    const std::string& kind, double loc, double conf, Report& rep) {
  std::vector<WeibullGroup> groups;
  std::vector<std::tuple<Key, std::vector<double>, double>> wide;
  for (const auto& [k, smp, m] : fails) {
    if (smp.size() >= 3) groups.push_back({smp, m});
    if (k.width > 12.5) wide.emplace_back(k, smp, m);
  }
  auto blank = [&](const std::string& measure, const std::string& note) {
    rep.weibull_family.rows.push_back(family_row(
        f, {"theta_f", kind, measure, "", "", "", num(loc), "", "", "", num(groups.size()), "",
            "", "", "", "", "", note}));
  };
  if (!std::isfinite(loc)) {
    for (const char* m : {"pooled_rescaled", "mean_scaling"})
      blank(m, "not fitted: the regime's location is unresolved");
  } else {
    try {
      const RescaledShapeFit r = fit_rescaled_shape(groups, loc, conf);
      const std::string agree =
          r.agree ? "the pooled shape and the across-size scaling agree"
                  : fmt::format("the pooled shape {:.3g} [{:.3g}, {:.3g}] and the across-size "
                                "scaling disagree: the sizes' scales do not shrink as M^(−1/α)",
                                r.alpha_pooled.value, r.alpha_pooled.ci.lo, r.alpha_pooled.ci.hi);
      rep.weibull_family.rows.push_back(family_row(
          f, {"theta_f", kind, "pooled_rescaled", num(r.alpha_pooled.value),
              num(r.alpha_pooled.ci.lo), num(r.alpha_pooled.ci.hi), num(loc), "", "", "",
              num(r.n_sizes), num(r.n_samples), "", "", "", "", "",
              "shape of the pooled (Θ_f − Θ_loc)/(Θ̄_f − Θ_loc), basic bootstrap interval; " +
                  agree}));
      if (r.scaling_open)
        blank("mean_scaling",
              fmt::format("unresolved: the slope of ln(Θ̄_f − Θ_loc) on ln M, {:.3g} [{:.3g}, "
                          "{:.3g}], reaches 0: α >= {:.3g} only",
                          r.slope, r.slope_ci.lo, r.slope_ci.hi, r.alpha_scaling.ci.lo));
      else
        rep.weibull_family.rows.push_back(family_row(
            f, {"theta_f", kind, "mean_scaling", num(r.alpha_scaling.value),
                num(r.alpha_scaling.ci.lo), num(r.alpha_scaling.ci.hi), num(loc), "", "", "",
                num(r.n_sizes), num(r.n_samples), "", "", "", "", "",
                fmt::format("−1/slope of ln(Θ̄_f − Θ_loc) on ln M_s, slope {:.3g} [{:.3g}, {:.3g}]; {}",
                            r.slope, r.slope_ci.lo, r.slope_ci.hi, agree)}));
    } catch (const std::exception& ex) {
      for (const char* m : {"pooled_rescaled", "mean_scaling"}) blank(m, "not fitted: " + what(ex));
    }
  }
  if (std::isfinite(loc) && wide.size() >= 2 && wide.size() < fails.size())
    collapse_rows(f, wide, "theta_f", kind, loc, "W H_eff, W > 12.5", conf, rep);
}

}  // namespace

std::map<FamilyKey, FamilyWeibull> family_weibull_step(const std::vector<SizeData>& sizes,
                                                       const RunGroups& g,
                                                       const std::map<Key, BoundaryRow>& theta_c,
                                                       double conf, Report& rep) {
  std::map<FamilyKey, FamilyWeibull> out;
  for (const auto& [f, members] : families_of(sizes)) {
    FamilyWeibull& fw = out[f];
    std::vector<std::tuple<Key, std::vector<double>, double>> firsts, fails;
    std::vector<OnsetGroup> onset;
    for (const SizeData* s : members) {
      if (!(s->h_eff > 0)) continue;  // M = W H_eff needs the bed's H_eff
      onset.push_back({first_mobilisations(g.b.at(s->k), g), s->k.width, s->k.width * s->h_eff});
      std::vector<double> upper;  // the collapse row of the table: the steps' upper ends
      for (const FirstMobile& r : onset.back().runs) upper.push_back(r.theta);
      firsts.emplace_back(s->k, upper, s->k.width * s->h_eff);
      fails.emplace_back(s->k, failures_of(g.b.at(s->k)), s->k.width * s->h_eff);
    }
    const double rf = g.b.at(members.front()->k).front()->rep_factor;
    // The collapse of the lowest mobilising Θ, shown with its test, and the diagnostic that says
    // which model of it the runs support.
    collapse_rows(f, firsts, "first_mobile", "fitted", kNaN, "W H_eff", conf, rep);
    const OnsetDiagnosis dg = diagnose_onset(onset, conf);
    // Θ_f at Θ_c (its interval propagated) and at a fitted location; the regime from the two.
    const auto tc = theta_c_for(theta_c, members.front()->k);
    const BoundaryRow* c = tc ? &tc->second : nullptr;
    const auto at_c = collapse_rows(f, fails, "theta_f", "theta_c", c ? c->determined() : kNaN,
                                    "W H_eff", conf, rep,
                                    c ? Interval{c->lo, c->hi} : Interval{kNaN, kNaN});
    const std::size_t fitted_row = rep.weibull_family.rows.size();
    const auto fitted = collapse_rows(f, fails, "theta_f", "fitted", kNaN, "W H_eff", conf, rep);
    std::string regime_why;
    fw.regime = regime_of(fitted, tc, regime_why);
    // At low Re_p Θ_loc = Θ_c. Where a Θ_f lies below Θ_c's value, that value is no Weibull
    // location of these runs (the fixed fit fails); with the fitted location inside Θ_c's
    // interval, Θ_loc is profiled within the interval, which gives the fitted collapse
    // (docs/analysis.md §1b): its row again, as theta_c_profiled.
    double min_f = std::numeric_limits<double>::infinity();  // the family's lowest Θ_f
    for (const auto& t : fails)
      for (const double v : std::get<1>(t)) min_f = std::min(min_f, v);
    const bool profiled = fw.regime == "low_re_p" && !at_c && fitted && c && min_f <= c->value &&
                          fitted->location >= c->lo && fitted->location <= c->hi;
    const auto& regime_c = profiled ? fitted : at_c;
    if (profiled) {
      auto row = rep.weibull_family.rows.at(fitted_row);
      set_cell(rep.weibull_family, row, "location_kind", "theta_c_profiled");
      set_cell(rep.weibull_family, row, "note",
               fmt::format("Θ_c = {:.4g} [{:.4g}, {:.4g}] lies above a Θ_f: Θ_loc profiled within "
                           "Θ_c's interval (the fitted location)",
                           c->value, c->lo, c->hi));
      rep.weibull_family.rows.push_back(row);
    }
    // Θ_0 as the study means it: at high Re_p the location of the Θ_f collapse, else the model the
    // first mobilisations support.
    BoundaryRow& b0 = fw.theta_0;
    for (const auto& t : firsts) b0.n += std::get<1>(t).size();
    if (fw.regime == "high_re_p") {
      b0.method = "theta_f_collapse_location";
      b0.value = fitted->location;
      b0.lo = std::max(0.0, fitted->location_ci.lo), b0.hi = fitted->location_ci.hi;
      b0.se = 0.5 * (b0.hi - b0.lo);
      b0.note = "high Re_p: " + regime_why;
    } else {
      b0.method = dg.method.empty() ? onset_model_name(dg.model) : dg.method;
      b0.value = dg.theta_0.value, b0.se = dg.theta_0.std_error;
      b0.lo = dg.theta_0.ci.lo, b0.hi = dg.theta_0.ci.hi;
      b0.note = dg.reason;
      if (dg.limit && dg.model == OnsetModel::self_averaging)
        b0.note += fmt::format("; m(W) = Θ_∞ + {:.3g} W^−{:.3g}, χ² {:.3g} ({} dof)",
                               dg.limit->amplitude, dg.limit->exponent, dg.limit->chi2,
                               dg.limit->dof);
    }
    if (!std::isfinite(b0.value) && std::isfinite(b0.hi))
      b0.note = fmt::format("a bound only, Θ_0 <= {:.4g}: ", b0.hi) + b0.note;
    rep.boundaries.rows.push_back(family_row(
        f, {"theta_0_family", num(b0.value), num(b0.se), num(b0.lo), num(b0.hi), b0.method,
            num(b0.n), num(re_p(rf, b0.value, f.first)), b0.note}));
    rep.boundaries.rows.push_back(family_row(
        f, {"regime", "", "", "", "", fw.regime, num(b0.n), "", regime_why}));
    rep.summary["families"][family_label(f)]["regime"] = json{{"regime", fw.regime}, {"why", regime_why}};
    rep.summary["families"][family_label(f)]["theta_0"] =
        json{{"value", jnum(b0.value)}, {"ci", {jnum(b0.lo), jnum(b0.hi)}}, {"method", b0.method},
             {"first_mobile_model", onset_model_name(dg.model)}, {"why", b0.note}};
    // Θ_f at the family's Θ_0 where it is resolved (at high Re_p this is the fitted collapse).
    const auto at_0 = fw.regime == "high_re_p"
                          ? fitted
                          : collapse_rows(f, fails, "theta_f", "theta_0", b0.determined(), "W H_eff",
                                          conf, rep, Interval{b0.lo, b0.hi});
    // At the regime's location: the literature's reading of α beside the joint collapse, and
    // the collapse without the narrowest widths.
    const bool high = fw.regime == "high_re_p";
    const double loc =
        high ? b0.determined() : (profiled ? fitted->location : (c ? c->determined() : kNaN));
    regime_location_readings(f, fails, high ? "theta_0" : (profiled ? "theta_c_profiled" : "theta_c"),
                             loc, conf, rep);
    for (const auto& [kind, fit] : {std::pair{"theta_c", &regime_c}, std::pair{"theta_0", &at_0},
                                    std::pair{"fitted", &fitted}}) {
      fw.alpha[kind] = *fit ? (*fit)->alpha : kNaN;
      fw.location[kind] = *fit ? (*fit)->location : kNaN;
    }
  }
  return out;
}

double family_collapse(const FamilyKey& f, const std::vector<std::pair<Key, double>>& sizes,
                       const RunGroups& g, const std::string& kind, double location,
                       const std::string& size_measure, double conf, Report& rep) {
  std::vector<std::tuple<Key, std::vector<double>, double>> fails;
  for (const auto& [k, m] : sizes) fails.emplace_back(k, failures_of(g.b.at(k)), m);
  const auto fit = collapse_rows(f, fails, "theta_f", kind, location, size_measure, conf, rep);
  return fit ? fit->alpha : kNaN;
}

std::map<Key, BoundaryRow> theta_0_step(const RunGroups& g, double conf, Report& rep) {
  std::map<Key, BoundaryRow> theta_0;
  const double zq = normal_quantile(conf);
  for (const auto& [k, rs] : g.b) {
    BoundaryRow b, bmin, bm;
    const std::vector<FirstMobile> firsts = first_mobilisations(rs, g);
    b.n = bmin.n = bm.n = firsts.size();
    b.method = fmt::format("quantile_{:g}", kOnsetQuantile);
    bmin.method = "min_over_runs";
    if (firsts.empty()) {
      b.note = bmin.note = "no run was ever mobilised";
    } else {
      // Θ_0 of this bed: a low quantile of the runs' lowest mobilising Θ with its
      // distribution-free interval (onset.hpp); the minimum is a bound only.
      const OnsetQuantile q = onset_quantile(firsts, kOnsetQuantile, conf);
      b.value = q.value, b.lo = q.ci.lo, b.hi = q.ci.hi;
      b.se = std::isfinite(q.value) ? 0.5 * (b.hi - b.lo) : kNaN;
      b.note = fmt::format(
          "the {:g}-quantile of the runs' lowest mobilising Θ (middle of the ramp step), "
          "distribution-free interval [X_({}), X_({})]",
          kOnsetQuantile, q.lower_rank, q.upper_rank);
      if (q.open_below)
        b.note = fmt::format("{}: {} runs, too few for a lower end of the {:g}-quantile's "
                             "interval (it needs (1 − {:g})^n <= {:g}); the lowest mobilising Θ "
                             "is a bound",
                             q.open_above ? std::string("unresolved")
                                          : fmt::format("a bound only, Θ_0 <= {:.4g}", b.hi),
                             firsts.size(), kOnsetQuantile, kOnsetQuantile, 0.5 * (1 - conf));
      const FirstMobile& lowest = *std::min_element(
          firsts.begin(), firsts.end(), [](const auto& x, const auto& y) { return x.theta < y.theta; });
      bmin.value = bmin.hi = lowest.theta;
      bmin.lo = lowest.lower();
      bmin.se = 0.5 * (bmin.hi - bmin.lo);
      bmin.note = "a bound, not an estimate: the lowest Θ of a temporary or permanent event (the "
                  "ramp step below it did not mobilise: ci = one ramp step); it can only fall as "
                  "runs are added";
      bm.method = "mean_over_runs";
      std::vector<double> values;
      for (const FirstMobile& f : firsts) values.push_back(f.theta);
      bm.value = mean(values);
      if (values.size() >= 2) {
        bm.se = standard_error(values);
        bm.lo = bm.value - zq * bm.se;
        bm.hi = bm.value + zq * bm.se;
      }
      bm.note = "mean over runs of each run's lowest mobilising Θ";
    }
    theta_0[k] = b;
    const double rf = rs.front()->rep_factor;
    rep.add_boundary(k, "theta_0", b, re_p(rf, b.value, k.gamma));
    rep.add_boundary(k, "theta_0_min", bmin, re_p(rf, bmin.value, k.gamma));
    rep.add_boundary(k, "theta_first_mobile_mean", bm, re_p(rf, bm.value, k.gamma));
  }
  return theta_0;
}

namespace {

// Rows of one replica-mean power law (fit or the reason there is none) and of its points.
void add_means_fit(Report& rep, const std::vector<std::string>& key_cells,
                   const std::string& scope, const std::string& quantity, const std::string& kind,
                   const std::optional<ReplicaPowerLawFit>& f, const std::string& note,
                   const std::vector<Key>& beds, bool resolved = true) {
  auto with_key = [&](std::vector<std::string> extra) {
    std::vector<std::string> c = key_cells;
    c.insert(c.end(), extra.begin(), extra.end());
    return c;
  };
  if (!f || !resolved) {  // no numbers: the note says why (the means are still written below)
    std::vector<std::string> c = {scope, quantity, kind};
    c.resize(24, "");
    c.push_back(note);
    rep.power_law_means.rows.push_back(with_key(c));
  } else {
    rep.power_law_means.rows.push_back(with_key(
      {scope, quantity, kind, num(f->exponent.value), num(f->exponent.ci.lo),
       num(f->exponent.ci.hi), num(f->amplitude.value), num(f->amplitude.ci.lo),
       num(f->amplitude.ci.hi), num(f->critical.value), num(f->critical.ci.lo),
       num(f->critical.ci.hi), "", "", "", num(f->n_points), num(f->n_excluded_points),
       num(f->n_censored_runs), num(f->dof), num(f->chi2), num(f->error_scale), num(f->n_groups),
       num(f->same_f), num(f->same_p), note}));
  }
  if (!f || kind != "fitted") return;  // the points once per scope
  for (const ReplicaMean& m : f->means)
    rep.power_law_mean_points.rows.push_back(with_key(
        {scope, quantity, beds.at(m.group).label(), num(m.x), num(m.mean), num(m.sd), num(m.n),
         num(m.censored), m.used ? "1" : "0", m.why}));
}

// The replicas of t_s − t_s0 of one bed at each Θ: the stopped runs with a t_s0, and the runs
// still mobile at t_max as censored.
std::vector<ReplicaPoint> stopping_replicas(const Key& k, const std::vector<const RunRecord*>& rs,
                                            const RunGroups& g, std::size_t group) {
  std::map<double, ReplicaPoint> at;
  for (const RunRecord* r : rs) {
    ReplicaPoint& p = at.try_emplace(r->theta, ReplicaPoint{r->theta, {}, 0, group}).first->second;
    if (r->outcome() == RunOutcome::Mobile) {
      ++p.censored;
    } else if (r->outcome() == RunOutcome::Rest) {
      auto it = g.ts0.find({k, r->seed});
      if (it != g.ts0.end()) p.y.push_back(r->t_stop - it->second);
    }
  }
  std::vector<ReplicaPoint> out;
  for (auto& [th, p] : at) out.push_back(p);
  return out;
}

// The replicas of t_s − t_s0 of one bed at each Θ for the censored likelihood: the stopped runs'
// values, and for each run still mobile at t_max its horizon t_max − t_s0.
std::vector<CensoredReplicas> stopping_censored(const Key& k, const std::vector<const RunRecord*>& rs,
                                                const RunGroups& g) {
  std::map<double, CensoredReplicas> at;
  for (const RunRecord* r : rs) {
    auto it = g.ts0.find({k, r->seed});
    if (it == g.ts0.end()) continue;
    CensoredReplicas& p = at.try_emplace(r->theta, CensoredReplicas{r->theta, {}, {}}).first->second;
    if (r->outcome() == RunOutcome::Mobile && r->t_max > it->second)
      p.horizons.push_back(r->t_max - it->second);
    else if (r->outcome() == RunOutcome::Rest && r->t_stop > it->second)
      p.y.push_back(r->t_stop - it->second);
  }
  std::vector<CensoredReplicas> out;
  for (auto& [th, p] : at) out.push_back(p);
  return out;
}

// The censored-likelihood rows of power_law_means.csv: x_c fitted, and x_c = Θ_c propagated.
void censored_stopping_fits(Report& rep, const std::vector<std::string>& key_cells,
                            const std::string& scope, const std::vector<CensoredReplicas>& pts,
                            const BoundaryRow* tc, double conf) {
  auto put = [&](const std::string& kind, const std::optional<CensoredPowerLawFit>& f,
                 const std::string& note) {
    std::vector<std::string> c = key_cells;
    std::vector<std::string> extra;
    if (!f) {
      extra = {scope, "t_stop_excess", kind};
      extra.resize(24, "");
      extra.push_back(note);
    } else {
      extra = {scope, "t_stop_excess", kind, num(f->exponent.value), num(f->exponent.ci.lo),
               num(f->exponent.ci.hi), num(f->amplitude.value), "", "", num(f->critical.value),
               num(f->critical.ci.lo), num(f->critical.ci.hi), "", "", "", num(f->n_x), "0",
               num(f->n_censored), "", "", "", "1", "", "",
               fmt::format("censored likelihood on {} replicas ({} never stopped, entered at "
                           "their horizon), scatter σ of ln t = {:.3g}{}",
                           f->n_ended + f->n_censored, f->n_censored, f->scatter.value,
                           note.empty() ? "" : "; " + note)};
    }
    c.insert(c.end(), extra.begin(), extra.end());
    rep.power_law_means.rows.push_back(c);
  };
  std::optional<CensoredPowerLawFit> fit;
  std::string note;
  try {
    fit = fit_censored_power_law(pts, PowerLawSide::below, std::nullopt, conf);
    if (fit->critical_open) {
      note = fmt::format("unresolved: x_c's interval is open above (x_c >= {:.4g}), so is the "
                         "exponent's",
                         fit->critical.ci.lo);
      fit.reset();
    }
  } catch (const std::exception& ex) {
    note = "not fitted: " + what(ex);
  }
  put("fitted_censored", fit, note);
  fit.reset();
  note.clear();
  if (!tc || !std::isfinite(tc->determined()) || !std::isfinite(tc->lo) || !std::isfinite(tc->hi)) {
    note = "not fitted: no Θ_c with an interval";
  } else {
    try {
      fit = fit_censored_power_law(pts, PowerLawSide::below,
                                   Estimate{tc->value, tc->se, {tc->lo, tc->hi}}, conf);
      note = fmt::format("x_c = Θ_c = {:.4g}, its interval [{:.4g}, {:.4g}] propagated", tc->value,
                         tc->lo, tc->hi);
    } catch (const std::exception& ex) {
      note = "not fitted: " + what(ex);
    }
  }
  put("theta_c_censored", fit, note);
}

// Fitted x_c, and x_c = Θ_c with Θ_c's interval propagated.
void stopping_fits(Report& rep, const std::vector<std::string>& key_cells, const std::string& scope,
                   const std::vector<ReplicaPoint>& pts, const BoundaryRow* tc, double conf,
                   const std::vector<Key>& beds) {
  std::optional<ReplicaPowerLawFit> fit;
  std::string note;
  try {
    fit = fit_replica_power_law(pts, PowerLawSide::below, std::nullopt, conf);
    if (fit->critical_open)  // a bound on x_c, and no exponent to report
      note = fmt::format("unresolved: x_c's interval is open above (x_c >= {:.4g}), so is the "
                         "exponent's",
                         fit->critical.ci.lo);
  } catch (const std::exception& ex) {
    note = "not fitted: " + what(ex);
  }
  add_means_fit(rep, key_cells, scope, "t_stop_excess", "fitted", fit, note, beds,
                fit && !fit->critical_open);
  fit.reset();
  note.clear();
  if (!tc || !std::isfinite(tc->value) || !std::isfinite(tc->lo) || !std::isfinite(tc->hi)) {
    note = "not fitted: no Θ_c with an interval";
  } else {
    try {
      fit = fit_replica_power_law(pts, PowerLawSide::below,
                                  Estimate{tc->value, tc->se, {tc->lo, tc->hi}}, conf);
      note = fmt::format("x_c = Θ_c = {:.4g}, its interval [{:.4g}, {:.4g}] propagated into the "
                         "exponent's; means at Θ below {:.4g}",
                         tc->value, tc->lo, tc->hi, tc->lo);
    } catch (const std::exception& ex) {
      note = "not fitted: " + what(ex);
    }
  }
  add_means_fit(rep, key_cells, scope, "t_stop_excess", "theta_c", fit, note, beds);
}

}  // namespace

void stopping_means_step(const RunGroups& g, const std::map<Key, BoundaryRow>& theta_c,
                         double conf, Report& rep) {
  std::map<FamilyKey, std::vector<Key>> families;
  for (const auto& [k, rs] : g.a) {
    if (k.coupled()) continue;
    families[family_of(k)].push_back(k);
    const auto pts = stopping_replicas(k, rs, g, 0);
    stopping_fits(rep, row(k, {}), "system", pts, &theta_c.at(k), conf, {k});
    censored_stopping_fits(rep, row(k, {}), "system", stopping_censored(k, rs, g), &theta_c.at(k),
                           conf);
  }
  // Several beds of one fluid: fitted together, with the test that their curves are the same;
  // x_c from the Θ_c of the largest bed.
  for (const auto& [f, beds] : families) {
    if (beds.size() < 2) continue;
    std::vector<ReplicaPoint> pts;
    for (std::size_t i = 0; i < beds.size(); ++i)
      for (const auto& p : stopping_replicas(beds[i], g.a.at(beds[i]), g, i)) pts.push_back(p);
    const auto tc = theta_c_for(theta_c, beds.front());
    stopping_fits(rep, family_row(f, {}), "family", pts, tc ? &tc->second : nullptr, conf, beds);
  }
}

void mobilization_means_step(const std::vector<SizeData>& sizes, const RunGroups& g,
                             const std::map<FamilyKey, FamilyWeibull>& families, double conf,
                             Report& rep) {
  for (const auto& [f, fw] : families) {
    std::vector<double> x, y, se;
    const double x0 = fw.theta_0.determined();
    for (const SizeData& s : sizes) {
      if (s.k.gamma != f.first || s.k.b != f.second) continue;
      std::vector<double> tm;
      for (const RunRecord* r : g.b.at(s.k))
        if (r->outcome() == RunOutcome::Failed && std::isfinite(r->mobilization_time)) tm.push_back(r->mobilization_time);
      if (tm.size() < 2 || !(s.mean_f > x0)) continue;
      x.push_back(s.mean_f), y.push_back(mean(tm)), se.push_back(standard_error(tm));
      rep.power_law_mean_points.rows.push_back(family_row(
          f, {"family", "mobilization_time", s.k.label(), num(s.mean_f), num(y.back()),
              num(standard_deviation(tm)), num(tm.size()), "0", "1", ""}));
    }
    std::string note;
    if (!std::isfinite(x0)) {
      note = std::isfinite(fw.theta_0.value)
                 ? "not fitted: the family's Θ_0 is undetermined (its interval is open below)"
                 : "not fitted: no family Θ_0";
    } else {
      std::optional<OffsetPowerLawFit> o;
      try {
        o = fit_offset_power_law(x, y, se, x0, PowerLawSide::above, conf);
      } catch (const std::exception& ex) {
        note = "not fitted: " + what(ex);
      }
      // An exponent whose interval is open (below: down to k -> 0, no divergence; or above) is a
      // bound, not a value (docs/analysis.md §2b).
      if (o && !(o->exponent.ci.lo > 0))
        note = fmt::format("unresolved: the exponent's interval is open below (k <= {:.3g}): no "
                           "divergence of t_m at Θ_0 is resolved",
                           o->exponent.ci.hi);
      else if (o && !std::isfinite(o->exponent.ci.hi))
        note = fmt::format("unresolved: the exponent's interval is open above (k >= {:.3g})",
                           o->exponent.ci.lo);
      else if (o) {
        rep.power_law_means.rows.push_back(family_row(
            f, {"family", "mobilization_time", "theta_0", num(o->exponent.value),
                num(o->exponent.ci.lo), num(o->exponent.ci.hi), num(o->amplitude.value),
                num(o->amplitude.ci.lo), num(o->amplitude.ci.hi), num(x0), num(fw.theta_0.lo),
                num(fw.theta_0.hi), num(o->offset.value), num(o->offset.ci.lo),
                num(o->offset.ci.hi), num(o->n_points), "0", "0", num(o->dof), num(o->chi2),
                num(o->error_scale), "", "", "",
                "t̄_m = t_m0 + A (Θ̄_f − Θ_0)^−k over the sizes' means, t_m0 fitted (offset)"}));
        continue;
      }
    }
    std::vector<std::string> c = {"family", "mobilization_time", "theta_0"};
    c.resize(24, "");
    c.push_back(note);
    rep.power_law_means.rows.push_back(family_row(f, c));
  }
}

}  // namespace shields::analysis::steps
