#pragma once
// The per-grain-law contract, beside the pair laws' (kernels/pair.hpp): a law that acts on each
// grain alone, not on pairs (gravity, the bottom wall, the Coulomb wall: docs/model.md §1, §3,
// "Friction"). It joins the same type list as the pair laws, and every pass that runs the pair
// laws on a grain's pairs runs the grain laws on the grain at the end of its row (after its pair
// sums, engine/pair_loop.hpp).
//
// A grain law is a type with
//   static constexpr unsigned provides;   // the parts it fills in (below)
//   template <unsigned Need> bool evaluate(const GrainGeometry& g, GrainTerms& t) const;
// evaluate returns whether the law acts on the grain (the wall: the grain touches it) and then
// fills in the parts of t that Need asks for (the PairPart bits kForce, kEnergy, kBranch, and
// kAdvance in the force pass of a step, where a law with history may change it, as for a pair law)
// and the law provides; the others keep their zero. What it provides: its force's components
// (kForceX, kForceY: a pass adds only the components a law has, so a vertical law costs no
// horizontal add), and kTorque, kEnergy, kBranch, kContact as a pair law does. A law with a force
// and without kBranch acts at the grain's centre (gravity: no force moment).
#include <concepts>
#include <cstddef>

#include "shields/kernels/pair.hpp"

namespace shields::kernels {

// Grain i of species s at height y (the wall is y = 0).
struct GrainGeometry {
  std::size_t i;
  int s;
  double y;
};

// The force components a grain law provides (beside kernels/pair.hpp's PairPart bits).
inline constexpr unsigned kForceX = 256;  // provides only: its force has a horizontal part (fx)
inline constexpr unsigned kForceY = 512;  // provides only: its force has a vertical part (fy)

// One grain law's contribution to grain i.
struct GrainTerms {
  double fx = 0, fy = 0;  // force on i
  double torque = 0;      // torque on i
  double energy = 0;
  double bx = 0, by = 0;  // branch vector: the contact point lies at r_i + (bx, by)
};

// A grain law: evaluate takes a grain.
template <class L>
concept GrainLaw = requires(const L& law, const GrainGeometry& g, GrainTerms& t) {
  { L::provides } -> std::convertible_to<unsigned>;
  { law.template evaluate<kForce>(g, t) } -> std::same_as<bool>;
};

}  // namespace shields::kernels
