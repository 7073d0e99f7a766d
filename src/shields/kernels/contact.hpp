#pragma once
// Normal contact law (docs/model.md §3): harmonic, undamped, frictionless.
//   grain-grain: F_ij = K (1 - r/D_ij) n_ij for r < D_ij
// The closed forms below are the reference; HarmonicContact is the pair law (kernels/pair.hpp) the
// engine's passes run, for force, energy and force moments alike.
#include <cmath>
#include <cstdint>

#include "shields/kernels/pair.hpp"
#include "shields/kernels/wall.hpp"

namespace shields::kernels {

// Magnitude of the repulsive contact force at centre distance r (zero when apart).
inline double contact_force(double stiffness, double d_ij, double r) {
  return r < d_ij ? stiffness * (1.0 - r / d_ij) : 0.0;
}

// Elastic energy stored in a contact: U = K D_ij / 2 (1 - r/D_ij)^2, so that -dU/dr = F.
inline double contact_energy(double stiffness, double d_ij, double r) {
  if (r >= d_ij) return 0.0;
  double s = 1.0 - r / d_ij;
  return 0.5 * stiffness * d_ij * s * s;
}

// The harmonic normal contact as a pair law (kernels/pair.hpp), per species pair p = s_i * 2 + s_j.
struct HarmonicContact {
  static constexpr unsigned provides = kForce | kEnergy | kBranch | kContact;
  double K = 0;
  double d[4] = {}, d2[4] = {}, inv_d[4] = {};
  double arm[4] = {};  // D_i / (D_i + D_j): the contact point splits the centre line as D_i : D_j

  HarmonicContact() = default;
  HarmonicContact(double stiffness, const double diameter[2]) : K(stiffness) {
    for (int si = 0; si < 2; ++si)
      for (int sj = 0; sj < 2; ++sj) {
        const int p = si * 2 + sj;
        d[p] = 0.5 * (diameter[si] + diameter[sj]);
        d2[p] = d[p] * d[p];
        inv_d[p] = 1.0 / d[p];
        arm[p] = diameter[si] / (diameter[si] + diameter[sj]);
      }
  }

  bool touching(const PairGeometry& g) const { return g.r2 < d2[g.p]; }
  // F on i = scale (dx, dy) for a touching pair: K (1 - r/D_ij) / r.
  double scale(const PairGeometry& g) const { return K * (1.0 / std::sqrt(g.r2) - inv_d[g.p]); }

  template <unsigned Need>
  bool evaluate(const PairGeometry& g, PairTerms& t) const {
    if (!touching(g)) return false;
    if constexpr ((Need & kForce) != 0) {
      const double f = scale(g);
      t.fx = f * g.dx;
      t.fy = f * g.dy;
    }
    if constexpr ((Need & kEnergy) != 0) t.energy = contact_energy(K, d[g.p], std::sqrt(g.r2));
    if constexpr ((Need & kBranch) != 0) t.arm = arm[g.p];
    return true;
  }
};

}  // namespace shields::kernels
