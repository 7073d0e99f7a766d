#pragma once
// Normal contact law (docs/model.md §3): harmonic, undamped, frictionless.
//   grain-grain: F_ij = K (1 - r/D_ij) n_ij for r < D_ij
// The closed forms below are the reference; HarmonicContact is the pair evaluator the engine's
// neighbour loop runs (engine/pair_loop.hpp), for force, energy and force moments alike.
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

// Pair evaluator of the harmonic normal contact, per species pair p = s_i * 2 + s_j.
struct HarmonicContact {
  double K = 0;
  double d[4] = {}, d2[4] = {}, inv_d[4] = {};

  HarmonicContact() = default;
  HarmonicContact(double stiffness, const double diameter[2]) : K(stiffness) {
    for (int si = 0; si < 2; ++si)
      for (int sj = 0; sj < 2; ++sj) {
        const int p = si * 2 + sj;
        d[p] = 0.5 * (diameter[si] + diameter[sj]);
        d2[p] = d[p] * d[p];
        inv_d[p] = 1.0 / d[p];
      }
  }

  bool touching(const PairGeometry& g) const { return g.r2 < d2[g.p]; }
  // F on i = scale (dx, dy) for a touching pair: K (1 - r/D_ij) / r.
  double scale(const PairGeometry& g) const { return K * (1.0 / std::sqrt(g.r2) - inv_d[g.p]); }
  double energy(const PairGeometry& g) const {
    return contact_energy(K, d[g.p], std::sqrt(g.r2));
  }

  // The force pass: adds F to i and -F to j, counts the contact.
  template <class Sink>
  int operator()(const PairGeometry& g, GrainSums& on_i, Sink& out) const {
    if (!touching(g)) return 0;
    const double f = scale(g);
    on_i.fx += f * g.dx;
    on_i.fy += f * g.dy;
    out.add_force(g.j, -(f * g.dx), -(f * g.dy));
    return 1;
  }
};

}  // namespace shields::kernels
