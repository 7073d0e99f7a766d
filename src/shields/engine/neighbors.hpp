#pragma once
// Verlet neighbour list with skin, built from a cell list that is periodic in x and unbounded in y:
// occupied cells are found by sorting the grains by cell key, so memory grows with the number of
// grains, never with the height of the highest one.
//
// Periodic images. A width of at least twice the largest cutoff leaves each pair one image within
// reach, the minimum image (engine/periodic.hpp), and the list stores j alone. A narrower bed
// (cutoff <= W < 2 cutoff) can bring both images of one pair within reach: the list then stores an
// entry per image in reach, with images()[k] = 0 for the minimum image and 1 for the other one
// (other_image). The roles, not fixed image numbers, are stored, so a grain that wraps across the
// seam between builds keeps its entries right; an image out of reach by more than the skin at the
// build stays out of reach until the next, whichever role it takes, and a touching pair (closer
// than W/2) is always the minimum image. Below W = cutoff a grain would meet its own image; the
// model refuses such widths (Model::min_width).
#include <cstdint>
#include <vector>

namespace shields {

struct PairRange {
  // range[s_i * 2 + s_j]: squared list cutoff of a pair of species.
  double cutoff2[4];
  double cell_size;  // >= the largest cutoff
};

class NeighborList {
 public:
  // Computes the permutation that sorts the grains by cell (spatial sorting for locality).
  // `order[k]` is the old index of the grain that goes to position k.
  static void cell_order(const std::vector<double>& x, const std::vector<double>& y, double width,
                         double cell_size, std::vector<std::uint32_t>& order,
                         std::vector<std::int64_t>& keys_scratch);

  // Builds the half list (each pair once, j > i) of grains already sorted by cell. Positions are
  // remembered for the displacement test. With threads > 1 (OpenMP) contiguous blocks of rows
  // are built in parallel and joined: the list is the same, element for element, for any count.
  // A bed narrower than twice the largest cutoff is listed by image (see above); its grains
  // number below 2^31 (rows are built as 2 j + image).
  void build(const std::vector<double>& x, const std::vector<double>& y,
             const std::vector<std::uint8_t>& species, double width, const PairRange& range,
             int threads = 1);

  // The entries of `wider` (a list built at these positions with cutoffs at least range's) that
  // lie within range: the pairs a build with range would list, in the same row order (with the
  // image entries of `wider` where it has them). Positions are remembered as build() does.
  void build_subset(const NeighborList& wider, const std::vector<double>& x,
                    const std::vector<double>& y, const std::vector<std::uint8_t>& species,
                    double width, const PairRange& range);

  const std::vector<std::uint32_t>& start() const { return start_; }
  const std::vector<std::uint32_t>& neighbors() const { return neighbors_; }
  // Image of each entry of neighbors() (0 minimum, 1 other); empty when each pair has one in reach.
  const std::vector<std::uint8_t>& images() const { return images_; }
  std::size_t pair_count() const { return neighbors_.size(); }
  std::int64_t builds() const { return builds_; }
  const std::vector<double>& x_ref() const { return x_ref_; }
  const std::vector<double>& y_ref() const { return y_ref_; }

 private:
  std::vector<std::uint32_t> start_, neighbors_;
  std::vector<std::uint8_t> images_;
  std::vector<double> x_ref_, y_ref_;
  std::vector<std::int64_t> keys_;        // cell key of each grain (sorted)
  std::vector<std::int64_t> cell_key_;    // occupied cells, ascending
  std::vector<std::uint32_t> cell_begin_; // first grain of each occupied cell (+ end sentinel)
  std::int64_t builds_ = 0;
  std::vector<std::vector<std::uint32_t>> parts_;  // per-block rows of a threaded build
};

}  // namespace shields
