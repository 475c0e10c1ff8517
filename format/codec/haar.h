// Internal: the 3-level nonstandard Haar transform of a 128 x 128 unit (spec/codec.md §2).
// Coefficients live in the Mallat layout, one int16 per channel, row-major, channels
// interleaved: LL3 averages in [0, 255], details in [-127, 127] after quantisation.
#pragma once

#include <cstdint>

namespace slf::codec {

// Level of the coefficient at (row, col) of the Mallat layout: 0 for an LL3 average,
// 1..3 for a detail of that level (1 = finest, 64 x 64 blocks).
inline int coefficient_level(int row, int col) {
  const int m = row > col ? row : col;
  return m < 16 ? 0 : m < 32 ? 3 : m < 64 ? 2 : 1;
}

// Number of pixels a coefficient influences (its basis function's support): the weight of
// its squared error in the unit's pixel-domain squared error (the Haar basis is orthogonal).
inline int coefficient_weight(int level) { return level == 0 ? 64 : 1 << (2 * level); }

// Exact transform (integers scaled by 4^k at level k), then each coefficient rounded on its
// own to the nearest integer, ties away from zero; details clamped to [-127, 127].
// `pixels` holds kUnitPixels * channels bytes, `coeffs` receives as many int16.
void forward_haar(const uint8_t* pixels, int channels, int16_t* coeffs);

// Inverse: integer sums (no division, no intermediate clamping), final clamp to [0, 255].
void inverse_haar(const int16_t* coeffs, int channels, uint8_t* pixels);

}  // namespace slf::codec
