// Unit images and helpers shared by the codec tests.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "format/codec/unit_codec.h"

namespace slf::testing_codec {

inline UnitImage make_unit(int channels, const std::function<uint8_t(int row, int col, int ch)>& f) {
  UnitImage u;
  u.channels = channels;
  u.pixels.resize(size_t(kUnitPixels) * channels);
  for (int r = 0; r < kUnitSize; ++r)
    for (int c = 0; c < kUnitSize; ++c)
      for (int ch = 0; ch < channels; ++ch) u.pixels[(size_t(r) * kUnitSize + c) * channels + ch] = f(r, c, ch);
  return u;
}

inline uint64_t lcg(uint64_t& s) {
  s = s * 6364136223846793005ull + 1442695040888963407ull;
  return s >> 33;
}

// A smooth field plus noise: looks like a directional sphere image.
inline UnitImage smooth_unit(int channels, uint64_t seed) {
  uint64_t s = seed;
  return make_unit(channels, [&](int r, int c, int ch) {
    const int base = (r * (2 + ch) + c * (3 - ch % 2) + int(seed % 97)) % 256;
    const int v = base + int(lcg(s) % 9) - 4;
    return uint8_t(v < 0 ? 0 : v > 255 ? 255 : v);
  });
}

inline UnitImage noise_unit(int channels, uint64_t seed) {
  uint64_t s = seed;
  return make_unit(channels, [&](int, int, int) { return uint8_t(lcg(s) & 0xFF); });
}

// An encoded unit with the buffers a view points into.
struct Viewed {
  EncodedUnit unit;
  std::vector<uint8_t> offsets_le;
  UnitView view;
};

inline std::vector<Viewed> view_all(const EncodedGroup& g, int channels) {
  std::vector<Viewed> out(g.units.size());
  for (size_t i = 0; i < g.units.size(); ++i) {
    out[i].unit = g.units[i];
    out[i].offsets_le = serialise_offsets(out[i].unit);
    out[i].view = make_view(out[i].unit, out[i].offsets_le, g.table ? &*g.table : nullptr, channels);
  }
  return out;
}

}  // namespace slf::testing_codec
