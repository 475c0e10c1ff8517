// Format-specific reading: files made here with the libraries' own writers (tiles, planes,
// orientations, palettes, data windows) and crafted hostile files.
#include <gtest/gtest.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <spng.h>
#include <tiffio.h>

#include <cmath>
#include <cstring>

#include "format/image/image.h"
#include "tests/image/test_util.h"

namespace slf {
namespace {

using slf::testing::read_bytes;
using slf::testing::TempDir;
using slf::testing::write_bytes;

// Sample value of pixel (x, y), channel c in a w x h test pattern, as an integer code.
uint32_t code_at(uint32_t x, uint32_t y, uint32_t c, uint32_t max) { return (x * 7 + y * 31 + c * 101 + x * y) % (max + 1); }

// --- TIFF ------------------------------------------------------------------------------

struct TiffLayout {
  uint16_t bits = 8;
  uint16_t channels = 3;
  bool tiled = false;
  bool separate = false;
  uint16_t orientation = ORIENTATION_TOPLEFT;
  uint16_t photometric = 0xffff;  // 0xffff: by channel count
};

// Writes a TIFF of the test pattern (in file order) with libtiff directly.
void write_tiff(const std::string& path, uint32_t w, uint32_t h, const TiffLayout& l) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, l.channels);
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, l.bits);
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, uint16_t(l.bits == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT));
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC,
               l.photometric != 0xffff ? l.photometric : uint16_t(l.channels >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK));
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, uint16_t(l.separate ? PLANARCONFIG_SEPARATE : PLANARCONFIG_CONTIG));
  TIFFSetField(t, TIFFTAG_ORIENTATION, l.orientation);
  TIFFSetField(t, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_LZW));
  if (l.channels == 2 || l.channels == 4) {
    const uint16_t extra[1] = {EXTRASAMPLE_ASSOCALPHA};
    TIFFSetField(t, TIFFTAG_EXTRASAMPLES, uint16_t(1), extra);
  }
  const uint32_t max = l.bits == 16 ? 65535 : 255;
  const int bps = l.bits / 8;
  const int planes = l.separate ? l.channels : 1;
  const int per_pixel = l.separate ? 1 : l.channels;
  auto put = [&](uint8_t* dst, uint32_t x, uint32_t y, uint32_t c) {
    const uint32_t v = code_at(x, y, c, max);
    if (l.bits == 8) *dst = uint8_t(v);
    else if (l.bits == 16) { const uint16_t s = uint16_t(v); std::memcpy(dst, &s, 2); }
    else { const float f = float(v) * 0.25f - 3.f; std::memcpy(dst, &f, 4); }
  };
  if (l.tiled) {
    const uint32_t tw = 16, th = 16;
    TIFFSetField(t, TIFFTAG_TILEWIDTH, tw);
    TIFFSetField(t, TIFFTAG_TILELENGTH, th);
    std::vector<uint8_t> tile(size_t(tw) * th * per_pixel * bps);
    for (int p = 0; p < planes; ++p)
      for (uint32_t ty = 0; ty < h; ty += th)
        for (uint32_t tx = 0; tx < w; tx += tw) {
          std::fill(tile.begin(), tile.end(), 0xee);  // padding outside the image must be ignored
          for (uint32_t y = ty; y < std::min(h, ty + th); ++y)
            for (uint32_t x = tx; x < std::min(w, tx + tw); ++x)
              for (int c = 0; c < per_pixel; ++c)
                put(&tile[((size_t(y - ty) * tw + (x - tx)) * per_pixel + c) * bps], x, y, uint32_t(l.separate ? p : c));
          ASSERT_GE(TIFFWriteTile(t, tile.data(), tx, ty, 0, uint16_t(p)), 0);
        }
  } else {
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, uint32_t(3));
    std::vector<uint8_t> row(size_t(w) * per_pixel * bps);
    for (int p = 0; p < planes; ++p)
      for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x)
          for (int c = 0; c < per_pixel; ++c) put(&row[(size_t(x) * per_pixel + c) * bps], x, y, uint32_t(l.separate ? p : c));
        ASSERT_GE(TIFFWriteScanline(t, row.data(), y, uint16_t(p)), 0);
      }
  }
  TIFFClose(t);
}

