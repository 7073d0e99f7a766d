#pragma once
// Model: the validated parameters of one simulation and the quantities derived from them
// (docs/model.md §2). Units: lengths D_s, masses m_s, accelerations g'; time tau_s = sqrt(D_s/g').
#include <array>
#include <string_view>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <variant>

#include "shields/base/error.hpp"
#include "shields/kernels/drag.hpp"
#include "shields/kernels/fluid.hpp"
#include "shields/kernels/pair_laws.hpp"
#include "shields/model/params.hpp"

namespace shields {

enum class ReferenceDiameter { Small, Mean };
enum class PhiWall { Empty, Exclude };
enum class WallFriction { Infinite, Coulomb };
enum class Lens { Table, Exact };

inline constexpr int small_species = 0;
inline constexpr int large_species = 1;

struct Species {
  double diameter;    // D_i
  double mass;        // m_i = m (D_i/D)^2
  double drag;        // B_i = B (D_i/D)
  double drag_rate;   // B_i / m_i
  double phi_radius;  // R_i = D_i/2 + D_l, radius of the packing-fraction circle
  double phi_area;    // pi R_i^2
};

// The coupled fluid (model.fluid_profile = "mixing_length", docs/model.md "Coupled fluid"), in
// model units (D_s = m_s = g' = 1; ρ_g = m_s / (π D_s²/4), per unit thickness as the grains).
struct CoupledFluid {
  double density_ratio = 0;  // s = ρ_g / ρ_f
  double galileo = 0;        // Ga = sqrt((s - 1) g D³) / ν = sqrt(s g' D³) / ν
  double grain_density = 0;  // ρ_g
  double density = 0;        // ρ_f
  double viscosity = 0;      // ν
  double stress = 0;        // τ = Θ (ρ_g - ρ_f) g D = Θ ρ_g g' D
  double spacing = 0;        // fluid.grid_spacing
  std::int64_t cells = 0;    // round(fluid.height / fluid.grid_spacing)
  std::int64_t update_interval = 1;
  double kappa = 0.41, phi_max = 0.84;
  bool van_driest = false;
  double van_driest_a = 26;
};

// Turbulent velocity fluctuations (turbulence.fluctuations = "random_walk", docs/model.md
// "Turbulent fluctuations"): grain i is dragged toward u_i x̂ + σ_i ξ_i, ξ_i a pair of standard
// normal numbers renewed after each eddy lifetime (engine/eddies.hpp). Prescribed fluid
// profiles: σ_i = I u_i and the lifetime τ_e; the coupled fluid: σ_i = c ℓ_m |du/dy| at the grain
// and the lifetime ℓ_m/σ_i = 1/(c |du/dy|), at most max_lifetime.
struct Turbulence {
  bool on = false;
  double intensity = 0;      // I
  double lifetime = 0;       // τ_e, tau_s
  double stress_factor = 1;  // c
  double max_lifetime = 0;   // tau_s
};

// What a run drives the bed with (docs/model.md §2): the Shields number Θ, the fluid velocity
// scale v0 = Θ m g' / B and the coupled fluid's stress τ = Θ ρ_g g' D. Protocols change it during
// a run (Simulation::set_theta, Simulation::drive()); the Model stays as configured.
struct Drive {
  double theta = 0;
  double v0 = 0;
  double fluid_stress = 0;
};

struct Model {
  // [system]
  std::int64_t n = 0;
  std::int64_t n_large = 0;
  double width = 0;
  double size_ratio = 0;
  double large_fraction = 0;
  std::uint64_t seed = 0;
  double initial_fraction = 0;
  // [model]
  double theta = 0;
  double gamma = 0;
  double b = 0;
  double stiffness = 0;
  ReferenceDiameter reference = ReferenceDiameter::Small;
  PhiWall phi_wall = PhiWall::Empty;
  // φ_i re-evaluated only when its bound passes this (0: every step; docs/model.md §4).
  double phi_tolerance = 0;
  Lens lens = Lens::Table;  // the lens areas of φ: fitted tables or the closed form (model.lens)
  kernels::FluidProfile fluid_profile;  // registry kernels/fluid.hpp (model.fluid_profile)
  kernels::DragLaw drag_law;           // registry kernels/drag.hpp (model.drag_law)
  double a_thresh = 0;
  double v_thresh = 0;
  // The test of rest over blocks of this time (τ_s; 0: at every step; run/rest_window.hpp).
  double rest_window = 0;
  double rep_factor = 1;
  // tangential friction and rotation (docs/model.md, "Friction")
  double friction = 0;                          // μ
  double tangential_stiffness_ratio = 1.0 / 3;  // k_t / k_n
  double tangential_damping = 0;                // damping ratio ζ_t
  WallFriction wall_friction = WallFriction::Infinite;
  // The optional pair laws the parameters switch on (registry kernels/pair_laws.hpp: cohesion).
  kernels::PairLawSet pair_laws;
  CoupledFluid fluid;  // used when fluid_profile is mixing_length
  Turbulence turbulence;
  double surface_bin = 1;  // layer height of the surface search y_surf (model.surface_bin), D_s
  // derived
  double d_ref = 1;           // reference diameter D
  double m_ref = 1;           // m = m_s (D/D_s)^2
  double drag_ref = 0;        // B = Γ m sqrt(g'/D)
  double v0 = 0;             // v0 = Θ m g' / B
  double collision_time = 0;  // t_c = pi sqrt(m_s D_s / (2K))
  double dt = 0;
  double skin = 0;
  std::array<Species, 2> species{};

