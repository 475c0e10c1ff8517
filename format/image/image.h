// Image files used by converters, the scene renderer and the viewer: PNG (8/16-bit),
// TIFF (8/16-bit, float), OpenEXR (half, float) and SGI .rgb (8/16-bit, RLE or verbatim).
// Every reader treats its file as hostile and honours ImageLimits before allocating.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "format/core/status.h"

namespace slf {

// Linear float samples in [0, 1] for integer sources (value / max), as stored for float
// sources; channels interleaved, row 0 is the TOP row of the picture.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;         // 1 (grey), 2 (grey+alpha), 3 (RGB), 4 (RGBA)
  int source_bits = 8;      // 8, 16, 32 (float) or 16 for half: what the file held
  bool source_float = false;
  std::vector<float> data;  // width * height * channels
  float at(int x, int y, int c) const { return data[(size_t(y) * width + x) * channels + c]; }
};

struct ImageLimits {
  uint32_t max_width = 1 << 15;
  uint32_t max_height = 1 << 15;
  uint64_t max_pixels = uint64_t(1) << 28;  // 268 M pixels
  uint64_t max_file_bytes = uint64_t(4) << 30;  // read_image refuses larger files unread
};

enum class ImageFileType { kAuto, kPng, kTiff, kExr, kSgi };

// Type from the extension (.png .tif .tiff .exr .rgb .rgba .sgi .bw), or kAuto if unknown.
ImageFileType image_type_from_path(const std::string& path);

// Type from the first bytes of a file, or kAuto if none matches.
ImageFileType image_type_from_magic(const uint8_t* data, size_t size);

// Reads any supported file (by magic bytes, not by extension). What each format accepts and
// refuses: spec/files.md.
StatusOr<Image> read_image(const std::string& path, const ImageLimits& limits = {});
// The same from bytes in memory; `name` stands for the file in messages.
StatusOr<Image> decode_image(const uint8_t* data, size_t size, const std::string& name,
                             const ImageLimits& limits = {});

struct ImageWriteOptions {
  int bits = 8;  // PNG/SGI: 8 or 16; TIFF: 8, 16 or 32 (float); EXR: 16 (half) or 32 (float)
  bool sgi_rle = true;  // SGI: run-length encoded (true) or verbatim storage
};

// Writes by extension; atomically (no partial file on failure).
Status write_image(const std::string& path, const Image& image, const ImageWriteOptions& options = {});

// 8-bit helpers: v in [0,1] -> round(v * 255) (halves away from zero, as std::lround),
// clamped. Inline, without the libm call: the converter rounds every sample through it.
// x - i is exact (i is x's integer part), so the test is lround's.
inline uint8_t to_u8(float v) {
  if (!(v > 0.f)) return 0;  // also NaN
  if (v >= 1.f) return 255;
  const float x = v * 255.f;
  const int i = int(x);
  return uint8_t(i + (x - float(i) >= 0.5f));
}

}  // namespace slf
