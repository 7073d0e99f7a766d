#include "shields/engine/neighbors.hpp"
#include "shields/engine/periodic.hpp"
#include "shields/base/error.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shields {

namespace {

// Rows may be negative (a grain pressed slightly into the wall); offset keeps keys ordered.
constexpr std::int64_t row_offset = 1 << 20;

struct Grid {
  double width, cell_w, cell_h;
  std::int64_t ncol;
  Grid(double w, double cell_size) : width(w) {
    ncol = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(w / cell_size)));
    cell_w = w / static_cast<double>(ncol);
    cell_h = cell_size;
  }
  std::int64_t row(double y) const {
    return static_cast<std::int64_t>(std::floor(y / cell_h)) + row_offset;
  }
  std::int64_t col(double x) const {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(x / cell_w), 0, ncol - 1);
  }
  std::int64_t key(double x, double y) const { return row(y) * ncol + col(x); }
};

// The occupied cells of grains sorted by key: each cell's key and first grain, plus an end
// sentinel (each cell is one contiguous run).
void occupied_cells(const std::vector<std::int64_t>& keys, std::vector<std::int64_t>& cell_key,
                    std::vector<std::uint32_t>& cell_begin) {
  cell_key.clear();
  cell_begin.clear();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i == 0 || keys[i] != keys[i - 1]) {
      cell_key.push_back(keys[i]);
      cell_begin.push_back(static_cast<std::uint32_t>(i));
    }
  }
  cell_begin.push_back(static_cast<std::uint32_t>(keys.size()));
}

// A narrow bed's rows hold 2 j + image: split them into the partners and their images.
void split_images(std::vector<std::uint32_t>& neighbors, std::vector<std::uint8_t>& images) {
  images.resize(neighbors.size());
  for (std::size_t k = 0; k < neighbors.size(); ++k) {
    images[k] = static_cast<std::uint8_t>(neighbors[k] & 1u);
    neighbors[k] >>= 1;
  }
}

}  // namespace

