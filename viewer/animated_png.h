// Animated PNG (APNG 1.0: acTL, fcTL, fdAT chunks) written frame by frame, for turntables
// people can watch in a browser. Debian's libpng 1.6 has no APNG patch and libspng 0.7 cannot
// write frames, so the chunks are written here over zlib-compressed, filtered rows. Viewers
// without APNG support show the first frame (it is also the PNG's default image).
// See spec/viewer.md section 9.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "format/core/file_io.h"
#include "format/core/status.h"
#include "viewer/output_image.h"
#include "viewer/render_backend.h"

namespace slf {

// Explicit limits: the PNG format caps sides at 2^31 - 1; these keep one frame's rows in memory
// bounded and the frame count inside acTL's u32.
constexpr int kMaxAnimationSide = kMaxFrameSide;
constexpr uint32_t kMaxAnimationFrames = 100000;

struct AnimationOptions {
  int channels = 4;           // 3: RGB (alpha dropped: give opaque frames) or 4: RGBA, straight
  uint16_t delay_num = 1;     // each frame is shown delay_num / delay_den seconds
  uint16_t delay_den = 25;
  uint32_t loops = 0;         // 0: loop forever
  int compression_level = 6;  // zlib 0..9
};

// Writes to a temporary beside `path`; finish() renames it into place once exactly
// `frame_count` frames were added. Destroyed unfinished, it leaves no file at `path`.
class AnimatedPngWriter {
 public:
  static StatusOr<std::unique_ptr<AnimatedPngWriter>> Create(const std::string& path, int width, int height,
                                                             uint32_t frame_count, const OutputEncoding& encoding,
                                                             const AnimationOptions& options = {});
  // A frame of the declared size (premultiplied, as the frame buffer holds it): written as
  // PNG's straight alpha in sRGB, exactly the bytes write_rgba_image would put in a .png.
  Status add_frame(const RgbaImage& frame);
  Status finish();
  uint32_t frames_written() const { return frames_written_; }

 private:
  AnimatedPngWriter() = default;
  Status write_chunk(const char type[4], const std::vector<uint8_t>& data);
  std::unique_ptr<AtomicFile> file_;
  std::string path_;
  int width_ = 0, height_ = 0;
  uint32_t frame_count_ = 0, frames_written_ = 0, sequence_ = 0;
  OutputEncoding encoding_;
  AnimationOptions options_;
};

// The PNG bytes of one frame's rows, unfiltered (what a decoder hands back): straight alpha,
// sRGB, `channels` (3 or 4) bytes per pixel, top row first. Shared with the writer so tests
// compare against exactly what it stores.
std::vector<uint8_t> frame_to_png_bytes(const RgbaImage& frame, int channels, const OutputEncoding& encoding);

}  // namespace slf
