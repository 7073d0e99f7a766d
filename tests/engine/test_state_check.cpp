// check_state (engine/state_check.hpp), with the limits of a script's positions (Python
// set_state), against an O(N²) search over explicit periodic images. The start-state limits and
// file/line names: tests/reliability/state_file_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "../support/support.hpp"
#include "shields/engine/state_check.hpp"
#include "shields/base/error.hpp"

using namespace shields;

namespace {

// Whether any grain reaches through the wall or any pair overlaps beyond the tolerance.
bool brute_violation(const State& s, const Model& m, double tol) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double di = m.species[s.species[i]].diameter;
    if (s.y[i] < (1 - tol) * di / 2) return true;
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double dij = (di + m.species[s.species[j]].diameter) / 2;
      for (int image = -1; image <= 1; ++image)
        if (std::hypot(s.x[j] + image * s.width - s.x[i], s.y[j] - s.y[i]) < (1 - tol) * dij)
          return true;
    }
  }
  return false;
}

bool throws(const State& s, const Model& m, double tol) {
  try {
    check_state(s, m.size_ratio, {tol, tol});
    return false;
  } catch (const Error&) {
    return true;
  }
}

}  // namespace

TEST(StateCheck, AgreesWithBruteForceOnRandomConfigurations) {
  std::mt19937_64 rng(11);
  int violations = 0, clean = 0;
  for (double width : {3.5, 12.0, 30.0}) {  // check_state reads the state's width; 3.5: two cells
    for (int trial = 0; trial < 150; ++trial) {
      const std::size_t n = 3 + static_cast<std::size_t>(trial % 12);
      const Model m = test::model_with({"system.n=" + std::to_string(n), "system.width=12"});
      State s;
      s.width = width;
      s.resize(n);
      std::uniform_real_distribution<double> ux(0, width), uy(0.3, 14.0);
      for (std::size_t i = 0; i < n; ++i) {
        s.x[i] = ux(rng);
        s.y[i] = uy(rng);
        s.species[i] = static_cast<std::uint8_t>(i % 2);
        s.id[i] = static_cast<std::int64_t>(i);
      }
      const bool expected = brute_violation(s, m, 0.1);
      EXPECT_EQ(throws(s, m, 0.1), expected) << "width " << width << " trial " << trial;
      (expected ? violations : clean) += 1;
    }
  }
  EXPECT_GT(violations, 50);  // both outcomes are exercised
  EXPECT_GT(clean, 50);
  std::printf("%d configurations refused, %d accepted\n", violations, clean);
}

TEST(StateCheck, NamesThePairAcrossThePeriodicBoundaryAndTheWall) {
  const Model m = test::model_with({"system.n=3", "system.width=12"});
  // Grains 0 and 2 touch across x = 0 with 5 % overlap (allowed), 1 is far away.
  State s = test::make_state(12.0, {{0.2, 5, 0, 0, 0}, {6, 5, 0, 0, 0}, {11.25, 5, 0, 0, 0}});
  EXPECT_NO_THROW(check_state(s, m.size_ratio, {0.1, 0.1}));
  s.x[2] = 11.6;  // 0.6 apart: 40 % overlap
  try {
    check_state(s, m.size_ratio, {0.1, 0.1});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("grain 0 overlaps grain 2"), std::string::npos)
        << e.what();
  }
  s.x[2] = 9;
  s.y[1] = 0.44;  // radius 0.5, 12 % into the wall
  EXPECT_THROW(check_state(s, m.size_ratio, {0.1, 0.1}), Error);
  s.y[1] = 0.46;
  EXPECT_NO_THROW(check_state(s, m.size_ratio, {0.1, 0.1}));
  s.vx[1] = NAN;
  EXPECT_THROW(check_state(s, m.size_ratio, {0.1, 0.1}), Error);
}

TEST(StateCheck, StartStateLimitsAllowWhatAScriptMayNotAndNameGrainsTheCallersWay) {
  const double r = test::default_size_ratio();
  // A small grain with its centre 0.2 above the wall (60 % into it), and a pair 0.55 of their
  // contact distance apart (45 % overlap): a start state may hold both (run.start_from accepts
  // centres at y >= 0 and overlaps up to half the contact distance), a script's positions not.
  State s = test::make_state(12.0, {{1, 0.2, 0, 0, 0}, {5, 3, 0, 0, 0}, {5.55, 3, 0, 0, 0}});
  EXPECT_NO_THROW(check_state(s, r, start_state_limits));
  EXPECT_THROW(check_state(s, r, {0.1, 0.1}), Error);
  s.y[0] = 0;  // the centre on the wall: still a start state
  EXPECT_NO_THROW(check_state(s, r, start_state_limits));
  s.y[0] = -1e-12;
  const GrainName name = [&](std::size_t i) {
    return "bed.csv: grain id " + std::to_string(s.id[i]);
  };
  try {
    check_state(s, r, start_state_limits, name);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bed.csv: grain id 0: y = "), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("below the bottom wall"), std::string::npos) << e.what();
  }
  s.y[0] = 1;
  s.x[2] = 5.45;  // 0.45 apart: 55 % overlap, beyond half
  try {
    check_state(s, r, start_state_limits, name);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bed.csv: grain id 1 overlaps bed.csv: grain id 2"),
              std::string::npos)
        << e.what();
  }
  s.x[2] = 7;
  s.id[2] = 1;
  EXPECT_THROW(check_state(s, r, start_state_limits), Error);  // a duplicate id
  s.id[2] = 2;
  s.width = std::numeric_limits<double>::infinity();
  EXPECT_THROW(check_state(s, r, start_state_limits), Error);
}
