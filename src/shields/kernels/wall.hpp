#pragma once
// The bottom wall (docs/model.md §1, §3): a grain of diameter d at height y touches it when y < d/2.
//   force:   F = K (1 - 2 y / d) y_hat (the mirror-image contact), energy K (d/4) (1 - 2y/d)^2;
//   rule:    a grain touching the wall does not move horizontally (infinite wall friction): its
//            v_x is set to zero after every velocity update and its horizontal acceleration
//            counts as zero. touches_wall() is the one place that decides it.
// WallContact is the wall as a grain law (kernels/grain.hpp), the one the engine's passes run.
#include "shields/kernels/grain.hpp"

namespace shields::kernels {

inline bool touches_wall(double d, double y) { return y < 0.5 * d; }

// Upward wall force on a grain of diameter d at height y.
inline double wall_force(double stiffness, double d, double y) {
  return touches_wall(d, y) ? stiffness * (1.0 - 2.0 * y / d) : 0.0;
}

// Wall energy U = K (d/4) (1 - 2y/d)^2, so that -dU/dy = wall_force.
inline double wall_energy(double stiffness, double d, double y) {
  if (!touches_wall(d, y)) return 0.0;
  double s = 1.0 - 2.0 * y / d;
  return 0.25 * stiffness * d * s * s;
}

// The wall's normal contact as a grain law: force and energy above, the contact point at y = 0
// (midway to the mirror image, straight below the centre: branch (0, -y)); a touching grain
// counts as a contact.
struct WallContact {
  static constexpr unsigned provides = kForceY | kEnergy | kBranch | kContact;
  double K = 0;
  double d[2] = {};  // diameter per species

  template <unsigned Need>
  bool evaluate(const GrainGeometry& g, GrainTerms& t) const {
    if (!touches_wall(d[g.s], g.y)) return false;
    if constexpr ((Need & kForce) != 0) t.fy = wall_force(K, d[g.s], g.y);
    if constexpr ((Need & kEnergy) != 0) t.energy = wall_energy(K, d[g.s], g.y);
    if constexpr ((Need & kBranch) != 0) t.by = -g.y;
    return true;
  }
};

}  // namespace shields::kernels
