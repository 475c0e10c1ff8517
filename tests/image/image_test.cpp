#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <tuple>

#include <zlib.h>

#include "format/image/image.h"
#include "tests/image/test_util.h"

namespace slf {
namespace {

using slf::testing::read_bytes;
using slf::testing::TempDir;
using slf::testing::write_bytes;

// Exactly representable at `bits`: integer codes k / max, so a round trip must be exact.
Image make_image(int width, int height, int channels, int bits) {
  Image im;
  im.width = width;
  im.height = height;
  im.channels = channels;
  im.data.resize(size_t(width) * height * channels);
  const double max = bits == 16 ? 65535.0 : 255.0;
  for (size_t i = 0; i < im.data.size(); ++i) {
    const uint64_t code = (i * 2654435761u + 12345u) % (uint64_t(max) + 1);
    im.data[i] = bits == 32 ? float(i) * 0.37f - 3.f : float(double(code) / max);
  }
  return im;
}

struct RoundTripCase {
  const char* extension;
  int bits;
  int channels;
  bool sgi_rle = true;
};

class RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip, WriteThenReadIsExact) {
  const RoundTripCase c = GetParam();
  TempDir dir;
  const std::string path = dir.file(std::string("im.") + c.extension);
  // Odd sizes catch row-stride and orientation mistakes.
  const Image in = make_image(7, 5, c.channels, c.bits);
  ImageWriteOptions options;
  options.bits = c.bits;
  options.sgi_rle = c.sgi_rle;
  ASSERT_TRUE(write_image(path, in, options).ok()) << write_image(path, in, options).to_string();
  auto out = read_image(path);
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  EXPECT_EQ(out->width, 7);
  EXPECT_EQ(out->height, 5);
  EXPECT_EQ(out->channels, c.channels);
  EXPECT_EQ(out->source_bits, c.bits);
  ASSERT_EQ(out->data.size(), in.data.size());
  for (size_t i = 0; i < in.data.size(); ++i) ASSERT_EQ(out->data[i], in.data[i]) << "sample " << i;
  // Deterministic writers: the same image gives the same bytes.
  const std::string again = dir.file(std::string("again.") + c.extension);
  ASSERT_TRUE(write_image(again, in, options).ok());
  EXPECT_EQ(read_bytes(path), read_bytes(again));
}

INSTANTIATE_TEST_SUITE_P(Png, RoundTrip,
                         ::testing::Values(RoundTripCase{"png", 8, 1}, RoundTripCase{"png", 8, 2},
                                           RoundTripCase{"png", 8, 3}, RoundTripCase{"png", 8, 4},
                                           RoundTripCase{"png", 16, 1}, RoundTripCase{"png", 16, 2},
                                           RoundTripCase{"png", 16, 3}, RoundTripCase{"png", 16, 4}));

INSTANTIATE_TEST_SUITE_P(Tiff, RoundTrip,
                         ::testing::Values(RoundTripCase{"tif", 8, 1}, RoundTripCase{"tif", 8, 2},
                                           RoundTripCase{"tif", 8, 3}, RoundTripCase{"tiff", 8, 4},
                                           RoundTripCase{"tif", 16, 1}, RoundTripCase{"tif", 16, 2},
                                           RoundTripCase{"tif", 16, 3}, RoundTripCase{"tif", 16, 4},
                                           RoundTripCase{"tif", 32, 1}, RoundTripCase{"tif", 32, 2},
                                           RoundTripCase{"tif", 32, 3}, RoundTripCase{"tif", 32, 4}));

INSTANTIATE_TEST_SUITE_P(Exr, RoundTrip,
                         ::testing::Values(RoundTripCase{"exr", 32, 1}, RoundTripCase{"exr", 32, 2},
                                           RoundTripCase{"exr", 32, 3}, RoundTripCase{"exr", 32, 4}));

INSTANTIATE_TEST_SUITE_P(Sgi, RoundTrip,
                         ::testing::Values(RoundTripCase{"bw", 8, 1}, RoundTripCase{"rgb", 8, 2},
                                           RoundTripCase{"rgb", 8, 3}, RoundTripCase{"rgba", 8, 4},
                                           RoundTripCase{"sgi", 16, 1}, RoundTripCase{"rgb", 16, 2},
                                           RoundTripCase{"rgb", 16, 3}, RoundTripCase{"rgb", 16, 4},
                                           RoundTripCase{"rgb", 8, 1, false}, RoundTripCase{"rgb", 8, 3, false},
                                           RoundTripCase{"rgb", 16, 4, false}));

TEST(Image, ToU8RoundsAndClamps) {
  EXPECT_EQ(to_u8(0.f), 0);
  EXPECT_EQ(to_u8(1.f), 255);
  EXPECT_EQ(to_u8(-2.f), 0);
  EXPECT_EQ(to_u8(7.f), 255);
  EXPECT_EQ(to_u8(std::nanf("")), 0);
  EXPECT_EQ(to_u8(0.5f), 128);
  EXPECT_EQ(to_u8(1.f / 255.f), 1);
}

TEST(Image, ToU8IsLroundOfTheScaledValue) {
  // to_u8 rounds without libm; it must be std::lround(v * 255) bit for bit (checked over all
  // 2^32 floats once; here every float within 4,096 steps of each half-way point and a
  // sweep over [0, 1]).
  auto ref = [](float v) { return !(v > 0.f) ? 0 : v >= 1.f ? 255 : int(std::lround(v * 255.f)); };
  auto check = [&](uint32_t bits) {
    float v;
    std::memcpy(&v, &bits, sizeof v);
    ASSERT_EQ(int(to_u8(v)), ref(v)) << v;
  };
  for (int k = 0; k < 255; ++k) {
    float half = (float(k) + 0.5f) / 255.f;
    uint32_t bits;
    std::memcpy(&bits, &half, sizeof bits);
    for (uint32_t b = bits - 4096; b <= bits + 4096; ++b) check(b);
  }
  for (uint32_t b = 0; b <= 0x3F800000u + 64; b += 997) check(b);
}

TEST(Image, TypeFromPath) {
  EXPECT_EQ(image_type_from_path("a/b.PNG"), ImageFileType::kPng);
  EXPECT_EQ(image_type_from_path("x.tif"), ImageFileType::kTiff);
  EXPECT_EQ(image_type_from_path("x.tiff"), ImageFileType::kTiff);
  EXPECT_EQ(image_type_from_path("x.exr"), ImageFileType::kExr);
  EXPECT_EQ(image_type_from_path("x.rgb"), ImageFileType::kSgi);
  EXPECT_EQ(image_type_from_path("x.bw"), ImageFileType::kSgi);
  EXPECT_EQ(image_type_from_path("dir.png/file"), ImageFileType::kAuto);
  EXPECT_EQ(image_type_from_path("noext"), ImageFileType::kAuto);
}

TEST(Image, WriterRefusesBadImages) {
  TempDir dir;
  Image im = make_image(2, 2, 3, 8);
  im.data.pop_back();
  EXPECT_EQ(write_image(dir.file("a.png"), im).code(), ErrorCode::kInvalidArgument);
  im = make_image(2, 2, 5, 8);
  EXPECT_EQ(write_image(dir.file("a.png"), im).code(), ErrorCode::kInvalidArgument);
  im = make_image(2, 2, 3, 8);
  EXPECT_EQ(write_image(dir.file("a.jpg"), im).code(), ErrorCode::kInvalidArgument);
  ImageWriteOptions twelve;
  twelve.bits = 12;
  EXPECT_EQ(write_image(dir.file("a.png"), im, twelve).code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.png")));
  // A missing folder is an I/O error naming the path, and leaves nothing behind.
  Status s = write_image(dir.file("missing/a.png"), im);
  EXPECT_EQ(s.code(), ErrorCode::kIoError);
  EXPECT_NE(s.message().find("missing"), std::string::npos);
}

TEST(Image, UnknownMagicIsRefused) {
  TempDir dir;
  write_bytes(dir.file("x.png"), {'G', 'I', 'F', '8', '9', 'a', 0, 0});
  auto r = read_image(dir.file("x.png"));
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_NE(r.status().message().find("x.png"), std::string::npos);
}

TEST(Image, FileSizeLimitIsCheckedBeforeReading) {
  TempDir dir;
  ASSERT_TRUE(write_image(dir.file("a.png"), make_image(16, 16, 3, 8)).ok());
  ImageLimits limits;
  limits.max_file_bytes = 10;
  EXPECT_EQ(read_image(dir.file("a.png"), limits).status().code(), ErrorCode::kLimitExceeded);
}

// --- PNG -------------------------------------------------------------------------------

TEST(Png, TruncatedFileIsAnError) {
  TempDir dir;
  const std::string path = dir.file("t.png");
  ASSERT_TRUE(write_image(path, make_image(64, 64, 4, 8)).ok());
  std::vector<uint8_t> bytes = read_bytes(path);
  for (size_t keep : {size_t(8), size_t(20), size_t(40), bytes.size() / 2, bytes.size() - 13}) {
    write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(keep)));
    auto r = read_image(path);
    ASSERT_FALSE(r.ok()) << "kept " << keep << " of " << bytes.size();
    EXPECT_NE(r.status().message().find("t.png"), std::string::npos) << r.status().to_string();
  }
}

