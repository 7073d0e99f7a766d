// Steps of analyze_sweeps (sweep_steps.hpp): profiles and velocity ratios, the per-system
// protocol-B analysis (power laws of t_m, Weibull fits of Θ_f, failure depths, H_eff), and the
// effective sizes with ξ.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "shields/analysis/effective_size.hpp"
#include "shields/analysis/stats.hpp"
#include "shields/analysis/sweep_steps.hpp"
#include "shields/analysis/weibull.hpp"
#include "shields/analysis/weibull_collapse.hpp"

namespace shields::analysis::steps {

namespace fs = std::filesystem;
using detail::CsvTable;

namespace {

std::string what(const std::exception& ex) { return ex.what(); }

// One profile snapshot of profiles.csv, layers in file order (y increasing).
struct Snapshot {
  double t = kNaN, theta = kNaN;
  std::vector<double> y, depth, count, phi, fluid_velocity, grain_velocity, fluid_force, pressure;
  bool empty() const { return y.empty(); }
};

// The first (first = true) or last snapshot of a run's profiles.csv; empty if there is none.
Snapshot read_snapshot(const fs::path& dir, bool first) {
  Snapshot s;
  std::error_code ec;
  if (!fs::exists(dir / "profiles.csv", ec)) return s;
  CsvTable t = detail::read_csv(dir / "profiles.csv");
  if (t.rows.empty()) return s;
  const auto snap = t.numbers("snapshot");
  double want = first ? *std::min_element(snap.begin(), snap.end())
                      : *std::max_element(snap.begin(), snap.end());
  const int c_t = t.column("t"), c_th = t.column("theta"), c_y = t.column("y"),
            c_d = t.column("depth"), c_n = t.column("count"), c_phi = t.column("phi"),
            c_u = t.column("fluid_velocity"), c_v = t.column("grain_velocity"),
            c_f = t.column("fluid_force"), c_p = t.column("pressure");
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (snap[i] != want) continue;
    s.t = t.number(i, c_t);
    s.theta = t.number(i, c_th);
    s.y.push_back(t.number(i, c_y));
    s.depth.push_back(t.number(i, c_d));
    s.count.push_back(t.number(i, c_n));
    s.phi.push_back(t.number(i, c_phi));
    s.fluid_velocity.push_back(t.number(i, c_u));
    s.grain_velocity.push_back(t.number(i, c_v));
    s.fluid_force.push_back(t.number(i, c_f));
    s.pressure.push_back(t.number(i, c_p));
  }
  return s;
}

// Occupied layers ordered by increasing depth, for the effective_size.hpp functions.
void by_depth(const Snapshot& s, const std::vector<double>& field, std::vector<double>& depth,
              std::vector<double>& value) {
  std::vector<std::pair<double, double>> p;
  for (std::size_t i = 0; i < s.y.size(); ++i)
    if (s.count[i] > 0 && std::isfinite(field[i]) && std::isfinite(s.depth[i]))
      p.emplace_back(s.depth[i], field[i]);
  std::sort(p.begin(), p.end());
  depth.clear();
  value.clear();
  for (auto& [d, v] : p) depth.push_back(d), value.push_back(v);
}

void add_profile(Report& rep, const Key& k, const std::string& state, const RunRecord& r,
                 const Snapshot& s) {
  std::vector<double> d, f;
  by_depth(s, s.fluid_force, d, f);
  double f0 = kNaN;
  try {
    f0 = profile_surface_value(d, f);
  } catch (...) {
  }
  for (std::size_t i = 0; i < s.y.size(); ++i)
    rep.profiles.rows.push_back(row(
        k, {state, r.protocol, role_name(r.role()), r.id, num(s.t), num(s.theta), num(s.y[i]), num(s.depth[i]),
            num(s.count[i]), num(s.phi[i]), num(s.fluid_velocity[i]), num(s.grain_velocity[i]),
            num(s.fluid_force[i]), num(f0 > 0 ? s.fluid_force[i] / f0 : kNaN),
            num(s.pressure[i])}));
}

// Velocity ratios from a static profile: u_above = v0 f(φ = 0) = (Θ/Γ) e^{b/2} (the fluid above
// the bed, where φ → 0), u_surface = the layer fluid velocity interpolated to depth 0, u_bulk =
// the mean layer fluid velocity over layers at depth >= 3 D_s and y >= 1.5 D_s.
struct Ratios {
  std::vector<double> above, surface, bulk, phis, phib;
};

void add_ratio(Ratios& acc, const RunRecord& r, const Snapshot& s) {
  if (r.reference_diameter != "small" || !(s.theta > 0)) return;
  std::vector<double> d, u, dp, ph;
  by_depth(s, s.fluid_velocity, d, u);
  by_depth(s, s.phi, dp, ph);
  double us, ps;
  try {
    us = profile_surface_value(d, u);
    ps = profile_surface_value(dp, ph);
  } catch (...) {
    return;
  }
  double sum = 0, sp = 0;
  int cnt = 0;
  for (std::size_t i = 0; i < s.y.size(); ++i)
    if (s.count[i] > 0 && s.depth[i] >= 3 && s.y[i] >= 1.5 && std::isfinite(s.fluid_velocity[i]))
      sum += s.fluid_velocity[i], sp += s.phi[i], ++cnt;
  if (!cnt) return;
  acc.above.push_back(s.theta / r.gamma * std::exp(r.b / 2));
  acc.surface.push_back(us);
  acc.bulk.push_back(sum / cnt);
  acc.phis.push_back(ps);
  acc.phib.push_back(sp / cnt);
}

void write_ratio(Report& rep, const Key& k, const std::string& source, const Ratios& a) {
  if (a.above.empty()) {
    rep.velocity_ratios.rows.push_back(
        row(k, {source, "0", "", "", "", "", "", "", "", "",
                "no static profile with layers at depth >= 3 (or reference diameter not small)"}));
    return;
  }
  // Ratios per profile, then averaged (each profile has its own Θ).
  std::vector<double> sa, ba, bs;
  for (std::size_t i = 0; i < a.above.size(); ++i) {
    sa.push_back(a.surface[i] / a.above[i]);
    ba.push_back(a.bulk[i] / a.above[i]);
    bs.push_back(a.bulk[i] / a.surface[i]);
  }
  rep.velocity_ratios.rows.push_back(
      row(k, {source, num(a.above.size()), num(mean(a.above)), num(mean(a.surface)),
              num(mean(a.bulk)), num(mean(sa)), num(mean(ba)), num(mean(bs)), num(mean(a.phis)),
              num(mean(a.phib)),
              "u_above = (Θ/Γ) exp(b/2) = v0 f(φ→0); velocities at the mean Θ of the profiles; "
              "ratios averaged over profiles"}));
  rep.system(k)["velocity_ratios_" + source] =
      json{{"surface_over_above", mean(sa)}, {"bulk_over_above", mean(ba)},
           {"bulk_over_surface", mean(bs)}, {"n_profiles", a.above.size()}};
}

// The Θ_f samples of a protocol-B system and what goes with them.
struct SystemSamples {
  std::vector<double> tx, ty;  // (Θ_f, t_m) of the failed runs with t_m > 0
  std::vector<double> theta_f, depths, heffs;
};

// The samples, the static (initial) and mobile (final) profiles, the velocity ratios and H_eff of
// each run's initial profile.
SystemSamples collect_samples(const Key& k, const std::vector<const RunRecord*>& rs, Report& rep) {
  SystemSamples s;
  Ratios rb;
  const RunRecord* rep_static = nullptr;
  const RunRecord* rep_mobile = nullptr;
  for (const RunRecord* r : rs) {
    if (r->outcome() == RunOutcome::Failed && std::isfinite(r->theta_failure)) {
      s.theta_f.push_back(r->theta_failure);
      if (std::isfinite(r->failure_depth)) s.depths.push_back(r->failure_depth);
      if (std::isfinite(r->mobilization_time) && r->mobilization_time > 0) {
        s.tx.push_back(r->theta_failure), s.ty.push_back(r->mobilization_time);
        rep.power_law_points.rows.push_back(row(
            k, {"mobilization_time", num(r->theta_failure), num(r->mobilization_time), r->id}));
      }
      if (!rep_mobile) rep_mobile = r;
    }
    Snapshot s0 = read_snapshot(r->dir, true);
    if (s0.empty()) continue;
    if (!rep_static) rep_static = r;
    add_ratio(rb, *r, s0);
    std::vector<double> d, f;
    by_depth(s0, s0.fluid_force, d, f);
    try {
      const double h = effective_height(d, f);
      s.heffs.push_back(h);
      rep.effective_height.rows.push_back(row(k, {r->id, num(h), num(profile_surface_value(d, f))}));
    } catch (const std::exception&) {
    }
  }
  if (rep_static) add_profile(rep, k, "static", *rep_static, read_snapshot(rep_static->dir, true));
  if (rep_mobile) add_profile(rep, k, "mobile", *rep_mobile, read_snapshot(rep_mobile->dir, false));
  write_ratio(rep, k, "B_initial", rb);
  return s;
}

// t_m = A (Θ − x_c)^-k above Θ_0: fitted, and with x_c = Θ_0.
void mobilization_power_laws(const Key& k, const SystemSamples& s, const BoundaryRow& b0,
                             double conf, Report& rep) {
  std::optional<PowerLawFit> f;
  std::string note;
  try {
    f = fit_power_law(s.tx, s.ty, PowerLawSide::above, conf);
  } catch (const std::exception& ex) {
    note = "not fitted: " + what(ex);
  }
  rep.add_power_law(k, "mobilization_time", "fitted", f, note);
  std::optional<PowerLawFit> g;
  note.clear();
  if (const double x0 = b0.determined(); std::isfinite(x0)) {
    std::vector<double> gx, gy;
    for (std::size_t i = 0; i < s.tx.size(); ++i)
      if (s.tx[i] > x0) gx.push_back(s.tx[i]), gy.push_back(s.ty[i]);
    try {
      g = fit_power_law_fixed(gx, gy, x0, PowerLawSide::above, conf);
    } catch (const std::exception& ex) {
      note = "not fitted: " + what(ex);
    }
  } else {
    note = std::isfinite(b0.value) ? "not fitted: this bed's Θ_0 is a bound only (its interval is open)"
                                   : "not fitted: no Θ_0";
  }
  rep.add_power_law(k, "mobilization_time", "theta_0", g, note);
}

// The Weibull locations: Θ_c (of the matching A system), Θ_0, and a fitted one.
std::vector<std::tuple<std::string, double, std::string>> weibull_locations(
    const Key& k, const std::map<Key, BoundaryRow>& theta_c) {
  std::vector<std::tuple<std::string, double, std::string>> locs;
  auto tc = theta_c_for(theta_c, k);
  locs.emplace_back("theta_c", tc ? tc->second.value : kNaN,
                    tc ? "Θ_c of " + tc->first.label() : "no Θ_c for this Γ and b");
  // Θ_0 of one bed is a quantile of its first mobilisations (docs/analysis.md §1c), not a
  // location below its Θ_f: the location Θ_0 is the family's, in its collapse.
  locs.emplace_back("theta_0", kNaN,
                    "a bed's own Θ_0 is a quantile of its first mobilisations, not a location "
                    "below its Θ_f: Θ_0 as a location is the family's (weibull_family.csv)");
  locs.emplace_back("fitted", kNaN, "");
  return locs;
}

// One Weibull fit of the samples at a location kind; a bootstrap that fails (tiny samples) still
// leaves the point estimate. `note` says what happened.
std::optional<WeibullFit> weibull_fit(const std::vector<double>& samples, const std::string& kind,
                                      double loc, const std::string& why,
                                      const BootstrapOptions& bo, std::string& note) {
  note = why;
  if (kind != "fitted" && !std::isfinite(loc)) {
    note = "not fitted: " + why;
    return std::nullopt;
  }
  auto fit = [&](const BootstrapOptions& o) {
    return kind == "fitted" ? fit_weibull(samples, o) : fit_weibull_fixed_location(samples, loc, o);
  };
  try {
    return fit(bo);
  } catch (const std::exception& ex) {
    note = (why.empty() ? "" : why + "; ") + "not fitted: " + what(ex);
    if (bo.n_boot > 0) {
      try {
        BootstrapOptions nb = bo;
        nb.n_boot = 0;
        std::optional<WeibullFit> f = fit(nb);
        note = (why.empty() ? "" : why + "; ") + "no bootstrap intervals: " + what(ex);
        return f;
      } catch (const std::exception&) {
      }
    }
  }
  return std::nullopt;
}

// Weibull fits of Θ_f at each location: weibull.csv, weibull_collapse.csv.
void weibull_fits(const Key& k, const std::vector<double>& samples, const SizeData& sd,
                  const std::map<Key, BoundaryRow>& theta_c, const SweepAnalysisOptions& options,
                  Report& rep) {
  BootstrapOptions bo;
  bo.n_boot = options.n_boot;
  bo.seed = options.seed;
  bo.confidence = options.confidence;
  auto ecdf = samples.size() ? empirical_cdf(samples) : EmpiricalCdf{};
  for (const auto& [kind, loc, why] : weibull_locations(k, theta_c)) {
    std::string note;
    const std::optional<WeibullFit> f = weibull_fit(samples, kind, loc, why, bo, note);
    if (!f) {
      rep.weibull.rows.push_back(row(k, {kind, num(loc), "", "", "", "", "", "", "", "", "",
                                         num(sd.mean_f), num(sd.se_f), num(samples.size()), "",
                                         "", "", "", note}));
      rep.system(k)["weibull"][kind] = json{{"note", note}};
      continue;
    }
    const WeibullParams& p = f->estimate;
    rep.weibull.rows.push_back(row(
        k, {kind, num(p.location), num(p.alpha), num(f->alpha_ci.lo), num(f->alpha_ci.hi),
            num(p.beta), num(f->beta_ci.lo), num(f->beta_ci.hi), num(f->location_ci.lo),
            num(f->location_ci.hi), num(weibull_mean(p)), num(sd.mean_f), num(sd.se_f),
            num(samples.size()), num(ks_statistic(samples, p)), num(f->log_likelihood),
            num(f->n_boot_used), num(f->n_boot_failed), note}));
    rep.system(k)["weibull"][kind] =
        json{{"location", p.location}, {"alpha", p.alpha},
             {"alpha_ci", {jnum(f->alpha_ci.lo), jnum(f->alpha_ci.hi)}}, {"beta", p.beta},
             {"beta_ci", {jnum(f->beta_ci.lo), jnum(f->beta_ci.hi)}},
             {"n_samples", samples.size()}, {"note", note}};
    for (std::size_t i = 0; i < ecdf.x.size(); ++i) {
      const double sc = (ecdf.x[i] - p.location) / p.beta;
      rep.weibull_collapse.rows.push_back(
          row(k, {kind, num(ecdf.x[i]), num(ecdf.probability[i]), num(sc),
                  num(std::pow(sc, p.alpha)), num(-std::log(1 - ecdf.probability[i])),
                  num(weibull_cdf(ecdf.x[i], p))}));
    }
  }
}

// Histogram of the failure depths in bins of `bin` from 0 (or below 0 when a grain above the
// surface, depth < 0, started a failure): failure_depth.csv.
void failure_depth_histogram(const Key& k, const std::vector<double>& depths, double bin,
                             Report& rep) {
  if (depths.empty()) return;
  const double top = std::max(
      bin, std::ceil(*std::max_element(depths.begin(), depths.end()) / bin) * bin);
  const double bottom =
      std::min(0.0, std::floor(*std::min_element(depths.begin(), depths.end()) / bin) * bin);
  std::vector<double> edges;
  for (int i = 0; bottom + i * bin <= top + 1e-9; ++i) edges.push_back(bottom + i * bin);
  if (edges.size() < 2) edges.push_back(bin);
  Histogram h = histogram_density(depths, edges);
  for (std::size_t i = 0; i + 1 < h.edges.size(); ++i)
    rep.failure_depth.rows.push_back(row(k, {num(h.edges[i]), num(h.edges[i + 1]),
                                             num(h.counts[i]), num(h.density[i]),
                                             num(h.n_inside), num(h.n_outside)}));
  rep.system(k)["failure_depth"] = json{{"mean", mean(depths)}, {"n", depths.size()}};
}

}  // namespace

