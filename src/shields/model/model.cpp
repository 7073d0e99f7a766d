#include "shields/model/model.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "shields/base/error.hpp"

namespace shields {

namespace {

// The value of a choice parameter from its table of variants; an unknown choice is an error.
template <class T>
T lookup(const ParamSet& p, const char* name,
         std::initializer_list<std::pair<std::string_view, T>> rows) {
  const std::string& v = p.string(name);
  for (const auto& [key, value] : rows)
    if (v == key) return value;
  throw Error(fmt::format("{} = '{}' is not a known choice", name, v));
}

// The law of a registry (kernels/law_list.hpp) named by a choice parameter.
template <class Registry>
typename Registry::Variant make_law(const ParamSet& p, const char* name) {
  const std::string& v = p.string(name);
  try {
    return Registry::make(v, p);
  } catch (const std::invalid_argument&) {
    throw Error(fmt::format("{} = '{}' is not a known law (known: {})", name, v,
                            fmt::join(Registry::names(), ", ")));
  }
}

// The coupled fluid: properties from s and Ga, and the drag of a sphere of diameter D_i and density
// ratio s on each grain (docs/model.md "Coupled fluid"): the Re -> 0 limit of the Dallavalle law,
// F = m_i (3/4) C_D |w| w / (s D_i) with C_D = 23.04/Re, is B_i = m_i 17.28 ν / (s D_i²), and the
// drag Reynolds number of the Dallavalle law is |w| D_i / ν.
void set_coupled_fluid(Model& m, const ParamSet& p) {
  // (A resolved configuration, as in checkpoints, sets every parameter: only another value than
  // the default is refused.)
  for (const char* derived : {"model.gamma", "model.drag_reynolds"})
    if (p.value(derived) != find_param(derived)->default_value)
      throw Error(fmt::format("{} = {} is derived from fluid.density_ratio and fluid.galileo when "
                              "model.fluid_profile = 'mixing_length'; leave it at its default",
                              derived, format_value(p.value(derived))));
  CoupledFluid& f = m.fluid;
  f.density_ratio = p.real("fluid.density_ratio");
  f.galileo = p.real("fluid.galileo");
  f.grain_density = 4.0 / std::numbers::pi;
  f.density = f.grain_density / f.density_ratio;
  f.viscosity = std::sqrt(f.density_ratio * m.d_ref * m.d_ref * m.d_ref) / f.galileo;
  f.spacing = p.real("fluid.grid_spacing");
  const double cells = std::round(p.real("fluid.height") / f.spacing);
  if (!(cells >= 4 && cells <= 1e6))
    throw Error(fmt::format("fluid.height / fluid.grid_spacing = {} cells: the fluid column needs "
                            "between 4 and 1e6",
                            cells));
  f.cells = static_cast<std::int64_t>(cells);
  f.update_interval = p.integer("fluid.update_interval");
  f.kappa = p.real("fluid.kappa");
  f.phi_max = p.real("fluid.phi_max");
  f.van_driest = p.string("fluid.mixing_length") == "van_driest";
  f.van_driest_a = p.real("fluid.van_driest_a");
  // Drag rates of a sphere, and the Dallavalle law at the fluid's Reynolds scale 1/ν.
  const double reynolds_scale = 1.0 / f.viscosity;
  if (!(reynolds_scale <= 1e6))
    throw Error(fmt::format("fluid.galileo = {}: the grain Reynolds scale 1/ν = {:.4g} exceeds the "
                            "drag law's range (1e6)",
                            f.galileo, reynolds_scale));
  ParamSet drag_params = p;
  drag_params.set("model.drag_reynolds", reynolds_scale);
  m.drag_law = make_law<kernels::DragLaws>(drag_params, "model.drag_law");
  const double rate_ref = 17.28 * f.viscosity / (f.density_ratio * m.d_ref * m.d_ref);
  m.drag_ref = rate_ref * m.m_ref;
  m.gamma = Model::coupled_gamma(f.density_ratio, f.galileo);  // Γ = (B/m) / sqrt(g'/D)
  for (Species& sp : m.species) {
    sp.drag_rate = 17.28 * f.viscosity / (f.density_ratio * sp.diameter * sp.diameter);
    sp.drag = sp.drag_rate * sp.mass;
  }
}

// turbulence.* (docs/model.md "Turbulent fluctuations"), after dt.
void set_turbulence(Model& m, const ParamSet& p) {
  Turbulence& t = m.turbulence;
  t.on = p.string("turbulence.fluctuations") == "random_walk";
  t.intensity = p.real("turbulence.intensity");
  t.lifetime = p.real("turbulence.eddy_lifetime");
  t.stress_factor = p.real("turbulence.stress_factor");
  t.max_lifetime = p.real("turbulence.max_lifetime");
  if (!t.on) return;
  // An eddy is held for whole steps: one shorter than a step is not resolved.
  const double shortest = m.coupled_fluid() ? t.max_lifetime : t.lifetime;
  const char* key = m.coupled_fluid() ? "turbulence.max_lifetime" : "turbulence.eddy_lifetime";
  if (!(shortest >= 10 * m.dt))
    throw Error(fmt::format("{} = {} tau_s is shorter than ten time steps (dt = {:.4g}): an eddy "
                            "is held for whole steps, so its lifetime must be resolved by them",
                            key, shortest, m.dt));
}

}  // namespace

Model Model::from_params(const ParamSet& p) {
  Model m;
  m.n = p.integer("system.n");
  m.width = p.real("system.width");
  m.size_ratio = p.real("system.size_ratio");
  m.large_fraction = p.real("system.large_fraction");
  m.n_large = std::llround(m.large_fraction * static_cast<double>(m.n));
  m.seed = static_cast<std::uint64_t>(p.integer("system.seed"));
  m.initial_fraction = p.real("system.initial_fraction");

  m.theta = p.real("model.theta");
  m.gamma = p.real("model.gamma");
  m.b = p.real("model.b");
  m.stiffness = p.real("model.stiffness");
  m.reference = lookup<ReferenceDiameter>(p, "model.reference_diameter",
                                          {{"small", ReferenceDiameter::Small},
                                           {"mean", ReferenceDiameter::Mean}});
  m.phi_wall = lookup<PhiWall>(p, "model.phi_wall",
                               {{"empty", PhiWall::Empty}, {"exclude", PhiWall::Exclude}});
  m.lens = lookup<Lens>(p, "model.lens", {{"table", Lens::Table}, {"exact", Lens::Exact}});
  m.fluid_profile = make_law<kernels::FluidProfiles>(p, "model.fluid_profile");
  m.drag_law = make_law<kernels::DragLaws>(p, "model.drag_law");
  m.a_thresh = p.real("model.a_thresh");
  m.v_thresh = p.real("model.v_thresh");
  m.rest_window = p.real("model.rest_window");
  m.rep_factor = p.real("model.rep_factor");
  m.friction = p.real("model.friction");
  m.tangential_stiffness_ratio = p.real("model.tangential_stiffness_ratio");
  m.tangential_damping = p.real("model.tangential_damping");
  m.wall_friction = p.string("model.wall_friction") == "coulomb" ? WallFriction::Coulomb
                                                                 : WallFriction::Infinite;
  m.surface_bin = p.real("model.surface_bin");
  m.skin = p.real("run.skin");

  const double n_l = static_cast<double>(m.n_large), n_s = static_cast<double>(m.n - m.n_large);
  m.d_ref = m.reference == ReferenceDiameter::Small
                ? 1.0
                : (n_s * 1.0 + n_l * m.size_ratio) / static_cast<double>(m.n);
  m.m_ref = m.d_ref * m.d_ref;
  m.drag_ref = m.gamma * m.m_ref / std::sqrt(m.d_ref);
  m.collision_time = std::numbers::pi * std::sqrt(1.0 / (2.0 * m.stiffness));
  m.dt = p.real("run.dt_fraction") * m.collision_time;

  const double d_large = m.size_ratio;
  const double diameters[2] = {1.0, d_large};
  for (int s = 0; s < 2; ++s) {
    Species& sp = m.species[s];
    sp.diameter = diameters[s];
    sp.mass = m.m_ref * (sp.diameter / m.d_ref) * (sp.diameter / m.d_ref);
    sp.drag = m.drag_ref * sp.diameter / m.d_ref;
    sp.drag_rate = sp.drag / sp.mass;
    sp.phi_radius = 0.5 * sp.diameter + d_large;
    sp.phi_area = std::numbers::pi * sp.phi_radius * sp.phi_radius;
  }
  m.pair_laws = kernels::OptionalPairLaws::make(p, diameters);
  require_rotation_for_torques(m.pair_laws, m.frictional());
  // A cohesive pair at rest overlaps F_c/K of its contact distance (F_c = Bo m_s g', m_s g' = 1),
  // and a grain pulled by its neighbours in a bed several times that: beyond a few percent the
  // bed is no longer a packing of grains (docs/model.md "Cohesion").
  if (const double bond = p.real("model.cohesion"); bond / m.stiffness > max_cohesion_overlap)
    throw Error(fmt::format(
        "model.cohesion = {}: a cohesive pair at rest overlaps F_c/K = {:.3g} of its contact "
        "distance with model.stiffness = {} (at most {} allowed: a bed's grains, pulled by "
        "several neighbours, would overlap several times that); lower model.cohesion to at most "
        "{:.4g} or raise model.stiffness",
        bond, bond / m.stiffness, m.stiffness, max_cohesion_overlap,
        max_cohesion_overlap * m.stiffness));
  if (m.coupled_fluid()) set_coupled_fluid(m, p);
  set_turbulence(m, p);
  m.phi_tolerance = p.real("model.phi_tolerance");
  if (m.phi_tolerance > 0 && m.phi_wall != PhiWall::Empty)
    throw Error(fmt::format("model.phi_tolerance = {} needs model.phi_wall = 'empty' (its bound "
                            "on the change of φ_i has no wall term)",
                            m.phi_tolerance));
  if (m.phi_tolerance > 0 && m.coupled_fluid())
    throw Error(fmt::format("model.phi_tolerance = {} needs a fluid law u_i = v0 f(φ_i): the "
                            "coupled fluid ('mixing_length') takes u from its column",
                            m.phi_tolerance));
  if (p.real("model.drag_hindrance") > 0 &&
      !(m.coupled_fluid() && std::holds_alternative<kernels::DallavalleDrag>(m.drag_law)))
    throw Error("model.drag_hindrance > 0 needs model.drag_law = 'dallavalle' and "
                "model.fluid_profile = 'mixing_length' (the hindrance uses the fluid column's "
                "solid fraction)");
  m.set_theta(m.theta);

  if (m.gamma == 0 && m.theta != 0)
    throw Error("model.gamma = 0 (no fluid) needs model.theta = 0: the Shields number is B v0 / "
                "(m g') and there is no drag B");
  if (m.width < m.min_width())
    throw Error(fmt::format(
        "system.width = {} is too narrow: with size_ratio = {} and run.skin = {} a grain would "
        "reach its own periodic image; the width must be at least 2 size_ratio + skin = {}",
        m.width, m.size_ratio, m.skin, m.min_width()));
  // Beyond it, a step's displacement of a slow grain is lost to the rounding of x.
  constexpr double max_width = 1e6;
  if (!(m.width <= max_width))
    throw Error(fmt::format("system.width = {} is wider than {:.0e} D_s: positions that large "
                            "round away a slow grain's motion in one step",
                            m.width, max_width));
  check_time_step(m, p.real("run.t_max"));
  return m;
}

void Model::check_time_step(const Model& m, double t_max) {
  // t_c against the gravitational time tau_s = sqrt(D_s/g') = 1: contacts this soft let a grain
  // sink through the one below it under its own weight (overlap m g'/K > D).
  constexpr double max_collision_time = 10.0;
  if (!(m.collision_time <= max_collision_time))
    throw Error(fmt::format(
        "model.stiffness = {}: the collision time t_c = {:.4g} tau_s is {:.3g} times the "
        "gravitational time tau_s = sqrt(D_s/g') (at most {} allowed): contacts this soft do not "
        "hold a grain up against its own weight; raise model.stiffness (default 5000; "
        "docs/model.md gives its convergence)",
        m.stiffness, m.collision_time, m.collision_time, max_collision_time));
  if (!(m.dt > 0) || !std::isfinite(m.dt))
    throw Error(fmt::format("time step dt = {} (run.dt_fraction x t_c) is not a positive number",
                            m.dt));
  if (m.v0 * m.dt > max_fluid_step)
    throw Error(fmt::format(
        "model.theta = {}: the fluid velocity scale v0 = Θ m/B = {:.4g} V_s carries a grain "
        "{:.3g} D_s in one time step dt = {:.4g} tau_s (at most {} D_s): the step cannot resolve "
        "the drag toward the fluid; lower model.theta or run.dt_fraction, or raise model.gamma",
        m.theta, m.v0, m.v0 * m.dt, m.dt, max_fluid_step));
  if (std::isfinite(t_max) && t_max / m.dt > max_run_steps)
    throw Error(fmt::format(
        "time step dt = {:.4g} tau_s (run.dt_fraction x t_c): run.t_max = {} would take {:.3g} "
        "steps, more than {:.0e}; raise run.dt_fraction or lower run.t_max",
        m.dt, t_max, t_max / m.dt, max_run_steps));
  if (m.dt > t_max)
    throw Error(fmt::format(
        "time step dt = {:.4g} tau_s (run.dt_fraction x t_c) is longer than run.t_max = {}: the "
        "run would be a single step; lower run.dt_fraction or raise run.t_max",
        m.dt, t_max));
}

void Model::check_theta(double new_theta, std::string_view what) const {
  if (!std::isfinite(new_theta) || new_theta < 0)
    throw Error(fmt::format("{}: Θ = {} is not a finite number >= 0", what, new_theta));
  if (gamma == 0 && new_theta != 0)
    throw Error(fmt::format("{}: Θ = {} with model.gamma = 0 (no fluid): the Shields number is "
                            "B v0 / (m g') and there is no drag B",
                            what, new_theta));
  const double speed = drive_at(new_theta).v0;
  if (speed * dt > max_fluid_step)
    throw Error(fmt::format(
        "{}: Θ = {}: the fluid velocity scale v0 = Θ m/B = {:.4g} V_s carries a grain {:.3g} D_s "
        "in one time step dt = {:.4g} tau_s (at most {} D_s, the bound of model.theta): the step "
        "cannot resolve the drag toward the fluid",
        what, new_theta, speed, speed * dt, dt, max_fluid_step));
}

Drive Model::drive_at(double new_theta) const {
  Drive d;
  d.theta = new_theta;
  // v0 = Θ m g' / B with g' = 1; without fluid (Γ = 0) there is no fluid velocity.
  d.v0 = drag_ref > 0 ? new_theta * m_ref / drag_ref : 0.0;
  d.fluid_stress = new_theta * fluid.grain_density * d_ref;  // τ = Θ ρ_g g' D
  return d;
}

Drive Model::drive() const { return drive_at(theta); }

void Model::set_theta(double new_theta) {
  const Drive d = drive_at(new_theta);
  theta = d.theta;
  v0 = d.v0;
  fluid.stress = d.fluid_stress;
}

}  // namespace shields
