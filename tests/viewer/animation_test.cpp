// Animated PNG: written frames are parsed back chunk by chunk (CRCs, acTL/fcTL fields, sequence
// numbers, inflated and unfiltered rows) and compared with what was rendered; libspng reads
// the default image as frame 0; a failed or unfinished animation leaves no file.
#include <gtest/gtest.h>

#include <zlib.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>

#include "format/core/file_io.h"
#include "format/image/image.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/animated_png.h"
#include "viewer/hybrid_view.h"
#include "viewer/loaded_field.h"

namespace slf {
namespace {

uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }
uint16_t be16(const uint8_t* p) { return uint16_t(p[0] << 8 | p[1]); }

struct ParsedFrame {
  uint32_t width = 0, height = 0, x = 0, y = 0;
  uint16_t delay_num = 0, delay_den = 0;
  uint8_t dispose = 0, blend = 0;
  std::vector<uint8_t> zdata;  // concatenated IDAT / fdAT payloads (sequence numbers removed)
  std::vector<uint8_t> pixels;
};

struct ParsedApng {
  uint32_t width = 0, height = 0;
  int channels = 0;
  uint32_t num_frames = 0, loops = 0;
  bool srgb = false;
  int data_chunks = 0;
  std::vector<ParsedFrame> frames;
};

uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return uint8_t(a);
  return uint8_t(pb <= pc ? b : c);
}