// Checks `im` against the pattern with file pixel (fx, fy) = map(x, y).
template <typename Map>
void expect_pattern(const Image& im, const TiffLayout& l, Map map) {
  const uint32_t max = l.bits == 16 ? 65535 : 255;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      for (int c = 0; c < im.channels; ++c) {
        auto [fx, fy] = map(uint32_t(x), uint32_t(y));
        const uint32_t v = code_at(fx, fy, uint32_t(c), max);
        const float want = l.bits == 32 ? float(v) * 0.25f - 3.f : float(v) / float(max);
        ASSERT_EQ(im.at(x, y, c), want) << "x " << x << " y " << y << " c " << c;
      }
}

class TiffLayouts : public ::testing::TestWithParam<TiffLayout> {};

TEST_P(TiffLayouts, ReadsThePattern) {
  const TiffLayout l = GetParam();
  TempDir dir;
  const std::string path = dir.file("p.tif");
  write_tiff(path, 37, 21, l);  // not a multiple of the 16 x 16 tiles or 3-row strips
  auto im = read_image(path);
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  EXPECT_EQ(im->width, 37);
  EXPECT_EQ(im->height, 21);
  EXPECT_EQ(im->channels, l.channels);
  EXPECT_EQ(im->source_bits, l.bits);
  EXPECT_EQ(im->source_float, l.bits == 32);
  expect_pattern(*im, l, [&](uint32_t x, uint32_t y) {
    const bool fx = l.orientation == ORIENTATION_TOPRIGHT || l.orientation == ORIENTATION_BOTRIGHT;
    const bool fy = l.orientation == ORIENTATION_BOTLEFT || l.orientation == ORIENTATION_BOTRIGHT;
    return std::pair<uint32_t, uint32_t>(fx ? 36 - x : x, fy ? 20 - y : y);
  });
}

INSTANTIATE_TEST_SUITE_P(
    Tiff, TiffLayouts,
    ::testing::Values(TiffLayout{8, 3, false, false}, TiffLayout{16, 4, false, false}, TiffLayout{32, 1, false, false},
                      TiffLayout{8, 3, true, false}, TiffLayout{16, 2, true, false}, TiffLayout{32, 4, true, false},
                      TiffLayout{8, 4, false, true}, TiffLayout{16, 3, true, true}, TiffLayout{32, 3, false, true},
                      TiffLayout{8, 3, false, false, ORIENTATION_BOTLEFT},
                      TiffLayout{8, 1, false, false, ORIENTATION_TOPRIGHT},
                      TiffLayout{16, 3, true, false, ORIENTATION_BOTRIGHT}));

TEST(Tiff, TransposedOrientationIsRefused) {
  TempDir dir;
  TiffLayout l;
  l.orientation = ORIENTATION_LEFTTOP;
  write_tiff(dir.file("o.tif"), 4, 4, l);
  auto r = read_image(dir.file("o.tif"));
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_NE(r.status().message().find("Orientation 5"), std::string::npos) << r.status().to_string();
}

TEST(Tiff, WhiteIsZeroIsRefused) {
  TempDir dir;
  TiffLayout l;
  l.channels = 1;
  l.photometric = PHOTOMETRIC_MINISWHITE;
  write_tiff(dir.file("w.tif"), 4, 4, l);
  EXPECT_EQ(read_image(dir.file("w.tif")).status().code(), ErrorCode::kUnsupported);
}

TEST(Tiff, TruncatedFileIsAnErrorNamingTheFile) {
  TempDir dir;
  const std::string path = dir.file("t.tif");
  ASSERT_TRUE(write_image(path, Image{40, 40, 3, 8, false, std::vector<float>(4800, 0.5f)}).ok());
  std::vector<uint8_t> bytes = read_bytes(path);
  for (size_t keep : {size_t(4), size_t(16), bytes.size() / 2, bytes.size() - 4}) {
    write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(keep)));
    auto r = read_image(path);
    ASSERT_FALSE(r.ok()) << "kept " << keep;
    EXPECT_NE(r.status().message().find("t.tif"), std::string::npos);
  }
}

