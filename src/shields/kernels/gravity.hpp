#pragma once
// Gravity as a grain law (kernels/grain.hpp; docs/model.md §1): the weight m_s g' of a grain of
// species s, downward, and its energy m_s g' y. A body force at the centre: no contact point, no
// force moment. g' is 1 in the model's units (Simulation::set_gravity changes it for tests).
#include "shields/kernels/grain.hpp"

namespace shields::kernels {

struct Gravity {
  static constexpr unsigned provides = kForceY | kEnergy;
  double weight[2] = {};  // m_s g' per species

  Gravity() = default;
  Gravity(const double mass[2], double g) {
    for (int s = 0; s < 2; ++s) weight[s] = mass[s] * g;
  }

  template <unsigned Need>
  bool evaluate(const GrainGeometry& g, GrainTerms& t) const {
    if constexpr ((Need & kForce) != 0) t.fy = -weight[g.s];
    if constexpr ((Need & kEnergy) != 0) t.energy = weight[g.s] * g.y;
    return true;
  }
};

}  // namespace shields::kernels
