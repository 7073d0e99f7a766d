#include "shields/model/params.hpp"
#include "shields/model/params_toml.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "shields/kernels/drag.hpp"
#include "shields/kernels/fluid.hpp"
#include "shields/model/error.hpp"
#include "shields/model/options.hpp"
#include "shields/model/spelling.hpp"
#include "shields/model/protocol_table.hpp"
#include "shields/trajectory/durable_file.hpp"

namespace shields {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

ParamSpec real(std::string section, std::string key, double def, std::string unit, double lo,
               double hi, bool lo_open, std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::Real, def, std::move(unit), lo,
                   hi, lo_open, false, {}, std::move(doc), std::move(ref)};
}
ParamSpec integer(std::string section, std::string key, std::int64_t def, double lo, double hi,
                  std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::Int, def, "1", lo, hi, false,
                   false, {}, std::move(doc), std::move(ref)};
}
ParamSpec choice(std::string section, std::string key, std::string def,
                 std::vector<std::string> choices, std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::String, std::move(def), "-", 0, 0,
                   false, false, std::move(choices), std::move(doc), std::move(ref)};
}
ParamSpec text(std::string section, std::string key, std::string def, std::string doc,
               std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::String, std::move(def), "-", 0, 0,
                   false, false, {}, std::move(doc), std::move(ref)};
}
// A row that defines the measurement (ParamSpec::measurement).
ParamSpec measured(ParamSpec spec, std::string which) {
  spec.measurement = std::move(which);
  return spec;
}

ParamSpec real_list(std::string section, std::string key, std::string unit, double lo,
                    std::string doc, std::string ref) {
  return ParamSpec{std::move(section), std::move(key), ParamKind::RealList, std::vector<double>{},
                   std::move(unit), lo, inf, false, false, {}, std::move(doc), std::move(ref)};
}


// [fluid] the coupled mixing-length fluid (model.fluid_profile = "mixing_length").
void add_fluid_rows(std::vector<ParamSpec>& t) {
  t.push_back(real("fluid", "density_ratio", 2.65, "1", 1, 1e6, true,
                   "coupled fluid: s = ρ_g / ρ_f (2.65 quartz in water, ~2000 sand in air)",
                   "docs/model.md#coupled-fluid"));
  t.push_back(real("fluid", "galileo", 100.0, "1", 0, 1e7, true,
                   "coupled fluid: Galileo number Ga = sqrt((s - 1) g D^3) / ν of the reference "
                   "grain; sets the viscosity ν = sqrt(s g' D^3) / Ga",
                   "docs/model.md#coupled-fluid"));
  t.push_back(measured(real("fluid", "grid_spacing", 0.1, "D_s", 0, 10, true,
                   "coupled fluid: height of the cells of the fluid column",
                   "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(real("fluid", "height", 60.0, "D_s", 0, 1e5, true,
                   "coupled fluid: height of the column (above it: stress τ, no grain coupling)",
                   "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(integer("fluid", "update_interval", 50, 1, 1e7,
                      "coupled fluid: the column is solved every this many steps",
                      "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(real("fluid", "kappa", 0.41, "1", 0, 1, true, "coupled fluid: von Kármán constant κ",
                   "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(real("fluid", "phi_max", 0.84, "1", 0, 1, true,
                   "coupled fluid: solid fraction at which the mixing length stops growing",
                   "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(choice("fluid", "mixing_length", "plain", {"plain", "van_driest"},
                     "coupled fluid: l = κ ∫ (1 - φ/φ_max) dy (plain), or times van Driest's "
                     "1 - exp(-y+/A) near the wall",
                     "docs/model.md#coupled-fluid"), "coupled"));
  t.push_back(measured(real("fluid", "van_driest_a", 26.0, "1", 0, 1e4, true,
                   "coupled fluid: damping length A of the van_driest mixing length, wall units",
                   "docs/model.md#coupled-fluid"), "coupled"));
}