TEST(Tiff, HugeDeclaredSizeIsRefusedBeforeAllocating) {
  // Little-endian TIFF, one IFD: 40000 x 40000 8-bit grey, one strip that is not there.
  std::vector<uint8_t> b = {'I', 'I', 42, 0, 8, 0, 0, 0};
  auto u16 = [&](uint16_t v) { b.push_back(uint8_t(v)); b.push_back(uint8_t(v >> 8)); };
  auto u32 = [&](uint32_t v) { for (int i = 0; i < 4; ++i) b.push_back(uint8_t(v >> (8 * i))); };
  auto entry = [&](uint16_t tag, uint16_t type, uint32_t value) {
    u16(tag);
    u16(type);
    u32(1);
    if (type == 3) { u16(uint16_t(value)); u16(0); } else { u32(value); }
  };
  u16(9);
  entry(256, 4, 40000);
  entry(257, 4, 40000);
  entry(258, 3, 8);
  entry(259, 3, 1);
  entry(262, 3, 1);
  entry(273, 4, 8);
  entry(277, 3, 1);
  entry(278, 4, 40000);
  entry(279, 4, 1600000000u);
  u32(0);
  TempDir dir;
  write_bytes(dir.file("huge.tif"), b);
  auto r = read_image(dir.file("huge.tif"));
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
}

// --- OpenEXR ---------------------------------------------------------------------------

TEST(Exr, HalfRoundTripIsWithinHalfPrecision) {
  TempDir dir;
  Image in{9, 6, 4, 8, false, {}};
  for (int i = 0; i < 9 * 6 * 4; ++i) in.data.push_back(std::pow(1.37f, float(i % 40 - 20)) * (i % 3 ? 1.f : -1.f));
  ImageWriteOptions o;
  o.bits = 16;
  ASSERT_TRUE(write_image(dir.file("h.exr"), in, o).ok());
  auto out = read_image(dir.file("h.exr"));
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  EXPECT_EQ(out->source_bits, 16);
  EXPECT_TRUE(out->source_float);
  ASSERT_EQ(out->data.size(), in.data.size());
  for (size_t i = 0; i < in.data.size(); ++i)
    ASSERT_LE(std::abs(out->data[i] - in.data[i]), std::abs(in.data[i]) * 0x1p-11f + 0x1p-25f) << i;
}

TEST(Exr, NonFiniteValuesAreNotWritten) {
  TempDir dir;
  Image in{2, 1, 1, 8, false, {std::nanf(""), INFINITY}};
  ImageWriteOptions o;
  o.bits = 16;
  ASSERT_TRUE(write_image(dir.file("n.exr"), in, o).ok());
  auto out = read_image(dir.file("n.exr"));
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  EXPECT_EQ(out->data[0], 0.f);
  EXPECT_EQ(out->data[1], 65504.f);
}

// Writes an EXR with the given channels (FLOAT) over data window (x0,y0)-(x1,y1); sample
// of channel k at (x, y) is 1000 k + 10 x + y.
void write_exr(const std::string& path, const std::vector<std::string>& names, int x0, int y0, int x1, int y1) {
  Imf::Header header(Imath::Box2i({0, 0}, {63, 63}), Imath::Box2i({x0, y0}, {x1, y1}));
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  std::vector<std::vector<float>> planes(names.size(), std::vector<float>(size_t(w) * h));
  Imf::FrameBuffer fb;
  for (size_t k = 0; k < names.size(); ++k) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) planes[k][size_t(y) * w + x] = float(1000 * k + 10 * (x + x0) + (y + y0));
    header.channels().insert(names[k], Imf::Channel(Imf::FLOAT));
    fb.insert(names[k], Imf::Slice::Make(Imf::FLOAT, planes[k].data(), header.dataWindow()));
  }
  Imf::OutputFile file(path.c_str(), header);
  file.setFrameBuffer(fb);
  file.writePixels(h);
}

// A light-field image with a NaN or an infinity (a broken render) is refused with the pixel
// named, so the user can find it.
TEST(Exr, NonFiniteSampleIsAnErrorNamingThePixel) {
  TempDir dir;
  for (float bad : {std::nanf(""), -INFINITY}) {
    const std::string path = dir.file("bad.exr");
    Imf::Header header(4, 3);
    std::vector<float> planes[3];
    Imf::FrameBuffer fb;
    const char* names[3] = {"R", "G", "B"};
    for (int k = 0; k < 3; ++k) {
      planes[k].assign(12, 0.25f);
      header.channels().insert(names[k], Imf::Channel(Imf::FLOAT));
    }
    planes[1][1 * 4 + 2] = bad;  // G at x = 2, y = 1
    for (int k = 0; k < 3; ++k) fb.insert(names[k], Imf::Slice::Make(Imf::FLOAT, planes[k].data(), header.dataWindow()));
    {
      Imf::OutputFile file(path.c_str(), header);
      file.setFrameBuffer(fb);
      file.writePixels(3);
    }
    auto im = read_image(path);
    ASSERT_FALSE(im.ok());
    const std::string m = im.status().message();
    EXPECT_NE(m.find("bad.exr"), std::string::npos) << m;
    EXPECT_NE(m.find("pixel (2, 1) channel G"), std::string::npos) << m;
    EXPECT_NE(m.find(std::isnan(bad) ? "NaN" : "-infinity"), std::string::npos) << m;
  }
}

