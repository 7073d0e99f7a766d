#pragma once
// The tangential contact as a pair evaluator of the engine's neighbour loop
// (engine/pair_loop.hpp): the Cundall–Strack law of kernels/tangential.hpp on every touching pair,
// with the pair's spring in a history store indexed by its slot in the current list
// (engine/contact_history.hpp), and the Coulomb wall as a per-grain operator.
#include <cmath>

#include "shields/kernels/contact.hpp"
#include "shields/kernels/pair.hpp"
#include "shields/kernels/tangential.hpp"

namespace shields::kernels {

struct TangentialContact {
  const double* vx = nullptr;  // half-step velocities and spins (the force pass of a step)
  const double* vy = nullptr;
  const double* omega = nullptr;
  TangentialHistory* history = nullptr;  // one entry per list slot
  double dt = 0;  // step the springs advance by; 0: reuse each contact's stored force
  double K = 0;
  double d[4] = {}, d2[4] = {}, arm[4] = {};  // D_ij, D_ij², a_i / r = D_i / (D_i + D_j)
  TangentialLaw law[4];

  // F_t t̂ on i (t̂ = (−n_y, n_x)), the opposite on j, torques −a_i F_t and −a_j F_t. Counts no
  // contact (the normal law does).
  template <class Sink>
  int operator()(const PairGeometry& g, GrainSums& on_i, Sink& out) const {
    TangentialHistory& h = history[g.slot];
    if (!(g.r2 < d2[g.p])) {
      h = {};  // an open contact forgets its spring
      return 0;
    }
    const double r = std::sqrt(g.r2), nx = g.dx / r, ny = g.dy / r;
    const double ai = arm[g.p] * r, aj = r - ai;
    double f = h.force;
    if (dt > 0) {
      const double vt = tangential_velocity(nx, ny, vx[g.i] - vx[g.j], vy[g.i] - vy[g.j],
                                            omega[g.i], ai, omega[g.j], aj);
      const TangentialResult res =
          tangential_step(law[g.p], contact_force(K, d[g.p], r), vt, h.spring, dt);
      h = {res.spring, res.force};
      f = res.force;
    }
    on_i.fx -= f * ny;
    on_i.fy += f * nx;
    on_i.torque -= ai * f;
    out.add_force(g.j, f * ny, -(f * nx));
    out.add_torque(g.j, -(aj * f));
    return 0;
  }
};

// The Coulomb wall for a grain of diameter d at height y < d/2: an immovable partner below,
// n̂ = ŷ, t̂ = −x̂, contact point at y = 0 (branch length y). Updates `h` when dt > 0 and returns
// F_t: the grain feels (−F_t, 0) and the torque −y F_t.
inline double wall_tangential(const TangentialLaw& law, double K, double d, double y, double vx,
                              double vy, double omega, TangentialHistory& h, double dt) {
  if (dt > 0) {
    const double vt = tangential_velocity(0.0, 1.0, vx, vy, omega, y, 0.0, 0.0);
    const TangentialResult res = tangential_step(law, wall_force(K, d, y), vt, h.spring, dt);
    h = {res.spring, res.force};
  }
  return h.force;
}

}  // namespace shields::kernels