// The rows of each section, in the order `shields params` lists them.
void system_rows(std::vector<ParamSpec>& t) {
  // [system] docs/model.md §1
  t.push_back(integer("system", "n", 200, 2, 1e8, "number of grains", "docs/model.md §1"));
  t.push_back(real("system", "width", 20.0, "D_s", 0, inf, true,
                   "horizontal period W (periodic in x; at least 2 size_ratio + skin)", "docs/model.md §1"));
  t.push_back(measured(real("system", "size_ratio", 1.4, "1", 1, 10, false, "D_l / D_s", "docs/model.md §1"), "all"));
  t.push_back(measured(real("system", "large_fraction", 0.5, "1", 0, 1, false,
                   "fraction of the grains that are large (rounded to a whole number)", "docs/model.md §1"), "all"));
  t.push_back(integer("system", "seed", 1, 0, 9.0e18,
                      "seed of the random initial placement (same seed, same configuration)",
                      "docs/protocols.md §6.1"));
  t.push_back(measured(real("system", "initial_fraction", 0.25, "1", 0, 0.5, true,
                   "area fraction of the loose box the grains are placed in at random",
                   "docs/protocols.md §6.1"), "A"));
}

void model_rows(std::vector<ParamSpec>& t) {
  // [model] docs/model.md §2-§4
  t.push_back(real("model", "theta", 0.1, "1", 0, inf, false, "Shields number Θ = B v0 / (m g')",
                   "docs/model.md §2"));
  t.push_back(real("model", "gamma", 0.25, "1", 0, inf, false,
                   "drag rate Γ = (B/m) / sqrt(g'/D); 0 (no fluid) needs theta = 0",
                   "docs/model.md §2"));
  t.push_back(real("model", "b", 4.0, "1", -50, 50, false,
                   "fluid-profile steepness (the paper uses 2, 4 and 6)", "docs/model.md §2"));
  t.push_back(measured(real("model", "stiffness", 5000.0, "m_s g'", 0, inf, true,
                   "contact stiffness K / (m_s g'); from 2.5e3 to 2e4 the bed does not change, "
                   "settling times grow 2-4 % per doubling (docs/model.md)",
                   "docs/model.md §2"), "all"));
  t.push_back(measured(choice("model", "reference_diameter", "small", {"small", "mean"},
                     "reference grain of Θ and Γ: the small grain or the number-mean diameter",
                     "docs/model.md §2"), "all"));
  t.push_back(measured(choice("model", "phi_wall", "empty", {"empty", "exclude"},
                     "wall region inside the φ circle: counted as empty, or excluded from its area",
                     "docs/model.md §4"), "all"));
  t.push_back(measured(real("model", "phi_tolerance", 0.0, "1", 0, 0.1, false,
                   "φ only where it changes: φ_i (and u_i) recomputed when a bound on its change "
                   "since its last evaluation passes this; 0: every step (the exact model). The "
                   "drag then sees u_i within a relative b·tolerance; needs phi_wall = empty and "
                   "an f(φ) fluid law",
                   "docs/model.md §4"), "all"));
  t.push_back(measured(choice("model", "fluid_profile", "exponential", kernels::FluidProfiles::names(),
                     "fluid velocity: f(φ) laws exponential (docs/model.md §3) or smooth_step, or "
                     "mixing_length, the two-way coupled fluid column ([fluid])",
                     "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_in_bed", 0.1, "1", 0, 1, false,
                   "smooth_step profile: f inside the bed, as a fraction of v0", "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_phi", 0.5, "1", 0, 1, true,
                   "smooth_step profile: packing fraction φ_c of the step's centre",
                   "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_width", 0.05, "1", 0, 1, true,
                   "smooth_step profile: width w of the step in φ", "docs/model.md"), "all"));
  t.push_back(measured(choice("model", "drag_law", "linear", kernels::DragLaws::names(),
                     "drag law: linear B_i (u - v) (docs/model.md §3) or dallavalle (C_D(Re))",
                     "docs/model.md"), "all"));
  t.push_back(measured(real("model", "drag_reynolds", 1.0, "1", 0, 1e6, true,
                   "dallavalle drag: V_s D_s / ν, the Reynolds number of a small grain at "
                   "relative speed sqrt(g' D_s)",
                   "docs/model.md"), "all"));
  t.push_back(measured(real("model", "drag_hindrance", 0.0, "1", 0, 10, false,
                   "dallavalle drag with the coupled fluid: Richardson-Zaki exponent n, the drag "
                   "times (1 - φ)^(-n) in a layer of solid fraction φ (0: none)",
                   "docs/model.md#coupled-fluid"), "all"));
  t.push_back(measured(real("model", "a_thresh", 0.1, "g'", 0, inf, true,
                   "rest threshold on the largest net acceleration a_max", "docs/protocols.md §6.3"), "all"));
  t.push_back(measured(real("model", "v_thresh", 0.01, "V_s", 0, inf, true,
                   "rest threshold on every grain's speed (inf: bare a_max criterion)",
                   "docs/protocols.md §6.3"), "all"));
  t.back().allows_inf = true;
  t.push_back(measured(real("model", "rep_factor", 1.0, "1", 0, inf, true,
                   "Re_p = rep_factor * Θ / Γ² (axes and tables only)", "docs/model.md §2"), "all"));
  // [model] tangential friction and rotation (off by default: docs/model.md is frictionless)
  t.push_back(measured(real("model", "friction", 0.0, "1", 0, 10, false,
                   "Coulomb friction coefficient μ of grain contacts (0: frictionless, docs/model.md)",
                   "docs/model.md#friction"), "all"));
  t.push_back(measured(real("model", "tangential_stiffness_ratio", 1.0 / 3.0, "1", 0, 1, true,
                   "tangential spring k_t as a fraction of the contact's normal stiffness "
                   "(1/3: the tangential oscillation of two disks has the normal period)",
                   "docs/model.md#friction"), "all"));
  t.push_back(measured(real("model", "tangential_damping", 0.0, "1", 0, 1, false,
                   "damping ratio of the tangential spring (0: undamped, 1: critical)",
                   "docs/model.md#friction"), "all"));
  t.push_back(measured(choice("model", "wall_friction", "infinite", {"infinite", "coulomb"},
                     "infinite: a grain touching the wall has v_x = 0 and no spin (docs/model.md §1); "
                     "coulomb: the wall is a contact with the friction law and μ of the grains",
                     "docs/model.md#friction"), "all"));
  // [model] short-range cohesion (off by default; docs/model.md, "Cohesion")
  t.push_back(measured(real("model", "cohesion", 0.0, "m_s g'", 0, 1e4, false,
                   "cohesion: pull F_c of the linear attraction between grains, as the Bond number "
                   "F_c / (m_s g') (0: no cohesion)",
                   "docs/model.md#cohesion"), "all"));
  t.push_back(measured(real("model", "cohesion_range", 0.05, "D_ij", 0, 1, true,
                   "cohesion: range ℓ_ij / D_ij beyond contact over which the pull falls linearly "
                   "to zero",
                   "docs/model.md#cohesion"), "all"));
  t.push_back(measured(real("model", "surface_bin", 1.0, "D_s", 0, inf, true,
                   "height of the layers whose mean φ locates the bed surface y_surf (where it "
                   "falls through 0.5); depths and failure depths are measured from y_surf",
                   "docs/model.md §5"), "all"));
}