TEST(Exr, DataWindowOffsetIsHonoured) {
  TempDir dir;
  write_exr(dir.file("dw.exr"), {"B", "G", "R"}, 10, 20, 14, 23);
  auto im = read_image(dir.file("dw.exr"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  EXPECT_EQ(im->width, 5);
  EXPECT_EQ(im->height, 4);
  ASSERT_EQ(im->channels, 3);
  // The file's channel list is sorted B, G, R (k = 0, 1, 2); ours is R, G, B.
  EXPECT_EQ(im->at(0, 0, 0), 2000.f + 100.f + 20.f);
  EXPECT_EQ(im->at(4, 3, 2), 0.f + 140.f + 23.f);
  EXPECT_EQ(im->source_bits, 32);
}

TEST(Exr, LuminanceAndAlpha) {
  TempDir dir;
  write_exr(dir.file("ya.exr"), {"A", "Y"}, 0, 0, 2, 1);
  auto im = read_image(dir.file("ya.exr"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  ASSERT_EQ(im->channels, 2);
  EXPECT_EQ(im->at(1, 1, 0), 1000.f + 11.f);  // Y
  EXPECT_EQ(im->at(1, 1, 1), 11.f);           // A
  write_exr(dir.file("xy.exr"), {"U", "V"}, 0, 0, 1, 1);
  EXPECT_EQ(read_image(dir.file("xy.exr")).status().code(), ErrorCode::kUnsupported);
}

TEST(Exr, TruncatedFileIsAnErrorNamingTheFile) {
  TempDir dir;
  const std::string path = dir.file("t.exr");
  write_exr(path, {"R", "G", "B"}, 0, 0, 31, 31);
  std::vector<uint8_t> bytes = read_bytes(path);
  for (size_t keep : {size_t(6), size_t(30), size_t(200), bytes.size() / 2, bytes.size() - 1}) {
    write_bytes(path, std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(keep)));
    auto r = read_image(path);
    ASSERT_FALSE(r.ok()) << "kept " << keep;
    EXPECT_NE(r.status().message().find("t.exr"), std::string::npos) << r.status().to_string();
  }
}

TEST(Exr, HugeDataWindowIsRefusedBeforeOpenExrSeesIt) {
  TempDir dir;
  const std::string path = dir.file("huge.exr");
  write_exr(path, {"R", "G", "B"}, 0, 0, 3, 3);
  std::vector<uint8_t> bytes = read_bytes(path);
  const char kKey[] = "dataWindow\0box2i";
  auto it = std::search(bytes.begin(), bytes.end(), kKey, kKey + sizeof kKey);
  ASSERT_NE(it, bytes.end());
  const size_t value = size_t(it - bytes.begin()) + sizeof kKey + 4;
  const int32_t big = 2000000000;
  std::memcpy(&bytes[value + 8], &big, 4);
  std::memcpy(&bytes[value + 12], &big, 4);
  write_bytes(path, bytes);
  auto r = read_image(path);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
}

TEST(Exr, WriteIntoMissingFolderIsAnIoError) {
  TempDir dir;
  Image im{1, 1, 3, 8, false, {0.f, 0.5f, 1.f}};
  ImageWriteOptions o;
  o.bits = 32;
  EXPECT_EQ(write_image(dir.file("no/such/dir/x.exr"), im, o).code(), ErrorCode::kIoError);
  o.bits = 8;
  EXPECT_EQ(write_image(dir.file("x.exr"), im, o).code(), ErrorCode::kInvalidArgument);
}

// --- SGI -------------------------------------------------------------------------------

// A 512-byte SGI header.
std::vector<uint8_t> sgi_header(uint8_t storage, uint8_t bpc, uint16_t dimension, uint16_t w, uint16_t h, uint16_t z) {
  std::vector<uint8_t> b(512, 0);
  auto be16 = [&](size_t at, uint16_t v) { b[at] = uint8_t(v >> 8); b[at + 1] = uint8_t(v); };
  be16(0, 474);
  b[2] = storage;
  b[3] = bpc;
  be16(4, dimension);
  be16(6, w);
  be16(8, h);
  be16(10, z);
  b[19] = 255;  // pixmax
  return b;
}
void append_be32(std::vector<uint8_t>* b, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) b->push_back(uint8_t(v >> s));
}

TEST(Sgi, RowsAreStoredBottomUp) {
  TempDir dir;
  std::vector<uint8_t> b = sgi_header(0, 1, 2, 2, 2, 1);
  b.insert(b.end(), {10, 20, 30, 40});  // bottom row, then top row
  write_bytes(dir.file("v.bw"), b);
  auto im = read_image(dir.file("v.bw"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  EXPECT_EQ(im->at(0, 0, 0), 30.f / 255.f);
  EXPECT_EQ(im->at(1, 0, 0), 40.f / 255.f);
  EXPECT_EQ(im->at(0, 1, 0), 10.f / 255.f);
}

TEST(Sgi, HandMadeRleDecodes) {
  // 5 x 1, one channel: repeat 3 x 7, literal [8, 9], end.
  std::vector<uint8_t> b = sgi_header(1, 1, 1, 5, 1, 1);
  append_be32(&b, 520);
  append_be32(&b, 6);
  b.insert(b.end(), {3, 7, 0x82, 8, 9, 0});
  TempDir dir;
  write_bytes(dir.file("r.rgb"), b);
  auto im = read_image(dir.file("r.rgb"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  const std::vector<float> want = {7 / 255.f, 7 / 255.f, 7 / 255.f, 8 / 255.f, 9 / 255.f};
  EXPECT_EQ(im->data, want);
}

struct BadRle {
  const char* what;
  uint32_t offset, length;
  std::vector<uint8_t> row;
  ErrorCode code;
};

TEST(Sgi, HostileRleTablesAreRefused) {
  const std::vector<BadRle> cases = {
      {"offset past the end", 100000, 6, {3, 7, 0x82, 8, 9, 0}, ErrorCode::kTruncated},
      {"length past the end", 520, 1000, {3, 7, 0x82, 8, 9, 0}, ErrorCode::kTruncated},
      {"offset inside the header", 0, 6, {3, 7, 0x82, 8, 9, 0}, ErrorCode::kFormatError},
      {"repeat run overflows the row", 520, 4, {9, 7, 0, 0}, ErrorCode::kFormatError},
      {"literal run overflows the row", 520, 9, {0x86, 1, 2, 3, 4, 5, 6, 0, 0}, ErrorCode::kFormatError},
      {"literal run passes the row data", 520, 3, {0x85, 1, 2}, ErrorCode::kFormatError},
      {"no end-of-row code", 520, 5, {3, 7, 0x82, 8, 9}, ErrorCode::kFormatError},
      {"row too short", 520, 3, {3, 7, 0}, ErrorCode::kFormatError},
  };
  TempDir dir;
  for (const BadRle& c : cases) {
    std::vector<uint8_t> b = sgi_header(1, 1, 1, 5, 1, 1);
    append_be32(&b, c.offset);
    append_be32(&b, c.length);
    b.insert(b.end(), c.row.begin(), c.row.end());
    write_bytes(dir.file("bad.rgb"), b);
    auto r = read_image(dir.file("bad.rgb"));
    ASSERT_FALSE(r.ok()) << c.what;
    EXPECT_EQ(r.status().code(), c.code) << c.what << ": " << r.status().to_string();
    EXPECT_NE(r.status().message().find("bad.rgb"), std::string::npos) << c.what;
    EXPECT_NE(r.status().message().find("offset"), std::string::npos) << c.what << ": " << r.status().to_string();
  }
}

TEST(Sgi, HeaderErrors) {
  TempDir dir;
  const std::string path = dir.file("h.rgb");
  std::vector<uint8_t> short_header = sgi_header(0, 1, 3, 4, 4, 3);
  short_header.resize(100);
  write_bytes(path, short_header);
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kTruncated);
  write_bytes(path, sgi_header(0, 3, 3, 4, 4, 3));
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kFormatError);
  write_bytes(path, sgi_header(0, 1, 3, 4, 4, 5));
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kUnsupported);
  write_bytes(path, sgi_header(0, 1, 3, 4, 4, 3));  // verbatim with no pixel data
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kTruncated);
  write_bytes(path, sgi_header(1, 2, 3, 65535, 65535, 4));  // 17 G samples
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kLimitExceeded);
  std::vector<uint8_t> b = sgi_header(1, 1, 3, 4, 4, 3);
  write_bytes(path, b);  // RLE tables missing
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kTruncated);
  b = sgi_header(0, 1, 2, 1, 1, 1);
  b[107] = 3;  // colormap
  b.push_back(0);
  write_bytes(path, b);
  EXPECT_EQ(read_image(path).status().code(), ErrorCode::kUnsupported);
}

