#pragma once
// Contact history of the tangential law (kernels/tangential.hpp): one spring per touching pair
// and one per grain on the wall.
//
// Working form: one entry per slot of the half neighbour list (pair_[k] belongs to the k-th
// neighbour entry, so the pair loop reads and writes it without a search and each thread owns the
// slots of its rows), plus one wall entry per grain in internal order.
// Persistent form: `KeyedContact`, keyed by the pair of stable grain ids, in ascending key order.
// A neighbour-list rebuild (which may re-sort the grains) goes through the keyed form:
// to_keyed() with the old list and ids, then from_keyed() with the new ones; checkpoints store
// the keyed form, which does not depend on the internal order.
#include <cstdint>
#include <vector>

#include "shields/engine/neighbors.hpp"
#include "shields/kernels/tangential.hpp"

namespace shields {

// A contact keyed by grain ids: first < second for two grains; second == wall_partner for the
// contact of grain `first` with the wall.
struct KeyedContact {
  std::int64_t first = 0, second = 0;
  kernels::TangentialHistory history;
  bool operator==(const KeyedContact&) const = default;
};
inline constexpr std::int64_t wall_partner = -1;

class ContactHistory {
 public:
  // Every entry zero, sized for `list` and n grains.
  void clear(const NeighborList& list, std::size_t n);
  kernels::TangentialHistory* pairs() { return pair_.data(); }
  const kernels::TangentialHistory* pairs() const { return pair_.data(); }
  kernels::TangentialHistory* walls() { return wall_.data(); }
  const kernels::TangentialHistory* walls() const { return wall_.data(); }
  std::size_t pair_slots() const { return pair_.size(); }
  std::size_t grains() const { return wall_.size(); }

  // The non-zero entries keyed by ids (`id[i]` of internal grain i), sorted by (first, second).
  std::vector<KeyedContact> to_keyed(const NeighborList& list, const std::vector<std::int64_t>& id) const;
  // Replaces the store by `keyed` laid out on `list` (grains with ids `id`). Entries whose pair
  // is not in the list, or whose grain is unknown, are dropped; returns how many.
  std::size_t from_keyed(const std::vector<KeyedContact>& keyed, const NeighborList& list,
                         const std::vector<std::int64_t>& id);

 private:
  std::vector<kernels::TangentialHistory> pair_, wall_;
};

}  // namespace shields
