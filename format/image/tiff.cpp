// TIFF through libtiff, in memory both ways: reading from the bytes read_image loaded,
// writing into a buffer that write_image then commits atomically. Errors go to a per-file
// handler (TIFFOpenOptions), never to libtiff's global stderr handler.
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>
#include <memory>

#include "format/core/checked.h"
#include "format/image/image_internal.h"

namespace slf::image_detail {
namespace {

// A seekable byte stream for libtiff: reads from a fixed buffer, or grows on writes.
struct MemoryStream {
  const uint8_t* in = nullptr;
  std::vector<uint8_t>* out = nullptr;
  uint64_t size = 0;
  uint64_t pos = 0;
  std::string first_error;
};

tmsize_t stream_read(thandle_t h, void* buf, tmsize_t n) {
  auto* s = static_cast<MemoryStream*>(h);
  if (n < 0 || s->pos >= s->size) return 0;
  const uint64_t k = std::min<uint64_t>(uint64_t(n), s->size - s->pos);
  std::memcpy(buf, (s->in ? s->in : s->out->data()) + s->pos, k);
  s->pos += k;
  return tmsize_t(k);
}

tmsize_t stream_write(thandle_t h, void* buf, tmsize_t n) {
  auto* s = static_cast<MemoryStream*>(h);
  if (!s->out || n < 0) return -1;
  const uint64_t end = s->pos + uint64_t(n);
  if (end > s->out->size()) s->out->resize(end);
  std::memcpy(s->out->data() + s->pos, buf, size_t(n));
  s->pos = end;
  s->size = std::max(s->size, end);
  return n;
}

toff_t stream_seek(thandle_t h, toff_t offset, int whence) {
  auto* s = static_cast<MemoryStream*>(h);
  int64_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? int64_t(s->pos) : int64_t(s->size);
  int64_t target = base + int64_t(offset);
  if (target < 0) return toff_t(-1);
  s->pos = uint64_t(target);
  return s->pos;
}

int stream_close(thandle_t) { return 0; }
toff_t stream_size(thandle_t h) { return static_cast<MemoryStream*>(h)->size; }
int stream_map(thandle_t, void**, toff_t*) { return 0; }
void stream_unmap(thandle_t, void*, toff_t) {}

int on_error(TIFF*, void* user, const char* module, const char* fmt, va_list ap) {
  auto* s = static_cast<MemoryStream*>(user);
  if (s->first_error.empty()) {
    char buf[512];
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    s->first_error = std::string(module ? module : "libtiff") + ": " + buf;
  }
  return 1;
}
int on_warning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

struct TiffClose {
  void operator()(TIFF* t) const { TIFFClose(t); }
};
using TiffPtr = std::unique_ptr<TIFF, TiffClose>;

TiffPtr open_stream(const std::string& path, const char* mode, MemoryStream* stream, uint64_t max_alloc) {
  TIFFOpenOptions* options = TIFFOpenOptionsAlloc();
  TIFFOpenOptionsSetErrorHandlerExtR(options, on_error, stream);
  TIFFOpenOptionsSetWarningHandlerExtR(options, on_warning, stream);
  TIFFOpenOptionsSetMaxSingleMemAlloc(options, tmsize_t(std::min<uint64_t>(max_alloc, uint64_t(INT64_MAX))));
  TIFF* t = TIFFClientOpenExt(path.c_str(), mode, stream, stream_read, stream_write, stream_seek, stream_close,
                              stream_size, stream_map, stream_unmap, options);
  TIFFOpenOptionsFree(options);
  return TiffPtr(t);
}

Status tiff_error(const std::string& path, const MemoryStream& stream, const std::string& what) {
  return FormatError(quoted(path) + ": TIFF " + what + (stream.first_error.empty() ? "" : ": " + stream.first_error));
}

// Where decoded sample (x, y) of the file goes, for orientations 1-4 (mirrors only).
struct Orientation {
  bool flip_x = false, flip_y = false;
};

template <typename T>
float sample_to_float(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if constexpr (std::is_same_v<T, float>) return v;
  else return float(v) / float(std::numeric_limits<T>::max());
}

}  // namespace

StatusOr<Image> read_tiff(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits) {
  MemoryStream stream;
  stream.in = bytes.data();
  stream.size = bytes.size();
  // No single libtiff buffer needs more than the whole image (strips, tiles, tables).
  const uint64_t max_alloc = std::max<uint64_t>(uint64_t(64) << 20, limits.max_pixels * 16);
  TiffPtr tif = open_stream(path, "rm", &stream, max_alloc);
  if (!tif) return tiff_error(path, stream, "header");

  uint32_t width = 0, height = 0;
  uint16_t spp = 1, bps = 1, format = SAMPLEFORMAT_UINT, planar = PLANARCONFIG_CONTIG, photometric = 0;
  uint16_t orientation = ORIENTATION_TOPLEFT;
  if (!TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &width) || !TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &height))
    return tiff_error(path, stream, "ImageWidth/ImageLength tags missing");
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &spp);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &bps);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &format);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_PLANARCONFIG, &planar);
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_ORIENTATION, &orientation);
  if (!TIFFGetField(tif.get(), TIFFTAG_PHOTOMETRIC, &photometric))
    return FormatError(quoted(path) + ": TIFF PhotometricInterpretation tag missing");

  SLF_RETURN_IF_ERROR(check_dimensions(path, width, height, spp, limits));
  const bool is_float = format == SAMPLEFORMAT_IEEEFP;
  if (!((format == SAMPLEFORMAT_UINT && (bps == 8 || bps == 16)) || (is_float && bps == 32)))
    return Unsupported(quoted(path) + ": TIFF with " + std::to_string(bps) + "-bit samples of SampleFormat " +
                       std::to_string(format) + " (8/16-bit unsigned and 32-bit float are read)");
  if (photometric != PHOTOMETRIC_MINISBLACK && photometric != PHOTOMETRIC_RGB)
    return Unsupported(quoted(path) + ": TIFF PhotometricInterpretation " + std::to_string(photometric) +
                       " (BlackIsZero grey and RGB are read; palette, WhiteIsZero, YCbCr, CMYK are not)");
  if (photometric == PHOTOMETRIC_RGB && spp < 3)
    return FormatError(quoted(path) + ": TIFF RGB image with " + std::to_string(spp) + " samples per pixel");
  if (photometric == PHOTOMETRIC_MINISBLACK && spp > 2)
    return Unsupported(quoted(path) + ": TIFF grey image with " + std::to_string(spp) + " samples per pixel");
  if (planar != PLANARCONFIG_CONTIG && planar != PLANARCONFIG_SEPARATE)
    return FormatError(quoted(path) + ": TIFF PlanarConfiguration " + std::to_string(planar) + " is undefined");
  Orientation orient;
  switch (orientation) {
    case ORIENTATION_TOPLEFT: break;
    case ORIENTATION_TOPRIGHT: orient.flip_x = true; break;
    case ORIENTATION_BOTRIGHT: orient.flip_x = orient.flip_y = true; break;
    case ORIENTATION_BOTLEFT: orient.flip_y = true; break;
    default:
      return Unsupported(quoted(path) + ": TIFF Orientation " + std::to_string(orientation) +
                         " (transposed orientations 5-8 are not read)");
  }

  const int bytes_per_sample = bps / 8;
  Image image;
  image.width = int(width);
  image.height = int(height);
  image.channels = spp;
  image.source_bits = bps;
  image.source_float = is_float;
  image.data.resize(size_t(width) * height * spp);

  auto convert = [&](const uint8_t* p) -> float {
    if (is_float) return sample_to_float<float>(p);
    if (bps == 16) return sample_to_float<uint16_t>(p);
    return sample_to_float<uint8_t>(p);
  };
  // Stores `count` decoded samples that start at file pixel (x, y): all channels (contig)
  // or channel `plane` only (separate).
  auto store_run = [&](const uint8_t* src, uint32_t x, uint32_t y, uint32_t count, int plane) {
    const uint32_t dst_y = orient.flip_y ? height - 1 - y : y;
    const int per_pixel = plane < 0 ? spp : 1;
    for (uint32_t i = 0; i < count; ++i) {
      const uint32_t dst_x = orient.flip_x ? width - 1 - (x + i) : x + i;
      float* dst = &image.data[(size_t(dst_y) * width + dst_x) * spp];
      for (int c = 0; c < per_pixel; ++c)
        dst[plane < 0 ? c : plane] = convert(src + (size_t(i) * per_pixel + c) * bytes_per_sample);
    }
  };

  const int planes = planar == PLANARCONFIG_SEPARATE ? spp : 1;
  const int samples_per_pixel_in_plane = planar == PLANARCONFIG_SEPARATE ? 1 : spp;
  if (TIFFIsTiled(tif.get())) {
    uint32_t tw = 0, th = 0;
    if (!TIFFGetField(tif.get(), TIFFTAG_TILEWIDTH, &tw) || !TIFFGetField(tif.get(), TIFFTAG_TILELENGTH, &th) ||
        tw == 0 || th == 0)
      return tiff_error(path, stream, "TileWidth/TileLength missing or zero");
    const tmsize_t tile_size = TIFFTileSize(tif.get());
    const auto expected = checked_mul3(tw, th, uint64_t(samples_per_pixel_in_plane) * bytes_per_sample);
    if (tile_size <= 0 || !expected || uint64_t(tile_size) != *expected || *expected > max_alloc)
      return tiff_error(path, stream, "tile size " + std::to_string(tw) + " x " + std::to_string(th) + " is not usable");
    std::vector<uint8_t> tile(static_cast<size_t>(tile_size));
    for (int plane = 0; plane < planes; ++plane)
      for (uint32_t ty = 0; ty < height; ty += th)
        for (uint32_t tx = 0; tx < width; tx += tw) {
          const ttile_t index = TIFFComputeTile(tif.get(), tx, ty, 0, uint16_t(plane));
          if (TIFFReadEncodedTile(tif.get(), index, tile.data(), tile_size) < 0)
            return tiff_error(path, stream, "tile " + std::to_string(index) + " (x " + std::to_string(tx) + ", y " +
                                                std::to_string(ty) + ") cannot be decoded");
          const uint32_t run = std::min(tw, width - tx);
          for (uint32_t r = 0; r < th && ty + r < height; ++r)
            store_run(tile.data() + size_t(r) * tw * samples_per_pixel_in_plane * bytes_per_sample, tx, ty + r, run,
                      planes > 1 ? plane : -1);
        }
  } else {
    uint32_t rows_per_strip = height;
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
    rows_per_strip = std::clamp<uint32_t>(rows_per_strip, 1, height);
    const uint64_t row_bytes = uint64_t(width) * samples_per_pixel_in_plane * bytes_per_sample;
    const uint64_t strip_bytes = row_bytes * rows_per_strip;
    if (strip_bytes > max_alloc) return tiff_error(path, stream, "strip of " + std::to_string(strip_bytes) + " bytes");
    std::vector<uint8_t> strip(strip_bytes);
    const uint32_t strips_per_plane = (height + rows_per_strip - 1) / rows_per_strip;
    if (uint64_t(strips_per_plane) * planes != TIFFNumberOfStrips(tif.get()))
      return tiff_error(path, stream, "has " + std::to_string(TIFFNumberOfStrips(tif.get())) + " strips, " +
                                          std::to_string(uint64_t(strips_per_plane) * planes) + " expected");
    for (int plane = 0; plane < planes; ++plane)
      for (uint32_t s = 0; s < strips_per_plane; ++s) {
        const uint32_t y0 = s * rows_per_strip;
        const uint32_t rows = std::min(rows_per_strip, height - y0);
        const tstrip_t index = tstrip_t(uint32_t(plane) * strips_per_plane + s);
        const tmsize_t want = tmsize_t(row_bytes * rows);
        if (TIFFReadEncodedStrip(tif.get(), index, strip.data(), want) != want)
          return tiff_error(path, stream, "strip " + std::to_string(index) + " (rows " + std::to_string(y0) + "-" +
                                              std::to_string(y0 + rows - 1) + ") cannot be decoded or is short");
        for (uint32_t r = 0; r < rows; ++r)
          store_run(strip.data() + r * row_bytes, 0, y0 + r, width, planes > 1 ? plane : -1);
      }
  }
  if (is_float)
    for (float& v : image.data)
      if (!std::isfinite(v))
        return FormatError(quoted(path) + ": TIFF float sample is not finite (NaN or infinity)");
  return image;
}