TEST(Sgi, RleCompressesFlatImages) {
  TempDir dir;
  Image flat{200, 100, 3, 8, false, std::vector<float>(200 * 100 * 3, 0.25f)};
  ImageWriteOptions rle, raw;
  raw.sgi_rle = false;
  ASSERT_TRUE(write_image(dir.file("rle.rgb"), flat, rle).ok());
  ASSERT_TRUE(write_image(dir.file("raw.rgb"), flat, raw).ok());
  EXPECT_LT(read_bytes(dir.file("rle.rgb")).size() * 5, read_bytes(dir.file("raw.rgb")).size());
  auto a = read_image(dir.file("rle.rgb"));
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->data, std::vector<float>(200 * 100 * 3, 64.f / 255.f));
}

// --- PNG -------------------------------------------------------------------------------

std::vector<uint8_t> spng_encode(uint32_t w, uint32_t h, uint8_t colour, uint8_t depth, const std::vector<uint8_t>& raw,
                                 const std::vector<std::array<uint8_t, 4>>& palette = {}, bool trns = false) {
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_ihdr ihdr{w, h, depth, colour, 0, 0, 0};
  spng_set_ihdr(ctx, &ihdr);
  if (!palette.empty()) {
    spng_plte plte{};
    plte.n_entries = uint32_t(palette.size());
    spng_trns t{};
    for (size_t i = 0; i < palette.size(); ++i) {
      plte.entries[i] = {palette[i][0], palette[i][1], palette[i][2], 0};
      t.type3_alpha[i] = palette[i][3];
    }
    t.n_type3_entries = uint32_t(palette.size());
    spng_set_plte(ctx, &plte);
    if (trns) spng_set_trns(ctx, &t);
  }
  EXPECT_EQ(spng_encode_image(ctx, raw.data(), raw.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE), 0);
  size_t len = 0;
  int err = 0;
  auto* buf = static_cast<uint8_t*>(spng_get_png_buffer(ctx, &len, &err));
  std::vector<uint8_t> out(buf, buf + len);
  std::free(buf);
  spng_ctx_free(ctx);
  return out;
}

