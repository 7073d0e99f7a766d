#pragma once
// The pair-law contract: what the engine's one neighbour loop (engine/pair_loop.hpp) hands to a
// pair law, and the one contribution a law returns for a pair, which every pass consumes (forces,
// energy, force moments, φ).
//
// A pair law is a type with
//   static constexpr unsigned provides;   // the PairPart bits it fills in
//   template <unsigned Need> bool evaluate(const PairGeometry& g, PairTerms& t) const;
// evaluate returns whether the law acts on the pair (a contact law: the grains touch; φ: the pair
// is within the φ range) and then fills in the parts of t that Need asks for and the law
// provides; the others keep their zero. Need carries kAdvance only in the force pass of the
// engine, where a law with history may change it (a spring advances, an open contact forgets its
// spring); every other pass reads. The engine composes the model's laws as a type list
// (engine/simulation_passes.hpp) and runs them in turn on each pair; a per-grain law (the wall,
// gravity: kernels/grain.hpp) has the same contract over one grain and joins the same list.
#include <concepts>
#include <cstddef>
#include <cstdint>

namespace shields::kernels {

// One pair of the half neighbour list (j > i). dx, dy: r_i - r_j with the minimum image in x, or
// the other image where a narrow bed lists both (engine/neighbors.hpp; a law sees one entry per
// image, and only the minimum image can touch).
// slot: the pair's index in the list (the list is rebuilt now and then; a law with per-contact
// history keys it by (id_i, id_j) and uses slot to find it in the current list).
struct PairGeometry {
  std::size_t i, j, slot;
  int si, sj, p;  // species, and the species pair p = si * 2 + sj
  double dx, dy, r2;
};

// The parts of a contribution: what a law provides and what a pass needs.
enum PairPart : unsigned {
  kForce = 1,    // force on i (j feels the opposite), and the torques where the law has them
  kTorque = 2,   // provides only: the law's torques are not zero
  kEnergy = 4,   // the pair's potential energy
  kPhi = 8,      // the lens areas of φ seen by i and by j
  kBranch = 16,  // the contact point (force moments)
  kContact = 32, // provides only: an acting pair counts as a contact
  kAdvance = 64, // need only: the force pass of the engine (a law with history updates it)
  kOneSide = 128, // need only: a pass over full rows (each pair in both grains' rows) wants i's
                  // part alone (phi_i, not phi_j)
};

// One law's contribution to a pair.
struct PairTerms {
  double fx = 0, fy = 0;              // force on i; j feels (-fx, -fy)
  double torque_i = 0, torque_j = 0;  // torques on i and on j
  double energy = 0;
  double phi_i = 0, phi_j = 0;        // lens areas cut out of i's and j's φ circles
  // The contact point lies at r_i - arm (dx, dy): branch vectors b_i = -arm (dx, dy) from i and
  // b_j = (1 - arm) (dx, dy) from j.
  double arm = 0;
};

// The row sums of grain i: force, torque (for laws with rotation) and the lens areas of φ.
struct GrainSums {
  double fx = 0, fy = 0, torque = 0, phi = 0;
};

// A pair law: evaluate takes a pair (the passes call it on every pair of the loop).
template <class L>
concept PairLaw = requires(const L& law, const PairGeometry& g, PairTerms& t) {
  { L::provides } -> std::convertible_to<unsigned>;
  { law.template evaluate<kForce>(g, t) } -> std::same_as<bool>;
};

// A list of laws (pair laws and per-grain laws), the template parameters of a pass.
template <class... Ts>
struct TypeList {};

}  // namespace shields::kernels
