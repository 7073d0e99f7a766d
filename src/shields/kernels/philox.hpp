#pragma once
// Philox4x32-10 (Salmon, Moraes, Dror & Shaw 2011, "Parallel random numbers: as easy as 1, 2, 3"):
// a counter-based generator. Four 32-bit words of output are a bijective function of a 128-bit
// counter under a 64-bit key, so the random numbers of (seed, grain id, eddy index) are computed
// where they are needed, in any order, on any thread, with no state to save or split
// (docs/model.md, "Turbulent fluctuations"). tests/kernels/test_philox.cpp checks the published
// known-answer vectors.
#include <array>
#include <cmath>
#include <cstdint>

namespace shields::kernels {

using Philox4x32Counter = std::array<std::uint32_t, 4>;
using Philox4x32Key = std::array<std::uint32_t, 2>;

constexpr Philox4x32Counter philox4x32_10(Philox4x32Counter ctr, Philox4x32Key key) {
  constexpr std::uint32_t m0 = 0xD2511F53u, m1 = 0xCD9E8D57u;
  constexpr std::uint32_t w0 = 0x9E3779B9u, w1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    if (round > 0) {
      key[0] += w0;
      key[1] += w1;
    }
    const std::uint64_t p0 = static_cast<std::uint64_t>(m0) * ctr[0];
    const std::uint64_t p1 = static_cast<std::uint64_t>(m1) * ctr[2];
    const auto hi0 = static_cast<std::uint32_t>(p0 >> 32), lo0 = static_cast<std::uint32_t>(p0);
    const auto hi1 = static_cast<std::uint32_t>(p1 >> 32), lo1 = static_cast<std::uint32_t>(p1);
    ctr = {hi1 ^ ctr[1] ^ key[0], lo1, hi0 ^ ctr[3] ^ key[1], lo0};
  }
  return ctr;
}

// A double uniform in [0, 1) with 53 random bits from two 32-bit words.
constexpr double uniform53(std::uint32_t a, std::uint32_t b) {
  return (static_cast<double>(a >> 5) * 67108864.0 + static_cast<double>(b >> 6)) *
         (1.0 / 9007199254740992.0);
}

// Two independent standard normal numbers from the four words of one Philox block
// (Box–Muller: 1 − u1 is in (0, 1], so the logarithm is finite).
inline std::array<double, 2> normal_pair(const Philox4x32Counter& r) {
  constexpr double two_pi = 6.283185307179586476925286766559;
  const double u1 = uniform53(r[0], r[1]), u2 = uniform53(r[2], r[3]);
  const double radius = std::sqrt(-2.0 * std::log(1.0 - u1));
  return {radius * std::cos(two_pi * u2), radius * std::sin(two_pi * u2)};
}

}  // namespace shields::kernels
