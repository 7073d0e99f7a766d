// The per-contact history store survives neighbour-list rebuilds and spatial re-sorting.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "shields/engine/contact_history.hpp"
#include "shields/engine/neighbors.hpp"

using namespace shields;

namespace {

struct Grains {
  std::vector<double> x, y;
  std::vector<std::uint8_t> species;
  std::vector<std::int64_t> id;
};

constexpr double width = 12.0;

PairRange range() {
  PairRange r{};
  for (double& c : r.cutoff2) c = 1.7 * 1.7;
  r.cell_size = 1.7;
  return r;
}

// Sorted by cell, as the engine keeps them; `id_scale` makes ids sparse (hash-map lookup).
Grains random_grains(unsigned seed, std::int64_t id_scale, std::size_t n = 60) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, width), uy(0, 6);
  Grains g;
  for (std::size_t i = 0; i < n; ++i) {
    g.x.push_back(ux(rng));
    g.y.push_back(uy(rng));
    g.species.push_back(static_cast<std::uint8_t>(i % 2));
    g.id.push_back(static_cast<std::int64_t>(i) * id_scale + (id_scale > 1 ? 12345 : 0));
  }
  std::vector<std::uint32_t> order;
  std::vector<std::int64_t> keys;
  NeighborList::cell_order(g.x, g.y, width, range().cell_size, order, keys);
  Grains s = g;
  for (std::size_t k = 0; k < n; ++k) {
    s.x[k] = g.x[order[k]];
    s.y[k] = g.y[order[k]];
    s.species[k] = g.species[order[k]];
    s.id[k] = g.id[order[k]];
  }
  return s;
}

// A history value that identifies the pair it belongs to.
kernels::TangentialHistory mark(std::int64_t a, std::int64_t b) {
  return {static_cast<double>(a) + 1e-3 * static_cast<double>(b), -static_cast<double>(a + b)};
}

}  // namespace

TEST(ContactHistory, SurvivesRebuildAndResorting) {
  for (std::int64_t id_scale : {1, 7}) {
    Grains g = random_grains(11, id_scale);
    NeighborList list;
    list.build(g.x, g.y, g.species, width, range());
    ContactHistory h;
    h.clear(list, g.x.size());
    // Mark every third pair and every fifth wall contact.
    std::map<std::pair<std::int64_t, std::int64_t>, kernels::TangentialHistory> expected;
    for (std::size_t i = 0; i < g.x.size(); ++i) {
      for (std::uint32_t k = list.start()[i]; k < list.start()[i + 1]; ++k) {
        if (k % 3) continue;
        const std::int64_t a = std::min(g.id[i], g.id[list.neighbors()[k]]);
        const std::int64_t b = std::max(g.id[i], g.id[list.neighbors()[k]]);
        h.pairs()[k] = mark(a, b);
        expected[{a, b}] = mark(a, b);
      }
      if (i % 5 == 0) {
        h.walls()[i] = mark(g.id[i], wall_partner);
        expected[{g.id[i], wall_partner}] = mark(g.id[i], wall_partner);
      }
    }
    const auto keyed = h.to_keyed(list, g.id);
    ASSERT_EQ(keyed.size(), expected.size());
    for (std::size_t k = 1; k < keyed.size(); ++k)
      EXPECT_TRUE(keyed[k - 1].first < keyed[k].first ||
                  (keyed[k - 1].first == keyed[k].first && keyed[k - 1].second < keyed[k].second));

    // Shuffle the grains (a different internal order), move them by less than the skin, re-sort
    // by cell and rebuild the list, as the engine does.
    std::mt19937_64 rng(5);
    std::vector<std::size_t> perm(g.x.size());
    for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    Grains moved = g;
    std::uniform_real_distribution<double> jiggle(-0.01, 0.01);
    for (std::size_t k = 0; k < perm.size(); ++k) {
      moved.x[k] = std::fmod(g.x[perm[k]] + jiggle(rng) + width, width);
      moved.y[k] = g.y[perm[k]] + jiggle(rng);
      moved.species[k] = g.species[perm[k]];
      moved.id[k] = g.id[perm[k]];
    }
    std::vector<std::uint32_t> order;
    std::vector<std::int64_t> keys;
    NeighborList::cell_order(moved.x, moved.y, width, range().cell_size, order, keys);
    Grains sorted = moved;
    for (std::size_t k = 0; k < order.size(); ++k) {
      sorted.x[k] = moved.x[order[k]];
      sorted.y[k] = moved.y[order[k]];
      sorted.species[k] = moved.species[order[k]];
      sorted.id[k] = moved.id[order[k]];
    }
    NeighborList list2;
    list2.build(sorted.x, sorted.y, sorted.species, width, range());
    ContactHistory h2;
    const std::size_t dropped = h2.from_keyed(keyed, list2, sorted.id);
    // Every marked pair is found again in the new list and keeps its value; nothing else is set.
    std::size_t found = 0;
    for (std::size_t i = 0; i < sorted.x.size(); ++i) {
      for (std::uint32_t k = list2.start()[i]; k < list2.start()[i + 1]; ++k) {
        const std::int64_t a = std::min(sorted.id[i], sorted.id[list2.neighbors()[k]]);
        const std::int64_t b = std::max(sorted.id[i], sorted.id[list2.neighbors()[k]]);
        const auto it = expected.find({a, b});
        if (it == expected.end()) {
          EXPECT_EQ(h2.pairs()[k], kernels::TangentialHistory{});
        } else {
          EXPECT_EQ(h2.pairs()[k], it->second);
          ++found;
        }
      }
      const auto it = expected.find({sorted.id[i], wall_partner});
      if (it != expected.end()) {
        EXPECT_EQ(h2.walls()[i], it->second);
        ++found;
      } else {
        EXPECT_EQ(h2.walls()[i], kernels::TangentialHistory{});
      }
    }
    EXPECT_EQ(found + dropped, expected.size());
    EXPECT_LE(dropped, expected.size() / 10);  // only pairs that the jiggle moved out of range
    // And the keyed form is the same whatever the internal order.
    if (dropped == 0) {
      EXPECT_EQ(h2.to_keyed(list2, sorted.id), keyed);
    }
  }
}

TEST(ContactHistory, DropsPairsThatAreNotInTheListAndUnknownGrains) {
  Grains g = random_grains(3, 1, 20);
  NeighborList list;
  list.build(g.x, g.y, g.species, width, range());
  // Find two grains that are not neighbours.
  std::int64_t a = -1, b = -1;
  for (std::size_t i = 0; i < g.x.size() && a < 0; ++i)
    for (std::size_t j = i + 1; j < g.x.size(); ++j) {
      const auto first = list.neighbors().begin() + list.start()[i];
      const auto last = list.neighbors().begin() + list.start()[i + 1];
      if (std::find(first, last, j) == last) {
        a = g.id[i], b = g.id[j];
        break;
      }
    }
  ASSERT_GE(a, 0);
  ContactHistory h;
  const std::vector<KeyedContact> keyed = {{std::min(a, b), std::max(a, b), {1.0, 2.0}},
                                           {1000, wall_partner, {3.0, 4.0}}};
  EXPECT_EQ(h.from_keyed(keyed, list, g.id), 2u);
  EXPECT_TRUE(h.to_keyed(list, g.id).empty());
}
