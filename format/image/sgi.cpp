// SGI image files (.rgb .rgba .bw .sgi), our own code: 512-byte big-endian header, channel
// planes of bottom-up rows, verbatim or run-length encoded with a row offset table. The RLE
// tables are hostile input: every offset, length and run is checked against the file and
// the row before a byte is copied.
#include <algorithm>
#include <cstring>

#include "format/core/checked.h"
#include "format/image/image_internal.h"

namespace slf::image_detail {
namespace {

constexpr size_t kHeaderSize = 512;
constexpr uint16_t kMagic = 474;

uint16_t be16(const uint8_t* p) { return uint16_t(p[0] << 8 | p[1]); }
uint32_t be32(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }
void put16(std::vector<uint8_t>* b, uint16_t v) { b->insert(b->end(), {uint8_t(v >> 8), uint8_t(v)}); }
void put32(std::vector<uint8_t>* b, uint32_t v) {
  b->insert(b->end(), {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)});
}

// Decodes one RLE row of `width` units (bpc bytes each) from [offset, offset + length).
Status decode_rle_row(const std::string& path, const std::vector<uint8_t>& b, uint64_t offset, uint64_t length,
                      int bpc, uint32_t width, uint32_t row, uint32_t channel, uint16_t* out) {
  auto where = [&](uint64_t at) {
    return quoted(path) + ": SGI RLE row " + std::to_string(row) + " of channel " + std::to_string(channel) +
           " at offset " + std::to_string(at);
  };
  if (!range_within(offset, length, b.size()))
    return Truncated(where(offset) + " with length " + std::to_string(length) + " passes the end of the file (" +
                     std::to_string(b.size()) + " bytes)");
  const uint64_t end = offset + length;
  uint64_t pos = offset;
  uint32_t x = 0;
  auto unit = [&](uint64_t at) -> uint16_t { return bpc == 1 ? b[at] : be16(&b[at]); };
  for (;;) {
    if (end - pos < uint64_t(bpc)) return FormatError(where(pos) + ": row data ends without an end-of-row code");
    const uint16_t code = unit(pos);
    pos += uint64_t(bpc);
    const uint32_t count = code & 0x7f;
    if (count == 0) break;
    if (count > width - x)
      return FormatError(where(pos - bpc) + ": run of " + std::to_string(count) + " at column " + std::to_string(x) +
                         " overflows the row of " + std::to_string(width));
    if (code & 0x80) {  // literal run
      if ((end - pos) / uint64_t(bpc) < count)
        return FormatError(where(pos) + ": literal run of " + std::to_string(count) + " passes the row data");
      for (uint32_t i = 0; i < count; ++i, pos += uint64_t(bpc)) out[x++] = unit(pos);
    } else {  // repeat run
      if (end - pos < uint64_t(bpc)) return FormatError(where(pos) + ": repeat run has no value");
      const uint16_t v = unit(pos);
      pos += uint64_t(bpc);
      std::fill(out + x, out + x + count, v);
      x += count;
    }
  }
  if (x != width)
    return FormatError(where(offset) + ": decodes to " + std::to_string(x) + " of " + std::to_string(width) +
                       " columns");
  return Status::Ok();
}

// Run-length encodes one row of units: repeats of 3 or more become repeat runs, the rest
// literal runs, each at most 127 units; then the end-of-row code.
void encode_rle_row(const uint16_t* row, uint32_t width, int bpc, std::vector<uint8_t>* out) {
  auto put = [&](uint16_t v) {
    if (bpc == 1) out->push_back(uint8_t(v));
    else put16(out, v);
  };
  uint32_t x = 0;
  while (x < width) {
    uint32_t run = 1;
    while (x + run < width && run < 127 && row[x + run] == row[x]) ++run;
    if (run >= 3) {
      put(uint16_t(run));
      put(row[x]);
      x += run;
      continue;
    }
    // Literal: until a run of 3 starts or 127 units are taken.
    uint32_t n = 0;
    while (x + n < width && n < 127) {
      if (x + n + 2 < width && row[x + n] == row[x + n + 1] && row[x + n] == row[x + n + 2]) break;
      ++n;
    }
    put(uint16_t(0x80 | n));
    for (uint32_t i = 0; i < n; ++i) put(row[x + i]);
    x += n;
  }
  put(0);
}

}  // namespace

