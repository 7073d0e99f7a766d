// The rows of the parameter table, section by section, and the helpers that make them.
#include "shields/model/param_rows.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "shields/kernels/drag.hpp"
#include "shields/kernels/fluid.hpp"
#include "shields/model/param_builders.hpp"
#include "shields/model/protocol_table.hpp"

namespace shields {

namespace {

using namespace param_rows;

// "name: doc; name: doc", each choice with its doc, in registry order.
std::string choices_doc(const std::vector<std::string>& names,
                        const std::vector<std::string>& docs) {
  std::string doc;
  for (std::size_t i = 0; i < names.size(); ++i)
    doc += fmt::format("{}{}: {}", i ? "; " : "", names[i], docs[i]);
  return doc;
}

// "fixed: constant Θ for t_max; A: ...", from the protocol registry.
std::string protocol_doc() {
  std::vector<std::string> summaries;
  for (const auto& e : protocol_registry) summaries.emplace_back(e.summary);
  return choices_doc(protocol_names(), summaries);
}

// "what: name: doc; ...", from a law registry (kernels/law_list.hpp): a law added to the
// registry is documented in `shields params` with no edit here.
template <class Laws>
std::string laws_doc(const std::string& what) {
  return what + ": " + choices_doc(Laws::names(), Laws::docs());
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
  t.push_back(choice("model", "lens", "table", {"table", "exact"},
                     "lens areas of φ: table (fitted tables, within ~1e-13 of the closed form; "
                     "the closed form where a table misses its target) or exact (the closed form "
                     "everywhere; slower)",
                     "docs/model.md §4"));
  t.push_back(measured(choice("model", "fluid_profile", "exponential", kernels::FluidProfiles::names(),
                     laws_doc<kernels::FluidProfiles>("fluid velocity profile"),
                     "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_in_bed", 0.1, "1", 0, 1, false,
                   "smooth_step profile: f inside the bed, as a fraction of v0", "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_phi", 0.5, "1", 0, 1, true,
                   "smooth_step profile: packing fraction φ_c of the step's centre",
                   "docs/model.md"), "all"));
  t.push_back(measured(real("model", "step_width", 0.05, "1", 0, 1, true,
                   "smooth_step profile: width w of the step in φ", "docs/model.md"), "all"));
  t.push_back(measured(choice("model", "drag_law", "linear", kernels::DragLaws::names(),
                     laws_doc<kernels::DragLaws>("drag law"),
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
  t.push_back(measured(real("model", "rest_window", 0.0, "τ_s", 0, inf, false,
                   "rest tested on averages over blocks of this time, a grain's displacement and "
                   "change of velocity over a block against v_thresh and a_thresh (0: at every "
                   "step; for a forcing that keeps grains moving in place)",
                   "docs/protocols.md §6.3"), "all"));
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
                   "F_c / (m_s g') (0: no cohesion); at most 0.02 model.stiffness (100 at the "
                   "default K): a pair at rest overlaps F_c/K of its contact distance and a "
                   "grain pulled by its neighbours in a bed several times that, so F_c/K <= 0.02 "
                   "keeps the overlaps well below the contact distance",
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


// [turbulence] velocity fluctuations of the fluid (off by default; docs/model.md,
// "Turbulent fluctuations").
void add_turbulence_rows(std::vector<ParamSpec>& t) {
  const std::string ref = "docs/model.md#turbulent-fluctuations";
  t.push_back(measured(choice("turbulence", "fluctuations", "off", {"off", "random_walk"},
                     "off: the grains are dragged toward the mean flow u_i (docs/model.md §3); "
                     "random_walk: toward u_i + u'_i, u'_i = σ_i (ξx, ξy) with ξ standard normal, "
                     "drawn per grain and renewed after each eddy lifetime",
                     ref), "all"));
  t.push_back(measured(real("turbulence", "intensity", 0.1, "1", 0, 10, false,
                   "prescribed fluid profiles: turbulence intensity I, σ_i = I u_i (0.1: the "
                   "near-bed streamwise intensity of open-channel flows)",
                   ref), "all"));
  t.push_back(measured(real("turbulence", "eddy_lifetime", 1.0, "tau_s", 0, 1e6, true,
                   "prescribed fluid profiles: lifetime τ_e of an eddy (at least ten steps)",
                   ref), "all"));
  t.push_back(measured(real("turbulence", "stress_factor", 1.0, "1", 0, 100, false,
                   "coupled fluid: c in σ_i = c ℓ_m |du/dy| at the grain (σ² = c² times the "
                   "Reynolds shear stress over ρ_f); the lifetime is ℓ_m/σ_i = 1/(c |du/dy|)",
                   ref), "coupled"));
  t.push_back(measured(real("turbulence", "max_lifetime", 10.0, "tau_s", 0, 1e6, true,
                   "coupled fluid: the longest eddy lifetime, where the shear |du/dy| vanishes "
                   "(at least ten steps)",
                   ref), "coupled"));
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
  // Each protocol's own rows, from its row of the protocol table (model/protocol_table.hpp).
  for (const auto& e : protocol_registry)
    if (e.parameters) e.parameters(t);
}

void output_rows(std::vector<ParamSpec>& t) {
  // [output]
  t.push_back(real("output", "timeseries_interval", 1.0, "tau_s", 0, inf, true,
                   "interval between rows of timeseries.csv", "docs/formats.md"));
  t.push_back(text("output", "timeseries_columns", "",
                   "the columns of timeseries.csv after t, by name (comma- or space-separated, "
                   "or a TOML list of names; 'default' stands for the default ones); empty: the "
                   "default columns",
                   "docs/formats.md"));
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
  t.push_back(ParamSpec{"output", "grain_stress", ParamKind::Bool, false, "-", 0, 0, false,
                        false, {},
                        "also write each grain's force-moment tensor M^i (moment_xx, moment_xy, "
                        "moment_yx, moment_yy) and grain pressure -tr(M^i)/2 in final_state.csv "
                        "and the h5md and vtk trajectory frames",
                        "docs/model.md §5"});
}

}  // namespace

std::vector<ParamSpec> build_parameter_table() {
  std::vector<ParamSpec> t;
  system_rows(t);
  model_rows(t);
  add_fluid_rows(t);
  add_turbulence_rows(t);
  run_rows(t);
  output_rows(t);
  return t;
}

}  // namespace shields
