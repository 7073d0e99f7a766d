// The engine reproduces its golden outputs (tests/golden/golden.hpp): bit for bit unless a case
// lists a tolerance below.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "golden.hpp"

using namespace shields;

namespace {

const std::filesystem::path data_dir = std::filesystem::path(SHIELDS_SOURCE_DIR) / "tests/golden/data";

// Relative tolerance per field (relative to the largest magnitude of the field); 0: bitwise.
// Everything is bitwise but the grain force moments: they take the contact force from the force
// pass's formula K (1/r - 1/D_ij) (one formula for the force and its moments) where the stored
// values used K (1 - r/D_ij) / r, a round-off change of ~1e-14 relative.
double tolerance(const std::string& field) {
  return field.rfind("moment", 0) == 0 ? 1e-12 : 0.0;
}

class Golden : public ::testing::TestWithParam<golden::Case> {};

// `threaded_tol` > 0: a threaded case on one thread (the reference back end), every field within
// that relative tolerance (of the field's largest magnitude; the observables, whose entries differ
// in kind, each of its own), the thread count, the observables' last entry, left out.
void expect_stored_values(const golden::Case& c, double threaded_tol = 0) {
  const State bed = golden::table_state(golden::read_table(data_dir / "dense_bed.txt"));
  const golden::Table want = golden::read_table(data_dir / (c.name + ".txt"));
  const golden::Table got = c.compute(bed);
  ASSERT_EQ(want.size(), got.size());
  for (const auto& [name, w] : want) {
    const double tol = threaded_tol > 0 ? std::max(threaded_tol, tolerance(name)) : tolerance(name);
    ASSERT_TRUE(got.count(name)) << name;
    const std::vector<double>& g = got.at(name);
    ASSERT_EQ(w.size(), g.size()) << name;
    const bool each = threaded_tol > 0 && name == "observables";
    double scale = 0;
    for (double v : w) scale = std::max(scale, std::abs(v));
    std::size_t bad = 0, first = w.size();
    double worst = 0;
    for (std::size_t k = 0; k < w.size() - (each ? 1 : 0); ++k) {
      if (each) scale = std::abs(w[k]);
      if (scale > 0) worst = std::max(worst, std::abs(w[k] - g[k]) / scale);
      const bool same = tol == 0 ? std::memcmp(&w[k], &g[k], sizeof(double)) == 0
                                 : std::abs(w[k] - g[k]) <= tol * scale;
      if (!same && bad++ == 0) first = k;
    }
    if (tol > 0 && worst > 0)
      std::printf("%s %s: largest difference %.2e of the field's largest magnitude\n",
                  c.name.c_str(), name.c_str(), worst);
    EXPECT_EQ(bad, 0u) << c.name << ": field " << name << " differs in " << bad << " of "
                       << w.size() << " values, first [" << first << "]: stored "
                       << (first < w.size() ? w[first] : 0.0) << ", now "
                       << (first < w.size() ? g[first] : 0.0);
  }
}

TEST_P(Golden, ReproducesStoredValues) { expect_stored_values(GetParam()); }

// Every one-thread case over every pair (the reference back end, engine/backend.hpp; friction's
// springs on its own rows): the same stored values, bit for bit, so the neighbour list, its cells
// and images miss no pair there. The threaded cases sum their forces in another order (blocks
// and their spill, docs/performance.md "OpenMP threads"): on one thread over every pair they
// agree within kThreadedTolerance of each field's largest magnitude (round-off of a reordered
// sum, grown over the run case's steps).
constexpr double kThreadedTolerance = 1e-10;

TEST_P(Golden, ReproducesStoredValuesOnTheReferenceBackEnd) {
  const golden::Case& c = GetParam();
  const bool threaded = c.name.find("threads") != std::string::npos;
  golden::on_reference_backend() = true;
  expect_stored_values(c, threaded ? kThreadedTolerance : 0.0);
  golden::on_reference_backend() = false;
}

INSTANTIATE_TEST_SUITE_P(Cases, Golden, ::testing::ValuesIn(golden::cases()),
                         [](const auto& info) {
                           std::string n = info.param.name;
                           std::replace(n.begin(), n.end(), '.', '_');
                           return n;
                         });

// The comparison itself can fail: a one-ulp change of one stored value is caught.
TEST(GoldenFormat, HexRoundTripAndOneUlpChangeIsSeen) {
  golden::Table t{{"a", {0.1, -3.5e-300, 1e300, 0.0}}};
  const golden::Table back = golden::parse_table(golden::format_table(t));
  ASSERT_EQ(back.at("a").size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(back.at("a")[k], t.at("a")[k]);
  golden::Table changed = back;
  changed.at("a")[0] = std::nextafter(changed.at("a")[0], 1.0);
  EXPECT_NE(changed.at("a")[0], t.at("a")[0]);
}

}  // namespace
