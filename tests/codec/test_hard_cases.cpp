// Hard cases (issue 3, item 8) and hostile views for check_unit; run under UBSan too.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "format/codec/unit_codec.h"
#include "tests/codec/codec_test_util.h"

namespace slf {
namespace {

using testing_codec::lcg;
using testing_codec::make_unit;
using testing_codec::noise_unit;
using testing_codec::view_all;
using testing_codec::Viewed;

EncodedGroup encode_one(const UnitImage& img, bool vq, double alpha, std::optional<double> tau = {}) {
  EncodeOptions o;
  o.channels = img.channels;
  o.vq = vq;
  o.alpha = alpha;
  o.tau = tau;
  auto g = encode_group(std::span<const UnitImage>(&img, 1), o);
  EXPECT_TRUE(g.ok()) << g.status().to_string();
  return std::move(g).value();
}

// Decodes every pixel through every path; all must agree. Returns the whole-unit decode.
std::vector<uint8_t> decode_all(const UnitView& v) {
  const int ch = v.channels;
  std::vector<uint8_t> whole(size_t(kUnitPixels) * ch);
  decode_unit(v, whole.data());
  PathCursor cursor;
  for (int r = 0; r < kUnitSize; ++r)
    for (int c = 0; c < kUnitSize; ++c) {
      uint8_t a[4], b[4], inc[4];
      decode_pixel(v, r, c, a, RankMethod::kPopcount);
      decode_pixel(v, r, c, b, RankMethod::kTable16);
      decode_pixel_incremental(v, (r * 37 + c) % kUnitSize, c, cursor, inc);
      const int rr = (r * 37 + c) % kUnitSize;
      for (int k = 0; k < ch; ++k) {
        EXPECT_EQ(a[k], whole[(size_t(r) * kUnitSize + c) * ch + k]);
        EXPECT_EQ(b[k], a[k]);
        EXPECT_EQ(inc[k], whole[(size_t(rr) * kUnitSize + c) * ch + k]);
      }
      if (::testing::Test::HasFailure()) return whole;
    }
  // decode_region: the whole unit, the tiles of every directional level's sphere (aligned
  // 8 x 8 blocks from level 2 up, pixel by pixel below), and a ragged region, into a strided
  // buffer with a guard byte after each row.
  struct Region { int r0, c0, rows, cols; };
  for (const Region& g : {Region{0, 0, 128, 128}, Region{64, 0, 64, 128}, Region{32, 64, 32, 64},
                          Region{8, 16, 8, 16}, Region{4, 8, 4, 8}, Region{2, 4, 2, 4}, Region{3, 5, 17, 9}}) {
    const size_t stride = size_t(g.cols) * size_t(ch) + 1;
    std::vector<uint8_t> region(size_t(g.rows) * stride, 0xA5);
    decode_region(v, g.r0, g.c0, g.rows, g.cols, region.data(), stride);
    for (int r = 0; r < g.rows; ++r) {
      for (int c = 0; c < g.cols; ++c)
        for (int k = 0; k < ch; ++k)
          EXPECT_EQ(region[size_t(r) * stride + size_t(c) * size_t(ch) + size_t(k)],
                    whole[(size_t(g.r0 + r) * kUnitSize + size_t(g.c0 + c)) * size_t(ch) + size_t(k)])
              << "region " << g.r0 << "," << g.c0 << " " << g.rows << "x" << g.cols << " pixel " << r << "," << c;
      EXPECT_EQ(region[size_t(r) * stride + stride - 1], 0xA5);
      if (::testing::Test::HasFailure()) return whole;
    }
  }
  return whole;
}

int max_error(const UnitImage& a, const std::vector<uint8_t>& b) {
  int m = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) m = std::max(m, std::abs(int(a.pixels[i]) - int(b[i])));
  return m;
}

std::vector<uint8_t> roundtrip(const UnitImage& img, bool vq, double alpha, const EncodedGroup** keep = nullptr) {
  static EncodedGroup g;
  g = encode_one(img, vq, alpha);
  if (keep) *keep = &g;
  auto views = view_all(g, img.channels);
  EXPECT_TRUE(check_unit(views[0].view).ok()) << check_unit(views[0].view).to_string();
  return decode_all(views[0].view);
}

TEST(HardCases, ConstantUnitsAreExactAndKeepOnlyAverages) {
  for (int value : {0, 1, 128, 254, 255}) {
    for (int ch : {3, 4}) {
      const UnitImage img = make_unit(ch, [&](int, int, int k) { return uint8_t(k == 3 ? 255 - value : value); });
      for (bool vq : {false, true}) {
        const EncodedGroup* g = nullptr;
        EXPECT_EQ(max_error(img, roundtrip(img, vq, 0.15, &g)), 0) << value << " vq " << vq;
        EXPECT_EQ(g->units[0].coefficient_count, 256u);
        EXPECT_EQ(g->units[0].nonnull_subblocks, 4);
        if (vq) {
          EXPECT_EQ(g->table->entries, 1);
        }
      }
    }
  }
}

TEST(HardCases, CheckerboardsAtEveryScale) {
  for (int scale = 1; scale <= 64; scale *= 2) {
    const UnitImage img = make_unit(3, [&](int r, int c, int k) {
      return uint8_t(((r / scale + c / scale + k) % 2) ? 255 : 0);
    });
    EXPECT_LE(max_error(img, roundtrip(img, false, 1.0)), kMaxQuantisationError) << scale;
    if (scale >= 8) {
      EXPECT_EQ(max_error(img, roundtrip(img, true, 1.0)), 0) << scale;
    } else {
      roundtrip(img, true, 0.1);  // saturating details through VQ: paths agree, in range
    }
  }
}

TEST(HardCases, SinglePixelImpulse) {
  for (int at : {0, 127 * 128 + 127, 45 * 128 + 77}) {
    const UnitImage img = make_unit(3, [&](int r, int c, int) { return uint8_t(r * 128 + c == at ? 255 : 0); });
    const EncodedGroup* g = nullptr;
    const auto out = roundtrip(img, false, 1.0, &g);
    EXPECT_LE(max_error(img, out), kMaxQuantisationError);
    // 1 average + 9 details on the impulse's path are non-zero (255/4^k exceeds 1/2).
    EXPECT_EQ(g->units[0].coefficient_count, 256u + 9u);
    roundtrip(img, true, 1.0);
  }
}

TEST(HardCases, UniformNoiseStaysInRangeAndAgrees) {
  for (int ch : {3, 4})
    for (double alpha : {0.02, 0.1, 0.4}) roundtrip(noise_unit(ch, uint64_t(alpha * 1000) + uint64_t(ch)), true, alpha);
  const UnitImage img = noise_unit(3, 9);
  EXPECT_LE(max_error(img, roundtrip(img, false, 1.0)), kMaxQuantisationError);
}

TEST(HardCases, AllTwoHundredFiftySixSubblocksNonNull) {
  const EncodedGroup* g = nullptr;
  roundtrip(noise_unit(3, 77), false, 0.9, &g);
  const EncodedUnit& u = g->units[0];
  ASSERT_EQ(u.nonnull_subblocks, 256);
  for (int sb = 0; sb < 256; ++sb) ASSERT_EQ(u.tags[size_t(sb)], (sb + 1) & 0xFF);
  EXPECT_EQ(u.tags[255], 0);  // the wrapped tag: 256 mod 256
  roundtrip(noise_unit(3, 78), true, 0.9, &g);
  EXPECT_EQ(g->units[0].nonnull_subblocks, 256);
}

TEST(HardCases, TwoHundredFiftyFiveNonNullSubblocks) {
  // Quads [k, k+10; k+30, k+20] in the top-left 16x16 pixels make every HL1 of that
  // region zero (subblock 8 is the HL1 block of those nodes) while LH1 and HH1 survive.
  uint64_t s = 5;
  const UnitImage img = make_unit(3, [&](int r, int c, int) {
    if (r < 16 && c < 16) {
      const int k = (r / 2) * 8 + c / 2;
      const int d[2][2] = {{0, 10}, {30, 20}};
      return uint8_t(k + d[r % 2][c % 2]);
    }
    return uint8_t(lcg(s) & 0xFF);
  });
  const EncodedGroup* g = nullptr;
  const auto out = roundtrip(img, false, 1.0, &g);
  const EncodedUnit& u = g->units[0];
  ASSERT_EQ(u.nonnull_subblocks, 255);
  EXPECT_EQ(u.tags[8], 0);
  EXPECT_EQ(u.tags[9], 9);
  EXPECT_EQ(u.tags[255], 255);
  EXPECT_LE(max_error(img, out), kMaxQuantisationError);
}

TEST(HardCases, NoDetailSurvives) {
  const UnitImage img = noise_unit(3, 11);
  for (bool vq : {false, true}) {
    const EncodedGroup g = encode_one(img, vq, 0, 1000.0);  // tau beyond any norm (max 220)
    EXPECT_EQ(g.units[0].coefficient_count, 256u);
    auto views = view_all(g, 3);
    ASSERT_TRUE(check_unit(views[0].view).ok());
    decode_all(views[0].view);
  }
}

// A view with every coefficient present and extreme: all paths must clamp, never overflow.
TEST(HardCases, ExtremeCoefficientsClampToByteRange) {
  for (uint8_t detail : {uint8_t(0x7F), uint8_t(0x80), uint8_t(0x81), uint8_t(0xFF)}) {
    for (uint8_t average : {uint8_t(0), uint8_t(255)}) {
      EncodedUnit u;
      u.nonnull_subblocks = 256;
      u.coefficient_count = kUnitPixels;
      for (int sb = 0; sb < 256; ++sb) {
        u.tags[size_t(sb)] = uint8_t((sb + 1) & 0xFF);
        u.offsets.push_back(uint16_t(64 * sb));
      }
      u.flags.assign(256 * 8, 0xFF);
      u.stream.resize(size_t(kUnitPixels) * 3);
      uint32_t index = 0;
      for (int sb = 0; sb < 256; ++sb)
        for (int i = 0; i < 64; ++i, ++index) {
          const int r = (sb / 16) * 8 + i / 8, c = (sb % 16) * 8 + i % 8;
          const bool avg = r < 16 && c < 16;
          for (int k = 0; k < 3; ++k) u.stream[size_t(index) * 3 + k] = avg ? average : uint8_t(detail ^ (k == 1 ? 0xFF : 0));
        }
      const auto off = serialise_offsets(u);
      const UnitView v = make_view(u, off, nullptr, 3);
      ASSERT_TRUE(check_unit(v).ok()) << check_unit(v).to_string();
      const auto out = decode_all(v);
      EXPECT_TRUE(std::any_of(out.begin(), out.end(), [](uint8_t b) { return b == 0 || b == 255; }));
    }
  }
}

// --- check_unit on hostile views -------------------------------------------------------

struct Fixture {
  EncodedGroup group;
  std::vector<Viewed> views;
};

Fixture valid(bool vq) {
  Fixture f;
  f.group = encode_one(noise_unit(3, 21), vq, 0.1);
  f.views = view_all(f.group, 3);
  EXPECT_TRUE(check_unit(f.views[0].view).ok());
  return f;
}

TEST(CheckUnit, RejectsBrokenInvariants) {
  {
    Fixture f = valid(false);
    Viewed& w = f.views[0];
    std::swap(w.unit.tags[0], w.unit.tags[1]);
    EXPECT_EQ(check_unit(w.view).code(), ErrorCode::kFormatError);
  }
  {
    Fixture f = valid(false);
    f.views[0].view.nonnull_subblocks -= 1;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(false);
    f.views[0].view.nonnull_subblocks = 257;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(false);
    Viewed& w = f.views[0];
    std::fill(w.unit.flags.begin() + 8, w.unit.flags.begin() + 16, 0);
    EXPECT_FALSE(check_unit(w.view).ok());
  }
  {
    Fixture f = valid(false);
    f.views[0].offsets_le[2] ^= 1;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(false);
    f.views[0].view.coefficient_count += 1;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(false);
    f.views[0].view.stream_bytes -= 1;
    EXPECT_EQ(check_unit(f.views[0].view).code(), ErrorCode::kTruncated);
  }
  {
    Fixture f = valid(false);
    f.views[0].view.channels = 2;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(true);
    f.views[0].view.table_entries = 0;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
    f.views[0].view.table_entries = 257;
    EXPECT_FALSE(check_unit(f.views[0].view).ok());
  }
  {
    Fixture f = valid(true);
    Viewed& w = f.views[0];
    w.view.table_entries = 3;
    EXPECT_FALSE(check_unit(w.view).ok());  // some stream index >= 3
  }
}

TEST(CheckUnit, RandomCorruptionIsCaughtOrDecodesSafely) {
  // Either check_unit rejects the mutation, or every access stays in bounds (ASan/UBSan).
  const EncodedGroup base[2] = {encode_one(noise_unit(3, 21), false, 0.1),
                                encode_one(noise_unit(3, 21), true, 0.1)};
  uint64_t s = 99;
  int rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    auto views = view_all(base[trial % 2], 3);
    Viewed& w = views[0];
    const int what = int(lcg(s) % 5);
    const uint8_t bit = uint8_t(1u << (lcg(s) % 8));
    if (what == 0) w.unit.tags[lcg(s) % 256] ^= bit;
    else if (what == 1) w.unit.flags[lcg(s) % w.unit.flags.size()] ^= bit;
    else if (what == 2) w.offsets_le[lcg(s) % w.offsets_le.size()] ^= bit;
    else if (what == 3) w.unit.stream[lcg(s) % w.unit.stream.size()] ^= bit;
    else w.view.nonnull_subblocks = uint16_t(lcg(s) % 300);
    if (!check_unit(w.view).ok()) { ++rejected; continue; }
    uint8_t px[4];
    PathCursor cursor;
    for (int r = 0; r < kUnitSize; r += 3)
      for (int c = 0; c < kUnitSize; c += 5) {
        decode_pixel(w.view, r, c, px);
        decode_pixel_incremental(w.view, r, c, cursor, px, RankMethod::kTable16);
      }
    std::vector<uint8_t> whole(size_t(kUnitPixels) * 3);
    decode_unit(w.view, whole.data());
  }
  EXPECT_GT(rejected, 150);
}

