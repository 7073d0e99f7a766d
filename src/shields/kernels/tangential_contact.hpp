#pragma once
// The tangential contact as a pair law (kernels/pair.hpp): the Cundall–Strack law of
// kernels/tangential.hpp on every touching pair, with the pair's spring in a history store indexed by its slot in the current list
// (engine/contact_history.hpp), and the Coulomb wall as a grain law (kernels/grain.hpp),
// CoulombWall, its spring per grain.
#include <cmath>

#include "shields/kernels/contact.hpp"
#include "shields/kernels/grain.hpp"
#include "shields/kernels/pair.hpp"
#include "shields/kernels/tangential.hpp"

namespace shields::kernels {

struct TangentialContact {
  static constexpr unsigned provides = kForce | kTorque | kEnergy | kBranch;
  const double* vx = nullptr;  // half-step velocities and spins (the force pass of a step)
  const double* vy = nullptr;
  const double* omega = nullptr;
  const TangentialHistory* history = nullptr;  // one entry per list slot
  // The same store, writable: set for the force pass of a step (kAdvance) alone, which advances
  // the springs; null in the passes that only read them.
  TangentialHistory* advance = nullptr;
  double dt = 0;  // step the springs advance by; 0: reuse each contact's stored force
  double K = 0;
  double d[4] = {}, d2[4] = {}, arm[4] = {};  // D_ij, D_ij², a_i / r = D_i / (D_i + D_j)
  TangentialLaw law[4];

  // F_t t̂ on i (t̂ = (−n_y, n_x)), the opposite on j, torques −a_i F_t and −a_j F_t, the spring's
  // energy ½ k_t ξ². Counts no contact (the normal law does). With kAdvance (the force pass of
  // the engine) an open contact forgets its spring, and with dt > 0 the spring advances.
  template <unsigned Need>
  bool evaluate(const PairGeometry& g, PairTerms& t) const {
    // The force pass reads the spring through the store it writes (one pointer, as the others read).
    const TangentialHistory* store;
    if constexpr ((Need & kAdvance) != 0) store = advance;
    else store = history;
    const TangentialHistory& h = store[g.slot];
    if (!(g.r2 < d2[g.p])) {
      if constexpr ((Need & kAdvance) != 0) advance[g.slot] = {};
      return false;
    }
    if constexpr ((Need & kEnergy) != 0) t.energy = tangential_energy(law[g.p], h.spring);
    if constexpr ((Need & (kForce | kBranch)) != 0) {
      const double r = std::sqrt(g.r2), nx = g.dx / r, ny = g.dy / r;
      const double ai = arm[g.p] * r, aj = r - ai;
      double f = h.force;
      if constexpr ((Need & kAdvance) != 0) {
        if (dt > 0) {
          const double vt = tangential_velocity(nx, ny, vx[g.i] - vx[g.j], vy[g.i] - vy[g.j],
                                                omega[g.i], ai, omega[g.j], aj);
          const TangentialResult res =
              tangential_step(law[g.p], contact_force(K, d[g.p], r), vt, h.spring, dt);
          advance[g.slot] = {res.spring, res.force};
          f = res.force;
        }
      }
      t.fx = -(f * ny);
      t.fy = f * nx;
      t.torque_i = -(ai * f);
      t.torque_j = -(aj * f);
      t.arm = arm[g.p];
    }
    return true;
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

// The Coulomb wall (model.wall_friction = "coulomb") as a grain law: wall_tangential on every
// grain touching the wall, with the grain's spring in a history store indexed by the grain. The
// force (−F_t, 0) and the torque −y F_t act at the contact point y = 0 (branch (0, −y)); the
// spring's energy ½ k_t ξ². As the pair law: the force pass of a step (kAdvance) writes the springs
// through `advance` (a grain off the wall forgets its spring; with dt > 0 the spring advances),
// every other pass reads `history`. Counts no contact (the wall's normal law does).
struct CoulombWall {
  static constexpr unsigned provides = kForceX | kTorque | kEnergy | kBranch;
  const double* vx = nullptr;  // half-step velocities and spins (the force pass of a step)
  const double* vy = nullptr;
  const double* omega = nullptr;
  const TangentialHistory* history = nullptr;  // one entry per grain
  TangentialHistory* advance = nullptr;        // the same store, writable: the force pass alone
  double dt = 0;  // step the springs advance by; 0: reuse each grain's stored force
  double K = 0;
  double d[2] = {};  // diameter per species
  TangentialLaw law[2];

  template <unsigned Need>
  bool evaluate(const GrainGeometry& g, GrainTerms& t) const {
    if (!touches_wall(d[g.s], g.y)) {
      if constexpr ((Need & kAdvance) != 0) advance[g.i] = {};
      return false;
    }
    const TangentialHistory* store;
    if constexpr ((Need & kAdvance) != 0) store = advance;
    else store = history;
    if constexpr ((Need & kEnergy) != 0) t.energy = tangential_energy(law[g.s], store[g.i].spring);
    if constexpr ((Need & (kForce | kBranch)) != 0) {
      double f = store[g.i].force;
      if constexpr ((Need & kAdvance) != 0)
        f = wall_tangential(law[g.s], K, d[g.s], g.y, vx[g.i], vy[g.i], omega[g.i], advance[g.i],
                            dt);
      t.fx = -f;
      t.torque = -(g.y * f);
      t.by = -g.y;
    }
    return true;
  }
};

}  // namespace shields::kernels