// "fixed: constant Θ for t_max; A: ...", from the protocol registry.
std::string protocol_doc() {
  std::string doc;
  for (const auto& e : protocol_registry)
    doc += fmt::format("{}{}: {}", doc.empty() ? "" : "; ", e.name, e.summary);
  return doc;
}

void run_rows(std::vector<ParamSpec>& t) {
  // [run] docs/model.md §5-§7
  t.push_back(choice("run", "protocol", "fixed", protocol_names(), protocol_doc(),
                     "docs/protocols.md §6, §7"));
  t.push_back(measured(real("run", "t_max", 100.0, "tau_s", 0, inf, true,
                   "longest simulated time (protocol A: 'mobile at t_max' beyond it); protocol B: "
                   "the horizon of each hold, from its start: a bed still mobile then is in "
                   "permanent motion, the same clock as A's (docs/protocols.md)",
                   "docs/protocols.md §6.2, §7.3"), "all"));
  t.push_back(measured(real("run", "dt_fraction", 1.0 / 40.0, "t_c", 0, 0.2, true,
                   "time step as a fraction of the small-small collision time t_c",
                   "docs/model.md §5"), "all"));
  t.push_back(real("run", "skin", 0.3, "D_s", 0, 5, true,
                   "neighbour-list skin (performance only; results do not depend on it)",
                   "docs/model.md"));
  t.push_back(integer("run", "threads", 1, 0, 256,
                      "OpenMP threads inside one run (used from 4000 grains; results are bitwise "
                      "reproducible for a given count); 0: SHIELDS_THREADS or OMP_NUM_THREADS",
                      "docs/performance.md"));
  t.push_back(text("run", "start_from", "",
                   "protocol B (or any run): a run directory or a state file to start from; "
                   "empty: random placement",
                   "docs/protocols.md §7.1"));
  t.push_back(real_list("run", "theta_schedule", "1", 0,
                        "protocol schedule: pairs t, Θ (t in tau_s, increasing): Θ from the first "
                        "step whose time reaches each t, constant in between",
                        "docs/protocols.md"));
  t.push_back(measured(real("run", "theta_start", 0.0, "1", 0, inf, false,
                   "protocol B: Θ at the start of the ramp; 0 uses the Θ of the start state",
                   "docs/protocols.md §7.1"), "B"));
  t.push_back(measured(real("run", "check_window", 1.0, "t_c", 0, inf, true,
                   "protocol B: length of one check window", "docs/protocols.md §7.2"), "B"));
  t.push_back(measured(real("run", "ramp_fraction", 0.01, "1", 0, inf, true,
                   "protocol B: Θ ← Θ (1 + ramp_fraction) after each quiet window",
                   "docs/protocols.md §7.2"), "B"));
  t.push_back(measured(real("run", "t_hold_max", 0.0, "tau_s", 0, inf, false,
                   "protocol B: an early verdict for quick looks, off at 0: a hold that stays "
                   "mobile this long after turning mobile (mean v̄_g over the second half above "
                   "mobile_speed) is permanent before the horizon t_max; biased toward low Θ_f "
                   "and short t_m (docs/protocols.md)",
                   "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "theta_max", 2.0, "1", 0, inf, true,
                   "protocol B: stop without failure when Θ reaches this value", "docs/protocols.md §7.6"), "B"));
  t.push_back(measured(real("run", "mobile_accel_ratio", 10.0, "1", 0, inf, true,
                   "protocol B: a held bed is mobile when a_max / a_thresh exceeds this (and "
                   "v̄_g exceeds mobile_speed)",
                   "docs/protocols.md §7.3"), "B"));
  t.push_back(measured(real("run", "mobile_speed", 0.04, "V_s", 0, inf, true,
                   "protocol B: a held bed is mobile when v̄_g exceeds this (and a_max / "
                   "a_thresh exceeds mobile_accel_ratio)",
                   "docs/protocols.md §7.3"), "B"));
  t.push_back(measured(choice("run", "mobile_measure", "mean_speed", {"mean_speed", "grain_flux"},
                     "protocol B: what the mobile criterion measures: mean_speed, v̄_g over all N "
                     "grains against mobile_speed (one grain at speed v adds v/N: the threshold "
                     "depends on N), or grain_flux, q = v̄_g N D_s / W per unit bed width against "
                     "mobile_flux (one grain adds v D_s / W: independent of the bed's depth)",
                     "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "mobile_flux", 0.32, "V_s", 0, inf, true,
                   "protocol B with mobile_measure = grain_flux: a held bed is mobile when "
                   "q = v̄_g N D_s / W exceeds this (0.32 is mobile_speed's 0.04 at the fill "
                   "height N D_s / W = 8 of the plans)",
                   "docs/protocols.md"), "B"));
  t.push_back(measured(real("run", "hold_sample_interval", 0.01, "tau_s", 0, inf, true,
                   "protocol B: interval between the samples of v̄_g during a hold (the "
                   "mobilisation time is read from them; rounded to whole steps, at least one)",
                   "docs/protocols.md §7.5"), "B"));
  t.push_back(measured(real("run", "mobilization_fraction", 0.9, "1", 0, 1, true,
                   "protocol B: the mobilisation time ends when v̄_g first reaches this fraction "
                   "of its late-time mean (over the second half of the permanent hold)",
                   "docs/protocols.md §7.5"), "B"));
}

