#include "format/codec/haar.h"

#include <algorithm>
#include <vector>

#include "format/codec/unit_codec.h"

namespace slf::codec {
namespace {

// round(x / 2^shift), ties away from zero, for an exact integer x.
inline int32_t round_shift(int32_t x, int shift) {
  const int32_t half = int32_t(1) << (shift - 1);
  return x >= 0 ? (x + half) >> shift : -((-x + half) >> shift);
}

inline int16_t quantise_detail(int32_t scaled, int shift) {
  return int16_t(std::clamp(round_shift(scaled, shift), -127, 127));
}

}  // namespace

void forward_haar(const uint8_t* pixels, int channels, int16_t* coeffs) {
  // cur holds the averages of the current level scaled by 4^k (exact integers).
  std::vector<int32_t> cur(size_t(kUnitPixels) * channels);
  std::vector<int32_t> next(size_t(kUnitPixels / 4) * channels);
  for (size_t i = 0; i < cur.size(); ++i) cur[i] = pixels[i];
  int size = kUnitSize;
  for (int level = 1; level <= kHaarLevels; ++level) {
    const int half = size / 2;
    const int shift = 2 * level;  // detail value = scaled / 4^level
    for (int i = 0; i < half; ++i) {
      for (int j = 0; j < half; ++j) {
        for (int ch = 0; ch < channels; ++ch) {
          const int32_t c1 = cur[(size_t(2 * i) * size + 2 * j) * channels + ch];
          const int32_t c2 = cur[(size_t(2 * i) * size + 2 * j + 1) * channels + ch];
          const int32_t c3 = cur[(size_t(2 * i + 1) * size + 2 * j) * channels + ch];
          const int32_t c4 = cur[(size_t(2 * i + 1) * size + 2 * j + 1) * channels + ch];
          // The children are scaled by 4^(level-1); these sums are 4x the paper's
          // quarter-sums, i.e. the level's coefficients scaled by exactly 4^level.
          next[(size_t(i) * half + j) * channels + ch] = c1 + c2 + c3 + c4;
          const int32_t hl = c1 - c2 + c3 - c4;
          const int32_t lh = c1 + c2 - c3 - c4;
          const int32_t hh = c1 - c2 - c3 + c4;
          coeffs[(size_t(i) * kUnitSize + half + j) * channels + ch] = quantise_detail(hl, shift);
          coeffs[(size_t(half + i) * kUnitSize + j) * channels + ch] = quantise_detail(lh, shift);
          coeffs[(size_t(half + i) * kUnitSize + half + j) * channels + ch] =
              quantise_detail(hh, shift);
        }
      }
    }
    cur.swap(next);
    size = half;
  }
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j)
      for (int ch = 0; ch < channels; ++ch)
        coeffs[(size_t(i) * kUnitSize + j) * channels + ch] =
            int16_t(round_shift(cur[(size_t(i) * size + j) * channels + ch], 2 * kHaarLevels));
}

void inverse_haar(const int16_t* coeffs, int channels, uint8_t* pixels) {
  std::vector<int32_t> cur(size_t(kUnitPixels) * channels);
  std::vector<int32_t> next(size_t(kUnitPixels) * channels);
  int size = kUnitSize >> kHaarLevels;
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j)
      for (int ch = 0; ch < channels; ++ch)
        cur[(size_t(i) * size + j) * channels + ch] = coeffs[(size_t(i) * kUnitSize + j) * channels + ch];
  for (int level = kHaarLevels; level >= 1; --level) {
    const int twice = size * 2;
    for (int i = 0; i < size; ++i) {
      for (int j = 0; j < size; ++j) {
        for (int ch = 0; ch < channels; ++ch) {
          const int32_t ll = cur[(size_t(i) * size + j) * channels + ch];
          const int32_t hl = coeffs[(size_t(i) * kUnitSize + size + j) * channels + ch];
          const int32_t lh = coeffs[(size_t(size + i) * kUnitSize + j) * channels + ch];
          const int32_t hh = coeffs[(size_t(size + i) * kUnitSize + size + j) * channels + ch];
          next[(size_t(2 * i) * twice + 2 * j) * channels + ch] = ll + hl + lh + hh;
          next[(size_t(2 * i) * twice + 2 * j + 1) * channels + ch] = ll - hl + lh - hh;
          next[(size_t(2 * i + 1) * twice + 2 * j) * channels + ch] = ll + hl - lh - hh;
          next[(size_t(2 * i + 1) * twice + 2 * j + 1) * channels + ch] = ll - hl - lh + hh;
        }
      }
    }
    cur.swap(next);
    size = twice;
  }
  for (size_t i = 0; i < size_t(kUnitPixels) * channels; ++i)
    pixels[i] = uint8_t(std::clamp(cur[i], 0, 255));
}

}  // namespace slf::codec
