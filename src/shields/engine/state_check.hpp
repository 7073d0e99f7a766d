#pragma once
// The one check of a grain configuration given from outside the engine: a start state
// (run.start_from, through io::check_start_state) and a script's positions (Python
// Simulation.set_state). Each caller sets how deep a grain may reach into the wall and into
// another grain, and how a grain is named in messages.
#include <functional>
#include <string>

#include "shields/engine/state.hpp"

namespace shields {

// Allowed overlaps, as fractions of the contact distance.
struct OverlapLimits {
  double pair;  // two grains closer than (1 - pair) D_ij are refused
  double wall;  // a centre below (1 - wall) D_i/2 is refused (1: only a centre below y = 0)
};

// A start state: every centre above the wall, no pair overlapping by more than half its contact
// distance.
inline constexpr OverlapLimits start_state_limits{0.5, 1.0};

// The name of grain i in a message ("grain 12", "bed.csv:14: grain id 12").
using GrainName = std::function<std::string(std::size_t)>;

// Throws shields::Error naming the first offending grain(s), with `name` (default "grain <id>"),
// when
//  - state.width is not a finite positive number;
//  - a coordinate or velocity is not finite, or a species is not 0 or 1;
//  - a centre is below (1 - limits.wall) D_i/2 (it reaches through the wall at y = 0);
//  - x is outside [0, W];
//  - two grains share an id;
//  - two grains are at one position, or closer than (1 - limits.pair) D_ij (periodic in x).
// Diameters are 1 (small) and size_ratio (large). Harmonic contacts overlap a little in any settled
// bed (δ/D ~ weight / K); the limits bound what may be given, far above that and far below what
// would blow up the first step. O(N log N): a grid of cells one large diameter wide.
void check_state(const State& state, double size_ratio, OverlapLimits limits,
                 const GrainName& name = {});

}  // namespace shields
