#include "format/codec/unit_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>

#include "format/codec/haar.h"
#include "tests/codec/codec_test_util.h"

namespace slf {
namespace {

using testing_codec::make_unit;
using testing_codec::noise_unit;
using testing_codec::smooth_unit;
using testing_codec::view_all;

EncodeOptions options(int channels, bool vq, double alpha) {
  EncodeOptions o;
  o.channels = channels;
  o.vq = vq;
  o.alpha = alpha;
  return o;
}

EncodedGroup encode(const std::vector<UnitImage>& units, const EncodeOptions& o) {
  auto g = encode_group(units, o);
  EXPECT_TRUE(g.ok()) << g.status().to_string();
  return std::move(g).value();
}

// Every access path agrees with decode_unit; returns the decoded pixels.
std::vector<uint8_t> decode_and_cross_check(const UnitView& v) {
  EXPECT_TRUE(check_unit(v).ok()) << check_unit(v).to_string();
  const int ch = v.channels;
  std::vector<uint8_t> whole(size_t(kUnitPixels) * ch);
  decode_unit(v, whole.data());
  PathCursor cursor;
  DecodeStats stats;
  for (int r = 0; r < kUnitSize; ++r) {
    for (int c = 0; c < kUnitSize; ++c) {
      uint8_t a[4], b[4], inc[4];
      decode_pixel(v, r, c, a, RankMethod::kPopcount);
      decode_pixel(v, r, c, b, RankMethod::kTable16);
      decode_pixel_incremental(v, r, c, cursor, inc, (r + c) % 2 ? RankMethod::kTable16 : RankMethod::kPopcount, &stats);
      for (int k = 0; k < ch; ++k) {
        const uint8_t w = whole[(size_t(r) * kUnitSize + c) * ch + k];
        if (a[k] != w || b[k] != w || inc[k] != w) {
          ADD_FAILURE() << "pixel (" << r << ", " << c << ") channel " << k << ": unit " << int(w)
                        << " popcount " << int(a[k]) << " table16 " << int(b[k]) << " incremental "
                        << int(inc[k]);
          return whole;
        }
      }
    }
  }
  EXPECT_EQ(stats.lookups, uint64_t(kUnitPixels));
  EXPECT_EQ(stats.level_hits + stats.level_misses, uint64_t(kUnitPixels) * kHaarLevels);
  return whole;
}

int max_error(const UnitImage& a, const std::vector<uint8_t>& b) {
  int m = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) m = std::max(m, std::abs(int(a.pixels[i]) - int(b[i])));
  return m;
}

TEST(UnitCodec, AlphaOneWithoutVqIsWithinTheQuantisationBound) {
  for (int ch : {3, 4}) {
    std::vector<UnitImage> units = {smooth_unit(ch, 1), noise_unit(ch, 2)};
    const EncodedGroup g = encode(units, options(ch, false, 1.0));
    ASSERT_FALSE(g.table.has_value());
    auto views = view_all(g, ch);
    for (size_t u = 0; u < units.size(); ++u) {
      const auto out = decode_and_cross_check(views[u].view);
      EXPECT_LE(max_error(units[u], out), kMaxQuantisationError) << "unit " << u << " ch " << ch;
    }
  }
}

TEST(UnitCodec, VqDecodesConsistentlyAndStaysClose) {
  std::vector<UnitImage> units;
  for (int i = 0; i < 8; ++i) units.push_back(smooth_unit(3, 10 + uint64_t(i)));
  const EncodedGroup g = encode(units, options(3, true, 0.15));
  ASSERT_TRUE(g.table.has_value());
  EXPECT_LE(g.table->entries, 256);
  EXPECT_EQ(g.table->data.size(), size_t(g.table->entries) * 3);
  auto views = view_all(g, 3);
  for (size_t u = 0; u < units.size(); ++u) {
    const auto out = decode_and_cross_check(views[u].view);
    double se = 0;
    for (size_t i = 0; i < out.size(); ++i) se += std::pow(double(out[i]) - units[u].pixels[i], 2);
    const double psnr = 10 * std::log10(255.0 * 255.0 / (se / double(out.size())));
    EXPECT_GT(psnr, 20.0) << "unit " << u;
  }
}

TEST(UnitCodec, FewDistinctVectorsGiveAnExactTable) {
  // Two colours in 8x8 tiles: few distinct averages and no details at all.
  std::vector<UnitImage> units = {make_unit(3, [](int r, int c, int ch) {
    return uint8_t(((r / 8 + c / 8) % 2) ? 200 - ch : 10 + ch);
  })};
  const EncodedGroup g = encode(units, options(3, true, 0.5));
  ASSERT_TRUE(g.table.has_value());
  EXPECT_EQ(g.table->entries, 2);
  auto views = view_all(g, 3);
  EXPECT_EQ(max_error(units[0], decode_and_cross_check(views[0].view)), 0);
}

TEST(UnitCodec, AveragesAlwaysStayAndAlphaZeroLeavesOnlyThem) {
  const std::vector<UnitImage> units = {noise_unit(3, 5)};
  for (double alpha : {0.0, 0.001, 1.0 / 64}) {
    const EncodedGroup g = encode(units, options(3, false, alpha));
    const EncodedUnit& u = g.units[0];
    EXPECT_EQ(u.coefficient_count, 256u);
    EXPECT_EQ(u.nonnull_subblocks, 4);  // LL3 = subblocks 0, 1, 16, 17
    EXPECT_EQ(u.tags[0], 1);
    EXPECT_EQ(u.tags[1], 2);
    EXPECT_EQ(u.tags[16], 3);
    EXPECT_EQ(u.tags[17], 4);
    auto views = view_all(g, 3);
    const auto out = decode_and_cross_check(views[0].view);
    // Every pixel equals the (rounded) average of its 8x8 block.
    for (int r = 0; r < kUnitSize; ++r)
      for (int c = 0; c < kUnitSize; ++c) {
        int sum = 0;
        for (int y = 0; y < 8; ++y)
          for (int x = 0; x < 8; ++x) sum += units[0].pixels[(size_t((r & ~7) + y) * kUnitSize + (c & ~7) + x) * 3];
        ASSERT_EQ(out[(size_t(r) * kUnitSize + c) * 3], (sum + 32) / 64);
      }
  }
}

TEST(UnitCodec, TargetAlphaIsMetExactly) {
  const std::vector<UnitImage> units = {noise_unit(3, 7)};
  for (double alpha : {0.05, 0.10, 0.15, 0.5, 1.0}) {
    const EncodedGroup g = encode(units, options(3, true, alpha));
    EXPECT_EQ(g.units[0].coefficient_count, uint32_t(std::llround(alpha * kUnitPixels))) << alpha;
  }
}

TEST(UnitCodec, GivenTauDeletesExactlyTheSmallNorms) {
  const UnitImage img = smooth_unit(3, 3);
  std::vector<int16_t> coeffs(size_t(kUnitPixels) * 3);
  codec::forward_haar(img.pixels.data(), 3, coeffs.data());
  EncodeOptions o = options(3, false, 0);
  o.tau = 6.0;
  const EncodedGroup g = encode({img}, o);
  auto views = view_all(g, 3);
  // Rebuild the kept set from the map and compare with the rule.
  uint32_t expected = 0;
  for (int r = 0; r < kUnitSize; ++r)
    for (int c = 0; c < kUnitSize; ++c) {
      const int16_t* v = &coeffs[(size_t(r) * kUnitSize + c) * 3];
      const int64_t n2 = int64_t(v[0]) * v[0] + int64_t(v[1]) * v[1] + int64_t(v[2]) * v[2];
      if (codec::coefficient_level(r, c) == 0 || (n2 > 0 && double(n2) >= 36.0)) ++expected;
    }
  EXPECT_EQ(g.units[0].coefficient_count, expected);
  decode_and_cross_check(views[0].view);
}

TEST(UnitCodec, SizeAccountingMatchesThePaper) {
  std::vector<UnitImage> units;
  for (int i = 0; i < 4; ++i) units.push_back(i % 2 ? noise_unit(3, uint64_t(i)) : smooth_unit(3, uint64_t(i)));
  units.push_back(make_unit(3, [](int r, int c, int) { return uint8_t((r / 32 + c / 32) % 2 ? 255 : 0); }));
  for (int G : {1, 4, 8}) {
    std::vector<UnitImage> group(units.begin(), units.begin() + std::min<size_t>(size_t(G), units.size()));
    while (int(group.size()) < G) group.push_back(smooth_unit(3, 100 + group.size()));
    for (double alpha : {0.05, 0.10, 0.15}) {
      const EncodedGroup g = encode(group, options(3, true, alpha));
      uint64_t real_total = uint64_t(g.table->data.size());
      for (const EncodedUnit& u : g.units) {
        const uint64_t real = u.tags.size() + u.flags.size() + 2 * u.offsets.size() + u.stream.size();
        const double a = unit_alpha(u), b = unit_beta(u);
        const double paper = 16384 * a + 10 * 256 * b + 256;
        EXPECT_EQ(real, unit_coded_bytes(u, true, 3));
        EXPECT_NEAR(double(real), paper, 1e-6);
        EXPECT_NEAR(unit_rho(u, true, 3), a / 3 + 5 * b / 96 + 1.0 / 192, 1e-12);
        EXPECT_LE(a, alpha + 0.5 / 16384);  // structured units may have fewer details
        real_total += real;
      }
      EXPECT_EQ(real_total, group_coded_bytes(g, 3));
      // With a full table, the table costs 768 / G bytes per unit.
      if (g.table->entries == 256) {
        double per_unit_table = double(g.table->data.size()) / G;
        EXPECT_DOUBLE_EQ(per_unit_table, 768.0 / G);
      }
    }
  }
}

TEST(UnitCodec, DeterministicAcrossRunsAndThreadCounts) {
  std::vector<UnitImage> units;
  for (int i = 0; i < 8; ++i) units.push_back(i % 3 ? smooth_unit(4, uint64_t(i)) : noise_unit(4, uint64_t(i)));
  EncodeOptions o = options(4, true, 0.1);
  o.threads = 1;
  const EncodedGroup ref = encode(units, o);
  for (int threads : {1, 2, 3}) {
    o.threads = threads;
    const EncodedGroup g = encode(units, o);
    ASSERT_EQ(g.table->data, ref.table->data) << threads;
    for (size_t u = 0; u < units.size(); ++u) {
      EXPECT_EQ(g.units[u].tags, ref.units[u].tags);
      EXPECT_EQ(g.units[u].flags, ref.units[u].flags);
      EXPECT_EQ(g.units[u].offsets, ref.units[u].offsets);
      EXPECT_EQ(g.units[u].stream, ref.units[u].stream);
    }
  }
}

TEST(UnitCodec, RejectsBadOptions) {
  std::vector<UnitImage> units = {smooth_unit(3, 1)};
  EncodeOptions o = options(4, true, 0.1);
  EXPECT_FALSE(encode_group(units, o).ok());
  o = options(3, true, 1.5);
  EXPECT_FALSE(encode_group(units, o).ok());
  o = options(3, true, std::nan(""));
  EXPECT_FALSE(encode_group(units, o).ok());
  o = options(3, true, 0.1);
  o.tau = -1;
  EXPECT_FALSE(encode_group(units, o).ok());
  EXPECT_FALSE(encode_group(std::vector<UnitImage>(9, units[0]), options(3, true, 0.1)).ok());
  EXPECT_FALSE(encode_group(std::vector<UnitImage>{}, options(3, true, 0.1)).ok());
  units[0].pixels.pop_back();
  EXPECT_FALSE(encode_group(units, options(3, true, 0.1)).ok());
}

}  // namespace
}  // namespace slf
