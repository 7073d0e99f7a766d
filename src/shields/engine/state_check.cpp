#include "shields/engine/state_check.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "shields/model/error.hpp"

namespace shields {

namespace {

void check_values(const State& s, const Model& m, double max_overlap) {
  if (s.size() != static_cast<std::size_t>(m.n))
    throw Error(fmt::format("{} grains given, the simulation has {}", s.size(), m.n));
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.vx[i]) ||
        !std::isfinite(s.vy[i]))
      throw Error(fmt::format("grain {}: position ({}, {}) or velocity ({}, {}) is not finite",
                              s.id[i], s.x[i], s.y[i], s.vx[i], s.vy[i]));
    if (s.species[i] > 1) throw Error(fmt::format("grain {}: species {} is not 0 or 1", s.id[i],
                                                  static_cast<int>(s.species[i])));
    const double lowest = (1.0 - max_overlap) * 0.5 * m.species[s.species[i]].diameter;
    if (s.y[i] < lowest)
      throw Error(fmt::format("grain {}: y = {} is below {} (its radius less the allowed "
                              "overlap): it would reach through the wall at y = 0",
                              s.id[i], s.y[i], lowest));
  }
}

}  // namespace

void check_state(const State& s, const Model& m, double max_overlap) {
  check_values(s, m, max_overlap);
  const double w = s.width;
  const double cell = m.largest_diameter();
  // At most as many columns as the grains need, so that a huge width cannot overflow the count
  // (wider cells are allowed); rows are clamped for the same reason (a key of 2^32 columns).
  const double most = 2.0 * static_cast<double>(s.size()) + 3.0;
  const auto nx = static_cast<std::int64_t>(std::clamp(std::floor(w / cell), 1.0, most));
  auto cy_of = [&](double y) {
    return static_cast<std::int64_t>(std::clamp(std::floor(y / cell), -1e9, 1e9));
  };
  const double cw = w / static_cast<double>(nx);
  auto cx_of = [&](double x) {
    const double xx = x - w * std::floor(x / w);
    return std::min<std::int64_t>(nx - 1, static_cast<std::int64_t>(xx / cw));
  };
  auto key = [](std::int64_t cx, std::int64_t cy) { return cy * 4294967296LL + cx; };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> cells;
  for (std::size_t i = 0; i < s.size(); ++i)
    cells[key(cx_of(s.x[i]), cy_of(s.y[i]))].push_back(i);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::int64_t cx = cx_of(s.x[i]);
    const std::int64_t cy = cy_of(s.y[i]);
    std::vector<std::int64_t> xs;
    for (std::int64_t d = -1; d <= 1; ++d) xs.push_back(((cx + d) % nx + nx) % nx);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    for (std::int64_t c : xs)
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells.find(key(c, cy + dy));
        if (it == cells.end()) continue;
        for (std::size_t j : it->second) {
          if (j <= i) continue;
          double dx = s.x[j] - s.x[i];
          dx -= w * std::round(dx / w);
          const double dyy = s.y[j] - s.y[i];
          const double dij = 0.5 * (m.species[s.species[i]].diameter +
                                    m.species[s.species[j]].diameter);
          const double limit = (1.0 - max_overlap) * dij;
          if (dx * dx + dyy * dyy < limit * limit)
            throw Error(fmt::format("grains {} and {} overlap: centres {} apart, less than {} "
                                    "({} of their contact distance {})",
                                    s.id[i], s.id[j], std::sqrt(dx * dx + dyy * dyy), limit,
                                    1.0 - max_overlap, dij));
        }
      }
  }
}

}  // namespace shields