void output_rows(std::vector<ParamSpec>& t) {
  // [output]
  t.push_back(real("output", "timeseries_interval", 1.0, "tau_s", 0, inf, true,
                   "interval between rows of timeseries.csv", "docs/formats.md"));
  t.push_back(real("output", "profile_interval", 0.0, "tau_s", 0, inf, false,
                   "interval between profile snapshots (0: none besides profile_times and the end)",
                   "docs/formats.md"));
  t.push_back(real_list("output", "profile_times", "tau_s", 0,
                        "extra simulated times at which profiles are written", "docs/formats.md"));
  t.push_back(real("output", "profile_bin", 1.0, "D_s", 0, inf, true,
                   "height of the layers of the profiles", "docs/model.md §5"));
  t.push_back(real("output", "checkpoint_interval", 300.0, "wall s", 0, inf, false,
                   "wall-clock seconds between checkpoints (0: only on a signal)", "docs/formats.md"));
  t.push_back(real("output", "trajectory_interval", 0.0, "tau_s", 0, inf, false,
                   "interval between trajectory frames (0: no trajectory)", "docs/formats.md"));
  t.push_back(choice("output", "trajectory_format", "h5md", {"h5md", "vtk", "lammps", "csv"},
                     "format of the trajectory frames", "docs/formats.md"));
  t.push_back(ParamSpec{"output", "trajectory_forces", ParamKind::Bool, false, "-", 0, 0, false,
                        false, {}, "also write contact+wall forces in trajectory frames",
                        "docs/formats.md"});
}

