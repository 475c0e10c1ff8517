#include "viewer/animated_png.h"

#include <zlib.h>

#include <cstdlib>
#include <cstring>

#include "format/core/bytes.h"
#include "format/image/image.h"

namespace slf {
namespace {

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
// Compressed frame data is cut into IDAT/fdAT chunks of at most this many bytes.
constexpr size_t kMaxChunkPayload = size_t(1) << 20;

void put_u32be(std::vector<uint8_t>& b, uint32_t v) {
  b.push_back(uint8_t(v >> 24));
  b.push_back(uint8_t(v >> 16));
  b.push_back(uint8_t(v >> 8));
  b.push_back(uint8_t(v));
}
void put_u16be(std::vector<uint8_t>& b, uint16_t v) {
  b.push_back(uint8_t(v >> 8));
  b.push_back(uint8_t(v));
}

uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return uint8_t(a);
  return uint8_t(pb <= pc ? b : c);
}

// Each row gets the filter (None, Sub, Up, Average, Paeth) with the smallest sum of absolute
// signed residuals, the heuristic libpng recommends; the filter byte leads the row.
std::vector<uint8_t> filter_rows(const std::vector<uint8_t>& pixels, int width, int height, int bpp) {
  const size_t stride = size_t(width) * size_t(bpp);
  std::vector<uint8_t> out;
  out.reserve((stride + 1) * size_t(height));
  std::vector<uint8_t> zero(stride, 0), trial[5];
  for (auto& t : trial) t.resize(stride);
  for (int y = 0; y < height; ++y) {
    const uint8_t* row = &pixels[size_t(y) * stride];
    const uint8_t* up = y > 0 ? &pixels[size_t(y - 1) * stride] : zero.data();
    uint64_t best_cost = UINT64_MAX;
    int best = 0;
    for (int f = 0; f < 5; ++f) {
      uint64_t cost = 0;
      for (size_t i = 0; i < stride; ++i) {
        const int a = i >= size_t(bpp) ? row[i - bpp] : 0;
        const int c = i >= size_t(bpp) ? up[i - bpp] : 0;
        const int b = up[i];
        int predicted = 0;
        switch (f) {
          case 1: predicted = a; break;
          case 2: predicted = b; break;
          case 3: predicted = (a + b) / 2; break;
          case 4: predicted = paeth(a, b, c); break;
          default: break;
        }
        const uint8_t r = uint8_t(row[i] - predicted);
        trial[f][i] = r;
        cost += r < 128 ? r : 256 - r;
      }
      if (cost < best_cost) best_cost = cost, best = f;
    }
    out.push_back(uint8_t(best));
    out.insert(out.end(), trial[best].begin(), trial[best].end());
  }
  return out;
}

StatusOr<std::vector<uint8_t>> deflate_bytes(const std::vector<uint8_t>& in, int level, const std::string& path) {
  uLongf bound = compressBound(uLong(in.size()));
  std::vector<uint8_t> out(bound);
  const int rc = compress2(out.data(), &bound, in.data(), uLong(in.size()), level);
  if (rc != Z_OK) return Internal("'" + path + "': zlib compress2 failed (" + std::to_string(rc) + ")");
  out.resize(bound);
  return out;
}

}  // namespace

std::vector<uint8_t> frame_to_png_bytes(const RgbaImage& frame, int channels, const OutputEncoding& encoding) {
  Image image = frame_to_image(frame, ImageFileType::kPng, encoding);
  const size_t pixels = size_t(frame.width) * size_t(frame.height);
  std::vector<uint8_t> out(pixels * size_t(channels));
  for (size_t p = 0; p < pixels; ++p)
    for (int c = 0; c < channels; ++c)
      out[p * channels + c] = c < image.channels ? to_u8(image.data[p * image.channels + c]) : uint8_t(255);
  return out;
}