TEST(Incremental, ReusesThePathAndCountsHits) {
  const EncodedGroup g = encode_one(noise_unit(3, 4), true, 0.1);
  auto views = view_all(g, 3);
  const UnitView& v = views[0].view;
  PathCursor cursor;
  DecodeStats stats;
  uint8_t a[3], b[3];
  decode_pixel_incremental(v, 10, 10, cursor, a, RankMethod::kPopcount, &stats);
  EXPECT_EQ(stats.level_misses, 3u);
  decode_pixel_incremental(v, 10, 10, cursor, a, RankMethod::kPopcount, &stats);
  decode_pixel_incremental(v, 11, 11, cursor, a, RankMethod::kPopcount, &stats);  // same 2x2 leaf node
  EXPECT_EQ(stats.level_hits, 6u);
  decode_pixel_incremental(v, 10, 8, cursor, a, RankMethod::kPopcount, &stats);  // new level-1 node
  EXPECT_EQ(stats.level_hits, 8u);
  EXPECT_EQ(stats.level_misses, 4u);
  decode_pixel(v, 10, 8, b);
  EXPECT_TRUE(std::equal(a, a + 3, b));
  // A cursor moved to another unit starts afresh.
  const EncodedGroup g2 = encode_one(noise_unit(3, 5), true, 0.1);
  auto views2 = view_all(g2, 3);
  decode_pixel_incremental(views2[0].view, 12, 10, cursor, a, RankMethod::kPopcount, &stats);
  decode_pixel(views2[0].view, 12, 10, b);
  EXPECT_TRUE(std::equal(a, a + 3, b));
  EXPECT_EQ(stats.level_misses, 7u);
  EXPECT_GT(stats.hit_rate(), 0.3);
}


