#include "shields/run/observers.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "shields/base/error.hpp"
#include "shields/model/options.hpp"

namespace shields {

namespace {

std::size_t bin_index(double y, double bin) {
  return y <= 0 ? 0 : static_cast<std::size_t>(y / bin);
}

}  // namespace

double surface_height(const std::vector<double>& y, const std::vector<double>& phi, double bin) {
  if (y.empty()) return 0.0;
  const std::size_t nb = bin_index(*std::max_element(y.begin(), y.end()), bin) + 2;
  std::vector<double> sum(nb, 0.0);
  std::vector<int> count(nb, 0);
  for (std::size_t i = 0; i < y.size(); ++i) {
    const std::size_t k = bin_index(y[i], bin);
    sum[k] += phi[i];
    ++count[k];
  }
  std::vector<double> mean(nb, 0.0);  // empty layers count as φ = 0
  for (std::size_t k = 0; k < nb; ++k) mean[k] = count[k] ? sum[k] / count[k] : 0.0;
  const std::size_t densest =
      static_cast<std::size_t>(std::max_element(mean.begin(), mean.end()) - mean.begin());
  if (mean[densest] < 0.5) return 0.0;
  for (std::size_t k = densest + 1; k < nb; ++k) {
    if (mean[k] < 0.5) {
      const double y0 = (static_cast<double>(k) - 0.5) * bin, y1 = y0 + bin;
      const double f = (mean[k - 1] - 0.5) / (mean[k - 1] - mean[k]);
      return y0 + f * (y1 - y0);
    }
  }
  return static_cast<double>(nb) * bin;
}

double surface_height(Simulation& sim) {
  return surface_height(sim.state().y, sim.phi(), sim.model().surface_bin);
}

Profile measure_profile(Simulation& sim, double bin) {
  const auto& phi = sim.phi();
  const auto& u = sim.fluid_velocity();
  const State& s = sim.state();
  const Model& m = sim.model();
  const auto moments = sim.grain_moments();
  Profile p;
  p.time = sim.time();
  p.theta = sim.theta();
  p.surface_height = surface_height(s.y, phi, m.surface_bin);
  p.spin = m.frictional();
  p.coupled = m.coupled_fluid();
  check_positive(bin, {"bin", "output.profile_bin"});
  const double y_top = *std::max_element(s.y.begin(), s.y.end());
  if (!(y_top / bin < max_profile_bins))
    throw OptionError(fmt::format("bin (output.profile_bin) = {}: the bed's {} D_s would need more "
                                  "than {} bins; give a larger bin",
                                  bin, y_top, max_profile_bins));
  const std::size_t nb = bin_index(y_top, bin) + 1;
  p.layers.assign(nb, ProfileLayer{});
  for (std::size_t i = 0; i < s.size(); ++i) {
    ProfileLayer& L = p.layers[bin_index(s.y[i], bin)];
    const Species& sp = m.species[s.species[i]];
    const auto& M = moments[i];
    ++L.count;
    L.phi += phi[i];
    L.fluid_velocity += u[i];
    L.grain_velocity += s.vx[i];
    L.angular_velocity += s.omega[i];
    L.fluid_force += sim.drag_force_x(i);
    L.pressure += -0.5 * (M[0] + M[3]);
    // Σ_contacts F ⊗ branch = r_i M^i; compression positive.
    const double r_i = 0.5 * sp.diameter;
    L.stress_xx += -r_i * M[0];
    L.stress_yy += -r_i * M[3];
    L.stress_xy += -r_i * M[1];
  }
  const double area = bin * s.width;
  for (std::size_t k = 0; k < nb; ++k) {
    ProfileLayer& L = p.layers[k];
    L.y = (static_cast<double>(k) + 0.5) * bin;
    L.stress_xx /= area;
    L.stress_yy /= area;
    L.stress_xy /= area;
    if (const FluidColumn* f = sim.fluid_column()) {
      L.fluid_u = f->velocity(L.y);
      L.fluid_stress = f->fluid_stress_at(L.y);
      L.grain_stress = f->grain_stress_at(L.y);
    }
    if (L.count) {
      const double c = static_cast<double>(L.count);
      L.phi /= c;
      L.fluid_velocity /= c;
      L.grain_velocity /= c;
      L.angular_velocity /= c;
      L.fluid_force /= c;
      L.pressure /= c;
    }
  }
  return p;
}

std::string profile_csv_rows(const Profile& p, std::int64_t snapshot, bool header) {
  std::string out;
  if (header)
    out += "snapshot,t,theta,y,depth,count,phi,fluid_velocity,grain_velocity,fluid_force,pressure,"
           "stress_xx,stress_yy";
  if (header) out += std::string(p.spin ? ",angular_velocity" : "") +
                     (p.coupled ? ",fluid_u,fluid_stress,grain_stress,stress_xy\n" : "\n");
  for (const auto& L : p.layers) {
    require_finite({p.time, p.theta, L.y, p.surface_height, L.phi, L.fluid_velocity,
                    L.grain_velocity, L.fluid_force, L.pressure, L.stress_xx, L.stress_yy,
                    L.angular_velocity, L.fluid_u, L.fluid_stress, L.grain_stress, L.stress_xy},
                   [&] { return fmt::format("profiles.csv (t = {}, layer y = {})", p.time, L.y); });
    // The means over a layer's grains have no value in an empty layer: empty fields there (not
    // zeros, which plots would draw as a fluid at rest); its stresses are a true zero.
    const auto mean_of = [&](double v) { return L.count ? fmt::format("{:.17g}", v) : ""; };
    out += fmt::format("{},{:.17g},{:.17g},{:.17g},{:.17g},{},{},{},{},{},{},{:.17g},{:.17g}",
                       snapshot, p.time, p.theta, L.y, p.surface_height - L.y, L.count,
                       mean_of(L.phi), mean_of(L.fluid_velocity), mean_of(L.grain_velocity),
                       mean_of(L.fluid_force), mean_of(L.pressure), L.stress_xx, L.stress_yy);
    if (p.spin) out += "," + mean_of(L.angular_velocity);
    if (p.coupled)
      out += fmt::format(",{:.17g},{:.17g},{:.17g},{:.17g}", L.fluid_u, L.fluid_stress,
                         L.grain_stress, L.stress_xy);
    out += "\n";
  }
  return out;
}

double transport_rate(const Simulation& sim) {
  const State& s = sim.state();
  double q = 0;
  for (std::size_t i = 0; i < s.size(); ++i) q += sim.model().species[s.species[i]].mass * s.vx[i];
  return q / s.width;
}

double dimensionless_transport_rate(const Model& m, double q) {
  const double D = m.d_ref, rho_g = 4.0 / std::numbers::pi;  // m_s / (π D_s²/4)
  return q / (rho_g * std::sqrt(m.fluid.density_ratio * D * D * D));
}

double failure_depth(Simulation& sim, double a_thresh) {
  const double y_surf = surface_height(sim);
  return failure_depth(sim.state().y, sim.accel2(), y_surf, a_thresh);
}

double failure_depth(const std::vector<double>& y, const std::vector<double>& a2, double y_surf,
                     double a_thresh) {
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < y.size(); ++i)
    if (a2[i] > a_thresh * a_thresh) sum += y_surf - y[i], ++count;
  return count ? sum / count : std::nan("");
}

}  // namespace shields