StatusOr<std::vector<uint8_t>> encode_tiff(const std::string& path, const Image& image,
                                           const ImageWriteOptions& options) {
  const int bits = options.bits;
  if (bits != 8 && bits != 16 && bits != 32)
    return InvalidArgument(quoted(path) + ": TIFF is written with 8, 16 or 32 (float) bits, not " +
                           std::to_string(bits));
  std::vector<uint8_t> out;
  MemoryStream stream;
  stream.out = &out;
  TiffPtr tif = open_stream(path, "w", &stream, uint64_t(1) << 40);
  if (!tif) return Internal(quoted(path) + ": cannot start a TIFF encoder: " + stream.first_error);

  const uint32_t w = uint32_t(image.width), h = uint32_t(image.height);
  const int ch = image.channels;
  const int bytes_per_sample = bits / 8;
  const uint64_t row_bytes = uint64_t(w) * ch * bytes_per_sample;
  const uint32_t rows_per_strip = uint32_t(std::clamp<uint64_t>((uint64_t(64) << 10) / row_bytes, 1, h));
  TIFFSetField(tif.get(), TIFFTAG_IMAGEWIDTH, w);
  TIFFSetField(tif.get(), TIFFTAG_IMAGELENGTH, h);
  TIFFSetField(tif.get(), TIFFTAG_SAMPLESPERPIXEL, uint16_t(ch));
  TIFFSetField(tif.get(), TIFFTAG_BITSPERSAMPLE, uint16_t(bits));
  TIFFSetField(tif.get(), TIFFTAG_SAMPLEFORMAT, uint16_t(bits == 32 ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT));
  TIFFSetField(tif.get(), TIFFTAG_PHOTOMETRIC, uint16_t(ch >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK));
  TIFFSetField(tif.get(), TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG));
  TIFFSetField(tif.get(), TIFFTAG_ORIENTATION, uint16_t(ORIENTATION_TOPLEFT));
  TIFFSetField(tif.get(), TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_ADOBE_DEFLATE));
  TIFFSetField(tif.get(), TIFFTAG_PREDICTOR, uint16_t(bits == 32 ? PREDICTOR_FLOATINGPOINT : PREDICTOR_HORIZONTAL));
  TIFFSetField(tif.get(), TIFFTAG_ROWSPERSTRIP, rows_per_strip);
  if (ch == 2 || ch == 4) {
    const uint16_t extra[1] = {EXTRASAMPLE_UNASSALPHA};
    TIFFSetField(tif.get(), TIFFTAG_EXTRASAMPLES, uint16_t(1), extra);
  }
  std::vector<uint8_t> row(row_bytes);
  for (uint32_t y = 0; y < h; ++y) {
    const float* src = &image.data[size_t(y) * w * ch];
    for (size_t i = 0; i < size_t(w) * ch; ++i) {
      if (bits == 8) {
        row[i] = to_u8(src[i]);
      } else if (bits == 16) {
        const uint16_t v = to_u16(src[i]);
        std::memcpy(&row[2 * i], &v, 2);
      } else {
        const float v = std::isfinite(src[i]) ? src[i] : 0.f;  // no NaN escapes into files
        std::memcpy(&row[4 * i], &v, 4);
      }
    }
    if (TIFFWriteScanline(tif.get(), row.data(), y, 0) < 0)
      return Internal(quoted(path) + ": TIFF encoder failed at row " + std::to_string(y) + ": " + stream.first_error);
  }
  if (!TIFFWriteDirectory(tif.get()))
    return Internal(quoted(path) + ": TIFF encoder failed writing the directory: " + stream.first_error);
  tif.reset();
  out.resize(stream.size);
  return out;
}

}  // namespace slf::image_detail
