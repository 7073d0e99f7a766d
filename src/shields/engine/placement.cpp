#include "shields/engine/placement.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>

#include "shields/base/error.hpp"

namespace shields {

State State::sorted_by_id() const {
  std::vector<std::size_t> order(size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return id[a] < id[b]; });
  State out;
  out.width = width;
  out.resize(size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    auto i = order[k];
    out.x[k] = x[i];
    out.y[k] = y[i];
    out.vx[k] = vx[i];
    out.vy[k] = vy[i];
    out.omega[k] = i < omega.size() ? omega[i] : 0.0;
    out.species[k] = species[i];
    out.id[k] = id[i];
  }
  return out;
}

State random_placement(const Model& model) {
  const auto n = static_cast<std::size_t>(model.n);
  const double W = model.width;
  double grain_area = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double d = model.species[i < static_cast<std::size_t>(model.n_large) ? 1 : 0].diameter;
    grain_area += std::numbers::pi * d * d / 4.0;
  }
  const double height = std::max(grain_area / (W * model.initial_fraction), 2.0 * model.size_ratio);

  // Grid of cells at least one large diameter wide: overlap tests look at 3x3 cells.
  const double cell = model.largest_diameter();
  if (!std::isfinite(W) || !std::isfinite(height) || !(W > 0))
    throw Error(fmt::format("random placement: width {} and box height {} must be finite and "
                            "positive",
                            W, height));
  // At most about 8n cells (wider or taller cells are still correct, only slower): the grid stays
  // bounded whatever the width or the box height; ordinary boxes keep cells of side `cell`.
  const double max_cells = 4.0 * static_cast<double>(n) + 3.0;
  const int ncol = static_cast<int>(std::clamp(std::floor(W / cell), 1.0, max_cells));
  const double rows = std::floor(height / cell), max_rows = std::max(3.0, max_cells / ncol);
  const double cell_h = rows > max_rows ? height / max_rows : cell;  // rows at least `cell` high
  const int nrow = static_cast<int>(std::min(rows, max_rows)) + 1;
  const double cw = W / ncol;
  std::vector<std::vector<std::size_t>> grid(static_cast<std::size_t>(ncol) *
                                                static_cast<std::size_t>(nrow));

  std::mt19937_64 rng(model.seed);
  State s;
  s.width = W;
  s.resize(n);
  constexpr int max_attempts = 1000000;
  for (std::size_t i = 0; i < n; ++i) {
    // Large grains first: they are the harder ones to fit.
    const int sp = i < static_cast<std::size_t>(model.n_large) ? 1 : 0;
    const double d = model.species[sp].diameter;
    bool placed = false;
    for (int attempt = 0; attempt < max_attempts && !placed; ++attempt) {
      const double x = uniform01(rng) * W;
      const double y = 0.5 * d + uniform01(rng) * (height - d);
      const int c = std::min(ncol - 1, static_cast<int>(x / cw));
      const int r = std::min(nrow - 1, static_cast<int>(y / cell_h));
      bool overlap = false;
      for (int dr = -1; dr <= 1 && !overlap; ++dr) {
        if (r + dr < 0 || r + dr >= nrow) continue;
        // Narrow grids (fewer than 3 columns): visit each column once.
        const int c_lo = ncol < 3 ? 0 : c - 1, c_hi = ncol < 3 ? ncol - 1 : c + 1;
        for (int ci = c_lo; ci <= c_hi && !overlap; ++ci) {
          const int cc = (ci + ncol) % ncol;
          for (std::size_t j : grid[static_cast<std::size_t>((r + dr) * ncol + cc)]) {
            double dx = x - s.x[j];
            dx -= W * std::nearbyint(dx / W);
            const double dy = y - s.y[j];
            const double dij = 0.5 * (d + model.species[s.species[j]].diameter);
            if (dx * dx + dy * dy < dij * dij) {
              overlap = true;
              break;
            }
          }
        }
      }
      if (overlap) continue;
      s.x[i] = x;
      s.y[i] = y;
      s.vx[i] = s.vy[i] = 0.0;
      s.species[i] = static_cast<std::uint8_t>(sp);
      s.id[i] = static_cast<std::int64_t>(i);
      grid[static_cast<std::size_t>(r * ncol + c)].push_back(i);
      placed = true;
    }
    if (!placed)
      throw Error(fmt::format("random placement failed for grain {} of {}: system.initial_fraction "
                              "= {} is too dense to fill at random",
                              i, n, model.initial_fraction));
  }
  return s;
}

State tile_side_by_side(const State& bed, int copies) {
  State out;
  const std::size_t n = bed.size();
  out.width = bed.width * copies;
  out.resize(n * copies);
  for (int c = 0; c < copies; ++c)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = c * n + i;
      out.x[k] = bed.x[i] + c * bed.width;
      out.y[k] = bed.y[i];
      out.vx[k] = bed.vx[i];
      out.vy[k] = bed.vy[i];
      out.omega[k] = i < bed.omega.size() ? bed.omega[i] : 0.0;
      out.species[k] = bed.species[i];
      out.id[k] = static_cast<std::int64_t>(c * n) + bed.id[i];
    }
  return out;
}

}  // namespace shields
