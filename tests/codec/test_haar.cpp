// The quantised transform: exactness, the paper's formulas, and the worst-case error bound
// (spec/codec.md §2) swept over crafted 8x8 trees.
#include "format/codec/haar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <functional>
#include <vector>

#include "format/codec/unit_codec.h"

namespace slf {
namespace {

using Block = std::array<uint8_t, 64>;

// Runs blocks through forward + inverse, 256 independent 8x8 trees per unit image (the
// trees do not interact), and returns the largest per-channel error seen.
class BoundSweep {
 public:
  void add(const Block& b) {
    pending_.push_back(b);
    if (pending_.size() == size_t(kSubblockCount)) flush();
  }
  int finish() {
    if (!pending_.empty()) flush();
    return worst_;
  }
  int64_t blocks() const { return blocks_; }

 private:
  void flush() {
    std::vector<uint8_t> px(kUnitPixels, 0), out(kUnitPixels);
    std::vector<int16_t> coeffs(kUnitPixels);
    for (size_t k = 0; k < pending_.size(); ++k) {
      const int r0 = int(k / 16) * 8, c0 = int(k % 16) * 8;
      for (int i = 0; i < 64; ++i) px[size_t(r0 + i / 8) * kUnitSize + c0 + i % 8] = pending_[k][size_t(i)];
    }
    codec::forward_haar(px.data(), 1, coeffs.data());
    for (int i = 0; i < kUnitPixels; ++i) {
      const int level = codec::coefficient_level(i / kUnitSize, i % kUnitSize);
      if (level == 0) ASSERT_TRUE(coeffs[size_t(i)] >= 0 && coeffs[size_t(i)] <= 255);
      else ASSERT_TRUE(coeffs[size_t(i)] >= -127 && coeffs[size_t(i)] <= 127);
    }
    codec::inverse_haar(coeffs.data(), 1, out.data());
    for (int i = 0; i < kUnitPixels; ++i) worst_ = std::max(worst_, std::abs(int(px[size_t(i)]) - int(out[size_t(i)])));
    blocks_ += int64_t(pending_.size());
    pending_.clear();
  }
  std::vector<Block> pending_;
  int worst_ = 0;
  int64_t blocks_ = 0;
};

TEST(Haar, FormulasAndMallatLayout) {
  // One 2x2 quad at the top-left, the rest zero: level-1 coefficients at (0,64),(64,0),(64,64).
  std::vector<uint8_t> px(kUnitPixels, 0);
  px[0] = 40;   // c1
  px[1] = 20;   // c2
  px[128] = 8;  // c3
  px[129] = 4;  // c4
  std::vector<int16_t> k(kUnitPixels);
  codec::forward_haar(px.data(), 1, k.data());
  EXPECT_EQ(k[0 * 128 + 64], (40 - 20 + 8 - 4) / 4);   // HL1 = (c1-c2+c3-c4)/4 = 6
  EXPECT_EQ(k[64 * 128 + 0], (40 + 20 - 8 - 4) / 4);   // LH1 = 12
  EXPECT_EQ(k[64 * 128 + 64], (40 - 20 - 8 + 4) / 4);  // HH1 = 4
  // LL1 = 18 lands in LL2's quad: HL2 = (18 - 0 + 0 - 0)/4 = 4.5 -> 5 (ties away from 0).
  EXPECT_EQ(k[0 * 128 + 32], 5);
  EXPECT_EQ(k[32 * 128 + 0], 5);
  EXPECT_EQ(k[32 * 128 + 32], 5);
  // LL2 = 4.5 -> level-3 details 4.5/4 = 1.125 -> 1; LL3 = 1.125 -> 1.
  EXPECT_EQ(k[0 * 128 + 16], 1);
  EXPECT_EQ(k[0], 1);
}

TEST(Haar, ConstantAndExtremeUnitsAreExact) {
  for (int value : {0, 1, 127, 128, 254, 255}) {
    std::vector<uint8_t> px(size_t(kUnitPixels) * 3, uint8_t(value)), out(px.size());
    std::vector<int16_t> k(px.size());
    codec::forward_haar(px.data(), 3, k.data());
    for (int i = 0; i < kUnitPixels; ++i)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(k[size_t(i) * 3 + c], codec::coefficient_level(i / 128, i % 128) == 0 ? value : 0);
    codec::inverse_haar(k.data(), 3, out.data());
    EXPECT_EQ(out, px);
  }
}

TEST(Haar, BoundOnQuadrantConstantBlocks) {
  // 4x4 quadrants from a 16-value alphabet (16^4 blocks): exercises level-3 rounding.
  const uint8_t alphabet[16] = {0, 1, 2, 3, 63, 64, 65, 126, 127, 128, 129, 191, 192, 253, 254, 255};
  BoundSweep sweep;
  for (int m = 0; m < 1 << 16; ++m) {
    Block b;
    for (int i = 0; i < 64; ++i) {
      const int q = (i / 8 / 4) * 2 + (i % 8) / 4;
      b[size_t(i)] = alphabet[(m >> (4 * q)) & 15];
    }
    sweep.add(b);
  }
  EXPECT_LE(sweep.finish(), kMaxQuantisationError);
}

TEST(Haar, BoundOnBinaryQuadPatterns) {
  // Every 2x2-constant block over {0, 255} (2^16): saturating level-2 and level-3 details.
  BoundSweep sweep;
  for (int m = 0; m < 1 << 16; ++m) {
    Block b;
    for (int i = 0; i < 64; ++i) b[size_t(i)] = (m >> ((i / 16) * 4 + (i % 8) / 2)) & 1 ? 255 : 0;
    sweep.add(b);
  }
  EXPECT_LE(sweep.finish(), kMaxQuantisationError);
}

TEST(Haar, BoundOnEveryQuadOfASmallAlphabetInEveryContext) {
  // All 2x2 quads over 8 values (8^4), placed in the top-left quad of a block whose other
  // pixels take one of several constants: every level sees the quad's rounding.
  const uint8_t alphabet[8] = {0, 1, 2, 3, 127, 128, 254, 255};
  BoundSweep sweep;
  for (uint8_t context : {uint8_t(0), uint8_t(1), uint8_t(2), uint8_t(129), uint8_t(255)}) {
    for (int m = 0; m < 8 * 8 * 8 * 8; ++m) {
      Block b;
      b.fill(context);
      b[0] = alphabet[m & 7];
      b[1] = alphabet[(m >> 3) & 7];
      b[8] = alphabet[(m >> 6) & 7];
      b[9] = alphabet[(m >> 9) & 7];
      sweep.add(b);
    }
  }
  EXPECT_LE(sweep.finish(), kMaxQuantisationError);
}

TEST(Haar, BoundOnHalfIntegerSeekingBlocks) {
  // Blocks built so that many coefficients sit on .5 ties (odd sums at every level), the
  // only place where a coefficient's error reaches 1/2, plus random bytes.
  BoundSweep sweep;
  uint64_t s = 12345;
  auto next = [&] { s = s * 6364136223846793005ull + 1442695040888963407ull; return uint32_t(s >> 33); };
  for (int n = 0; n < 200000; ++n) {
    Block b;
    const int mode = n % 4;
    for (int i = 0; i < 64; ++i) {
      const uint32_t r = next();
      switch (mode) {
        case 0: b[size_t(i)] = uint8_t(r); break;
        case 1: b[size_t(i)] = (r & 1) ? 255 : 0; break;
        case 2: b[size_t(i)] = uint8_t((r & 3) + ((r >> 2) & 1 ? 252 : 0)); break;
        default: b[size_t(i)] = uint8_t(((r & 1) ? 2 : 0) + ((i % 2) ^ ((i / 8) % 2))); break;
      }
    }
    sweep.add(b);
  }
  EXPECT_LE(sweep.finish(), kMaxQuantisationError);
  EXPECT_EQ(sweep.blocks(), 200000);
}

TEST(Haar, CheckerboardsSaturateDetailsAtEveryScale) {
  for (int scale : {1, 2, 4}) {
    std::vector<uint8_t> px(kUnitPixels), out(kUnitPixels);
    for (int r = 0; r < kUnitSize; ++r)
      for (int c = 0; c < kUnitSize; ++c) px[size_t(r) * kUnitSize + c] = ((r / scale + c / scale) % 2) ? 255 : 0;
    std::vector<int16_t> k(kUnitPixels);
    codec::forward_haar(px.data(), 1, k.data());
    // The HH detail at the checkerboard's own scale is +-127.5, stored clamped as -+127.
    const int level = scale == 1 ? 1 : scale == 2 ? 2 : 3;
    const int side = kUnitSize >> level;
    EXPECT_EQ(std::abs(k[size_t(side) * kUnitSize + side]), 127) << "scale " << scale;
    codec::inverse_haar(k.data(), 1, out.data());
    int worst = 0;
    for (int i = 0; i < kUnitPixels; ++i) worst = std::max(worst, std::abs(int(px[size_t(i)]) - int(out[size_t(i)])));
    EXPECT_LE(worst, kMaxQuantisationError);
  }
}

}  // namespace
}  // namespace slf
