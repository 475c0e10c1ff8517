// Reproducible pseudo-random numbers: results that depend on a shuffle or a seeding must
// not depend on the platform's <random> engines or distributions.
#pragma once

#include <cstdint>

namespace slf {

// Vigna's splitmix64: advances `state` and returns the next 64-bit value.
inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace slf