TEST(Png, CorruptChecksumIsAnError) {
  TempDir dir;
  const std::string path = dir.file("c.png");
  ASSERT_TRUE(write_image(path, make_image(8, 8, 3, 8)).ok());
  std::vector<uint8_t> bytes = read_bytes(path);
  bytes[8 + 8 + 4] ^= 0x01;  // a byte of IHDR's data: its CRC no longer matches
  write_bytes(path, bytes);
  EXPECT_FALSE(read_image(path).ok());
}

// Crafts a PNG signature + IHDR with the given size (valid CRC), and nothing else.
std::vector<uint8_t> png_header(uint32_t width, uint32_t height);

TEST(Png, HugeDeclaredSizeIsRefusedBeforeAllocating) {
  TempDir dir;
  const std::string path = dir.file("huge.png");
  write_bytes(path, png_header(30000, 30000));  // 900 M pixels: over max_pixels
  auto r = read_image(path);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
  write_bytes(path, png_header(1u << 20, 4));  // over max_width
  r = read_image(path);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
  ImageLimits small;
  small.max_width = small.max_height = 16;
  ASSERT_TRUE(write_image(path, make_image(17, 3, 1, 8)).ok());
  EXPECT_EQ(read_image(path, small).status().code(), ErrorCode::kLimitExceeded);
}