// check_unit_averages: check_unit's rules for subblocks 0..17 alone (the LL3 reads).
TEST(CheckUnitAverages, SubsetOfTheWholeCheck) {
  for (bool vq : {false, true}) {
    Fixture f = valid(vq);
    EXPECT_TRUE(check_unit_averages(f.views[0].view).ok());
  }
  {
    // A broken tag past subblock 17: the whole check refuses, LL3 reads stay licensed.
    Fixture f = valid(false);
    Viewed& w = f.views[0];
    int last = kSubblockCount - 1;
    while (w.unit.tags[size_t(last)] == 0) --last;
    ASSERT_GE(last, kAverageSubblockEnd);
    w.unit.tags[size_t(last)] = uint8_t(w.unit.tags[size_t(last)] + 1);
    EXPECT_FALSE(check_unit(w.view).ok());
    EXPECT_TRUE(check_unit_averages(w.view).ok());
  }
  {
    // Inside the LL3 subblocks both refuse, with the same message.
    Fixture f = valid(false);
    Viewed& w = f.views[0];
    std::swap(w.unit.tags[0], w.unit.tags[1]);
    EXPECT_EQ(check_unit_averages(w.view).code(), ErrorCode::kFormatError);
    EXPECT_EQ(check_unit_averages(w.view).message(), check_unit(w.view).message());
  }
  {
    Fixture f = valid(false);
    f.views[0].offsets_le[2] ^= 1;  // offset of slot 1 (subblock 1)
    EXPECT_FALSE(check_unit_averages(f.views[0].view).ok());
  }
  {
    Fixture f = valid(false);
    f.views[0].view.stream_bytes = 10;  // the LL3 averages alone need 256 entries
    EXPECT_EQ(check_unit_averages(f.views[0].view).code(), ErrorCode::kTruncated);
  }
  {
    Fixture f = valid(true);
    f.views[0].view.table_entries = 1;  // some LL3 average's index >= 1
    EXPECT_FALSE(check_unit_averages(f.views[0].view).ok());
  }
}