std::vector<ParamSpec> build_table() {
  std::vector<ParamSpec> t;
  system_rows(t);
  model_rows(t);
  add_fluid_rows(t);
  run_rows(t);
  output_rows(t);
  return t;
}

std::string where_prefix(const std::string& where) { return where.empty() ? "" : where + ": "; }

// Parse a command-line value by the parameter's kind.
ParamValue parse_assignment_value(const ParamSpec& spec, std::string_view raw,
                                  const std::string& where) {
  std::string text(raw);
  // Reuse TOML's scalar grammar: "x = <value>".
  toml::table doc;
  bool parsed = false;
  check_toml_bounds(text, where.empty() ? spec.name() : where + ": " + spec.name());
  try {
    doc = toml::parse("x = " + text);
    parsed = true;
  } catch (const toml::parse_error&) {
  }
  if (!parsed || !doc.contains("x")) {
    if (spec.kind == ParamKind::String) return text;  // bare string
    throw Error(fmt::format("{}{}: cannot parse value '{}' as {}", where_prefix(where), spec.name(),
                            excerpt(text), kind_name(spec.kind)));
  }
  const toml::node& node = *doc.get("x");
  switch (spec.kind) {
    case ParamKind::Bool:
      if (auto v = node.value_exact<bool>()) return *v;
      break;
    case ParamKind::Int:
      if (auto v = node.value_exact<std::int64_t>()) return *v;
      break;
    case ParamKind::Real:
      if (auto v = node.value<double>()) return *v;
      break;
    case ParamKind::String:
      if (auto v = node.value_exact<std::string>()) return *v;
      return text;
    case ParamKind::RealList:
      if (auto arr = node.as_array()) {
        std::vector<double> out;
        for (const auto& el : *arr) {
          auto v = el.value<double>();
          if (!v) break;
          out.push_back(*v);
        }
        if (out.size() == arr->size()) return out;
      }
      break;
  }
  throw Error(fmt::format("{}{}: expected {}, got '{}'", where_prefix(where), spec.name(),
                          kind_name(spec.kind), text));
}

std::string source_line(const toml::source_region& src, const std::string& source_name) {
  if (src.begin.line == 0) return source_name;
  return fmt::format("{}:{}", source_name, src.begin.line);
}

}  // namespace

const char* kind_name(ParamKind kind) {
  switch (kind) {
    case ParamKind::Bool: return "boolean";
    case ParamKind::Int: return "integer";
    case ParamKind::Real: return "real";
    case ParamKind::String: return "string";
    case ParamKind::RealList: return "list of reals";
  }
  return "?";
}