uint32_t crc32_ieee(const uint8_t* p, size_t n) {
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::vector<uint8_t> png_header(uint32_t width, uint32_t height) {
  std::vector<uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  auto be32 = [&](uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) b.push_back(uint8_t(v >> s));
  };
  be32(width);
  be32(height);
  b.insert(b.end(), {8, 2, 0, 0, 0});  // 8-bit RGB
  be32(crc32_ieee(b.data() + 12, 17));
  return b;
}

TEST(Png, SixteenBitSamplesAreBigEndianInTheFile) {
  // One grey 16-bit pixel of code 0x0102: the inflated IDAT must be filter byte, 01, 02.
  TempDir dir;
  Image im;
  im.width = im.height = im.channels = 1;
  im.data = {float(0x0102) / 65535.f};
  ImageWriteOptions o;
  o.bits = 16;
  ASSERT_TRUE(write_image(dir.file("g.png"), im, o).ok());
  std::vector<uint8_t> bytes = read_bytes(dir.file("g.png"));
  ASSERT_GT(bytes.size(), 45u);
  EXPECT_EQ(bytes[24], 16);  // IHDR bit depth
  EXPECT_EQ(bytes[25], 0);   // colour type grey
  ASSERT_EQ(std::memcmp(bytes.data() + 37, "IDAT", 4), 0);
  const uLong idat_size = uLong(bytes[33]) << 24 | uLong(bytes[34]) << 16 | uLong(bytes[35]) << 8 | bytes[36];
  uint8_t raw[16];
  uLongf raw_size = sizeof raw;
  ASSERT_EQ(uncompress(raw, &raw_size, bytes.data() + 41, idat_size), Z_OK);
  ASSERT_EQ(raw_size, 3u);
  EXPECT_EQ(raw[1], 0x01);
  EXPECT_EQ(raw[2], 0x02);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// Every format, many corrupted copies: each read fails cleanly or yields a consistent
// image; none may crash (this test is most useful under the sanitizer build).
TEST(Image, CorruptedFilesFailCleanly) {
  TempDir dir;
  const Image in = make_image(23, 11, 4, 16);
  const std::vector<std::pair<std::string, int>> kinds = {{"png", 16}, {"tif", 16}, {"exr", 16}, {"rgb", 16}, {"tif", 32}};
  for (const auto& [ext, bits] : kinds) {
    const std::string path = dir.file("c." + ext);
    ImageWriteOptions o;
    o.bits = bits;
    ASSERT_TRUE(write_image(path, in, o).ok());
    const std::vector<uint8_t> good = read_bytes(path);
    uint32_t state = 12345;
    for (int trial = 0; trial < 400; ++trial) {
      std::vector<uint8_t> b = good;
      state = state * 1664525u + 1013904223u;
      const size_t at = (state >> 8) % b.size();
      if (trial % 3 == 0) b.resize(at);
      else b[at] ^= uint8_t(1u << (state % 8)) | uint8_t(trial % 3 == 2 ? 0xff : 0);
      auto r = decode_image(b.data(), b.size(), "c." + ext);
      if (r.ok()) {
        ASSERT_EQ(r->data.size(), size_t(r->width) * r->height * r->channels) << ext << " trial " << trial;
      } else {
        EXPECT_NE(r.status().message().find("c." + ext), std::string::npos) << r.status().to_string();
      }
    }
  }
}

}  // namespace
}  // namespace slf
