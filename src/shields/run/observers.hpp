#pragma once
// Observers of a bed (docs/model.md §5): surface height, layer profiles, failure depth.
#include <string>
#include <vector>

#include "shields/engine/simulation.hpp"

namespace shields {

// Height at which the layer-averaged φ_i (bins of height `bin`, grains binned by centre) falls
// through 0.5, scanning upward from the densest layer; linear interpolation between bin centres.
// 0 when no layer reaches 0.5 (no bed).
double surface_height(const std::vector<double>& y, const std::vector<double>& phi, double bin);
// The same for a simulation, in layers of its model's surface_bin.
double surface_height(Simulation& sim);

struct ProfileLayer {
  double y = 0;             // bin centre
  std::int64_t count = 0;   // grains with centre in the bin
  double phi = 0;           // mean φ_i
  double fluid_velocity = 0;  // mean v0 f(φ_i)
  double grain_velocity = 0;  // mean v_x
  double fluid_force = 0;     // mean B_i (v0 f(φ_i) - v_x,i)
  double pressure = 0;        // mean grain pressure -tr(M^i)/2 (force units, compression > 0)
  double stress_xx = 0, stress_yy = 0;  // Love-Weber stress of the layer, compression > 0
  double angular_velocity = 0;          // mean ω_i (frictional runs)
  // Coupled fluid (columns of runs with fluid_profile = mixing_length): the column's u and fluid
  // shear stress at the layer centre, the grain-borne stress (drag taken by the grains above),
  // and the Love-Weber contact shear stress of the layer, −Σ F_x b_y / (W h).
  double fluid_u = 0, fluid_stress = 0, grain_stress = 0, stress_xy = 0;
};

struct Profile {
  double time = 0, theta = 0, surface_height = 0;
  bool spin = false;  // frictional run: the CSV has an angular_velocity column
  bool coupled = false;  // coupled fluid: fluid_u, fluid_stress, grain_stress, stress_xy columns
  std::vector<ProfileLayer> layers;
};

// `bin` > 0 and finite, and at most max_profile_bins bins up to the highest grain (OptionError).
inline constexpr double max_profile_bins = 1e7;
Profile measure_profile(Simulation& sim, double bin);

// CSV: one row per layer and snapshot (tidy). `header` writes the column names first.
std::string profile_csv_rows(const Profile& p, std::int64_t snapshot, bool header);

// Transport rate q = Σ m_i v_x,i / W (grain momentum per unit width, m_s V_s / D_s).
double transport_rate(const Simulation& sim);
// q* = q / (ρ_g sqrt((s - 1) g D³)) = q / (ρ_g sqrt(s g' D³)), s = fluid.density_ratio.
double dimensionless_transport_rate(const Model& m, double q);

// Mean depth y_surf - y_i of the grains whose |a_i| exceeds a_thresh now; NaN when there are none.
double failure_depth(Simulation& sim, double a_thresh);
// The same from heights y_i, squared accelerations a2_i and the surface height.
double failure_depth(const std::vector<double>& y, const std::vector<double>& a2, double y_surf,
                     double a_thresh);

}  // namespace shields