// A systems: static (stopped, largest Θ) and mobile (mobile, largest Θ) final profiles.
void profiles_a_step(const RunGroups& g, Report& rep) {
  for (const auto& [k, rs] : g.a) {
    const RunRecord* st = nullptr;
    const RunRecord* mo = nullptr;
    Ratios ra;
    for (const RunRecord* r : rs) {
      if (r->outcome() == RunOutcome::Rest && (!st || r->theta > st->theta)) st = r;
      if (r->outcome() == RunOutcome::Mobile && (!mo || r->theta > mo->theta)) mo = r;
      if (r->outcome() == RunOutcome::Rest) add_ratio(ra, *r, read_snapshot(r->dir, false));
    }
    if (st) add_profile(rep, k, "static", *st, read_snapshot(st->dir, false));
    if (mo) add_profile(rep, k, "mobile", *mo, read_snapshot(mo->dir, false));
    write_ratio(rep, k, "A_stopped", ra);
  }
}

std::vector<SizeData> systems_b_step(const RunGroups& g, const std::map<Key, BoundaryRow>& theta_c,
                                     const std::map<Key, BoundaryRow>& theta_0,
                                     const SweepAnalysisOptions& options, Report& rep) {
  std::vector<SizeData> sizes;
  for (const auto& [k, rs] : g.b) {
    const SystemSamples s = collect_samples(k, rs, rep);
    const BoundaryRow& b0 = theta_0.at(k);
    mobilization_power_laws(k, s, b0, options.confidence, rep);
    SizeData sd;
    sd.k = k;
    sd.n_f = s.theta_f.size();
    if (s.theta_f.size() >= 1) sd.mean_f = mean(s.theta_f);
    if (s.theta_f.size() >= 2) sd.se_f = standard_error(s.theta_f);
    weibull_fits(k, s.theta_f, sd, theta_c, options, rep);
    failure_depth_histogram(k, s.depths, options.depth_bin, rep);
    if (!s.heffs.empty()) {
      sd.h_eff = mean(s.heffs);
      sd.n_h = s.heffs.size();
      if (s.heffs.size() >= 2) sd.h_eff_se = standard_error(s.heffs);
      rep.system(k)["h_eff"] = json{{"mean", sd.h_eff}, {"std_error", jnum(sd.h_eff_se)},
                                    {"n_profiles", s.heffs.size()}};
    }
    sizes.push_back(sd);
  }
  return sizes;
}

