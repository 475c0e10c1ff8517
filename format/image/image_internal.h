// Shared by the per-format readers and writers of slf_image; not a public header.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "format/image/image.h"

namespace slf::image_detail {

// Refuses dimensions that are zero, over the limits, or whose sample buffer would overflow,
// before anything is allocated. `what` names the header field(s) for the message.
Status check_dimensions(const std::string& path, uint64_t width, uint64_t height, uint64_t channels,
                        const ImageLimits& limits);
// Writers' common precondition: 1-4 channels, positive size, data of the right length.
Status check_writable(const std::string& path, const Image& image);

inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

// v in [0,1] -> round(v * max), clamped; NaN -> 0.
inline uint16_t to_u16(float v) {
  if (!(v > 0.f)) return 0;
  if (v >= 1.f) return 65535;
  return uint16_t(std::lround(v * 65535.f));
}

StatusOr<Image> read_png(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits);
StatusOr<std::vector<uint8_t>> encode_png(const std::string& path, const Image& image, const ImageWriteOptions& options);

StatusOr<Image> read_tiff(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits);
StatusOr<std::vector<uint8_t>> encode_tiff(const std::string& path, const Image& image, const ImageWriteOptions& options);

StatusOr<Image> read_exr(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits);
StatusOr<std::vector<uint8_t>> encode_exr(const std::string& path, const Image& image, const ImageWriteOptions& options);

StatusOr<Image> read_sgi(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits);
StatusOr<std::vector<uint8_t>> encode_sgi(const std::string& path, const Image& image, const ImageWriteOptions& options);

}  // namespace slf::image_detail
