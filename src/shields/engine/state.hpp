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

// For each row k of `to`, the row of `from` that holds the same grain (ids 0 .. n-1 each once in
// both, as the engine keeps them): per-grain values follow their grains across a re-sort.
inline std::vector<std::size_t> rows_of_same_grains(const State& from, const State& to) {
  std::vector<std::size_t> at(from.size()), rows(to.size());
  for (std::size_t i = 0; i < from.size(); ++i) at[static_cast<std::size_t>(from.id[i])] = i;
  for (std::size_t k = 0; k < to.size(); ++k) rows[k] = at[static_cast<std::size_t>(to.id[k])];
  return rows;
}

}  // namespace shields
