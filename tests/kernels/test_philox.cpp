// The counter-based generator of the turbulent fluctuations (kernels/philox.hpp): the published
// known-answer vectors of Philox4x32-10 (Random123's kat_vectors), and the uniforms and normals
// made from its words.
#include <gtest/gtest.h>

#include <cmath>

#include "shields/kernels/philox.hpp"

using namespace shields::kernels;

TEST(Philox, KnownAnswerVectors) {
  EXPECT_EQ(philox4x32_10({0, 0, 0, 0}, {0, 0}),
            (Philox4x32Counter{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}));
  EXPECT_EQ(philox4x32_10({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
                          {0xffffffffu, 0xffffffffu}),
            (Philox4x32Counter{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}));
  EXPECT_EQ(philox4x32_10({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u},
                          {0xa4093822u, 0x299f31d0u}),
            (Philox4x32Counter{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}));
}

TEST(Philox, UniformsCoverTheUnitIntervalWithoutReachingOne) {
  EXPECT_EQ(uniform53(0, 0), 0.0);
  EXPECT_LT(uniform53(0xffffffffu, 0xffffffffu), 1.0);
  EXPECT_EQ(uniform53(0xffffffffu, 0xffffffffu), 1.0 - std::ldexp(1.0, -53));
}

// Box–Muller over consecutive counters: mean 0, variance 1, the two normals uncorrelated, and the
// fourth moment 3 (a Gaussian's), each within four standard errors of 100 000 pairs.
TEST(Philox, NormalPairsAreStandardGaussians) {
  constexpr int n = 100000;
  double m[2] = {0, 0}, v[2] = {0, 0}, k4 = 0, cross = 0;
  for (std::uint32_t c = 0; c < n; ++c) {
    const auto z = normal_pair(philox4x32_10({c, 0, 7, 0}, {12345u, 678u}));
    for (int d = 0; d < 2; ++d) {
      m[d] += z[d];
      v[d] += z[d] * z[d];
    }
    k4 += z[0] * z[0] * z[0] * z[0];
    cross += z[0] * z[1];
  }
  const double se = 1.0 / std::sqrt(n);
  for (int d = 0; d < 2; ++d) {
    EXPECT_NEAR(m[d] / n, 0.0, 4 * se);
    EXPECT_NEAR(v[d] / n, 1.0, 4 * std::sqrt(2.0) * se);
  }
  EXPECT_NEAR(cross / n, 0.0, 4 * se);
  EXPECT_NEAR(k4 / n, 3.0, 4 * std::sqrt(96.0) * se);
}
