#pragma once
// Contact history of the tangential law (kernels/tangential.hpp): one spring per touching pair
// and one per grain on the wall.
//
// Working form: one entry per slot of the rows the force pass runs over, the half neighbour list
// (pair_[k] belongs to the k-th neighbour entry, so the pair loop reads and writes it without a
// search and each thread owns the slots of its rows) or the reference back end's every pair
// (engine/backend.hpp), plus one wall entry per grain in internal order.
// Persistent form: `KeyedContact`, keyed by the pair of stable grain ids, in ascending key order.
// A neighbour-list rebuild (which may re-sort the grains) goes through the keyed form:
// to_keyed() with the old list and ids, then from_keyed() with the new ones; checkpoints store
// the keyed form, which does not depend on the internal order.
#include <cstdint>
#include <span>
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

// The rows a store is laid out on: row i's partners neighbors[start[i] .. start[i+1]), ascending,
// each image of a pair next to the other (a half neighbour list, or the reference's rows).
struct SlotRows {
  std::span<const std::uint32_t> start, neighbors;
  SlotRows(std::span<const std::uint32_t> s, std::span<const std::uint32_t> nb)
      : start(s), neighbors(nb) {}
  SlotRows(const NeighborList& list) : start(list.start()), neighbors(list.neighbors()) {}
};

class ContactHistory {
 public:
  // Every entry zero, sized for `rows` and n grains.
  void clear(const SlotRows& rows, std::size_t n);
  kernels::TangentialHistory* pairs() { return pair_.data(); }
  const kernels::TangentialHistory* pairs() const { return pair_.data(); }
  kernels::TangentialHistory* walls() { return wall_.data(); }
  const kernels::TangentialHistory* walls() const { return wall_.data(); }
  std::size_t pair_slots() const { return pair_.size(); }
  std::size_t grains() const { return wall_.size(); }

  // The non-zero entries keyed by ids (`id[i]` of internal grain i), sorted by (first, second).
  std::vector<KeyedContact> to_keyed(const SlotRows& rows, const std::vector<std::int64_t>& id) const;
  // Replaces the store by `keyed` laid out on `rows` (grains with ids `id`). Entries whose pair
  // is not in the rows, or whose grain is unknown, are dropped; returns how many.
  std::size_t from_keyed(const std::vector<KeyedContact>& keyed, const SlotRows& rows,
                         const std::vector<std::int64_t>& id);

 private:
  std::vector<kernels::TangentialHistory> pair_, wall_;
};

}  // namespace shields