  static Model from_params(const ParamSet& params);
  // The most steps a run bounded by t_max may take (README "Failure behaviour").
  static constexpr double max_run_steps = 1e12;
  // The farthest the fluid velocity scale v0 may carry a grain in one step, in D_s.
  static constexpr double max_fluid_step = 1.0;
  // A grain moving farther than this in one step (in D_s) is a numerical blow-up (exit 4).
  static constexpr double max_grain_step = 1.0;
  // Refuses a time step that cannot resolve the run: a collision time far longer than the
  // gravitational time, a fluid velocity scale carrying a grain more than max_fluid_step per step,
  // dt > t_max, or more than max_run_steps steps to t_max (shields::Error saying which).
  static void check_time_step(const Model& m, double t_max);
  // A Θ a run is driven at after its start (a run.theta_schedule entry, a schedule function's
  // value): the bounds model.theta has, a finite number >= 0, none without fluid (Γ = 0), and a
  // fluid velocity scale v0 = Θ m/B that carries a grain at most max_fluid_step per step.
  // Throws shields::Error "WHAT: Θ = ...: why".
  void check_theta(double new_theta, std::string_view what) const;
  // The rest overlap F_c/K (a fraction of the contact distance) that model.cohesion may give at
  // most (docs/model.md "Cohesion").
  static constexpr double max_cohesion_overlap = 0.02;

  // Sets the configured Θ, and the fluid velocity scale v0 (the coupled fluid's stress τ) with it:
  // a model at another Θ, made before a run. During a run Θ changes in the Simulation's Drive.
  void set_theta(double new_theta);
  // The drive at Θ (Drive below); drive() at the configured Θ.
  struct Drive drive_at(double theta) const;
  struct Drive drive() const;
  // Particle Reynolds number Re_p = rep_factor Θ / Γ² (docs/model.md §2), here and for the analysis.
  static double particle_reynolds(double rep_factor, double theta, double gamma) {
    return rep_factor * theta / (gamma * gamma);
  }
  // At the configured Θ (a run: particle_reynolds with Simulation::theta()).
  double reynolds() const { return particle_reynolds(rep_factor, theta, gamma); }
  // Γ of the coupled fluid: the Stokes drag rate of a sphere, 17.28 ν / (s D²), in units of
  // sqrt(g'/D), with ν = sqrt(s D³) / Ga (D cancels): 17.28 / (Ga sqrt(s)).
  static double coupled_gamma(double density_ratio, double galileo) {
    return 17.28 / (galileo * std::sqrt(density_ratio));
  }
  // Largest distance at which two grains interact through φ: D_ij + D_l for the pair.
  double phi_range(int si, int sj) const {
    return 0.5 * (species[si].diameter + species[sj].diameter) + species[large_species].diameter;
  }
  double largest_diameter() const { return species[large_species].diameter; }
  // Smallest width the periodic pair search allows: the largest list cutoff, the φ range of two
  // large grains plus the skin, so that no grain reaches its own image and each pair has at most
  // two images in reach (engine/neighbors.hpp); it is above 2 D_l, so a pair touches through one
  // image at most. Below twice this width the list stores each pair's images.
  double min_width() const { return 2.0 * largest_diameter() + skin; }
  // Whether contacts carry tangential forces (and the grains rotate).
  bool frictional() const { return friction > 0; }
  bool needs_phi_every_step() const {
    return std::visit([](const auto& f) { return f.needs_phi(); }, fluid_profile);
  }
  // Whether the fluid is the two-way coupled column (engine/fluid_column.hpp).
  bool coupled_fluid() const {
    return std::holds_alternative<kernels::MixingLengthProfile>(fluid_profile);
  }
  // The fluid profile f(φ) of the model's law (NaN for the coupled fluid, which has none).
  double fluid_f(double phi) const {
    return std::visit(
        [phi](const auto& f) {
          if constexpr (kernels::is_coupled_fluid<std::decay_t<decltype(f)>>) return std::nan("");
          else return f(phi);
        },
        fluid_profile);
  }
};

// Refuses an optional pair law of the model that gives torques (provides kernels::kTorque) where
// the grains do not rotate: the engine keeps torques and spins only with friction (model.friction
// > 0, engine/friction.cpp), so such a law runs only beside it (docs/model.md, "The pair-law
// contract"). Throws shields::Error naming the law.
template <class... Laws>
void require_rotation_for_torques(const std::tuple<std::optional<Laws>...>& laws, bool rotates) {
  std::string refused;
  std::apply(
      [&](const auto&... law) {
        auto check = [&](const auto& l) {
          using L = std::decay_t<decltype(*l)>;
          if constexpr ((L::provides & kernels::kTorque) != 0)
            if (l && !rotates && refused.empty()) refused = L::name;
        };
        (check(law), ...);
      },
      laws);
  if (!refused.empty())
    throw Error("the pair law '" + refused + "' gives torques, but the grains rotate only with "
                "friction: set model.friction > 0, or switch the law off");
}

}  // namespace shields