namespace {

// The common Weibull location of a (Γ, b) family, as its regime calls for (docs/analysis.md §1c):
// the family's Θ_0 at high Re_p, Θ_c otherwise, where it lies below every Θ_f of the family.
// `kind` names it.
double family_location(const std::vector<const SizeData*>& members, const RunGroups& g,
                       const std::map<Key, BoundaryRow>& theta_c, const FamilyWeibull& fw,
                       std::string& kind) {
  const auto tc = theta_c_for(theta_c, members.front()->k);
  double min_f = kNaN;  // the smallest Θ_f of the family
  for (const SizeData* s : members)
    for (const RunRecord* r : g.b.at(s->k))
      if (r->outcome() == RunOutcome::Failed && !(r->theta_failure >= min_f)) min_f = r->theta_failure;
  if (fw.regime == "high_re_p") {
    if (const double t0 = fw.theta_0.determined(); std::isfinite(t0) && min_f > t0) {
      kind = "theta_0";
      return t0;
    }
  } else if (tc.has_value() && std::isfinite(tc->second.determined())) {
    // Θ_c, or the location profiled within its interval where a Θ_f lies below its value
    // (family_weibull_step)
    const auto l = fw.location.find("theta_c");
    const double loc = l != fw.location.end() && std::isfinite(l->second) ? l->second
                                                                             : tc->second.value;
    if (min_f > loc) {
      kind = "theta_c";
      return loc;
    }
  }
  return kNaN;
}

const std::vector<std::string> kStudyColumns = {
    "gamma", "b", "location_kind", "location", "alpha", "n_sizes", "prefactor", "prefactor_lo",
    "prefactor_hi", "prefactor_width", "n_prefactor", "xi", "xi_lo", "xi_hi", "xi_resolved",
    "chi2", "dof", "error_scale", "note"};

// The study's ξ (fit_xi_fixed_prefactor): finite_size_study.csv and finite_size_zeta.csv rows.
std::optional<FixedPrefactorXiFit> study_xi(const FamilyKey& gb,
                                            const std::vector<const SizeData*>& members,
                                            const std::vector<FiniteSizePoint>& pts,
                                            const std::string& kind, double loc, double alpha,
                                            double conf, FiniteSizeTables& t, Report& rep,
                                            std::vector<std::string>& lines) {
  std::optional<FixedPrefactorXiFit> fit;
  std::string note;
  if (!std::isfinite(loc) || !std::isfinite(alpha)) {
    note = "no location below every mean Θ_f, or no collapse α at it";
  } else {
    try {
      fit = fit_xi_fixed_prefactor(pts, alpha, loc, 1.0, conf);
      note = fit->note;
    } catch (const std::exception& ex) {
      note = "not fitted: " + what(ex);
    }
  }
  const bool ok = fit.has_value();
  // An unresolved ξ has bounds, not a value (docs/analysis.md §4).
  const double xi_value = ok && fit->xi_resolved ? fit->xi.value : kNaN;
  t.study_fit.rows.push_back(
      {num(gb.first), num(gb.second), kind, num(loc), num(alpha), num(pts.size()),
       num(ok ? fit->prefactor.value : kNaN), num(ok ? fit->prefactor.ci.lo : kNaN),
       num(ok ? fit->prefactor.ci.hi : kNaN), num(ok ? fit->prefactor_width : kNaN),
       num(ok ? fit->n_prefactor : 0), num(xi_value),
       num(ok ? fit->xi.ci.lo : kNaN), num(ok ? fit->xi.ci.hi : kNaN),
       ok ? (fit->xi_resolved ? "1" : "0") : "", num(ok ? fit->chi2 : kNaN),
       num(ok ? fit->dof : 0), num(ok ? fit->error_scale : kNaN), note});
  rep.summary["finite_size_study"].push_back(
      json{{"gamma", gb.first}, {"b", gb.second}, {"location_kind", kind},
           {"xi", jnum(xi_value)},
           {"xi_ci", {jnum(ok ? fit->xi.ci.lo : kNaN), jnum(ok ? fit->xi.ci.hi : kNaN)}},
           {"prefactor", jnum(ok ? fit->prefactor.value : kNaN)}, {"note", note}});
  if (!ok) {
    lines.push_back(fmt::format("Γ={} b={}: ξ (C from the large systems) not fitted ({})",
                                gb.first, gb.second, note));
    return fit;
  }
  lines.push_back(fit->xi_resolved
                      ? fmt::format("Γ={} b={}: ξ (C from W = {}) = {:.4g} [{:.4g}, {:.4g}]",
                                    gb.first, gb.second, fit->prefactor_width, fit->xi.value,
                                    fit->xi.ci.lo, fit->xi.ci.hi)
                      : fmt::format("Γ={} b={}: ξ (C from W = {}) unresolved, within [{:.4g}, "
                                    "{:.4g}] ({})",
                                    gb.first, gb.second, fit->prefactor_width, fit->xi.ci.lo,
                                    fit->xi.ci.hi, note));
  for (std::size_t i = 0, j = 0; i < members.size(); ++i) {
    const SizeData* s = members[i];
    if (j >= pts.size() || pts[j].width != s->k.width || pts[j].effective_height != s->h_eff)
      continue;
    const double model = std::isfinite(xi_value) && xi_value > 0
                             ? -std::expm1(-s->k.width / xi_value)
                             : kNaN;
    t.zeta.rows.push_back(row(s->k, {num(s->h_eff), num(s->mean_f), num(s->se_f),
                                     num(fit->zeta[j]), num(fit->zeta_se[j]), num(model),
                                     std::isnan(fit->zeta[j]) ? "1" : "0"}));
    ++j;
  }
  return fit;
}

// The Θ_f collapse with ξ profiled jointly (fit_weibull_collapse_xi) at the family's location: a
// weibull_family.csv row with size measure "W_eff(ξ profiled) H_eff" and ξ (or its bound) in the
// note and the summary.
void joint_xi_collapse(const FamilyKey& gb, const std::vector<const SizeData*>& members,
                       const RunGroups& g, const std::string& kind, double loc, double conf,
                       Report& rep, std::vector<std::string>& lines) {
  std::vector<WeibullGroup> groups;
  std::vector<double> widths;
  for (const SizeData* s : members) {
    WeibullGroup gr{{}, s->h_eff};
    for (const RunRecord* r : g.b.at(s->k))
      if (r->outcome() == RunOutcome::Failed && std::isfinite(r->theta_failure))
        gr.samples.push_back(r->theta_failure);
    if (gr.samples.size() >= 2 && s->h_eff > 0) groups.push_back(gr), widths.push_back(s->k.width);
  }
  const std::string measure = "W_eff(ξ profiled) H_eff";
  std::string note;
  std::optional<XiCollapseFit> x;
  if (!std::isfinite(loc)) {
    note = "not fitted: no resolved location for this family";
  } else {
    try {
      x = fit_weibull_collapse_xi(groups, widths, loc, conf);
    } catch (const std::exception& ex) {
      note = "not fitted: " + std::string(ex.what());
    }
  }
  if (!x) {
    rep.weibull_family.rows.push_back(family_row(
        gb, {"theta_f", kind, measure, "", "", "", num(loc), "", "", "", num(groups.size()), "", "",
             "", "", "", "", note}));
    lines.push_back(fmt::format("Γ={} b={}: collapse with ξ profiled {}", gb.first, gb.second, note));
    return;
  }
  const WeibullCollapseFit& c = x->fit;
  if (const std::string why = collapse_unresolved(c, conf); !why.empty()) {
    rep.weibull_family.rows.push_back(family_row(
        gb, {"theta_f", kind, measure, "", "", "", num(loc), "", "", "", num(c.n_groups),
             num(c.n_samples), num(c.log_likelihood), num(c.free_log_likelihood),
             num(c.lr_statistic), num(c.lr_dof), num(c.lr_p_value), why}));
    lines.push_back(fmt::format("Γ={} b={}: collapse with ξ profiled {}", gb.first, gb.second, why));
    return;
  }
  note = x->xi_resolved
             ? fmt::format("ξ = {:.4g} [{:.4g}, {:.4g}] D profiled with α", x->xi, x->xi_ci.lo,
                           x->xi_ci.hi)
             : fmt::format("ξ unresolved, within [{:.4g}, {:.4g}] D: α at the limit the profile "
                           "prefers",
                           x->xi_ci.lo, x->xi_ci.hi);
  rep.weibull_family.rows.push_back(family_row(
      gb, {"theta_f", kind, measure, num(c.alpha), num(c.alpha_ci.lo), num(c.alpha_ci.hi),
           num(c.location), num(c.location_ci.lo), num(c.location_ci.hi), num(c.beta_unit),
           num(c.n_groups), num(c.n_samples), num(c.log_likelihood), num(c.free_log_likelihood),
           num(c.lr_statistic), num(c.lr_dof), num(c.lr_p_value), note}));
  rep.summary["families"][family_label(gb)]["xi_profiled"] =
      json{{"xi", jnum(x->xi)}, {"xi_ci", {jnum(x->xi_ci.lo), jnum(x->xi_ci.hi)}},
           {"alpha", c.alpha}, {"alpha_ci", {jnum(c.alpha_ci.lo), jnum(c.alpha_ci.hi)}}};
  lines.push_back(fmt::format("Γ={} b={}: collapse with ξ profiled: α = {:.3g} [{:.3g}, {:.3g}], {}",
                              gb.first, gb.second, c.alpha, c.alpha_ci.lo, c.alpha_ci.hi, note));
}

}  // namespace

