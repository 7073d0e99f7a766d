#pragma once
// Helpers shared by the tests of the engine and the layers above it: building small systems, and
// those of tests/support/model_support.hpp.
#include <algorithm>
#include <utility>
#include <vector>

#include "model_support.hpp"
#include "shields/engine/placement.hpp"
#include "shields/engine/simulation.hpp"

namespace shields::test {

inline State make_state(double width, std::initializer_list<std::array<double, 5>> grains) {
  // each grain: {x, y, vx, vy, species}
  State s;
  s.width = width;
  for (const auto& g : grains) {
    const std::size_t i = s.size();
    s.resize(i + 1);
    s.x[i] = g[0];
    s.y[i] = g[1];
    s.vx[i] = g[2];
    s.vy[i] = g[3];
    s.species[i] = static_cast<std::uint8_t>(g[4]);
    s.id[i] = static_cast<std::int64_t>(i);
  }
  return s;
}

// A bed settled from random placement: `steps` steps at Θ = 0.
inline State settled_bed(const Model& model, std::int64_t steps) {
  Simulation sim(model, random_placement(model));
  for (std::int64_t k = 0; k < steps; ++k) sim.step();
  return sim.state();
}

// Mean φ_i of the bulk of a bed: grains more than `margin` above the wall and below the top grain.
// Returns {mean, count}.
inline std::pair<double, int> bulk_phi(const State& s, const std::vector<double>& phi,
                                       double margin = 4.0) {
  double ymax = 0;
  for (double y : s.y) ymax = std::max(ymax, y);
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.y[i] > margin && s.y[i] < ymax - margin) sum += phi[i], ++count;
  return {count ? sum / count : 0.0, count};
}

}  // namespace shields::test