StatusOr<Image> read_sgi(const std::string& path, const std::vector<uint8_t>& b, const ImageLimits& limits) {
  if (b.size() < kHeaderSize)
    return Truncated(quoted(path) + ": SGI file of " + std::to_string(b.size()) + " bytes ends inside its 512-byte header");
  if (be16(&b[0]) != kMagic) return FormatError(quoted(path) + ": SGI magic at offset 0 is not 474");
  const uint8_t storage = b[2], bpc = b[3];
  const uint16_t dimension = be16(&b[4]);
  uint32_t width = be16(&b[6]), height = be16(&b[8]), channels = be16(&b[10]);
  const uint32_t colormap = be32(&b[104]);
  if (storage > 1)
    return FormatError(quoted(path) + ": SGI storage " + std::to_string(storage) + " at offset 2 (0 verbatim, 1 RLE)");
  if (bpc != 1 && bpc != 2)
    return FormatError(quoted(path) + ": SGI bytes per channel " + std::to_string(bpc) + " at offset 3 (1 or 2)");
  if (dimension == 1) height = channels = 1;
  else if (dimension == 2) channels = 1;
  else if (dimension != 3)
    return FormatError(quoted(path) + ": SGI dimension " + std::to_string(dimension) + " at offset 4 (1, 2 or 3)");
  if (colormap != 0)
    return Unsupported(quoted(path) + ": SGI colormap type " + std::to_string(colormap) +
                       " at offset 104 (only 0, normal pixels, is read)");
  SLF_RETURN_IF_ERROR(check_dimensions(path, width, height, channels, limits));

  const uint64_t rows = uint64_t(height) * channels;
  std::vector<uint16_t> planes(size_t(rows) * width);  // channel-major, bottom-up rows
  if (storage == 0) {
    const uint64_t need = kHeaderSize + rows * width * bpc;
    if (b.size() < need)
      return Truncated(quoted(path) + ": verbatim SGI image needs " + std::to_string(need) + " bytes, the file has " +
                       std::to_string(b.size()));
    for (uint64_t i = 0; i < planes.size(); ++i)
      planes[i] = bpc == 1 ? b[kHeaderSize + i] : be16(&b[kHeaderSize + 2 * i]);
  } else {
    const uint64_t table_bytes = rows * 4;
    if (!range_within(kHeaderSize, 2 * table_bytes, b.size()))
      return Truncated(quoted(path) + ": SGI RLE offset tables (" + std::to_string(2 * table_bytes) +
                       " bytes at offset 512) pass the end of the file");
    for (uint32_t c = 0; c < channels; ++c)
      for (uint32_t y = 0; y < height; ++y) {
        const uint64_t i = uint64_t(c) * height + y;
        const uint64_t offset = be32(&b[kHeaderSize + 4 * i]);
        const uint64_t length = be32(&b[kHeaderSize + table_bytes + 4 * i]);
        SLF_RETURN_IF_ERROR(decode_rle_row(path, b, offset, length, bpc, width, y, c, &planes[i * width]));
      }
  }

  Image image;
  image.width = int(width);
  image.height = int(height);
  image.channels = int(channels);
  image.source_bits = bpc * 8;
  image.data.resize(size_t(width) * height * channels);
  const float max = bpc == 1 ? 255.f : 65535.f;
  for (uint32_t c = 0; c < channels; ++c)
    for (uint32_t y = 0; y < height; ++y) {
      const uint16_t* src = &planes[(size_t(c) * height + y) * width];
      float* dst = &image.data[size_t(height - 1 - y) * width * channels + c];  // bottom-up -> top row first
      for (uint32_t x = 0; x < width; ++x) dst[size_t(x) * channels] = float(src[x]) / max;
    }
  return image;
}

StatusOr<std::vector<uint8_t>> encode_sgi(const std::string& path, const Image& image,
                                          const ImageWriteOptions& options) {
  if (options.bits != 8 && options.bits != 16)
    return InvalidArgument(quoted(path) + ": SGI holds 8 or 16 bits per channel, not " + std::to_string(options.bits));
  if (image.width > 65535 || image.height > 65535)
    return InvalidArgument(quoted(path) + ": SGI images are at most 65535 x 65535, not " +
                           std::to_string(image.width) + " x " + std::to_string(image.height));
  const int bpc = options.bits / 8;
  const uint32_t w = uint32_t(image.width), h = uint32_t(image.height), ch = uint32_t(image.channels);
  std::vector<uint8_t> out;
  out.reserve(kHeaderSize);
  put16(&out, kMagic);
  out.push_back(options.sgi_rle ? 1 : 0);
  out.push_back(uint8_t(bpc));
  put16(&out, ch == 1 ? 2 : 3);
  put16(&out, uint16_t(w));
  put16(&out, uint16_t(h));
  put16(&out, uint16_t(ch));
  put32(&out, 0);                          // pixmin
  put32(&out, bpc == 1 ? 255 : 65535);     // pixmax
  out.resize(kHeaderSize, 0);              // dummy, empty name, colormap 0, padding

  std::vector<uint16_t> row(w);
  auto fill_row = [&](uint32_t c, uint32_t y) {  // file row y counts from the bottom
    const float* src = &image.data[size_t(h - 1 - y) * w * ch + c];
    for (uint32_t x = 0; x < w; ++x) row[x] = bpc == 1 ? to_u8(src[size_t(x) * ch]) : to_u16(src[size_t(x) * ch]);
  };
  if (!options.sgi_rle) {
    for (uint32_t c = 0; c < ch; ++c)
      for (uint32_t y = 0; y < h; ++y) {
        fill_row(c, y);
        for (uint32_t x = 0; x < w; ++x) {
          if (bpc == 1) out.push_back(uint8_t(row[x]));
          else put16(&out, row[x]);
        }
      }
    return out;
  }
  const uint64_t rows = uint64_t(h) * ch;
  std::vector<uint8_t> data;
  std::vector<uint32_t> starts(rows), lengths(rows);
  const uint64_t data_start = kHeaderSize + rows * 8;
  for (uint32_t c = 0; c < ch; ++c)
    for (uint32_t y = 0; y < h; ++y) {
      const size_t i = size_t(c) * h + y;
      const uint64_t before = data.size();
      fill_row(c, y);
      encode_rle_row(row.data(), w, bpc, &data);
      if (data_start + data.size() > 0xffffffffu)
        return InvalidArgument(quoted(path) + ": SGI RLE data passes the 4 GB its offsets can address");
      starts[i] = uint32_t(data_start + before);
      lengths[i] = uint32_t(data.size() - before);
    }
  for (uint32_t s : starts) put32(&out, s);
  for (uint32_t l : lengths) put32(&out, l);
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

}  // namespace slf::image_detail
