// .lid parsing (hostile input, messages with file, line and field), writing, and loading
// slabs with their images.
#include <gtest/gtest.h>

#include <filesystem>

#include "converters/lightpack.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::TempDir;

// Four slabs around an object in the unit box, uv quads at distance 10 (the published
// authoring layout), plus one slab with its uv plane at infinity.
const char* kFourSlabs = R"(# LIF1.0
# four slabs around the object
SLAB 0 front/obj
SLAB_UV
  -10 -10 10 1   0 0
   10 -10 10 1   1 0
   10  10 10 1   1 1
  -10  10 10 1   0 1
SLAB_ST
  -1.1 -1.1 0 1  0 0
   1.1 -1.1 0 1  1 0
   1.1  1.1 0 1  1 1
  -1.1  1.1 0 1  0 1
SAMPLES_UV 4 4
SAMPLES_ST 128 128
FORMAT RGB
slab 1 right/obj   # keywords are case-insensitive
slab_uv
  10 -10 10 1  0 0
  10 -10 -10 1 1 0
  10 10 -10 1  1 1
  10 10 10 1   0 1
SLAB_ST
  0 -1.1 1.1 1   0 0
  0 -1.1 -1.1 1  1 0
  0 1.1 -1.1 1   1 1
  0 1.1 1.1 1    0 1
SAMPLES_UV	4	4
SAMPLES_ST	128	128
FORMAT	RGBA
SLAB 2 back/obj
SLAB_UV 10 -10 -10 1 0 0  -10 -10 -10 1 1 0  -10 10 -10 1 1 1  10 10 -10 1 0 1
SLAB_ST 1.1 -1.1 0 1 0 0  -1.1 -1.1 0 1 1 0  -1.1 1.1 0 1 1 1  1.1 1.1 0 1 0 1
SAMPLES_UV 4 4
SAMPLES_ST 128 128
SLAB 3 ortho/obj
SLAB_UV
  -1 -1 1 0  0 0
   1 -1 1 0  1 0
   1  1 1 0  1 1
  -1  1 1 0  0 1
SLAB_ST
  -1 -1 0 1  0 0
   1 -1 0 1  1 0
   1  1 0 1  1 1
  -1  1 0 1  0 1
SAMPLES_UV 8 8
SAMPLES_ST 32 32
FORMAT RGB
)";

TEST(Lid, ParsesPublishedLayout) {
  auto slabs = parse_lid_text(kFourSlabs, "four.lid");
  ASSERT_TRUE(slabs.ok()) << slabs.status().to_string();
  ASSERT_EQ(slabs->size(), 4u);
  const auto& s0 = (*slabs)[0];
  EXPECT_EQ(s0.id, 0);
  EXPECT_EQ(s0.basename, "front/obj");
  EXPECT_EQ(s0.nu, 4);
  EXPECT_EQ(s0.ns, 128);
  EXPECT_DOUBLE_EQ(s0.st[1].x, 1.1);
  EXPECT_EQ((*slabs)[1].format, SlabFormat::kRgba);
  EXPECT_EQ((*slabs)[2].format, SlabFormat::kRgb);  // FORMAT may be left out: RGB
  EXPECT_EQ((*slabs)[3].uv[0].w, 0.0);
}

TEST(Lid, FormatRoundTrips) {
  auto slabs = parse_lid_text(kFourSlabs, "four.lid");
  ASSERT_TRUE(slabs.ok());
  std::string text = format_lid(*slabs);
  auto again = parse_lid_text(text, "again.lid");
  ASSERT_TRUE(again.ok()) << again.status().to_string();
  EXPECT_EQ(format_lid(*again), text);
}

std::string error_of(const std::string& text) {
  auto r = parse_lid_text(text, "x.lid");
  EXPECT_FALSE(r.ok());
  return r.ok() ? "" : r.status().message();
}

