#pragma once
// The force field of a run (docs/model.md §3-§4, "Friction", "Cohesion"): what the laws need that
// does not change while the bed moves, made once from the Model. The species tables, the pair
// laws (the contact, the lens tables of φ, the tangential laws per contact type, the model's
// optional pair laws), the neighbour lists' cutoffs and which parts of the model run. Nothing in
// it changes after construction: the bed state, the integrator's passes and the back ends
// (engine/backend.hpp) read it. OpenMM's System: the description, apart from its execution.
#include <array>

#include "shields/engine/lazy_phi.hpp"
#include "shields/engine/neighbors.hpp"
#include "shields/kernels/contact.hpp"
#include "shields/kernels/lens_phi.hpp"
#include "shields/kernels/lens_table.hpp"
#include "shields/kernels/pair_laws.hpp"
#include "shields/kernels/tangential.hpp"
#include "shields/kernels/wall.hpp"
#include "shields/model/model.hpp"

namespace shields {

struct ForceField {
  ForceField() = default;
  explicit ForceField(const Model& model);

  // Species tables (index: species 0 small, 1 large).
  double mass[2] = {}, inv_mass[2] = {}, drag_rate[2] = {}, drag[2] = {}, diameter[2] = {},
         phi_radius[2] = {}, phi_area[2] = {}, own_area[2] = {};
  double relax[2] = {};  // e^{-(B_i/m_i) dt/2}, the linear drag's O(dt/2)
  double pair_phi2[4] = {};  // (D_ij + D_l)², the φ range of species pair p = s_i * 2 + s_j

  // What runs: φ every step (the fluid law needs it), φ only where it changes
  // (model.phi_tolerance), the coupled fluid column, its hindered drag.
  bool phi_every_step = true, lazy_phi = false, coupled = false, hindered = false;
  // The pair loop sums φ: the fluid law needs it every step and no tolerance defers it.
  bool phi_in_pass() const { return phi_every_step && !lazy_phi; }

  // The pair laws and the wall (a grain law, kernels/grain.hpp; gravity is the Simulation's, which
  // tests may switch off).
  kernels::HarmonicContact contact;
  kernels::WallContact wall;
  // Fast lens areas (kernels/lens_table.hpp), table [s_i * 2 + s_j] for A(R_si, D_sj/2, d);
  // unused with model.lens = "exact" (or SHIELDS_EXACT_LENS at build time), or when a table misses
  // its accuracy target: then the closed form kernels::lens_area.
  std::array<kernels::LensTable, 4> lens_table;
  bool use_lens_table = true;
  // Friction (docs/model.md, "Friction"): off when the model is frictionless.
  bool frictional = false, spin = false, wall_pins = true, wall_coulomb = false;
  kernels::TangentialLaw pair_law[4], wall_law[2];
  double inv_inertia[2] = {}, inertia[2] = {};

  // The lists' cutoffs: the contact list (the farthest law the force pass runs, plus the skin),
  // and the φ list beside it under model.phi_tolerance.
  PairRange range{}, phi_range{};

  // The lens evaluator over the tables (made per pass: its views point into *this).
  template <bool Table>
  kernels::LensPhi<Table> lens_phi() const {
    kernels::LensPhi<Table> lens;
    for (int p = 0; p < 4; ++p) lens.table[p] = lens_table[p].view();
    for (int s = 0; s < 2; ++s) {
      lens.radius[s] = phi_radius[s];
      lens.half_d[s] = 0.5 * diameter[s];
    }
    for (int p = 0; p < 4; ++p) lens.range2[p] = pair_phi2[p];
    return lens;
  }
  LazyPhi::Geometry lazy_geometry() const;
  // φ_i from the lens sum of grain i (docs/model.md §4): (own disk + lenses) / area of its φ
  // circle, the wall region counted as empty or excluded from the area.
  // Inline: the force pass calls it for every grain.
  double normalised_phi(PhiWall wall, double lens_sum, int s, double y) const {
    const double area =
        wall == PhiWall::Empty ? phi_area[s] : kernels::circle_area_above_wall(phi_radius[s], y);
    return (lens_sum + own_area[s]) / area;
  }

 private:
  void setup_lens_tables(Lens lens);
  void setup_friction(const Model& model);
};

}  // namespace shields