TEST(Png, PaletteExpandsToRgbOrRgba) {
  TempDir dir;
  const std::vector<std::array<uint8_t, 4>> palette = {{255, 0, 0, 255}, {0, 128, 255, 64}};
  write_bytes(dir.file("p.png"), spng_encode(2, 1, SPNG_COLOR_TYPE_INDEXED, 8, {1, 0}, palette));
  auto im = read_image(dir.file("p.png"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  ASSERT_EQ(im->channels, 3);
  EXPECT_EQ(im->at(0, 0, 1), 128.f / 255.f);
  EXPECT_EQ(im->at(1, 0, 0), 1.f);
  write_bytes(dir.file("t.png"), spng_encode(2, 1, SPNG_COLOR_TYPE_INDEXED, 8, {1, 0}, palette, true));
  im = read_image(dir.file("t.png"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  ASSERT_EQ(im->channels, 4);
  EXPECT_EQ(im->at(0, 0, 3), 64.f / 255.f);
  EXPECT_EQ(im->at(1, 0, 3), 1.f);
}

TEST(Png, OneBitGreyScalesToFullRange) {
  TempDir dir;
  write_bytes(dir.file("g1.png"), spng_encode(8, 1, SPNG_COLOR_TYPE_GRAYSCALE, 1, {0xa0}));
  auto im = read_image(dir.file("g1.png"));
  ASSERT_TRUE(im.ok()) << im.status().to_string();
  ASSERT_EQ(im->channels, 1);
  EXPECT_EQ(im->data, (std::vector<float>{1.f, 0.f, 1.f, 0.f, 0.f, 0.f, 0.f, 0.f}));
}

}  // namespace
}  // namespace slf
