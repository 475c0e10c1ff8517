#pragma once

#include <cstdint>

namespace slf {

// Bits set in x. The build targets baseline x86-64 (no -mpopcnt), where std::popcount is a
// call into libgcc (__popcountdi2); this SWAR form is inlined. The codec's random access (the
// rank of a coefficient in its flag block) and the validator's offset checks both run it per
// flag block, so both use this one.
inline uint32_t popcount64(uint64_t x) {
  x = x - ((x >> 1) & 0x5555555555555555ull);
  x = (x & 0x3333333333333333ull) + ((x >> 2) & 0x3333333333333333ull);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0Full;
  return uint32_t((x * 0x0101010101010101ull) >> 56);
}

}  // namespace slf