// Per (Γ, b) family of protocol-B systems: Θ_loc (family_location), α of the family's collapse
// at it, the joint fit of ξ and C, and the study's ξ with C from the large systems.
FiniteSizeTables finite_size_step(const std::vector<SizeData>& sizes, const RunGroups& g,
                                  const std::map<Key, BoundaryRow>& theta_c,
                                  const std::map<FamilyKey, FamilyWeibull>& families, double conf,
                                  Report& rep, std::vector<std::string>& lines) {
  FiniteSizeTables t{
      {cols({"h_eff", "h_eff_se", "n_profiles", "mean_theta_f", "theta_f_se", "n_samples",
             "location_kind", "location", "alpha", "xi", "w_eff", "m_eff", "excess",
             "model_excess", "note"}),
       {}},
      {{"gamma", "b", "location_kind", "location", "alpha", "n_sizes", "xi", "xi_se", "xi_lo",
        "xi_hi", "prefactor", "prefactor_lo", "prefactor_hi", "chi2", "dof", "error_scale",
        "note"},
       {}},
      {kStudyColumns, {}},
      {cols({"h_eff", "mean_theta_f", "theta_f_se", "zeta", "zeta_se", "model_zeta",
             "sets_prefactor"}),
       {}}};
  rep.summary["finite_size"] = json::array();
  rep.summary["finite_size_study"] = json::array();
  std::map<FamilyKey, std::vector<const SizeData*>> fams;
  for (const auto& s : sizes) fams[family_of(s.k)].push_back(&s);
  for (const auto& [gb, members] : fams) {
    std::string kind;
    const FamilyWeibull& fw = families.at(gb);
    const double loc = family_location(members, g, theta_c, fw, kind);
    bool loc_ok = std::isfinite(loc);
    for (const SizeData* s : members)
      if (loc_ok && !(s->mean_f > loc)) loc_ok = false;
    const double alpha = loc_ok && fw.alpha.count(kind) ? fw.alpha.at(kind) : kNaN;
    std::vector<FiniteSizePoint> pts;
    std::vector<const SizeData*> used;
    for (const SizeData* s : members)
      if (std::isfinite(s->h_eff) && std::isfinite(s->se_f) && s->se_f > 0 && loc_ok)
        pts.push_back({s->k.width, s->h_eff, s->mean_f, s->se_f}), used.push_back(s);
    std::optional<FiniteSizeFit> fit;
    std::string note;
    if (!loc_ok) {
      note = "no location below every mean Θ_f";
    } else if (!std::isfinite(alpha)) {
      note = "no collapse α at the location";
    } else {
      try {
        fit = fit_finite_size(pts, alpha, loc, 1.0, conf);
      } catch (const std::exception& ex) {
        note = "not fitted: " + what(ex);
      }
    }
    // An unresolved ξ (its interval open on a side) has no value to report: its bounds and the
    // note are written. Where ξ → 0 is admitted (the lower side open) the fit gives that limit,
    // W_eff = W, with its C, and W_eff, M_eff and the model follow from it; otherwise none.
    const bool resolved = fit && fit->xi_resolved;
    const bool zero_limit = fit && !resolved && fit->xi.ci.lo == 0.0;
    if (fit && !resolved) note = fit->note;
    const double xi = resolved ? fit->xi.value : kNaN;
    const bool have_c = resolved || zero_limit;
    for (const SizeData* s : members) {
      const double we = resolved ? effective_width(s->k.width, xi, 1.0)
                                 : (zero_limit ? s->k.width : kNaN);
      const double me = std::isfinite(we) && std::isfinite(s->h_eff) ? we * s->h_eff : kNaN;
      const double model = have_c ? fit->prefactor.value * std::pow(me, -1 / alpha) : kNaN;
      t.effective_size.rows.push_back(
          row(s->k, {num(s->h_eff), num(s->h_eff_se), num(s->n_h), num(s->mean_f), num(s->se_f),
                     num(s->n_f), kind, num(loc), num(alpha), num(xi), num(we), num(me),
                     num(s->mean_f - loc), num(model), note}));
    }
    t.joint_fit.rows.push_back({num(gb.first), num(gb.second), kind, num(loc), num(alpha),
                                num(pts.size()), num(xi), num(resolved ? fit->xi.std_error : kNaN),
                                num(fit ? fit->xi.ci.lo : kNaN), num(fit ? fit->xi.ci.hi : kNaN),
                                num(have_c ? fit->prefactor.value : kNaN),
                                num(have_c ? fit->prefactor.ci.lo : kNaN),
                                num(have_c ? fit->prefactor.ci.hi : kNaN),
                                num(fit ? fit->chi2 : kNaN), num(fit ? fit->dof : 0),
                                num(fit ? fit->error_scale : kNaN), note});
    rep.summary["finite_size"].push_back(
        json{{"gamma", gb.first}, {"b", gb.second}, {"location_kind", kind},
             {"location", jnum(loc)}, {"alpha", jnum(alpha)}, {"n_sizes", pts.size()},
             {"xi", jnum(xi)},
             {"xi_ci", {jnum(fit ? fit->xi.ci.lo : kNaN), jnum(fit ? fit->xi.ci.hi : kNaN)}},
             {"prefactor", jnum(have_c ? fit->prefactor.value : kNaN)}, {"note", note}});
    if (resolved) {
      lines.push_back(fmt::format("Γ={} b={}: ξ (C fitted with it) = {:.4g} [{:.4g}, {:.4g}] from "
                                  "{} sizes",
                                  gb.first, gb.second, xi, fit->xi.ci.lo, fit->xi.ci.hi,
                                  pts.size()));
    } else if (fit) {
      lines.push_back(fmt::format("Γ={} b={}: ξ (C fitted with it) in [{:.4g}, {:.4g}] from {} "
                                  "sizes ({})",
                                  gb.first, gb.second, fit->xi.ci.lo, fit->xi.ci.hi, pts.size(),
                                  note));
    } else {
      lines.push_back(fmt::format("Γ={} b={}: ξ not fitted ({})", gb.first, gb.second, note));
    }
    const auto sf = study_xi(gb, used, pts, kind, loc, alpha, conf, t, rep, lines);
    joint_xi_collapse(gb, members, g, kind, loc_ok ? loc : kNaN, conf, rep, lines);
    // With the study's ξ resolved, the collapse again with M_eff = W_eff H_eff.
    if (sf && sf->xi_resolved) {
      std::vector<std::pair<Key, double>> m;
      for (const SizeData* s : used)
        m.emplace_back(s->k, effective_width(s->k.width, sf->xi.value, 1.0) * s->h_eff);
      family_collapse(gb, m, g, kind, loc, "W_eff H_eff", conf, rep);
    }
  }
  return t;
}

}  // namespace shields::analysis::steps
