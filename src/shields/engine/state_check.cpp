#include "shields/engine/state_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

namespace {

// Diameter of grain i: 1 (small) or size_ratio (large).
double diameter_of(const State& s, double size_ratio, std::size_t i) {
  return s.species[i] ? size_ratio : 1.0;
}

// Each grain alone: finite values, a species, above the wall, inside the period.
void check_grains(const State& s, double size_ratio, OverlapLimits limits, const GrainName& name) {
  const std::size_t n = s.size();
  if (s.y.size() != n || s.vx.size() != n || s.vy.size() != n || s.omega.size() != n ||
      s.species.size() != n || s.id.size() != n)
    throw Error(fmt::format("the grains' arrays hold different numbers of values (x {}, y {}, vx "
                            "{}, vy {}, omega {}, species {}, id {})",
                            n, s.y.size(), s.vx.size(), s.vy.size(), s.omega.size(),
                            s.species.size(), s.id.size()));
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || !std::isfinite(s.vx[i]) ||
        !std::isfinite(s.vy[i]) || !std::isfinite(s.omega[i]))
      throw Error(fmt::format("{}: position ({}, {}), velocity ({}, {}) or spin {} is not finite",
                              name(i), s.x[i], s.y[i], s.vx[i], s.vy[i], s.omega[i]));
    if (s.species[i] > 1)
      throw Error(fmt::format("{}: species {} is not 0 or 1", name(i),
                              static_cast<int>(s.species[i])));
    const double radius = 0.5 * diameter_of(s, size_ratio, i);
    const double lowest = (1.0 - limits.wall) * radius;
    if (s.y[i] < lowest)
      throw Error(lowest == 0 ? fmt::format("{}: y = {} is below the bottom wall (y >= 0 needed)",
                                            name(i), s.y[i])
                              : fmt::format("{}: y = {} is below the bottom wall (y >= {} needed: "
                                            "its radius less the allowed overlap)",
                                            name(i), s.y[i], lowest));
    if (!(s.x[i] >= 0 && s.x[i] <= s.width))
      throw Error(fmt::format("{}: x = {} is outside the periodic box [0, {}]", name(i), s.x[i],
                              s.width));
  }
}

void check_ids(const State& s, const GrainName& name) {
  std::vector<std::size_t> by_id(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) by_id[i] = i;
  std::sort(by_id.begin(), by_id.end(), [&](auto a, auto b) { return s.id[a] < s.id[b]; });
  for (std::size_t k = 1; k < by_id.size(); ++k)
    if (s.id[by_id[k]] == s.id[by_id[k - 1]])
      throw Error(fmt::format("{}: duplicate id (also {})", name(by_id[k]), name(by_id[k - 1])));
}

// Pairs closer than (1 - limits.pair) of their contact distance, found through a grid of cells one
// large diameter wide (periodic in x): O(N log N). Needs x in [0, W] and y >= 0.
void check_pairs(const State& s, double size_ratio, OverlapLimits limits, const GrainName& name) {
  const double cell = std::max(1.0, size_ratio), W = s.width;
  // Columns at least one large diameter wide, and never more than the grains need (a huge width
  // must not overflow the count: the cells then are wider, which the search allows).
  const double most = 2.0 * static_cast<double>(s.size()) + 3.0;
  const auto ncol = static_cast<std::int64_t>(std::clamp(std::floor(W / cell), 1.0, most));
  const double cw = W / static_cast<double>(ncol);
  auto col_of = [&](std::size_t i) {
    return std::min<std::int64_t>(ncol - 1, static_cast<std::int64_t>(s.x[i] / cw));
  };
  auto row_of = [&](std::size_t i) {
    return static_cast<std::int64_t>(std::min(s.y[i] / cell, 1e15));
  };
  std::vector<std::pair<std::int64_t, std::int64_t>> key(s.size());
  std::vector<std::size_t> order(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) key[i] = {row_of(i), col_of(i)}, order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return key[a] < key[b]; });
  std::vector<std::pair<std::int64_t, std::int64_t>> sorted(s.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted[k] = key[order[k]];
  for (std::size_t i = 0; i < s.size(); ++i) {
    // The column and its two neighbours (all columns when there are fewer than three).
    const std::int64_t c_lo = ncol < 3 ? 0 : key[i].second - 1;
    const std::int64_t c_hi = ncol < 3 ? ncol - 1 : key[i].second + 1;
    for (std::int64_t dr = -1; dr <= 1; ++dr) {
      for (std::int64_t c = c_lo; c <= c_hi; ++c) {
        const std::pair<std::int64_t, std::int64_t> k{key[i].first + dr, (c + ncol) % ncol};
        auto [lo, hi] = std::equal_range(sorted.begin(), sorted.end(), k);
        for (auto it = lo; it != hi; ++it) {
          const std::size_t j = order[static_cast<std::size_t>(it - sorted.begin())];
          if (j <= i) continue;
          double dx = s.x[i] - s.x[j];
          dx -= W * std::nearbyint(dx / W);
          const double dist = std::hypot(dx, s.y[i] - s.y[j]);
          const double contact =
              0.5 * (diameter_of(s, size_ratio, i) + diameter_of(s, size_ratio, j));
          if (dist < 1e-9 * contact)
            throw Error(fmt::format("{} and {} are at the same position ({}, {})", name(i),
                                    name(j), s.x[i], s.y[i]));
          if (dist < (1.0 - limits.pair) * contact)
            throw Error(fmt::format("{} overlaps {} by {:.3g} of their contact distance (centres "
                                    "{:.4g} apart, contact at {:.4g}); at most {} is accepted",
                                    name(i), name(j), 1.0 - dist / contact, dist, contact,
                                    limits.pair));
        }
      }
    }
  }
}

}  // namespace

void check_state(const State& s, double size_ratio, OverlapLimits limits, const GrainName& name) {
  const GrainName by_id = [&](std::size_t i) { return fmt::format("grain {}", s.id[i]); };
  const GrainName& named = name ? name : by_id;
  if (!(std::isfinite(s.width) && s.width > 0))
    throw Error(fmt::format("the width W = {} of the grains' box is not a finite positive number",
                            s.width));
  check_grains(s, size_ratio, limits, named);
  check_ids(s, named);
  check_pairs(s, size_ratio, limits, named);
}

}  // namespace shields
