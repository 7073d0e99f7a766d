#pragma once
// Short-range cohesion (docs/model.md, "Cohesion"): a linear attraction between two grains that
// reaches a distance ℓ_ij = λ D_ij beyond contact,
//   F_ij = -F_c n_ij                       r < D_ij (touching: the pull adds to the contact)
//   F_ij = -F_c (1 - (r - D_ij)/ℓ_ij) n_ij  D_ij <= r < D_ij + ℓ_ij
// and zero beyond, with F_c = Bo m_s g' (Bo = model.cohesion, the granular Bond number of a small
// grain) and λ = model.cohesion_range. The force is continuous in r and derives from
//   U = -F_c (ℓ_ij/2 - (r - D_ij))  r < D_ij,   U = -F_c (ℓ_ij - (r - D_ij))² / (2 ℓ_ij)  beyond,
// so energy is conserved. Grain-grain pairs only (the wall does not attract). Off (model.cohesion
// = 0) by default.
#include <cmath>
#include <string_view>

#include "shields/kernels/pair.hpp"

namespace shields::kernels {

struct LinearCohesion {
  static constexpr std::string_view name = "cohesion";
  static constexpr std::string_view doc =
      "linear attraction Bo m_s g' over lambda D_ij beyond contact (model.cohesion, "
      "model.cohesion_range)";
  static constexpr unsigned provides = kForce | kEnergy | kBranch;

  double pull = 0;   // F_c
  double range = 0;  // λ
  double d[4] = {}, reach2[4] = {}, len[4] = {}, inv_len[4] = {}, arm[4] = {};

  // On when the model asks for it (its parameter row, model.cohesion > 0).
  template <class P>
  static bool enabled(const P& params) { return params.real("model.cohesion") > 0; }
  template <class P>
  explicit LinearCohesion(const P& params)
      : LinearCohesion(params.real("model.cohesion"), params.real("model.cohesion_range")) {}
  LinearCohesion(double bond_number, double range_fraction)
      : pull(bond_number), range(range_fraction) {}

  // The per-pair constants for the grains' diameters.
  void set_diameters(const double diameter[2]) {
    for (int si = 0; si < 2; ++si)
      for (int sj = 0; sj < 2; ++sj) {
        const int p = si * 2 + sj;
        d[p] = 0.5 * (diameter[si] + diameter[sj]);
        len[p] = range * d[p];
        inv_len[p] = 1.0 / len[p];
        reach2[p] = (d[p] + len[p]) * (d[p] + len[p]);
        arm[p] = diameter[si] / (diameter[si] + diameter[sj]);
      }
  }
  // The farthest centre distance at which pair p attracts (the neighbour list's cutoff).
  double reach(int p) const { return d[p] + len[p]; }

  // The pull's magnitude at distance r.
  double pull_at(int p, double r) const {
    const double gap = r - d[p];
    return gap <= 0 ? pull : pull * (1.0 - gap * inv_len[p]);
  }
  double energy_at(int p, double r) const {
    const double gap = r - d[p];
    if (gap <= 0) return -pull * (0.5 * len[p] - gap);
    const double left = len[p] - gap;
    return -0.5 * pull * left * left * inv_len[p];
  }

  template <unsigned Need>
  bool evaluate(const PairGeometry& g, PairTerms& t) const {
    if (!(g.r2 < reach2[g.p])) return false;
    const double r = std::sqrt(g.r2);
    if constexpr ((Need & kForce) != 0) {
      const double s = -pull_at(g.p, r) / r;
      t.fx = s * g.dx;
      t.fy = s * g.dy;
    }
    if constexpr ((Need & kEnergy) != 0) t.energy = energy_at(g.p, r);
    if constexpr ((Need & kBranch) != 0) t.arm = arm[g.p];
    return true;
  }
};

}  // namespace shields::kernels