// An independent reader, strict about what the writer promises: every chunk's CRC, one
// contiguous sequence over fcTL and fdAT from 0, frame 0 in IDAT.
ParsedApng parse_apng(const std::vector<uint8_t>& file) {
  ParsedApng out;
  static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  EXPECT_GE(file.size(), 8u);
  EXPECT_EQ(0, std::memcmp(file.data(), sig, 8));
  size_t pos = 8;
  uint32_t next_sequence = 0;
  bool ended = false;
  while (pos + 12 <= file.size() && !ended) {
    const uint32_t length = be32(&file[pos]);
    EXPECT_LE(size_t(pos) + 12 + length, file.size());
    if (pos + 12 + length > file.size()) break;
    const std::string type(reinterpret_cast<const char*>(&file[pos + 4]), 4);
    const uint8_t* d = &file[pos + 8];
    const uint32_t crc = uint32_t(crc32(crc32(0L, Z_NULL, 0), &file[pos + 4], length + 4));
    EXPECT_EQ(crc, be32(d + length)) << type << " at " << pos;
    if (type == "IHDR") {
      out.width = be32(d);
      out.height = be32(d + 4);
      EXPECT_EQ(d[8], 8);
      out.channels = d[9] == 6 ? 4 : d[9] == 2 ? 3 : 0;
      EXPECT_EQ(d[12], 0);  // not interlaced
    } else if (type == "sRGB") {
      out.srgb = true;
    } else if (type == "acTL") {
      out.num_frames = be32(d);
      out.loops = be32(d + 4);
    } else if (type == "fcTL") {
      EXPECT_EQ(be32(d), next_sequence++);
      ParsedFrame f;
      f.width = be32(d + 4);
      f.height = be32(d + 8);
      f.x = be32(d + 12);
      f.y = be32(d + 16);
      f.delay_num = be16(d + 20);
      f.delay_den = be16(d + 22);
      f.dispose = d[24];
      f.blend = d[25];
      out.frames.push_back(std::move(f));
    } else if (type == "IDAT") {
      EXPECT_EQ(out.frames.size(), 1u) << "IDAT belongs to frame 0 only";
      if (!out.frames.empty()) out.frames.back().zdata.insert(out.frames.back().zdata.end(), d, d + length);
      ++out.data_chunks;
    } else if (type == "fdAT") {
      EXPECT_EQ(be32(d), next_sequence++);
      EXPECT_GE(out.frames.size(), 2u);
      if (!out.frames.empty()) out.frames.back().zdata.insert(out.frames.back().zdata.end(), d + 4, d + length);
      ++out.data_chunks;
    } else if (type == "IEND") {
      ended = true;
    }
    pos += 12 + length;
  }
  EXPECT_TRUE(ended);
  EXPECT_EQ(pos, file.size());
  const size_t stride = size_t(out.width) * out.channels;
  for (ParsedFrame& f : out.frames) {
    std::vector<uint8_t> filtered((stride + 1) * f.height);
    uLongf n = uLongf(filtered.size());
    EXPECT_EQ(Z_OK, uncompress(filtered.data(), &n, f.zdata.data(), uLong(f.zdata.size())));
    EXPECT_EQ(n, filtered.size());
    f.pixels.assign(stride * f.height, 0);
    const int bpp = out.channels;
    for (uint32_t y = 0; y < f.height; ++y) {
      const uint8_t type = filtered[y * (stride + 1)];
      const uint8_t* in = &filtered[y * (stride + 1) + 1];
      uint8_t* row = &f.pixels[y * stride];
      const uint8_t* up = y > 0 ? &f.pixels[(y - 1) * stride] : nullptr;
      EXPECT_LE(type, 4);
      for (size_t i = 0; i < stride; ++i) {
        const int a = i >= size_t(bpp) ? row[i - bpp] : 0;
        const int b = up ? up[i] : 0;
        const int c = up && i >= size_t(bpp) ? up[i - bpp] : 0;
        const int p = type == 1 ? a : type == 2 ? b : type == 3 ? (a + b) / 2 : type == 4 ? paeth(a, b, c) : 0;
        row[i] = uint8_t(in[i] + p);
      }
    }
  }
  return out;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("slf_animation_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

RgbaImage pattern(int width, int height, int seed, bool opaque) {
  RgbaImage f{width, height, std::vector<uint8_t>(size_t(width) * height * 4)};
  std::mt19937 rng(seed);
  for (size_t p = 0; p < size_t(width) * height; ++p) {
    const uint8_t a = opaque ? 255 : uint8_t(rng() % 256);
    for (int c = 0; c < 3; ++c) f.rgba[p * 4 + c] = uint8_t(rng() % (a + 1));  // premultiplied
    f.rgba[p * 4 + 3] = a;
  }
  return f;
}

TEST(AnimatedPng, FramesParseBackExactlyAndFrameZeroIsThePngImage) {
  const std::string path = temp_path("pattern.png");
  AnimationOptions options;
  options.channels = 4;
  options.delay_num = 1;
  options.delay_den = 12;
  auto w = AnimatedPngWriter::Create(path, 37, 21, 3, {}, options);
  ASSERT_TRUE(w.ok()) << w.status().to_string();
  std::vector<RgbaImage> frames;
  for (int k = 0; k < 3; ++k) {
    frames.push_back(pattern(37, 21, k, false));
    ASSERT_TRUE((*w)->add_frame(frames.back()).ok());
  }
  ASSERT_TRUE((*w)->finish().ok());
  auto bytes = read_file(path, 1 << 20);
  ASSERT_TRUE(bytes.ok());
  const ParsedApng apng = parse_apng(*bytes);
  EXPECT_EQ(apng.width, 37u);
  EXPECT_EQ(apng.height, 21u);
  EXPECT_EQ(apng.channels, 4);
  EXPECT_TRUE(apng.srgb);
  EXPECT_EQ(apng.num_frames, 3u);
  EXPECT_EQ(apng.loops, 0u);
  ASSERT_EQ(apng.frames.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const ParsedFrame& f = apng.frames[k];
    EXPECT_EQ(f.width, 37u);
    EXPECT_EQ(f.height, 21u);
    EXPECT_EQ(f.x, 0u);
    EXPECT_EQ(f.delay_num, 1);
    EXPECT_EQ(f.delay_den, 12);
    EXPECT_EQ(f.dispose, 0);
    EXPECT_EQ(f.blend, 0);
    EXPECT_EQ(f.pixels, frame_to_png_bytes(frames[k], 4, {})) << "frame " << k;
  }
  EXPECT_NE(apng.frames[0].pixels, apng.frames[1].pixels);
  // An APNG-unaware decoder (libspng) sees frame 0, with the bytes write_rgba_image writes.
  auto image = read_image(path);
  ASSERT_TRUE(image.ok()) << image.status().to_string();
  ASSERT_EQ(image->channels, 4);
  const std::vector<uint8_t> expect = frame_to_png_bytes(frames[0], 4, {});
  for (size_t i = 0; i < expect.size(); ++i) ASSERT_EQ(to_u8(image->data[i]), expect[i]) << i;
  std::filesystem::remove(path);
}

TEST(AnimatedPng, LargeFramesSplitIntoSequencedChunks) {
  // Incompressible 600 x 480 RGBA noise: 1.15 MB per frame, more than one 1 MiB data chunk.
  const std::string path = temp_path("large.png");
  auto w = AnimatedPngWriter::Create(path, 600, 480, 2, {}, {.channels = 4, .compression_level = 1});
  ASSERT_TRUE(w.ok());
  const RgbaImage a = pattern(600, 480, 7, false), b = pattern(600, 480, 8, false);
  ASSERT_TRUE((*w)->add_frame(a).ok());
  ASSERT_TRUE((*w)->add_frame(b).ok());
  ASSERT_TRUE((*w)->finish().ok());
  auto bytes = read_file(path, 16 << 20);
  ASSERT_TRUE(bytes.ok());
  const ParsedApng apng = parse_apng(*bytes);
  EXPECT_GE(apng.data_chunks, 4);
  ASSERT_EQ(apng.frames.size(), 2u);
  EXPECT_EQ(apng.frames[0].pixels, frame_to_png_bytes(a, 4, {}));
  EXPECT_EQ(apng.frames[1].pixels, frame_to_png_bytes(b, 4, {}));
  std::filesystem::remove(path);
}

TEST(AnimatedPng, TurntableOfTheDemoFieldRoundTrips) {
  auto field = make_demo_field(PositionalBase::kOctahedron, 4, 3, 2);
  ASSERT_TRUE(field.ok());
  auto renderer = FieldRenderer::Create(field->geometry, field->source.get());
  ASSERT_TRUE(renderer.ok());
  HybridView view(&viewer_test::backend(), &*renderer, {});
  Camera camera = viewer_test::small_camera(Projection::kPerspective);
  camera.width = 40;
  camera.height = 30;
  const std::string path = temp_path("turntable.png");
  auto w = AnimatedPngWriter::Create(path, camera.width, camera.height, 4, {}, {.channels = 3});
  ASSERT_TRUE(w.ok());
  std::vector<RgbaImage> rendered;
  auto report = run_turntable(view, camera, 4, {}, [&](int, const RgbaImage& image) {
    rendered.push_back(image);
    return (*w)->add_frame(image);
  });
  ASSERT_TRUE(report.ok()) << report.status().to_string();
  ASSERT_TRUE((*w)->finish().ok());
  auto bytes = read_file(path, 1 << 20);
  ASSERT_TRUE(bytes.ok());
  const ParsedApng apng = parse_apng(*bytes);
  EXPECT_EQ(apng.channels, 3);
  ASSERT_EQ(apng.frames.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(apng.frames[k].pixels, frame_to_png_bytes(rendered[k], 3, {})) << k;
  EXPECT_NE(apng.frames[0].pixels, apng.frames[1].pixels) << "the turntable turns";
  std::filesystem::remove(path);
}

TEST(AnimatedPng, RefusesBadInputAndLeavesNoFileUnlessFinished) {
  const std::string path = temp_path("bad.png");
  EXPECT_FALSE(AnimatedPngWriter::Create(path, 0, 10, 1, {}).ok());
  EXPECT_FALSE(AnimatedPngWriter::Create(path, 10, kMaxAnimationSide + 1, 1, {}).ok());
  EXPECT_FALSE(AnimatedPngWriter::Create(path, 10, 10, 0, {}).ok());
  EXPECT_FALSE(AnimatedPngWriter::Create(path, 10, 10, 1, {}, {.channels = 2}).ok());
  EXPECT_FALSE(AnimatedPngWriter::Create(path, 10, 10, 1, {}, {.delay_den = 0}).ok());
  {
    auto w = AnimatedPngWriter::Create(path, 10, 10, 2, {});
    ASSERT_TRUE(w.ok());
    const Status wrong = (*w)->add_frame(pattern(11, 10, 0, true));
    EXPECT_EQ(wrong.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(wrong.message().find("frame 0 is 11x10"), std::string::npos) << wrong.message();
    ASSERT_TRUE((*w)->add_frame(pattern(10, 10, 0, true)).ok());
    const Status short_count = (*w)->finish();
    EXPECT_FALSE(short_count.ok());
    EXPECT_NE(short_count.message().find("1 frames written, 2 declared"), std::string::npos);
  }
  EXPECT_FALSE(std::filesystem::exists(path)) << "an unfinished animation must not leave a file";
  {
    auto w = AnimatedPngWriter::Create(path, 10, 10, 1, {});
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->add_frame(pattern(10, 10, 0, true)).ok());
    EXPECT_FALSE((*w)->add_frame(pattern(10, 10, 1, true)).ok());
    ASSERT_TRUE((*w)->finish().ok());
    EXPECT_FALSE((*w)->finish().ok());
  }
  EXPECT_TRUE(std::filesystem::exists(path));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace slf