void NeighborList::cell_order(const std::vector<double>& x, const std::vector<double>& y,
                              double width, double cell_size, std::vector<std::uint32_t>& order,
                              std::vector<std::int64_t>& keys) {
  const Grid grid(width, cell_size);
  const std::size_t n = x.size();
  keys.resize(n);
  order.resize(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = grid.key(x[i], y[i]);
  std::iota(order.begin(), order.end(), 0u);
  // Stable: grains already in cell order keep their order, so re-sorting sorted data is the identity.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
}

void NeighborList::build(const std::vector<double>& x, const std::vector<double>& y,
                         const std::vector<std::uint8_t>& species, double width,
                         const PairRange& range, int threads) {
  const Grid grid(width, range.cell_size);
  const std::size_t n = x.size();
  keys_.resize(n);
  for (std::size_t i = 0; i < n; ++i) keys_[i] = grid.key(x[i], y[i]);
  // The rows below find a cell's grains as one contiguous run: grains out of cell order at these
  // positions would lose pairs without a sign (cell_order sorts them; a restored list is built at
  // the positions its grains were sorted for).
  if (!std::is_sorted(keys_.begin(), keys_.end()))
    throw Error("neighbour list: the grains are not in the cell order of the positions it is "
                "built at (sort them with NeighborList::cell_order first)");

  occupied_cells(keys_, cell_key_, cell_begin_);

  // Rows [i0, i1) appended to `out`; start_[i] is set relative to out's size at entry.
  const std::int64_t ncol = grid.ncol;
  const double inv_w = 1.0 / width;
  // The cells that can hold a partner j > i of a grain in cell `key`: grains are sorted by key
  // (row-major), so the row below and the cell to the left hold only j < i, except the left cell
  // across the periodic seam; each cell is taken once even on grids narrower than three columns.
  // Found once per occupied cell, not once per grain.
  struct Span {
    std::uint32_t begin, end;
  };
  auto later_cells = [&](std::int64_t key, Span* spans) {
    const std::int64_t row = key / ncol, col = key % ncol;
    std::int64_t keys[6];
    int nkeys = 0;
    for (std::int64_t dr = 0; dr <= 1; ++dr)
      for (std::int64_t dc = -1; dc <= 1; ++dc) {
        const std::int64_t k = (row + dr) * ncol + ((col + dc) % ncol + ncol) % ncol;
        if (k >= key && std::find(keys, keys + nkeys, k) == keys + nkeys) keys[nkeys++] = k;
      }
    int count = 0;
    for (int k = 0; k < nkeys; ++k) {
      auto it = std::lower_bound(cell_key_.begin(), cell_key_.end(), keys[k]);
      if (it == cell_key_.end() || *it != keys[k]) continue;
      const auto cell = static_cast<std::size_t>(it - cell_key_.begin());
      spans[count++] = {cell_begin_[cell], cell_begin_[cell + 1]};
    }
    return count;
  };
  // Narrower than twice the largest cutoff: a pair may have both images in reach (neighbors.hpp).
  const bool narrow = width < 2.0 * range.cell_size;
  auto build_rows = [&](std::size_t i0, std::size_t i1, std::vector<std::uint32_t>& out) {
    Span spans[6];
    int nspans = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      const std::size_t row_begin = out.size();
      start_[i] = static_cast<std::uint32_t>(row_begin);
      if (i == i0 || keys_[i] != keys_[i - 1]) nspans = later_cells(keys_[i], spans);
      const double xi = x[i], yi = y[i];
      const double* cut2 = range.cutoff2 + species[i] * 2;
      for (int c = 0; c < nspans; ++c) {
        const std::uint32_t jb = std::max<std::uint32_t>(spans[c].begin,
                                                          static_cast<std::uint32_t>(i + 1));
        for (std::uint32_t j = jb; j < spans[c].end; ++j) {
          const double dx = min_image(xi - x[j], width, inv_w);
          const double dy = yi - y[j];
          if (!narrow) {
            if (dx * dx + dy * dy < cut2[species[j]]) out.push_back(j);
            continue;
          }
          // Narrow bed: entry 2 j + image for each image in reach, so that sorting a row orders
          // it by (j, image); split into neighbours_ and images_ once the list is built.
          const double d1 = other_image(dx, width);
          if (dx * dx + dy * dy < cut2[species[j]]) out.push_back(2 * j);
          if (d1 * d1 + dy * dy < cut2[species[j]]) out.push_back(2 * j + 1);
        }
      }
      // Ascending j within a row of the list: memory order for the force loop.
      std::sort(out.begin() + static_cast<std::ptrdiff_t>(row_begin), out.end());
    }
  };

  start_.resize(n + 1);
  neighbors_.clear();
  images_.clear();
  const int T = std::max(1, std::min<int>(threads, static_cast<int>(n / 1000)));
  if (T <= 1) {
    build_rows(0, n, neighbors_);
  } else {
    parts_.resize(T);
    std::vector<std::size_t> offset(T + 1, 0);
    auto lo = [&](int b) { return n * static_cast<std::size_t>(b) / static_cast<std::size_t>(T); };
#pragma omp parallel num_threads(T)
    {
#ifdef _OPENMP
      const int rank = omp_get_thread_num(), size = omp_get_num_threads();
#else
      const int rank = 0, size = 1;
#endif
      for (int b = rank; b < T; b += size) {
        parts_[b].clear();
        build_rows(lo(b), lo(b + 1), parts_[b]);
      }
#pragma omp barrier
#pragma omp single
      {
        for (int b = 0; b < T; ++b) offset[b + 1] = offset[b] + parts_[b].size();
        neighbors_.resize(offset[T]);
      }
      for (int b = rank; b < T; b += size) {
        std::copy(parts_[b].begin(), parts_[b].end(),
                  neighbors_.begin() + static_cast<std::ptrdiff_t>(offset[b]));
        const auto off = static_cast<std::uint32_t>(offset[b]);
        for (std::size_t i = lo(b); i < lo(b + 1); ++i) start_[i] += off;
      }
    }
  }
  if (narrow) split_images(neighbors_, images_);
  start_[n] = static_cast<std::uint32_t>(neighbors_.size());
  x_ref_ = x;
  y_ref_ = y;
  ++builds_;
}

void NeighborList::build_subset(const NeighborList& wider, const std::vector<double>& x,
                                const std::vector<double>& y,
                                const std::vector<std::uint8_t>& species, double width,
                                const PairRange& range) {
  const std::size_t n = x.size();
  const double inv_w = 1.0 / width;
  const bool images = !wider.images_.empty();
  start_.resize(n + 1);
  neighbors_.clear();
  images_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    start_[i] = static_cast<std::uint32_t>(neighbors_.size());
    const double* cut2 = range.cutoff2 + species[i] * 2;
    for (std::uint32_t k = wider.start_[i]; k < wider.start_[i + 1]; ++k) {
      const std::uint32_t j = wider.neighbors_[k];
      double dx = min_image(x[i] - x[j], width, inv_w);
      if (images && wider.images_[k]) dx = other_image(dx, width);
      const double dy = y[i] - y[j];
      if (!(dx * dx + dy * dy < cut2[species[j]])) continue;
      neighbors_.push_back(j);
      if (images) images_.push_back(wider.images_[k]);
    }
  }
  start_[n] = static_cast<std::uint32_t>(neighbors_.size());
  x_ref_ = x;
  y_ref_ = y;
  ++builds_;
}

}  // namespace shields
