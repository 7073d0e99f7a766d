#pragma once
// Pair law of the local packing fraction (docs/model.md §4): the lens A(R_si, D_sj/2, r) that
// grain j's disk cuts out of grain i's φ circle, and the lens j's circle sees of i. Table = true:
// the fitted tables of kernels/lens_table.hpp (one sqrt per lens); false: the closed form.
#include <cmath>

#include "shields/kernels/lens.hpp"
#include "shields/kernels/lens_table.hpp"
#include "shields/kernels/pair.hpp"

namespace shields::kernels {

template <bool Table>
struct LensPhi {
  static constexpr unsigned provides = kPhi;
  LensView table[4] = {};  // [si * 2 + sj]: A(R_si, D_sj/2, d)
  double radius[2] = {};                             // R_s, φ-circle radius
  double half_d[2] = {};                             // D_s / 2
  double range2[4] = {};                             // (D_ij + D_l)^2

  // Lens areas (seen by i, seen by j) of a pair within range. For two grains of the same species
  // both circles see the same lens: computed once.
  void areas(const PairGeometry& g, double& ai, double& aj) const {
    if constexpr (Table) {
      ai = table[g.p](g.r2);
      aj = g.si == g.sj ? ai : table[g.sj * 2 + g.si](g.r2);
    } else {
      const double r = std::sqrt(g.r2);
      ai = lens_area(radius[g.si], half_d[g.sj], r);
      aj = g.si == g.sj ? ai : lens_area(radius[g.sj], half_d[g.si], r);
    }
  }

  // The lens area grain i's φ circle sees (kOneSide: φ of one grain over its full row).
  double area_i(const PairGeometry& g) const {
    if constexpr (Table) return table[g.p](g.r2);
    else return lens_area(radius[g.si], half_d[g.sj], std::sqrt(g.r2));
  }

  template <unsigned Need>
  bool evaluate(const PairGeometry& g, PairTerms& t) const {
    if (!(g.r2 < range2[g.p])) return false;
    if constexpr ((Need & kPhi) != 0 && (Need & kOneSide) != 0) t.phi_i = area_i(g);
    else if constexpr ((Need & kPhi) != 0) areas(g, t.phi_i, t.phi_j);
    return true;
  }
};

}  // namespace shields::kernels
