#pragma once
// What the engine's one neighbour loop (engine/pair_loop.hpp) hands to a pair evaluator, and what
// an evaluator adds to the row's grain i.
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

// The row sums of grain i: force, torque (for laws with rotation) and the lens areas of φ.
struct GrainSums {
  double fx = 0, fy = 0, torque = 0, phi = 0;
};

}  // namespace shields::kernels