const char* kHead = "SLAB 0 a\n";
const char* kUv = "SLAB_UV -1 -1 1 1 0 0  1 -1 1 1 1 0  1 1 1 1 1 1  -1 1 1 1 0 1\n";
const char* kSt = "SLAB_ST -1 -1 0 1 0 0  1 -1 0 1 1 0  1 1 0 1 1 1  -1 1 0 1 0 1\n";

TEST(Lid, ErrorsNameFileLineAndField) {
  std::string base = std::string(kHead) + kUv + kSt;
  EXPECT_EQ(error_of(base + "SAMPLES_UV 4 -1\nSAMPLES_ST 8 8\n"),
            "'x.lid' line 4: SAMPLES_UV: expected 2 positive integers (at most 4096), got \"4 -1\"");
  EXPECT_NE(error_of(base + "SAMPLES_UV 4\nSAMPLES_ST 8 8\n").find("line 4: SAMPLES_UV"), std::string::npos);
  EXPECT_NE(error_of(base + "SAMPLES_UV 4 4 4\nSAMPLES_ST 8 8\n").find("SAMPLES_UV"), std::string::npos);
  EXPECT_NE(error_of(base + "SAMPLES_UV 4 4\n").find("line 1: SLAB 0: missing SAMPLES_ST"), std::string::npos);
  EXPECT_NE(error_of(base + "SAMPLES_UV 4 4\nSAMPLES_ST 8 8\nFORMAT YUV\n").find("line 6: FORMAT: expected RGB or RGBA"),
            std::string::npos);
  EXPECT_NE(error_of(base + "SAMPLES_UV 4 4\nSAMPLES_ST 8 8\nCOLOUR RGB\n").find("line 6: unknown keyword \"COLOUR\""),
            std::string::npos);
  EXPECT_NE(error_of("SAMPLES_UV 4 4\n").find("line 1: expected SLAB"), std::string::npos);
  EXPECT_NE(error_of("SLAB 30 a\n").find("SLAB: expected a slab id"), std::string::npos);
  EXPECT_NE(error_of("SLAB\n0 a\n").find("line 1: SLAB"), std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) + "SLAB_UV -1 -1 1 1 0 0\n 1 -1 1 x 1 0\n").find(
                "line 3: SLAB_UV: corner 1: expected 6 numbers x y z w s t, got \"x"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) + "SLAB_UV -1 -1 1 1 0 0\n").find("got end of file"), std::string::npos);
  EXPECT_NE(error_of(std::string(kHead) + "SLAB_UV 1e999 -1 1 1 0 0\n").find("SLAB_UV: corner 0"), std::string::npos);
  std::string full = base + "SAMPLES_UV 4 4\nSAMPLES_ST 8 8\n";
  EXPECT_NE(error_of(full + full).find("line 6: SLAB: id 0 is already used on line 1"), std::string::npos);
  EXPECT_NE(error_of(base + kUv).find("line 4: SLAB_UV: given twice"), std::string::npos);
  EXPECT_NE(error_of("").find("no SLAB"), std::string::npos);
}