ParamValue param_value_from_toml(const toml::node& val, const std::string& name,
                                 const std::string& where) {
  if (auto b = val.value_exact<bool>()) return *b;
  if (auto i = val.value_exact<std::int64_t>()) return *i;
  if (auto d = val.value_exact<double>()) return *d;
  if (auto s = val.value_exact<std::string>()) return *s;
  if (auto arr = val.as_array()) {
    std::vector<double> list;
    for (const auto& el : *arr) {
      auto x = el.value<double>();
      if (!x) throw Error(fmt::format("{}: {}: expected a list of reals", where, name));
      list.push_back(*x);
    }
    return list;
  }
  throw Error(fmt::format("{}: {}: unsupported value type", where, name));
}

std::string format_value(const ParamValue& value) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          return v ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::int64_t>) {
          return std::to_string(v);
        } else if constexpr (std::is_same_v<T, double>) {
          if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
          if (std::isnan(v)) return "nan";
          std::string s = fmt::format("{}", v);  // shortest round-trip representation
          if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
          return s;
        } else if constexpr (std::is_same_v<T, std::string>) {
          std::ostringstream os;
          os << toml::value<std::string>(v);
          return os.str();
        } else {
          std::string s = "[";
          for (std::size_t i = 0; i < v.size(); ++i) {
            if (i) s += ", ";
            s += format_value(ParamValue{v[i]});
          }
          return s + "]";
        }
      },
      value);
}

std::string ParamSpec::range_text() const {
  if (kind == ParamKind::String) {
    if (choices.empty()) return "any string";
    std::string s = "one of:";
    for (const auto& c : choices) s += " " + c;
    return s;
  }
  if (kind == ParamKind::Bool) return "true or false";
  auto num = [](double v) { return format_value(ParamValue{v}); };
  std::string lo = min_exclusive ? "(" : "[";
  std::string hi = (max_exclusive || (std::isinf(max) && !allows_inf)) ? ")" : "]";
  std::string text = lo + num(min) + ", " + num(max) + hi;
  if (kind == ParamKind::RealList) text = "each in " + text;
  return text;
}

const std::vector<ParamSpec>& parameter_table() {
  static const std::vector<ParamSpec> table = build_table();
  return table;
}

namespace {
// Position of each parameter in parameter_table(), by full name.
const std::map<std::string, std::size_t, std::less<>>& param_index() {
  static const auto index = [] {
    std::map<std::string, std::size_t, std::less<>> m;
    const auto& table = parameter_table();
    for (std::size_t i = 0; i < table.size(); ++i) m.emplace(table[i].name(), i);
    return m;
  }();
  return index;
}
}  // namespace

const ParamSpec* find_param(std::string_view full_name) {
  const auto& index = param_index();
  const auto it = index.find(full_name);
  return it == index.end() ? nullptr : &parameter_table()[it->second];
}

std::string unknown_param_hint(std::string_view name) {
  const std::string_view key = name.substr(name.find('.') + 1);
  // A key of at least 2 L + 2 characters, L the longest parameter name, is more than half its
  // length away from every name and key (an edit distance is at least the difference of the
  // lengths), so the rule below finds nothing close: said without the quadratic distances (a
  // hostile file's 100 kB keys made each unknown key cost seconds).
  static const std::size_t longest = [] {
    std::size_t m = 0;
    for (const auto& p : parameter_table()) m = std::max(m, p.name().size());
    return m;
  }();
  if (key.size() >= 2 * longest + 2) return "no parameter is close to it; `shields params` lists them all";
  const ParamSpec* best = nullptr;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& p : parameter_table()) {
    // Compare against the full name and against the bare key (a key put in the wrong section).
    std::size_t d = std::min(edit_distance(name, p.name()), edit_distance(key, p.key) + 1);
    if (d < best_d) best_d = d, best = &p;
  }
  // A suggestion only when it is close, key to key: "fluid.foo" is no misspelling of "model.b".
  const std::size_t key_d = best ? edit_distance(key, best->key) : key.size();
  if (!best || key_d >= key.size() || std::min(best_d, key_d) > std::max<std::size_t>(1, key.size() / 2))
    return "no parameter is close to it; `shields params` lists them all";
  return fmt::format("did you mean '{}'?", best->name());
}

