// run/observers.cpp: a profile row with NaN or inf is never written.
#include <gtest/gtest.h>

#include <cmath>

#include "reliability.hpp"
#include "shields/run/observers.hpp"

using namespace shields;
using shields::test::contains;

TEST(ReliabilityObservers, NonFiniteProfileValueThrowsNumericalError) {
  Profile p;
  p.time = 1.5;
  p.layers.resize(2);
  p.layers[0].y = 0.5;
  EXPECT_NO_THROW(profile_csv_rows(p, 0, true));
  p.layers[1].y = 1.5;
  p.layers[1].grain_velocity = -NAN;  // what gamma = inf once gave
  try {
    profile_csv_rows(p, 0, true);
    FAIL() << "no exception";
  } catch (const NumericalError& e) {
    EXPECT_TRUE(contains(e.what(), "profiles.csv (t = 1.5, layer y = 1.5) would hold nan"))
        << e.what();
  }
  p.layers[1].grain_velocity = INFINITY;
  EXPECT_THROW(profile_csv_rows(p, 0, false), NumericalError);
}