TEST(Lid, GeometryErrors) {
  std::string tail = std::string(kSt) + "SAMPLES_UV 4 4\nSAMPLES_ST 8 8\n";
  // One corner lifted off the plane.
  std::string msg = error_of(std::string(kHead) +
                             "SLAB_UV -1 -1 1 1 0 0  1 -1 1 1 1 0  1 1 1.5 1 1 1  -1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("SLAB_UV: corners are not coplanar"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'x.lid' line 1: SLAB 0"), std::string::npos) << msg;
  // Three corners on a line.
  msg = error_of(std::string(kHead) + "SLAB_UV -1 -1 1 1 0 0  0 -1 1 1 1 0  1 -1 1 1 1 1  -1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("SLAB_UV: degenerate quad"), std::string::npos) << msg;
  // All corners the same point.
  msg = error_of(std::string(kHead) + "SLAB_UV 1 1 1 1 0 0  1 1 1 1 1 0  1 1 1 1 1 1  1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("SLAB_UV: degenerate quad"), std::string::npos) << msg;
  // A bow tie (corners 2 and 3 swapped).
  msg = error_of(std::string(kHead) + "SLAB_UV -1 -1 1 1 0 0  1 -1 1 1 1 0  -1 1 1 1 1 1  1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("SLAB_UV: corners are not a convex quad"), std::string::npos) << msg;
  // Mixed w.
  msg = error_of(std::string(kHead) + "SLAB_UV -1 -1 1 0 0 0  1 -1 1 1 1 0  1 1 1 1 1 1  -1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("SLAB_UV: corners mix w = 0"), std::string::npos) << msg;
  // Degenerate texture coordinates.
  msg = error_of(std::string(kHead) + "SLAB_UV -1 -1 1 1 0 0  1 -1 1 1 0 0  1 1 1 1 1 1  -1 1 1 1 0 1\n" + tail);
  EXPECT_NE(msg.find("texture coordinates are degenerate"), std::string::npos) << msg;
  // Both planes at infinity.
  msg = error_of(std::string(kHead) + "SLAB_UV -1 -1 1 0 0 0  1 -1 1 0 1 0  1 1 1 0 1 1  -1 1 1 0 0 1\n" +
                 "SLAB_ST -1 -1 2 0 0 0  1 -1 2 0 1 0  1 1 2 0 1 1  -1 1 2 0 0 1\nSAMPLES_UV 4 4\nSAMPLES_ST 8 8\n");
  EXPECT_NE(msg.find("both quads are at infinity"), std::string::npos) << msg;
}

TEST(Lid, ReadsFromDiskWithLimits) {
  TempDir dir;
  testing::write_text(dir.file("a.lid"), kFourSlabs);
  EXPECT_TRUE(parse_lid(dir.file("a.lid")).ok());
  LidLimits small;
  small.max_file_bytes = 100;
  auto r = parse_lid(dir.file("a.lid"), small);
  EXPECT_FALSE(r.ok());
  small = LidLimits{};
  small.max_slabs = 2;
  EXPECT_EQ(parse_lid(dir.file("a.lid"), small).status().code(), ErrorCode::kLimitExceeded);
  EXPECT_FALSE(parse_lid(dir.file("missing.lid")).ok());
}

SlabDescription small_slab(int id, const std::string& base, SlabFormat format = SlabFormat::kRgb) {
  auto slabs = parse_lid_text(std::string("SLAB 0 x\n") + kUv + kSt + "SAMPLES_UV 3 2\nSAMPLES_ST 5 4\n", "t");
  SlabDescription d = (*slabs)[0];
  d.id = id;
  d.basename = base;
  d.format = format;
  return d;
}

LightPack gradient_pack(SampleStorage storage, SlabFormat format) {
  SlabDescription d = small_slab(0, "imgs/grad", format);
  auto slab = LightSlab::Create(d, storage);
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v)
      for (int t = 0; t < d.nt; ++t)
        for (int s = 0; s < d.ns; ++s) {
          float px[4] = {u / 2.0f, v * 0.7f, s / 4.0f, t / 3.0f};
          if (storage == SampleStorage::kU16) px[0] += 1.0f / 65535.0f;
          if (storage == SampleStorage::kF32) px[1] = 0.123456f;
          slab->set_sample(u, v, s, t, px);
        }
  LightPack pack;
  pack.slabs.push_back(std::move(*slab));
  return pack;
}

void expect_same_samples(const LightSlab& a, const LightSlab& b) {
  const auto& d = a.description();
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v)
      for (int t = 0; t < d.nt; ++t)
        for (int s = 0; s < d.ns; ++s)
          for (int c = 0; c < d.channels(); ++c)
            ASSERT_EQ(a.sample(u, v, s, t, c), b.sample(u, v, s, t, c)) << u << v << s << t << c;
}

struct RoundTrip {
  const char* ext;
  int bits;
  SampleStorage storage;
  SlabFormat format;
};

class LidRoundTrip : public ::testing::TestWithParam<RoundTrip> {};

TEST_P(LidRoundTrip, WriteThenLoadKeepsEverySample) {
  const RoundTrip p = GetParam();
  TempDir dir;
  LightPack pack = gradient_pack(p.storage, p.format);
  LidWriteOptions w;
  w.extension = p.ext;
  w.bits = p.bits;
  Status st = write_lid(dir.file("pack.lid"), pack, w);
  ASSERT_TRUE(st.ok()) << st.to_string();
  EXPECT_TRUE(std::filesystem::exists(dir.file("imgs/grad.2.1." + std::string(p.ext))));
  auto loaded = load_lid(dir.file("pack.lid"));
  ASSERT_TRUE(loaded.ok()) << loaded.status().to_string();
  ASSERT_EQ(loaded->slabs.size(), 1u);
  EXPECT_EQ(loaded->slabs[0].storage(), p.storage);
  expect_same_samples(pack.slabs[0], loaded->slabs[0]);
  // Bottom-up rows: the files differ, the samples read back with the same option agree.
  w.conventions.rows = RowOrder::kBottomFirst;
  ASSERT_TRUE(write_lid(dir.file("flip.lid"), pack, w).ok());
  LidLoadOptions lo;
  lo.conventions.rows = RowOrder::kBottomFirst;
  auto flipped = load_lid(dir.file("flip.lid"), lo);
  ASSERT_TRUE(flipped.ok());
  expect_same_samples(pack.slabs[0], flipped->slabs[0]);
}

INSTANTIATE_TEST_SUITE_P(Formats, LidRoundTrip,
                         ::testing::Values(RoundTrip{"png", 8, SampleStorage::kU8, SlabFormat::kRgb},
                                           RoundTrip{"png", 16, SampleStorage::kU16, SlabFormat::kRgb},
                                           RoundTrip{"png", 8, SampleStorage::kU8, SlabFormat::kRgba},
                                           RoundTrip{"tif", 16, SampleStorage::kU16, SlabFormat::kRgba},
                                           RoundTrip{"rgb", 8, SampleStorage::kU8, SlabFormat::kRgb},
                                           RoundTrip{"exr", 32, SampleStorage::kF32, SlabFormat::kRgb}),
                         [](const auto& info) {
                           return std::string(info.param.ext) + std::to_string(info.param.bits) +
                                  (info.param.format == SlabFormat::kRgba ? "rgba" : "rgb");
                         });

TEST(Lid, MissingAndWrongSizeImages) {
  TempDir dir;
  LightPack pack = gradient_pack(SampleStorage::kU8, SlabFormat::kRgb);
  ASSERT_TRUE(write_lid(dir.file("pack.lid"), pack).ok());
  std::filesystem::remove(dir.file("imgs/grad.1.1.png"));
  auto r = load_lid(dir.file("pack.lid"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kNotFound);
  EXPECT_NE(r.status().message().find("slab 0: image '"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("imgs/grad.1.1.<ext>"), std::string::npos) << r.status().message();

  // An image of another size in place of 1.1.
  Image wrong;
  wrong.width = 7;
  wrong.height = 4;
  wrong.channels = 3;
  wrong.data.assign(7 * 4 * 3, 0.5f);
  ASSERT_TRUE(write_image(dir.file("imgs/grad.1.1.png"), wrong).ok());
  r = load_lid(dir.file("pack.lid"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("grad.1.1.png': slab 0: image is 7x4, SAMPLES_ST says 5x4"), std::string::npos)
      << r.status().message();

  // A basename that climbs out of the folder is refused by the writer.
  pack.slabs[0] = std::move(*LightSlab::Create(small_slab(0, "../up"), SampleStorage::kU8));
  EXPECT_EQ(write_lid(dir.file("bad.lid"), pack).code(), ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace slf