ParamValue validate_value(const ParamSpec& spec, ParamValue value, const std::string& where) {
  const std::string pre = where_prefix(where) + spec.name();
  // Integers are accepted where reals are expected.
  if (spec.kind == ParamKind::Real && std::holds_alternative<std::int64_t>(value))
    value = static_cast<double>(std::get<std::int64_t>(value));
  if (spec.kind == ParamKind::Int && std::holds_alternative<double>(value)) {
    double d = std::get<double>(value);
    if (std::floor(d) != d || std::abs(d) > 9.0e18)
      throw Error(fmt::format("{}: expected an integer, got {}", pre, format_value(value)));
    value = static_cast<std::int64_t>(d);
  }
  const bool kind_ok =
      (spec.kind == ParamKind::Bool && std::holds_alternative<bool>(value)) ||
      (spec.kind == ParamKind::Int && std::holds_alternative<std::int64_t>(value)) ||
      (spec.kind == ParamKind::Real && std::holds_alternative<double>(value)) ||
      (spec.kind == ParamKind::String && std::holds_alternative<std::string>(value)) ||
      (spec.kind == ParamKind::RealList && std::holds_alternative<std::vector<double>>(value));
  if (!kind_ok)
    throw Error(fmt::format("{}: expected {}, got {}", pre, kind_name(spec.kind),
                            excerpt(format_value(value))));
  auto check_number = [&](double v) {
    if (std::isinf(v) && !spec.allows_inf)
      throw Error(fmt::format("{}: value {} is out of range {}: this parameter must be finite", pre,
                              format_value(ParamValue{v}), spec.range_text()));
    bool ok = !std::isnan(v) && (spec.min_exclusive ? v > spec.min : v >= spec.min) &&
              (spec.max_exclusive ? v < spec.max : v <= spec.max);
    if (!ok)
      throw Error(fmt::format("{}: value {} is out of range {}", pre, format_value(ParamValue{v}),
                              spec.range_text()));
  };
  if (auto* d = std::get_if<double>(&value)) check_number(*d);
  if (auto* i = std::get_if<std::int64_t>(&value)) check_number(static_cast<double>(*i));
  if (auto* l = std::get_if<std::vector<double>>(&value))
    for (double v : *l) check_number(v);
  if (auto* s = std::get_if<std::string>(&value); s && !spec.choices.empty()) {
    if (std::find(spec.choices.begin(), spec.choices.end(), *s) == spec.choices.end())
      throw Error(fmt::format("{}: '{}' is not {}", pre, excerpt(*s), spec.range_text()));
  }
  return value;
}

ParamSet::ParamSet() : explicit_(parameter_table().size(), false) {
  values_.reserve(parameter_table().size());
  for (const auto& p : parameter_table()) values_.push_back(p.default_value);
}

void ParamSet::set(std::string_view name, ParamValue value, const std::string& where) {
  const ParamSpec* spec = find_param(name);
  if (!spec)
    throw Error(fmt::format("{}unknown parameter '{}' ({})", where_prefix(where),
                            excerpt(name), unknown_param_hint(name)));
  const auto i = static_cast<std::size_t>(spec - parameter_table().data());
  values_[i] = validate_value(*spec, std::move(value), where);
  explicit_[i] = true;
}

void ParamSet::set_from_assignment(std::string_view assignment) {
  // One assignment per --set: a second line would be parsed as TOML and silently dropped.
  if (assignment.find_first_of("\n\r") != std::string_view::npos)
    throw Error(fmt::format("--set '{}': one section.key=value per --set (the value spans lines)",
                            excerpt(assignment)));
  auto eq = assignment.find('=');
  if (eq == std::string_view::npos)
    throw Error(fmt::format("--set '{}': expected section.key=value", excerpt(assignment)));
  std::string name(assignment.substr(0, eq));
  std::string raw(assignment.substr(eq + 1));
  auto trim = [](std::string& s) {
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
  };
  trim(name);
  trim(raw);
  const ParamSpec* spec = find_param(name);
  if (!spec)
    throw Error(fmt::format("--set: unknown parameter '{}' ({})", excerpt(name),
                            unknown_param_hint(name)));
  set(name, parse_assignment_value(*spec, raw, "--set"), "--set");
}

