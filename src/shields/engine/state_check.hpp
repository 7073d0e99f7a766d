#pragma once
// Checks a grain configuration given from outside the engine (a script's positions): finite
// coordinates, no grain through the wall, no two grains overlapping deeply.
#include "shields/engine/state.hpp"
#include "shields/model/model.hpp"

namespace shields {

// Throws shields::Error naming the first offending grain (by id) when
//  - a coordinate or velocity is not finite, or the grain count or species disagree with the model;
//  - a grain's centre is below (1 - max_overlap) D_i/2 (it reaches through the wall at y = 0);
//  - two grains are closer than (1 - max_overlap) D_ij (periodic in x, width state.width).
// Harmonic contacts overlap a little in any settled bed (δ/D ~ weight / K); max_overlap bounds
// what a script may set, far above that and far below what would blow up the first step.
void check_state(const State& state, const Model& model, double max_overlap);

}  // namespace shields
