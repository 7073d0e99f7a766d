#pragma once
// Stable hashes for run identities and derived seeds. Both must never change between versions:
// existing catalogs and the seeds of published sweeps depend on them.
#include <cstdint>
#include <string_view>

namespace shields::sweep {

// splitmix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// FNV-1a, 64 bit, over bytes.
constexpr std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The seed of one run: a function of the plan's base seed, the point's identity (0 when every
// point shares its replicas' initial configurations) and the replica index. Kept below 2^62 so
// that it fits the range of system.seed.
constexpr std::uint64_t derive_seed(std::uint64_t base_seed, std::uint64_t point_hash,
                                    std::uint64_t replica) {
  std::uint64_t h = splitmix64(base_seed);
  h = splitmix64(h ^ point_hash);
  h = splitmix64(h ^ (replica + 1));
  return h & ((std::uint64_t{1} << 62) - 1);
}

}  // namespace shields::sweep