ParamSet ParamSet::from_toml_file(const std::filesystem::path& path) {
  check_input_file(path, "configuration");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw Error(fmt::format("cannot read configuration '{}': not readable", path.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return from_toml_string(text.str(), path.string());
}

void check_toml_bounds(std::string_view text, const std::string& source_name) {
  // A scan of the text before the parser (whose recursion is as deep as the nesting): quoted
  // strings and comments skipped, dotted-key chains ("a.b.c", also quoted parts) and open
  // brackets counted (README "Failure behaviour").
  int line = 1, depth = 0, parts = 0;
  bool after_dot = false;
  auto fail = [&](const std::string& what) {
    throw Error(fmt::format("{}:{}: {} (at most {}): refusing to parse", source_name, line, what,
                            max_toml_nesting));
  };
  auto segment = [&] {
    parts = after_dot ? parts + 1 : 1;
    after_dot = false;
    if (parts > max_toml_nesting) fail("a key or value of more dotted parts than allowed");
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const bool triple = text.substr(i, 3) == std::string(3, c);
      std::size_t j = i + (triple ? 3 : 1);
      for (; j < text.size(); ++j) {
        if (text[j] == '\n') ++line;
        if (c == '"' && text[j] == '\\') { ++j; continue; }
        if (text[j] == c && (!triple || text.substr(j, 3) == std::string(3, c))) break;
      }
      i = triple ? std::min(text.size(), j + 2) : j;
      segment();
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+') {
      while (i + 1 < text.size() && (std::isalnum(static_cast<unsigned char>(text[i + 1])) ||
                                     text[i + 1] == '_' || text[i + 1] == '-' || text[i + 1] == '+'))
        ++i;
      segment();
    } else if (c == '.') {
      after_dot = parts > 0;
    } else if (c == '[' || c == '{') {
      if (++depth > max_toml_nesting) fail("arrays or tables nested deeper than allowed");
      parts = 0, after_dot = false;
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
      parts = 0, after_dot = false;
    } else if (c != ' ' && c != '\t') {
      parts = 0, after_dot = false;
    }
  }
}

toml::table parse_toml_document(std::string_view text, const std::string& source_name) {
  check_toml_bounds(text, source_name);
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    throw Error(fmt::format("{}:{}: TOML syntax error: {}", source_name, e.source().begin.line,
                            e.description()));
  }
}

ParamSet ParamSet::from_toml_string(std::string_view text, const std::string& source_name) {
  const toml::table doc = parse_toml_document(text, source_name);
  ParamSet set;
  for (const auto& [section, node] : doc) {
    const auto* table = node.as_table();
    if (!table)
      throw Error(fmt::format("{}: '{}' must be a section ([{}]) of key = value lines",
                              source_line(node.source(), source_name), section.str(),
                              section.str()));
    for (const auto& [key, val] : *table) {
      std::string name = std::string(section.str()) + "." + std::string(key.str());
      std::string where = source_line(val.source(), source_name);
      if (!find_param(name))
        throw Error(fmt::format("{}: unknown parameter '{}' ({})", where, excerpt(name),
                                unknown_param_hint(name)));
      set.set(name, param_value_from_toml(val, name, where), where);
    }
  }
  return set;
}

const ParamValue& ParamSet::value(std::string_view name) const {
  const auto& index = param_index();
  const auto it = index.find(name);
  if (it == index.end()) throw std::logic_error("no parameter named " + std::string(name));
  return values_[it->second];
}
bool ParamSet::explicitly_set(std::string_view name) const {
  const auto& index = param_index();
  const auto it = index.find(name);
  return it != index.end() && explicit_[it->second];
}
bool ParamSet::boolean(std::string_view name) const { return std::get<bool>(value(name)); }
std::int64_t ParamSet::integer(std::string_view name) const {
  return std::get<std::int64_t>(value(name));
}
double ParamSet::real(std::string_view name) const { return std::get<double>(value(name)); }
const std::string& ParamSet::string(std::string_view name) const {
  return std::get<std::string>(value(name));
}
const std::vector<double>& ParamSet::real_list(std::string_view name) const {
  return std::get<std::vector<double>>(value(name));
}

std::string ParamSet::to_toml() const {
  std::string out = "# shields resolved configuration: every parameter, defaults included\n";
  std::string section;
  for (const auto& p : parameter_table()) {
    if (p.section != section) {
      section = p.section;
      out += "\n[" + section + "]\n";
    }
    out += fmt::format("{} = {}\n", p.key, format_value(value(p.name())));
  }
  return out;
}

}  // namespace shields