StatusOr<std::unique_ptr<AnimatedPngWriter>> AnimatedPngWriter::Create(const std::string& path, int width,
                                                                       int height, uint32_t frame_count,
                                                                       const OutputEncoding& encoding,
                                                                       const AnimationOptions& options) {
  const std::string at = "'" + path + "': ";
  if (width < 1 || height < 1 || width > kMaxAnimationSide || height > kMaxAnimationSide)
    return InvalidArgument(at + "animation frame size " + std::to_string(width) + "x" + std::to_string(height) +
                           " outside 1.." + std::to_string(kMaxAnimationSide));
  if (frame_count < 1 || frame_count > kMaxAnimationFrames)
    return InvalidArgument(at + "animation frame count " + std::to_string(frame_count) + " outside 1.." +
                           std::to_string(kMaxAnimationFrames));
  if (options.channels != 3 && options.channels != 4)
    return InvalidArgument(at + "animation channels must be 3 or 4");
  if (options.delay_den == 0) return InvalidArgument(at + "animation delay denominator is 0");
  if (options.compression_level < 0 || options.compression_level > 9)
    return InvalidArgument(at + "zlib compression level outside 0..9");
  std::unique_ptr<AnimatedPngWriter> w(new AnimatedPngWriter());
  SLF_ASSIGN_OR_RETURN(w->file_, AtomicFile::Create(path));
  w->path_ = path;
  w->width_ = width;
  w->height_ = height;
  w->frame_count_ = frame_count;
  w->encoding_ = encoding;
  w->options_ = options;
  SLF_RETURN_IF_ERROR(w->file_->write(kSignature, sizeof kSignature));
  std::vector<uint8_t> ihdr;
  put_u32be(ihdr, uint32_t(width));
  put_u32be(ihdr, uint32_t(height));
  ihdr.push_back(8);                                // bit depth
  ihdr.push_back(options.channels == 4 ? 6 : 2);    // colour type: RGBA or RGB
  ihdr.push_back(0);                                // deflate
  ihdr.push_back(0);                                // adaptive filtering
  ihdr.push_back(0);                                // no interlace
  SLF_RETURN_IF_ERROR(w->write_chunk("IHDR", ihdr));
  SLF_RETURN_IF_ERROR(w->write_chunk("sRGB", {0}));  // perceptual intent: the rows are sRGB
  std::vector<uint8_t> actl;
  put_u32be(actl, frame_count);
  put_u32be(actl, options.loops);
  SLF_RETURN_IF_ERROR(w->write_chunk("acTL", actl));
  return w;
}

Status AnimatedPngWriter::write_chunk(const char type[4], const std::vector<uint8_t>& data) {
  std::vector<uint8_t> b;
  b.reserve(data.size() + 12);
  put_u32be(b, uint32_t(data.size()));
  b.insert(b.end(), type, type + 4);
  b.insert(b.end(), data.begin(), data.end());
  const uint32_t crc = uint32_t(crc32(crc32(0L, Z_NULL, 0), b.data() + 4, uInt(data.size() + 4)));
  put_u32be(b, crc);
  return file_->write(b.data(), b.size());
}

Status AnimatedPngWriter::add_frame(const RgbaImage& frame) {
  const std::string at = "'" + path_ + "': ";
  if (!file_) return InvalidArgument(at + "animation already finished");
  if (frames_written_ >= frame_count_)
    return InvalidArgument(at + "more frames than the " + std::to_string(frame_count_) + " declared in acTL");
  if (frame.width != width_ || frame.height != height_ ||
      frame.rgba.size() != size_t(width_) * size_t(height_) * 4)
    return InvalidArgument(at + "frame " + std::to_string(frames_written_) + " is " + std::to_string(frame.width) +
                           "x" + std::to_string(frame.height) + ", the animation " + std::to_string(width_) + "x" +
                           std::to_string(height_));
  const std::vector<uint8_t> pixels = frame_to_png_bytes(frame, options_.channels, encoding_);
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> z,
                       deflate_bytes(filter_rows(pixels, width_, height_, options_.channels),
                                     options_.compression_level, path_));
  // fcTL: the whole canvas, shown for the delay, then left as it is (every frame is opaque
  // over the whole canvas or replaces it: blend op SOURCE).
  std::vector<uint8_t> fctl;
  put_u32be(fctl, sequence_++);
  put_u32be(fctl, uint32_t(width_));
  put_u32be(fctl, uint32_t(height_));
  put_u32be(fctl, 0);
  put_u32be(fctl, 0);
  put_u16be(fctl, options_.delay_num);
  put_u16be(fctl, options_.delay_den);
  fctl.push_back(0);  // dispose op NONE
  fctl.push_back(0);  // blend op SOURCE
  SLF_RETURN_IF_ERROR(write_chunk("fcTL", fctl));
  for (size_t begin = 0; begin < z.size(); begin += kMaxChunkPayload) {
    const size_t n = std::min(kMaxChunkPayload, z.size() - begin);
    std::vector<uint8_t> data;
    if (frames_written_ == 0) {
      data.assign(z.begin() + begin, z.begin() + begin + n);  // frame 0 is the default image
      SLF_RETURN_IF_ERROR(write_chunk("IDAT", data));
    } else {
      data.reserve(n + 4);
      put_u32be(data, sequence_++);
      data.insert(data.end(), z.begin() + begin, z.begin() + begin + n);
      SLF_RETURN_IF_ERROR(write_chunk("fdAT", data));
    }
  }
  ++frames_written_;
  return Status::Ok();
}

Status AnimatedPngWriter::finish() {
  const std::string at = "'" + path_ + "': ";
  if (!file_) return InvalidArgument(at + "animation already finished");
  if (frames_written_ != frame_count_)
    return InvalidArgument(at + std::to_string(frames_written_) + " frames written, " +
                              std::to_string(frame_count_) + " declared in acTL");
  SLF_RETURN_IF_ERROR(write_chunk("IEND", {}));
  Status s = file_->commit();
  file_.reset();
  return s;
}

}  // namespace slf
