#include "shields/engine/contact_history.hpp"

#include <algorithm>
#include <unordered_map>

namespace shields {

namespace {

bool is_set(const kernels::TangentialHistory& h) { return h.spring != 0.0 || h.force != 0.0; }

// Internal index of each id: a direct table when the ids are 0..n-1 in some order (as placement
// and every state file give them), a hash map otherwise.
class IdIndex {
 public:
  explicit IdIndex(const std::vector<std::int64_t>& id) {
    const auto n = static_cast<std::int64_t>(id.size());
    dense_.assign(id.size(), -1);
    for (std::size_t i = 0; i < id.size(); ++i) {
      if (id[i] < 0 || id[i] >= n || dense_[id[i]] >= 0) {
        dense_.clear();
        break;
      }
      dense_[id[i]] = static_cast<std::int64_t>(i);
    }
    if (dense_.empty() && !id.empty())
      for (std::size_t i = 0; i < id.size(); ++i) map_[id[i]] = static_cast<std::int64_t>(i);
  }
  std::int64_t operator()(std::int64_t key) const {
    if (!dense_.empty()) return key >= 0 && key < static_cast<std::int64_t>(dense_.size()) ? dense_[key] : -1;
    const auto it = map_.find(key);
    return it == map_.end() ? -1 : it->second;
  }

 private:
  std::vector<std::int64_t> dense_;
  std::unordered_map<std::int64_t, std::int64_t> map_;
};

}  // namespace

void ContactHistory::clear(const SlotRows& rows, std::size_t n) {
  pair_.assign(rows.neighbors.size(), kernels::TangentialHistory{});
  wall_.assign(n, kernels::TangentialHistory{});
}

std::vector<KeyedContact> ContactHistory::to_keyed(const SlotRows& rows,
                                                   const std::vector<std::int64_t>& id) const {
  std::vector<KeyedContact> out;
  const auto& start = rows.start;
  const auto& nb = rows.neighbors;
  for (std::size_t i = 0; i + 1 < start.size() && i < wall_.size(); ++i) {
    for (std::uint32_t k = start[i]; k < start[i + 1] && k < pair_.size(); ++k) {
      if (!is_set(pair_[k])) continue;
      const std::int64_t a = id[i], b = id[nb[k]];
      out.push_back({std::min(a, b), std::max(a, b), pair_[k]});
    }
    if (is_set(wall_[i])) out.push_back({id[i], wall_partner, wall_[i]});
  }
  auto same_key = [](const KeyedContact& p, const KeyedContact& q) {
    return p.first == q.first && p.second == q.second;
  };
  std::sort(out.begin(), out.end(), [](const KeyedContact& p, const KeyedContact& q) {
    return p.first != q.first ? p.first < q.first : p.second < q.second;
  });
  // A narrow bed lists a pair once per image; both carry the spring only between from_keyed and
  // the next force pass (which clears the image not in contact), and then they are equal.
  out.erase(std::unique(out.begin(), out.end(), same_key), out.end());
  return out;
}

std::size_t ContactHistory::from_keyed(const std::vector<KeyedContact>& keyed,
                                       const SlotRows& rows,
                                       const std::vector<std::int64_t>& id) {
  clear(rows, id.size());
  const IdIndex index(id);
  const auto& start = rows.start;
  const auto& nb = rows.neighbors;
  std::size_t dropped = 0;
  for (const KeyedContact& c : keyed) {
    const std::int64_t a = index(c.first);
    if (a < 0) {
      ++dropped;
      continue;
    }
    if (c.second == wall_partner) {
      wall_[a] = c.history;
      continue;
    }
    const std::int64_t b = index(c.second);
    if (b < 0) {
      ++dropped;
      continue;
    }
    // Half list: the pair sits in the row of the lower internal index.
    const auto row = static_cast<std::uint32_t>(std::min(a, b));
    const auto col = static_cast<std::uint32_t>(std::max(a, b));
    const auto first = nb.begin() + start[row], last = nb.begin() + start[row + 1];
    auto it = std::find(first, last, col);
    if (it == last) {
      ++dropped;
      continue;
    }
    // Every image of the pair (a narrow bed lists up to two; W >= 2 D_l lets only one touch): the
    // tangential law clears the spring of the image not in contact at the next force pass.
    for (; it != last && *it == col; ++it) pair_[static_cast<std::size_t>(it - nb.begin())] = c.history;
  }
  return dropped;
}

}  // namespace shields
