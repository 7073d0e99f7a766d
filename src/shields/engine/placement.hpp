#pragma once
#include <cstdint>

#include "shields/engine/state.hpp"
#include "shields/model/model.hpp"

namespace shields {

// Portable uniform double in [0, 1) from a 64-bit engine (std::mt19937_64 is fully specified by the
// standard; the distribution is written out so that results do not depend on the library).
template <class Engine>
double uniform01(Engine& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// docs/protocols.md §6.1: grains at random without overlap in x in [0, W), above the wall, in a box of area
// fraction model.initial_fraction; zero velocities. Depends only on the system parameters and seed.
State random_placement(const Model& model);

// `copies` side-by-side copies of `bed` (a state of width w), as one state of width copies * w:
// the bed is periodic in x, so the copies join without overlap (the benchmarks' large beds).
// Ids of copy c are c * n + the original id.
State tile_side_by_side(const State& bed, int copies);

}  // namespace shields
