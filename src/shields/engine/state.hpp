#pragma once
// Particle state, structure of arrays. Positions are wrapped into x in [0, width).
#include <cstdint>
#include <vector>

namespace shields {

struct State {
  double width = 0;
  std::vector<double> x, y, vx, vy;
  std::vector<double> omega;          // angular velocity (counter-clockwise positive), rad / tau_s
  std::vector<std::uint8_t> species;  // 0 small, 1 large
  std::vector<std::int64_t> id;       // stable identity (internal order changes with spatial sorting)

  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    x.resize(n);
    y.resize(n);
    vx.resize(n);
    vy.resize(n);
    omega.resize(n);
    species.resize(n);
    id.resize(n);
  }
  // The same grains ordered by id (for output independent of the internal order).
  State sorted_by_id() const;
};

}  // namespace shields
