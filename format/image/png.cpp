// PNG through libspng: it reports errors as codes (no setjmp), enforces image and chunk
// limits itself, and encodes into memory so the file can then be written atomically.
#include <spng.h>

#include <cstring>
#include <memory>

#include "format/core/checked.h"
#include "format/image/image_internal.h"

namespace slf::image_detail {
namespace {

struct SpngFree {
  void operator()(spng_ctx* ctx) const { spng_ctx_free(ctx); }
};
using SpngCtx = std::unique_ptr<spng_ctx, SpngFree>;

Status spng_status(const std::string& path, const char* step, int error) {
  std::string m = quoted(path) + ": PNG " + step + ": " + spng_strerror(error);
  if (error == SPNG_EOF || error == SPNG_EIDAT_TOO_SHORT || error == SPNG_EIDAT_STREAM) return Truncated(m);
  if (error == SPNG_ECHUNK_LIMITS || error == SPNG_EUSER_WIDTH || error == SPNG_EUSER_HEIGHT)
    return LimitExceeded(m);
  if (error == SPNG_EMEM) return LimitExceeded(m);
  return FormatError(m);
}

// What to ask libspng for, given the file's colour type: tRNS is applied by expanding to
// RGBA, palettes to RGB(A)8, sub-byte grey to G8, and 16-bit samples stay 16-bit.
struct DecodePlan {
  int fmt = SPNG_FMT_PNG;
  int flags = 0;
  int channels = 0;
  int bits = 8;  // 8 or 16 in the decoded buffer
};

DecodePlan plan_decode(const spng_ihdr& ihdr, bool has_trns) {
  DecodePlan p;
  const bool deep = ihdr.bit_depth == 16;
  p.bits = deep ? 16 : 8;
  switch (ihdr.color_type) {
    case SPNG_COLOR_TYPE_GRAYSCALE:
      if (has_trns) p = {deep ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8, SPNG_DECODE_TRNS, 4, p.bits};
      else p = {deep ? SPNG_FMT_PNG : SPNG_FMT_G8, 0, 1, p.bits};
      break;
    case SPNG_COLOR_TYPE_TRUECOLOR:
      if (has_trns) p = {deep ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8, SPNG_DECODE_TRNS, 4, p.bits};
      else p = {deep ? SPNG_FMT_PNG : SPNG_FMT_RGB8, 0, 3, p.bits};
      break;
    case SPNG_COLOR_TYPE_INDEXED:
      if (has_trns) p = {SPNG_FMT_RGBA8, SPNG_DECODE_TRNS, 4, 8};
      else p = {SPNG_FMT_RGB8, 0, 3, 8};
      break;
    case SPNG_COLOR_TYPE_GRAYSCALE_ALPHA: p = {SPNG_FMT_PNG, 0, 2, p.bits}; break;
    case SPNG_COLOR_TYPE_TRUECOLOR_ALPHA: p = {deep ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8, 0, 4, p.bits}; break;
    default: p.channels = 0;
  }
  return p;
}

}  // namespace

StatusOr<Image> read_png(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits) {
  SpngCtx ctx(spng_ctx_new(0));
  if (!ctx) return Internal(quoted(path) + ": cannot create a PNG decoder");
  const uint32_t kSpngMax = 0x7fffffff;
  spng_set_image_limits(ctx.get(), std::min(limits.max_width, kSpngMax), std::min(limits.max_height, kSpngMax));
  spng_set_chunk_limits(ctx.get(), size_t(64) << 20, size_t(64) << 20);
  if (int e = spng_set_png_buffer(ctx.get(), bytes.data(), bytes.size())) return spng_status(path, "input", e);

  spng_ihdr ihdr{};
  if (int e = spng_get_ihdr(ctx.get(), &ihdr)) return spng_status(path, "header (IHDR)", e);
  spng_trns trns{};
  const bool has_trns = spng_get_trns(ctx.get(), &trns) == 0;
  const DecodePlan plan = plan_decode(ihdr, has_trns);
  if (plan.channels == 0)
    return FormatError(quoted(path) + ": PNG IHDR at offset 16: colour type " + std::to_string(ihdr.color_type) +
                       " is not defined");
  SLF_RETURN_IF_ERROR(check_dimensions(path, ihdr.width, ihdr.height, uint64_t(plan.channels), limits));

  size_t decoded_size = 0;
  if (int e = spng_decoded_image_size(ctx.get(), plan.fmt, &decoded_size)) return spng_status(path, "header", e);
  const uint64_t samples = uint64_t(ihdr.width) * ihdr.height * uint64_t(plan.channels);
  if (decoded_size != samples * uint64_t(plan.bits / 8))
    return Internal(quoted(path) + ": PNG decoder buffer size " + std::to_string(decoded_size) + " was not expected");
  std::vector<uint8_t> raw(decoded_size);
  if (int e = spng_decode_image(ctx.get(), raw.data(), raw.size(), plan.fmt, plan.flags))
    return spng_status(path, "image data (IDAT)", e);
  // The image may be complete before the file is: reading on to IEND checks the last
  // IDAT's CRC and that the file is not cut short.
  if (int e = spng_decode_chunks(ctx.get())) return spng_status(path, "chunks after the image data", e);

  Image image;
  image.width = int(ihdr.width);
  image.height = int(ihdr.height);
  image.channels = plan.channels;
  image.source_bits = plan.bits;
  image.data.resize(samples);
  if (plan.bits == 16) {
    for (uint64_t i = 0; i < samples; ++i) {
      uint16_t v;
      std::memcpy(&v, raw.data() + 2 * i, 2);  // host-endian, as libspng delivers it
      image.data[i] = float(v) / 65535.f;
    }
  } else {
    for (uint64_t i = 0; i < samples; ++i) image.data[i] = float(raw[i]) / 255.f;
  }
  return image;
}

StatusOr<std::vector<uint8_t>> encode_png(const std::string& path, const Image& image,
                                          const ImageWriteOptions& options) {
  if (options.bits != 8 && options.bits != 16)
    return InvalidArgument(quoted(path) + ": PNG holds 8 or 16 bits per sample, not " + std::to_string(options.bits));
  static const uint8_t kColourType[5] = {0, SPNG_COLOR_TYPE_GRAYSCALE, SPNG_COLOR_TYPE_GRAYSCALE_ALPHA,
                                         SPNG_COLOR_TYPE_TRUECOLOR, SPNG_COLOR_TYPE_TRUECOLOR_ALPHA};
  const size_t samples = image.data.size();
  std::vector<uint8_t> raw(samples * size_t(options.bits / 8));
  if (options.bits == 16) {
    for (size_t i = 0; i < samples; ++i) {
      uint16_t v = to_u16(image.data[i]);
      std::memcpy(raw.data() + 2 * i, &v, 2);
    }
  } else {
    for (size_t i = 0; i < samples; ++i) raw[i] = to_u8(image.data[i]);
  }

  SpngCtx ctx(spng_ctx_new(SPNG_CTX_ENCODER));
  if (!ctx) return Internal(quoted(path) + ": cannot create a PNG encoder");
  spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1);
  spng_ihdr ihdr{};
  ihdr.width = uint32_t(image.width);
  ihdr.height = uint32_t(image.height);
  ihdr.bit_depth = uint8_t(options.bits);
  ihdr.color_type = kColourType[image.channels];
  if (int e = spng_set_ihdr(ctx.get(), &ihdr)) return spng_status(path, "encoder header", e);
  if (int e = spng_encode_image(ctx.get(), raw.data(), raw.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE))
    return spng_status(path, "encoder", e);
  size_t len = 0;
  int error = 0;
  void* buffer = spng_get_png_buffer(ctx.get(), &len, &error);
  if (!buffer) return spng_status(path, "encoder output", error);
  std::vector<uint8_t> out(static_cast<uint8_t*>(buffer), static_cast<uint8_t*>(buffer) + len);
  std::free(buffer);
  return out;
}

}  // namespace slf::image_detail
