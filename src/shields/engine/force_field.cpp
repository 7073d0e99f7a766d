// The force field of a run (engine/force_field.hpp): the tables and laws made from the Model.
#include "shields/engine/force_field.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>
#include <variant>


namespace shields {

ForceField::ForceField(const Model& model) {
  phi_every_step = model.needs_phi_every_step();
  lazy_phi = phi_every_step && model.phi_tolerance > 0;
  for (int s = 0; s < 2; ++s) {
    const Species& sp = model.species[s];
    mass[s] = sp.mass;
    inv_mass[s] = 1.0 / sp.mass;
    drag_rate[s] = sp.drag_rate;
    drag[s] = sp.drag;
    relax[s] = std::exp(-sp.drag_rate * 0.5 * model.dt);
    diameter[s] = sp.diameter;
    phi_radius[s] = sp.phi_radius;
    phi_area[s] = sp.phi_area;
    own_area[s] = 0.25 * std::numbers::pi * sp.diameter * sp.diameter;
  }
  contact = kernels::HarmonicContact(model.stiffness, diameter);
  wall.K = model.stiffness;
  for (int s = 0; s < 2; ++s) wall.d[s] = diameter[s];
  double largest = 0, largest_phi = 0;
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj) {
      const int p = si * 2 + sj;
      const double phi_cut_range = model.phi_range(si, sj);
      pair_phi2[p] = phi_cut_range * phi_cut_range;
      // The list reaches the farthest law: φ's range where the pass sums φ, else the contact or
      // an optional law's reach (cohesion: model.cohesion_range caps it at the φ range).
      double reach = contact.d[p];
      std::apply(
          [&](const auto&... law) {
            ((law ? void(reach = std::max(reach, law->reach(p))) : void()), ...);
          },
          model.pair_laws);
      const double cut = (phi_in_pass() ? std::max(phi_cut_range, reach) : reach) + model.skin;
      range.cutoff2[p] = cut * cut;
      largest = std::max(largest, cut);
      const double phi_cut = phi_cut_range + model.skin;
      phi_range.cutoff2[p] = phi_cut * phi_cut;
      largest_phi = std::max(largest_phi, phi_cut);
    }
  // With the φ list beside the contact list both are built from one sort, by the larger cells.
  range.cell_size = lazy_phi ? largest_phi : largest;
  phi_range.cell_size = largest_phi;
  setup_lens_tables(model.lens);
  setup_friction(model);
  coupled = model.coupled_fluid();
  std::visit(
      [this](const auto& law) {
        if constexpr (requires { law.hindrance_exponent; })
          hindered = coupled && law.hindrance_exponent != 0;
      },
      model.drag_law);
}

void ForceField::setup_lens_tables(Lens lens) {
#ifdef SHIELDS_EXACT_LENS
  use_lens_table = false;
#else
  use_lens_table = lens == Lens::Table;
#endif
  if (!use_lens_table) return;
  for (int si = 0; si < 2; ++si)
    for (int sj = 0; sj < 2; ++sj) {
      const double R = phi_radius[si], r = 0.5 * diameter[sj];
      kernels::LensTable& t = lens_table[si * 2 + sj];
      t = kernels::LensTable::cached(R, r);
      // The fit reaches ~2e-16 of the small circle's area for any sizes tried; should it not,
      // the closed form is used (docs/model.md §4 asks for 1e-9 of φ; the tests assume ~1e-14).
      const double small = std::min(R, r);
      if (t.max_fit_error() > 1e-14 * std::numbers::pi * small * small) use_lens_table = false;
    }
}

void ForceField::setup_friction(const Model& model) {
  frictional = model.frictional();
  wall_coulomb = model.wall_friction == WallFriction::Coulomb;
  wall_pins = !wall_coulomb;
  spin = frictional || wall_coulomb;
  const double K = model.stiffness, ratio = model.tangential_stiffness_ratio;
  for (int s = 0; s < 2; ++s) {
    inertia[s] = kernels::disk_inertia(mass[s], diameter[s]);
    inv_inertia[s] = 1.0 / inertia[s];
  }
  for (int si = 0; si < 2; ++si) {
    for (int sj = 0; sj < 2; ++sj) {
      const int p = si * 2 + sj;
      // Normal stiffness K / D_ij (F = K (1 - r/D_ij)); a disk touched at its rim has
      // 1/m + (d/2)²/I = 3/m.
      const double kt = ratio * K / contact.d[p];
      const double inv_mt = 3.0 * inv_mass[si] + 3.0 * inv_mass[sj];
      pair_law[p] = {kt, kernels::tangential_damping(model.tangential_damping, kt, inv_mt),
                     model.friction};
    }
    // The wall: normal stiffness 2K / D_i (F = K (1 - 2y/D_i)), an immovable partner.
    const double kt = ratio * 2.0 * K / diameter[si];
    wall_law[si] = {kt,
                    kernels::tangential_damping(model.tangential_damping, kt, 3.0 * inv_mass[si]),
                    model.friction};
  }
}

LazyPhi::Geometry ForceField::lazy_geometry() const {
  LazyPhi::Geometry g;
  g.tables = lens_phi<true>();
  g.exact = lens_phi<false>();
  g.use_tables = use_lens_table;
  for (int s = 0; s < 2; ++s) {
    g.phi_area[s] = phi_area[s];
    g.own_area[s] = own_area[s];
  }
  return g;
}

}  // namespace shields
