// `shields analyze`: the derived results of MODEL.md §8 from sweep catalogs (docs/analysis.md §6).
#include "shields/analysis/sweep_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "shields/analysis/effective_size.hpp"
#include "shields/analysis/phase_boundary.hpp"
#include "shields/analysis/power_law.hpp"
#include "shields/analysis/stats.hpp"
#include "shields/analysis/sweep_io.hpp"
#include "shields/analysis/weibull.hpp"

namespace shields::analysis {

namespace fs = std::filesystem;
using detail::CsvTable;
using detail::format_number;
using detail::Table;
using json = nlohmann::ordered_json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string num(double v) { return format_number(v); }
std::string num(std::size_t v) { return std::to_string(v); }
json jnum(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A system: the parameters that define one set of comparable runs.
struct Key {
  double gamma, b;
  std::int64_t n;
  double width;
  bool operator<(const Key& o) const {
    return std::tie(gamma, b, n, width) < std::tie(o.gamma, o.b, o.n, o.width);
  }
  std::string label() const { return fmt::format("G{}_b{}_n{}_W{}", gamma, b, n, width); }
};
Key key_of(const RunRecord& r) { return {r.gamma, r.b, r.n, r.width}; }

std::vector<std::string> key_cells(const Key& k) {
  return {k.label(), num(k.gamma), num(k.b), std::to_string(k.n), num(k.width)};
}
const std::vector<std::string> kKeyColumns = {"system", "gamma", "b", "n", "width"};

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

// Protocol B events of a run: the lowest Θ of a temporary or permanent event, and every mark.
struct BEvents {
  double first_mobile_theta = kNaN;
  std::string first_mobile_kind;
  std::vector<std::pair<double, std::string>> marks;  // (Θ, temporary | permanent)
};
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

std::string what(const std::exception& ex) { return ex.what(); }

// Interval at the given confidence from an estimate and its standard error (normal quantile).
double normal_quantile(double confidence) {
  // Acklam-free: the two values used in practice, else a rational approximation (Abramowitz 26.2.23).
  const double p = 0.5 * (1 - confidence);
  const double t = std::sqrt(-2 * std::log(p));
  return t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                 (1 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t);
}

struct BoundaryRow {
  double value = kNaN, se = kNaN, lo = kNaN, hi = kNaN;
  std::string method, note;
  std::size_t n = 0;
};

}  // namespace

SweepAnalysisResult analyze_sweeps(const std::vector<fs::path>& sweep_dirs, const fs::path& out,
                                   const SweepAnalysisOptions& options) {
  SweepAnalysisResult result;
  std::vector<RunRecord> runs;
  for (const auto& d : sweep_dirs) {
    auto r = read_catalog(d);
    runs.insert(runs.end(), r.begin(), r.end());
  }
  result.runs = runs.size();
  if (runs.empty())
    throw std::runtime_error("analyze_sweeps: no done runs in the given sweep directories");
  fs::create_directories(out);
  const double conf = options.confidence;
  const double zq = normal_quantile(conf);
  auto write = [&](const Table& t, const std::string& name) {
    t.write(out / name);
    result.files.push_back(out / name);
  };

  // ---------------------------------------------------------------- per-run table and groups
  // t_s0: the Θ = 0 protocol-A run with the same system and seed (plans use seeds = "shared").
  std::map<std::tuple<Key, std::int64_t>, double> ts0;
  for (const auto& r : runs)
    if (r.protocol == "A" && r.theta == 0 && r.status == "stopped")
      ts0[{key_of(r), r.seed}] = r.t_stop;
  std::map<Key, std::vector<const RunRecord*>> groups_a, groups_b;
  std::map<const RunRecord*, BEvents> events;
  for (const auto& r : runs) {
    if (r.protocol == "A" && r.theta > 0) groups_a[key_of(r)].push_back(&r);
    if (r.protocol == "B") {
      groups_b[key_of(r)].push_back(&r);
      events[&r] = read_events(r.dir);
    }
  }
  auto re_p = [](const Key& k, double rep_factor, double theta) {
    return rep_factor * theta / (k.gamma * k.gamma);
  };

  Table runs_t{{"sweep", "id", "step", "protocol", "status", "gamma", "b", "n", "width", "seed",
                "replica", "theta", "re_p", "t_stop", "t_s0", "t_stop_excess", "theta_failure",
                "theta_first_mobile", "first_mobile_kind", "failure_depth", "mobilization_time",
                "simulated_time", "wall_seconds"},
               {}};
  Table marks_t{cols({"protocol", "theta", "re_p", "kind", "run"}), {}};
  for (const auto& r : runs) {
    const Key k = key_of(r);
    double s0 = kNaN;
    if (r.protocol == "A") {
      auto it = ts0.find({k, r.seed});
      if (it != ts0.end()) s0 = it->second;
    }
    const double excess = (r.status == "stopped" && r.theta > 0) ? r.t_stop - s0 : kNaN;
    const BEvents* ev = r.protocol == "B" ? &events[&r] : nullptr;
    const double theta_row = r.protocol == "B" ? r.theta_failure : r.theta;
    runs_t.rows.push_back({r.sweep, r.id, r.step, r.protocol, r.status, num(r.gamma), num(r.b),
                           std::to_string(r.n), num(r.width), std::to_string(r.seed),
                           std::to_string(r.replica), num(theta_row),
                           num(re_p(k, r.rep_factor, theta_row)), num(r.t_stop), num(s0),
                           num(excess), num(r.theta_failure),
                           num(ev ? ev->first_mobile_theta : kNaN),
                           ev ? ev->first_mobile_kind : "", num(r.failure_depth),
                           num(r.mobilization_time), num(r.simulated_time), num(r.wall_seconds)});
    if (r.protocol == "A" && r.theta > 0)
      marks_t.rows.push_back(row(k, {"A", num(r.theta), num(re_p(k, r.rep_factor, r.theta)),
                                     r.status == "stopped" ? "stopped" : "mobile", r.id}));
    if (ev)
      for (const auto& [th, kind] : ev->marks)
        marks_t.rows.push_back(row(k, {"B", num(th), num(re_p(k, r.rep_factor, th)), kind, r.id}));
  }
  write(runs_t, "runs.csv");
  write(marks_t, "phase_marks.csv");

  json summary;
  summary["sweeps"] = json::array();
  for (const auto& d : sweep_dirs) summary["sweeps"].push_back(d.string());
  summary["done_runs"] = runs.size();
  summary["confidence"] = conf;
  summary["systems"] = json::object();
  auto sys_json = [&](const Key& k) -> json& {
    json& s = summary["systems"][k.label()];
    if (s.is_null()) s = json{{"gamma", k.gamma}, {"b", k.b}, {"n", k.n}, {"width", k.width}};
    return s;
  };

  // ---------------------------------------------------------------- boundaries
  Table bound_t{cols({"quantity", "value", "std_error", "ci_lo", "ci_hi", "method", "n_runs",
                      "re_p", "note"}),
                {}};
  Table pl_t{cols({"quantity", "critical_kind", "exponent", "exponent_se", "exponent_lo",
                   "exponent_hi", "amplitude", "amplitude_lo", "amplitude_hi", "critical",
                   "critical_lo", "critical_hi", "n_points", "dof", "log_residual_rms", "note"}),
             {}};
  Table plp_t{cols({"quantity", "x", "y", "run"}), {}};
  std::map<Key, BoundaryRow> theta_c, theta_0;
  auto add_bound = [&](const Key& k, const std::string& q, const BoundaryRow& b, double rep) {
    bound_t.rows.push_back(row(k, {q, num(b.value), num(b.se), num(b.lo), num(b.hi), b.method,
                                   num(b.n), num(re_p(k, rep, b.value)), b.note}));
    sys_json(k)[q] = json{{"value", jnum(b.value)}, {"std_error", jnum(b.se)},
                          {"ci", {jnum(b.lo), jnum(b.hi)}}, {"method", b.method},
                          {"n_runs", b.n}, {"note", b.note}};
  };
  auto add_pl = [&](const Key& k, const std::string& q, const std::string& kind,
                    const std::optional<PowerLawFit>& f, const std::string& note) {
    if (f) {
      pl_t.rows.push_back(row(
          k, {q, kind, num(f->exponent.value), num(f->exponent.std_error), num(f->exponent.ci.lo),
              num(f->exponent.ci.hi), num(f->amplitude.value), num(f->amplitude.ci.lo),
              num(f->amplitude.ci.hi), num(f->critical.value), num(f->critical.ci.lo),
              num(f->critical.ci.hi), num(f->n_points), num(f->dof), num(f->log_residual_rms),
              note}));
      sys_json(k)["power_laws"][q + "/" + kind] =
          json{{"exponent", f->exponent.value}, {"exponent_ci", {jnum(f->exponent.ci.lo), jnum(f->exponent.ci.hi)}},
               {"amplitude", f->amplitude.value}, {"critical", f->critical.value},
               {"critical_ci", {jnum(f->critical.ci.lo), jnum(f->critical.ci.hi)}},
               {"n_points", f->n_points}};
    } else {
      std::vector<std::string> c = {q, kind};
      c.resize(15, "");
      c.push_back(note);
      pl_t.rows.push_back(row(k, c));
      sys_json(k)["power_laws"][q + "/" + kind] = json{{"note", note}};
    }
  };

  // Protocol A: Θ_c from the classification and from the divergence of t_s − t_s0.
  for (const auto& [k, rs] : groups_a) {
    std::vector<double> x;
    std::vector<bool> mobile;
    double rep = rs.front()->rep_factor;
    double max_stopped = kNaN, min_mobile = kNaN;
    for (const RunRecord* r : rs) {
      if (r->status != "stopped" && r->status != "mobile") continue;
      x.push_back(r->theta);
      mobile.push_back(r->status == "mobile");
      if (r->status == "stopped") max_stopped = std::isnan(max_stopped) ? r->theta : std::max(max_stopped, r->theta);
      else min_mobile = std::isnan(min_mobile) ? r->theta : std::min(min_mobile, r->theta);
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
    theta_c[k] = b;
    add_bound(k, "theta_c", b, rep);

    // Power law of the excess stopping time below Θ_c.
    std::vector<double> px, py;
    for (const RunRecord* r : rs) {
      if (r->status != "stopped") continue;
      auto it = ts0.find({k, r->seed});
      if (it == ts0.end()) continue;
      const double e = r->t_stop - it->second;
      plp_t.rows.push_back(row(k, {"t_stop_excess", num(r->theta), num(e), r->id}));
      if (e > 0) px.push_back(r->theta), py.push_back(e);
    }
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
    add_bound(k, "theta_c_power_law", bp, rep);
    add_pl(k, "t_stop_excess", "fitted", fit, fit ? "" : "not fitted: " + note_fit);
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
    add_pl(k, "t_stop_excess", "theta_c", fixed, note_fixed);
  }

  // Protocol B: Θ_0, the lowest Θ at which a bed was ever mobilised.
  for (const auto& [k, rs] : groups_b) {
    BoundaryRow b, bm;
    std::vector<double> firsts;
    double ramp = kNaN;
    for (const RunRecord* r : rs) {
      const double f = events[r].first_mobile_theta;
      if (std::isfinite(f)) {
        firsts.push_back(f);
        if (!(f >= b.value)) b.value = f, ramp = r->ramp_fraction;
      }
    }
    b.n = bm.n = firsts.size();
    b.method = "min_over_runs";
    if (firsts.empty()) {
      b.note = "no run was ever mobilised";
    } else {
      b.hi = b.value;
      b.lo = b.value / (1 + ramp);
      b.se = 0.5 * (b.hi - b.lo);
      b.note = "lowest Θ of a temporary or permanent event; the ramp step below it did not "
               "mobilise (ci = one ramp step); more runs can only lower it";
      bm.method = "mean_over_runs";
      bm.value = mean(firsts);
      if (firsts.size() >= 2) {
        bm.se = standard_error(firsts);
        bm.lo = bm.value - zq * bm.se;
        bm.hi = bm.value + zq * bm.se;
      }
      bm.note = "mean over runs of each run's lowest mobilising Θ";
    }
    theta_0[k] = b;
    add_bound(k, "theta_0", b, rs.front()->rep_factor);
    add_bound(k, "theta_first_mobile_mean", bm, rs.front()->rep_factor);
  }

  // Θ_c for a protocol-B system: the A system with the same Γ and b, the largest n (then W).
  auto theta_c_for = [&](const Key& kb) -> std::optional<std::pair<Key, BoundaryRow>> {
    std::optional<std::pair<Key, BoundaryRow>> best;
    for (const auto& [ka, b] : theta_c) {
      if (ka.gamma != kb.gamma || ka.b != kb.b || !std::isfinite(b.value)) continue;
      if (ka.n == kb.n && ka.width == kb.width) return std::make_pair(ka, b);
      if (!best || std::tie(ka.n, ka.width) > std::tie(best->first.n, best->first.width))
        best = std::make_pair(ka, b);
    }
    return best;
  };

  // ---------------------------------------------------------------- t_m, Weibull, profiles
  Table w_t{cols({"location_kind", "location", "alpha", "alpha_lo", "alpha_hi", "beta", "beta_lo",
                  "beta_hi", "location_lo", "location_hi", "weibull_mean", "sample_mean",
                  "sample_std_error", "n_samples", "ks_statistic", "log_likelihood",
                  "n_boot_used", "n_boot_failed", "note"}),
            {}};
  Table wc_t{cols({"location_kind", "theta_f", "empirical_cdf", "scaled", "scaled_pow_alpha",
                   "minus_log_survival", "model_cdf"}),
             {}};
  Table fd_t{cols({"bin_lo", "bin_hi", "count", "density", "n_inside", "n_outside"}), {}};
  Table prof_t{cols({"state", "protocol", "run", "t", "theta", "y", "depth", "count", "phi",
                     "fluid_velocity", "grain_velocity", "fluid_force", "fluid_force_norm",
                     "pressure"}),
               {}};
  Table vr_t{cols({"source", "n_profiles", "u_above", "u_surface", "u_bulk", "surface_over_above",
                   "bulk_over_above", "bulk_over_surface", "phi_surface", "phi_bulk", "note"}),
             {}};
  Table heff_t{cols({"run", "h_eff", "surface_force"}), {}};
  struct SizeData {
    Key k;
    double h_eff = kNaN, h_eff_se = kNaN, mean_f = kNaN, se_f = kNaN;
    std::size_t n_f = 0, n_h = 0;
    std::map<std::string, std::pair<double, double>> alpha_loc;  // kind -> (alpha, location)
    std::map<std::string, std::size_t> alpha_n;
  };
  std::vector<SizeData> sizes;

  auto add_profile = [&](const Key& k, const std::string& state, const RunRecord& r,
                         const Snapshot& s) {
    std::vector<double> d, f;
    by_depth(s, s.fluid_force, d, f);
    double f0 = kNaN;
    try {
      f0 = profile_surface_value(d, f);
    } catch (...) {
    }
    for (std::size_t i = 0; i < s.y.size(); ++i)
      prof_t.rows.push_back(row(
          k, {state, r.protocol, r.id, num(s.t), num(s.theta), num(s.y[i]), num(s.depth[i]),
              num(s.count[i]), num(s.phi[i]), num(s.fluid_velocity[i]), num(s.grain_velocity[i]),
              num(s.fluid_force[i]), num(f0 > 0 ? s.fluid_force[i] / f0 : kNaN),
              num(s.pressure[i])}));
  };
  // Velocity ratios from a static profile: u_above = v0 f(φ = 0) = (Θ/Γ) e^{b/2} (the fluid
  // above the bed, where φ → 0), u_surface = the layer fluid velocity interpolated to depth 0,
  // u_bulk = the mean layer fluid velocity over layers at depth >= 3 D_s and y >= 1.5 D_s.
  struct Ratios {
    std::vector<double> above, surface, bulk, phis, phib;
  };
  auto add_ratio = [&](Ratios& acc, const RunRecord& r, const Snapshot& s) {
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
  };
  auto write_ratio = [&](const Key& k, const std::string& source, const Ratios& a) {
    if (a.above.empty()) {
      vr_t.rows.push_back(row(k, {source, "0", "", "", "", "", "", "", "", "",
                                  "no static profile with layers at depth >= 3 (or reference "
                                  "diameter not small)"}));
      return;
    }
    // Ratios per profile, then averaged (each profile has its own Θ).
    std::vector<double> sa, ba, bs;
    for (std::size_t i = 0; i < a.above.size(); ++i) {
      sa.push_back(a.surface[i] / a.above[i]);
      ba.push_back(a.bulk[i] / a.above[i]);
      bs.push_back(a.bulk[i] / a.surface[i]);
    }
    vr_t.rows.push_back(row(k, {source, num(a.above.size()), num(mean(a.above)),
                                num(mean(a.surface)), num(mean(a.bulk)), num(mean(sa)),
                                num(mean(ba)), num(mean(bs)), num(mean(a.phis)), num(mean(a.phib)),
                                "u_above = (Θ/Γ) exp(b/2) = v0 f(φ→0); velocities at the mean Θ "
                                "of the profiles; ratios averaged over profiles"}));
    sys_json(k)["velocity_ratios_" + source] = json{
        {"surface_over_above", mean(sa)}, {"bulk_over_above", mean(ba)},
        {"bulk_over_surface", mean(bs)}, {"n_profiles", a.above.size()}};
  };

  // A systems: static (stopped, largest Θ) and mobile (mobile, largest Θ) final profiles.
  for (const auto& [k, rs] : groups_a) {
    const RunRecord* st = nullptr;
    const RunRecord* mo = nullptr;
    Ratios ra;
    for (const RunRecord* r : rs) {
      if (r->status == "stopped" && (!st || r->theta > st->theta)) st = r;
      if (r->status == "mobile" && (!mo || r->theta > mo->theta)) mo = r;
      if (r->status == "stopped") add_ratio(ra, *r, read_snapshot(r->dir, false));
    }
    if (st) add_profile(k, "static", *st, read_snapshot(st->dir, false));
    if (mo) add_profile(k, "mobile", *mo, read_snapshot(mo->dir, false));
    write_ratio(k, "A_stopped", ra);
  }

  for (const auto& [k, rs] : groups_b) {
    SizeData sd;
    sd.k = k;
    // t_m divergence above Θ_0.
    std::vector<double> tx, ty, samples, depths, heffs;
    Ratios rb;
    const RunRecord* rep_static = nullptr;
    const RunRecord* rep_mobile = nullptr;
    for (const RunRecord* r : rs) {
      if (r->status == "failed" && std::isfinite(r->theta_failure)) {
        samples.push_back(r->theta_failure);
        if (std::isfinite(r->failure_depth)) depths.push_back(r->failure_depth);
        if (std::isfinite(r->mobilization_time) && r->mobilization_time > 0) {
          tx.push_back(r->theta_failure), ty.push_back(r->mobilization_time);
          plp_t.rows.push_back(
              row(k, {"mobilization_time", num(r->theta_failure), num(r->mobilization_time), r->id}));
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
        heffs.push_back(h);
        heff_t.rows.push_back(row(k, {r->id, num(h), num(profile_surface_value(d, f))}));
      } catch (const std::exception&) {
      }
    }
    if (rep_static) add_profile(k, "static", *rep_static, read_snapshot(rep_static->dir, true));
    if (rep_mobile) add_profile(k, "mobile", *rep_mobile, read_snapshot(rep_mobile->dir, false));
    write_ratio(k, "B_initial", rb);

    const BoundaryRow& b0 = theta_0[k];
    {
      std::optional<PowerLawFit> f;
      std::string note;
      try {
        f = fit_power_law(tx, ty, PowerLawSide::above, conf);
      } catch (const std::exception& ex) {
        note = "not fitted: " + what(ex);
      }
      add_pl(k, "mobilization_time", "fitted", f, note);
      std::optional<PowerLawFit> g;
      note.clear();
      if (std::isfinite(b0.value)) {
        std::vector<double> gx, gy;
        for (std::size_t i = 0; i < tx.size(); ++i)
          if (tx[i] > b0.value) gx.push_back(tx[i]), gy.push_back(ty[i]);
        try {
          g = fit_power_law_fixed(gx, gy, b0.value, PowerLawSide::above, conf);
        } catch (const std::exception& ex) {
          note = "not fitted: " + what(ex);
        }
      } else {
        note = "not fitted: no Θ_0";
      }
      add_pl(k, "mobilization_time", "theta_0", g, note);
    }

    // Weibull fits of Θ_f.
    sd.n_f = samples.size();
    if (samples.size() >= 1) sd.mean_f = mean(samples);
    if (samples.size() >= 2) sd.se_f = standard_error(samples);
    double smean = sd.mean_f, sse = sd.se_f;
    auto tc = theta_c_for(k);
    std::vector<std::tuple<std::string, double, std::string>> locs;
    locs.emplace_back("theta_c", tc ? tc->second.value : kNaN,
                      tc ? "Θ_c of " + tc->first.label() : "no Θ_c for this Γ and b");
    // Θ_0 is the Θ of some run's first mobilisation, so it can equal that run's Θ_f (a first
    // mobilisation that was permanent); the location must lie below every sample, so then the
    // lower end of Θ_0's interval (the ramp step below, which did not mobilise) is used.
    {
      double l0 = b0.value;
      std::string why0 = std::isfinite(l0) ? "" : "no Θ_0";
      if (std::isfinite(l0) && !samples.empty() &&
          *std::min_element(samples.begin(), samples.end()) <= l0) {
        l0 = b0.lo;
        why0 = "Θ_0 equals the smallest Θ_f: location at the lower end of its interval (the ramp "
               "step below)";
      }
      locs.emplace_back("theta_0", l0, why0);
    }
    locs.emplace_back("fitted", kNaN, "");
    BootstrapOptions bo;
    bo.n_boot = options.n_boot;
    bo.seed = options.seed;
    bo.confidence = conf;
    auto ecdf = samples.size() ? empirical_cdf(samples) : EmpiricalCdf{};
    for (const auto& [kind, loc, why] : locs) {
      std::optional<WeibullFit> f;
      std::string note = why;
      if (kind != "fitted" && !std::isfinite(loc)) {
        note = "not fitted: " + why;
      } else {
        try {
          f = kind == "fitted" ? fit_weibull(samples, bo) : fit_weibull_fixed_location(samples, loc, bo);
        } catch (const std::exception& ex) {
          note = (why.empty() ? "" : why + "; ") + "not fitted: " + what(ex);
          // A bootstrap that fails (tiny samples) still leaves the point estimate.
          if (bo.n_boot > 0) {
            try {
              BootstrapOptions nb = bo;
              nb.n_boot = 0;
              f = kind == "fitted" ? fit_weibull(samples, nb)
                                   : fit_weibull_fixed_location(samples, loc, nb);
              note = (why.empty() ? "" : why + "; ") + "no bootstrap intervals: " + what(ex);
            } catch (const std::exception&) {
            }
          }
        }
      }
      if (!f) {
        w_t.rows.push_back(row(k, {kind, num(loc), "", "", "", "", "", "", "", "", "", num(smean),
                                   num(sse), num(samples.size()), "", "", "", "", note}));
        sys_json(k)["weibull"][kind] = json{{"note", note}};
        continue;
      }
      const WeibullParams& p = f->estimate;
      w_t.rows.push_back(row(
          k, {kind, num(p.location), num(p.alpha), num(f->alpha_ci.lo), num(f->alpha_ci.hi),
              num(p.beta), num(f->beta_ci.lo), num(f->beta_ci.hi), num(f->location_ci.lo),
              num(f->location_ci.hi), num(weibull_mean(p)), num(smean), num(sse),
              num(samples.size()), num(ks_statistic(samples, p)), num(f->log_likelihood),
              num(f->n_boot_used), num(f->n_boot_failed), note}));
      sys_json(k)["weibull"][kind] =
          json{{"location", p.location}, {"alpha", p.alpha},
               {"alpha_ci", {jnum(f->alpha_ci.lo), jnum(f->alpha_ci.hi)}}, {"beta", p.beta},
               {"beta_ci", {jnum(f->beta_ci.lo), jnum(f->beta_ci.hi)}},
               {"n_samples", samples.size()}, {"note", note}};
      for (std::size_t i = 0; i < ecdf.x.size(); ++i) {
        const double sc = (ecdf.x[i] - p.location) / p.beta;
        wc_t.rows.push_back(row(k, {kind, num(ecdf.x[i]), num(ecdf.probability[i]), num(sc),
                                    num(std::pow(sc, p.alpha)),
                                    num(-std::log(1 - ecdf.probability[i])),
                                    num(weibull_cdf(ecdf.x[i], p))}));
      }
      sd.alpha_loc[kind] = {p.alpha, p.location};
      sd.alpha_n[kind] = samples.size();
    }

    // Failure depths.
    if (!depths.empty()) {
      const double top = std::max(options.depth_bin,
                                  std::ceil(*std::max_element(depths.begin(), depths.end()) /
                                            options.depth_bin) * options.depth_bin);
      // From 0, or from below 0 when a grain above the surface (depth < 0) started the failure.
      const double bottom = std::min(0.0, std::floor(*std::min_element(depths.begin(), depths.end()) /
                                                     options.depth_bin) * options.depth_bin);
      std::vector<double> edges;
      for (int i = 0; bottom + i * options.depth_bin <= top + 1e-9; ++i)
        edges.push_back(bottom + i * options.depth_bin);
      if (edges.size() < 2) edges.push_back(options.depth_bin);
      Histogram h = histogram_density(depths, edges);
      for (std::size_t i = 0; i + 1 < h.edges.size(); ++i)
        fd_t.rows.push_back(row(k, {num(h.edges[i]), num(h.edges[i + 1]), num(h.counts[i]),
                                    num(h.density[i]), num(h.n_inside), num(h.n_outside)}));
      sys_json(k)["failure_depth"] = json{{"mean", mean(depths)}, {"n", depths.size()}};
    }
    if (!heffs.empty()) {
      sd.h_eff = mean(heffs);
      sd.n_h = heffs.size();
      if (heffs.size() >= 2) sd.h_eff_se = standard_error(heffs);
      sys_json(k)["h_eff"] = json{{"mean", sd.h_eff}, {"std_error", jnum(sd.h_eff_se)},
                                  {"n_profiles", heffs.size()}};
    }
    sizes.push_back(sd);
  }
  write(bound_t, "boundaries.csv");
  write(pl_t, "power_laws.csv");
  write(plp_t, "power_law_points.csv");
  write(w_t, "weibull.csv");
  write(wc_t, "weibull_collapse.csv");
  write(fd_t, "failure_depth.csv");
  write(prof_t, "profiles.csv");
  write(vr_t, "velocity_ratios.csv");
  write(heff_t, "effective_height.csv");

  // ---------------------------------------------------------------- effective size and ξ
  // Per (Γ, b) family of protocol-B systems: Θ_loc = Θ_c (if below every Θ_f of the family) or
  // else the smallest Θ_0 of the family (its interval's lower end if a Θ_f equals it); α = the
  // sample-size-weighted mean of the α of each size refitted with that common location.
  Table es_t{cols({"h_eff", "h_eff_se", "n_profiles", "mean_theta_f", "theta_f_se", "n_samples",
                   "location_kind", "location", "alpha", "xi", "w_eff", "m_eff", "excess",
                   "model_excess", "note"}),
             {}};
  Table fs_t{{"gamma", "b", "location_kind", "location", "alpha", "n_sizes", "xi", "xi_se",
              "xi_lo", "xi_hi", "prefactor", "prefactor_lo", "prefactor_hi", "chi2", "dof",
              "error_scale", "note"},
             {}};
  summary["finite_size"] = json::array();
  std::map<std::pair<double, double>, std::vector<const SizeData*>> families;
  for (const auto& s : sizes) families[{s.k.gamma, s.k.b}].push_back(&s);
  for (const auto& [gb, members] : families) {
    std::string kind;
    double loc = kNaN;
    std::optional<std::pair<Key, BoundaryRow>> tc = theta_c_for(members.front()->k);
    double min_f = kNaN;  // the smallest Θ_f of the family
    for (const SizeData* s : members)
      for (const RunRecord* r : groups_b[s->k])
        if (r->status == "failed" && !(r->theta_failure >= min_f)) min_f = r->theta_failure;
    const bool tc_ok = tc.has_value() && min_f > tc->second.value;
    if (tc_ok) {
      kind = "theta_c", loc = tc->second.value;
    } else {
      for (const SizeData* s : members) {
        const double t0 = theta_0[s->k].value;
        if (std::isfinite(t0) && !(t0 >= loc)) loc = t0;
      }
      if (std::isfinite(loc) && !(min_f > loc)) {  // as for the per-system fits (above)
        loc = kNaN;
        for (const SizeData* s : members) {
          const double t0 = theta_0[s->k].lo;
          if (std::isfinite(t0) && !(t0 >= loc)) loc = t0;
        }
      }
      if (std::isfinite(loc)) kind = "theta_0";
    }
    bool loc_ok = std::isfinite(loc);
    for (const SizeData* s : members)
      if (loc_ok && !(s->mean_f > loc)) loc_ok = false;
    // α at the common location: refit each size with Θ_loc = loc, weight by sample size.
    double asum = 0, an = 0;
    if (loc_ok) {
      for (const SizeData* s : members) {
        std::vector<double> smp;
        for (const RunRecord* r : groups_b[s->k])
          if (r->status == "failed" && std::isfinite(r->theta_failure)) smp.push_back(r->theta_failure);
        try {
          BootstrapOptions nb;
          nb.n_boot = 0;
          WeibullFit f = fit_weibull_fixed_location(smp, loc, nb);
          asum += f.estimate.alpha * static_cast<double>(smp.size());
          an += static_cast<double>(smp.size());
        } catch (const std::exception&) {
        }
      }
    }
    const double alpha = an > 0 ? asum / an : kNaN;
    std::vector<FiniteSizePoint> pts;
    std::vector<const SizeData*> used;
    for (const SizeData* s : members)
      if (std::isfinite(s->h_eff) && std::isfinite(s->se_f) && s->se_f > 0 && loc_ok)
        pts.push_back({s->k.width, s->h_eff, s->mean_f, s->se_f}), used.push_back(s);
    std::optional<FiniteSizeFit> fit;
    std::string note;
    if (!loc_ok) note = "no location below every mean Θ_f";
    else if (!std::isfinite(alpha)) note = "no Weibull α at the location";
    else {
      try {
        fit = fit_finite_size(pts, alpha, loc, 1.0, conf);
      } catch (const std::exception& ex) {
        note = "not fitted: " + what(ex);
      }
    }
    const double xi = fit ? fit->xi.value : kNaN;
    for (const SizeData* s : members) {
      const double we = fit ? effective_width(s->k.width, xi, 1.0) : kNaN;
      const double me = fit && std::isfinite(s->h_eff) ? effective_size(s->k.width, s->h_eff, xi, 1.0) : kNaN;
      const double model = fit ? fit->prefactor.value * std::pow(me, -1 / alpha) : kNaN;
      es_t.rows.push_back(row(s->k, {num(s->h_eff), num(s->h_eff_se), num(s->n_h), num(s->mean_f),
                                     num(s->se_f), num(s->n_f), kind, num(loc), num(alpha), num(xi),
                                     num(we), num(me), num(s->mean_f - loc), num(model), note}));
    }
    fs_t.rows.push_back({num(gb.first), num(gb.second), kind, num(loc), num(alpha),
                         num(pts.size()), num(xi), num(fit ? fit->xi.std_error : kNaN),
                         num(fit ? fit->xi.ci.lo : kNaN), num(fit ? fit->xi.ci.hi : kNaN),
                         num(fit ? fit->prefactor.value : kNaN),
                         num(fit ? fit->prefactor.ci.lo : kNaN),
                         num(fit ? fit->prefactor.ci.hi : kNaN), num(fit ? fit->chi2 : kNaN),
                         num(fit ? fit->dof : 0), num(fit ? fit->error_scale : kNaN), note});
    summary["finite_size"].push_back(
        json{{"gamma", gb.first}, {"b", gb.second}, {"location_kind", kind},
             {"location", jnum(loc)}, {"alpha", jnum(alpha)}, {"n_sizes", pts.size()},
             {"xi", jnum(xi)},
             {"xi_ci", {jnum(fit ? fit->xi.ci.lo : kNaN), jnum(fit ? fit->xi.ci.hi : kNaN)}},
             {"prefactor", jnum(fit ? fit->prefactor.value : kNaN)}, {"note", note}});
    result.lines.push_back(fit ? fmt::format("Γ={} b={}: ξ = {:.4g} [{:.4g}, {:.4g}] from {} sizes",
                                             gb.first, gb.second, xi, fit->xi.ci.lo, fit->xi.ci.hi,
                                             pts.size())
                               : fmt::format("Γ={} b={}: ξ not fitted ({})", gb.first, gb.second,
                                             note));
  }
  write(es_t, "effective_size.csv");
  write(fs_t, "finite_size_fit.csv");

  // ---------------------------------------------------------------- Re_p where Θ_0 = Θ_c
  // For each b: Θ_c(Γ) and Θ_0(Γ) (largest system of each Γ), d = ln Θ_0 − ln Θ_c interpolated
  // linearly in ln Γ between the sampled Γ where it changes sign.
  Table cross_t{{"b", "n_gamma", "gamma_cross", "theta_cross", "re_p_cross", "note"}, {}};
  summary["re_p_crossing"] = json::array();
  {
    std::map<double, std::map<double, std::pair<double, double>>> by_b;  // b -> Γ -> (Θ_c, Θ_0)
    std::map<double, double> rep_of_b;
    std::map<std::pair<double, double>, std::pair<Key, double>> best_c, best_0;
    for (const auto& [k, b] : theta_c)
      if (std::isfinite(b.value)) {
        auto& e = best_c[{k.b, k.gamma}];
        if (e.first.n == 0 || std::tie(k.n, k.width) > std::tie(e.first.n, e.first.width)) e = {k, b.value};
      }
    for (const auto& [k, b] : theta_0)
      if (std::isfinite(b.value)) {
        auto& e = best_0[{k.b, k.gamma}];
        if (e.first.n == 0 || std::tie(k.n, k.width) > std::tie(e.first.n, e.first.width)) e = {k, b.value};
      }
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
        if (d1 == 0) gx = g1, tx = c1;
        else if (d1 * d2 < 0) {
          const double s = d1 / (d1 - d2);
          gx = std::exp(std::log(g1) + s * (std::log(g2) - std::log(g1)));
          tx = std::exp(std::log(c1) + s * (std::log(c2) - std::log(c1)));
        }
      }
      if (std::isnan(gx) && !g.empty() && std::log(std::get<2>(g.back()) / std::get<1>(g.back())) == 0)
        gx = std::get<0>(g.back()), tx = std::get<1>(g.back());
      if (g.size() < 2 && std::isnan(gx))
        note = fmt::format("needs Θ_c and Θ_0 at >= 2 values of Γ (have {})", g.size());
      else if (std::isnan(gx))
        note = "Θ_0 - Θ_c does not change sign over the sampled Γ";
      else
        note = "linear interpolation of ln(Θ_0/Θ_c) and ln Θ_c in ln Γ";
      const double rp = std::isfinite(gx) ? rep_of_b[b] * tx / (gx * gx) : kNaN;
      cross_t.rows.push_back({num(b), num(g.size()), num(gx), num(tx), num(rp), note});
      summary["re_p_crossing"].push_back(json{{"b", b}, {"n_gamma", g.size()},
                                              {"gamma", jnum(gx)}, {"theta", jnum(tx)},
                                              {"re_p", jnum(rp)}, {"note", note}});
    }
  }
  write(cross_t, "re_p_crossing.csv");

  // ---------------------------------------------------------------- flow curves (protocol A)
  // q = v̄_g N D / W (D = D_s) at t_max k / flow_times: the mean of v̄_g over the samples in
  // (t − t_max/(2 flow_times), t]; after t_s (the run ended at rest) the last recorded value.
  Table flow_t{cols({"theta", "re_p", "run", "replica", "t", "mean_vx", "q", "at_rest"}), {}};
  for (const auto& [k, rs] : groups_a)
    for (const RunRecord* r : rs) {
      std::error_code ec;
      if (!fs::exists(r->dir / "timeseries.csv", ec)) continue;
      CsvTable ts = detail::read_csv(r->dir / "timeseries.csv");
      const auto t = ts.numbers("t"), v = ts.numbers("mean_vx");
      if (t.empty()) continue;
      for (std::size_t j = 1; j <= options.flow_times; ++j) {
        const double tt = r->t_max * static_cast<double>(j) / static_cast<double>(options.flow_times);
        const double half = r->t_max / (2.0 * static_cast<double>(options.flow_times));
        double sum = 0;
        int cnt = 0;
        for (std::size_t i = 0; i < t.size(); ++i)
          if (t[i] > tt - half && t[i] <= tt + 1e-9 && std::isfinite(v[i])) sum += v[i], ++cnt;
        const bool rest = r->status == "stopped" && tt > r->t_stop;
        double vx = cnt ? sum / cnt : kNaN;
        if (rest) vx = v.back();
        if (std::isnan(vx)) continue;
        flow_t.rows.push_back(row(k, {num(r->theta), num(re_p(k, r->rep_factor, r->theta)), r->id,
                                      std::to_string(r->replica), num(tt), num(vx),
                                      num(vx * static_cast<double>(r->n) / r->width),
                                      rest ? "1" : "0"}));
      }
    }
  write(flow_t, "flow_curves.csv");

  // ---------------------------------------------------------------- summary lines and JSON
  for (const auto& [k, b] : theta_c)
    result.lines.push_back(
        std::isfinite(b.value)
            ? fmt::format("{}: Θ_c = {:.4g} ± {:.2g} ({}, {} runs)", k.label(), b.value, b.se,
                          b.method, b.n)
            : fmt::format("{}: Θ_c not located: {}", k.label(), b.note));
  for (const auto& [k, b] : theta_0)
    result.lines.push_back(
        std::isfinite(b.value)
            ? fmt::format("{}: Θ_0 = {:.4g} (ramp step below: {:.4g}; {} runs mobilised)",
                          k.label(), b.value, b.lo, b.n)
            : fmt::format("{}: Θ_0 not located: {}", k.label(), b.note));
  {
    std::ofstream js(out / "analysis.json");
    js << summary.dump(2) << '\n';
    if (!js) throw std::runtime_error("analyze_sweeps: cannot write analysis.json");
    result.files.push_back(out / "analysis.json");
  }
  return result;
}

}  // namespace shields::analysis