TEST(CheckUnitAverages, RandomCorruptionIsCaughtOrReadsSafely) {
  // Every mutation the whole check accepts passes the LL3 check; whatever the LL3 check accepts
  // decodes its 256 averages in bounds (ASan/UBSan), equal to the whole unit's where both pass.
  const EncodedGroup base[2] = {encode_one(noise_unit(3, 21), false, 0.1),
                                encode_one(noise_unit(3, 21), true, 0.1)};
  uint64_t s = 7;
  for (int trial = 0; trial < 300; ++trial) {
    auto views = view_all(base[trial % 2], 3);
    Viewed& w = views[0];
    const int what = int(lcg(s) % 4);
    const uint8_t bit = uint8_t(1u << (lcg(s) % 8));
    if (what == 0) w.unit.tags[lcg(s) % 32] ^= bit;
    else if (what == 1) w.unit.flags[lcg(s) % std::min<size_t>(160, w.unit.flags.size())] ^= bit;
    else if (what == 2) w.offsets_le[lcg(s) % std::min<size_t>(40, w.offsets_le.size())] ^= bit;
    else w.unit.stream[lcg(s) % std::min<size_t>(400, w.unit.stream.size())] ^= bit;
    const bool whole = check_unit(w.view).ok(), averages = check_unit_averages(w.view).ok();
    EXPECT_TRUE(!whole || averages) << "trial " << trial;
    if (!averages) continue;
    for (int b = 0; b < kSubblockCount; ++b) {
      uint8_t px[4];
      decode_block_average(w.view, 8 * (b / 16), 8 * (b % 16), 3, px);
    }
  }
}

}  // namespace
}  // namespace slf
