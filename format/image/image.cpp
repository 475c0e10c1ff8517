#include "format/image/image.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "format/core/checked.h"
#include "format/core/file_io.h"
#include "format/core/path.h"
#include "format/image/image_internal.h"

namespace slf {
namespace image_detail {

Status check_dimensions(const std::string& path, uint64_t width, uint64_t height, uint64_t channels,
                        const ImageLimits& limits) {
  const std::string size = std::to_string(width) + " x " + std::to_string(height);
  if (width == 0 || height == 0) return FormatError(quoted(path) + ": image size " + size + " is empty");
  if (channels < 1 || channels > 4)
    return Unsupported(quoted(path) + ": " + std::to_string(channels) + " channels (1-4 are supported)");
  if (width > limits.max_width || height > limits.max_height)
    return LimitExceeded(quoted(path) + ": image size " + size + " exceeds the limit of " +
                         std::to_string(limits.max_width) + " x " + std::to_string(limits.max_height));
  auto pixels = checked_mul(width, height);
  if (!pixels || *pixels > limits.max_pixels)
    return LimitExceeded(quoted(path) + ": image size " + size + " exceeds the limit of " +
                         std::to_string(limits.max_pixels) + " pixels");
  auto samples = checked_mul(*pixels, channels);
  if (!samples || !checked_mul(*samples, sizeof(float)) || *samples > SIZE_MAX / sizeof(float))
    return LimitExceeded(quoted(path) + ": image size " + size + " does not fit in memory");
  return Status::Ok();
}

Status check_writable(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0)
    return InvalidArgument(quoted(path) + ": cannot write an image of size " + std::to_string(image.width) +
                           " x " + std::to_string(image.height));
  if (image.channels < 1 || image.channels > 4)
    return InvalidArgument(quoted(path) + ": cannot write " + std::to_string(image.channels) +
                           " channels (1-4 are supported)");
  auto samples = checked_mul3(uint64_t(image.width), uint64_t(image.height), uint64_t(image.channels));
  if (!samples || *samples != image.data.size())
    return InvalidArgument(quoted(path) + ": image data holds " + std::to_string(image.data.size()) +
                           " samples, " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                           " x " + std::to_string(image.channels) + " expected");
  return Status::Ok();
}

}  // namespace image_detail

using namespace image_detail;

ImageFileType image_type_from_path(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == "png") return ImageFileType::kPng;
  if (ext == "tif" || ext == "tiff") return ImageFileType::kTiff;
  if (ext == "exr") return ImageFileType::kExr;
  if (ext == "rgb" || ext == "rgba" || ext == "sgi" || ext == "bw" || ext == "int" || ext == "inta")
    return ImageFileType::kSgi;
  return ImageFileType::kAuto;
}

ImageFileType image_type_from_magic(const uint8_t* p, size_t n) {
  static const uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 8 && std::memcmp(p, kPng, 8) == 0) return ImageFileType::kPng;
  if (n >= 4 && ((p[0] == 'I' && p[1] == 'I' && (p[2] == 42 || p[2] == 43) && p[3] == 0) ||
                 (p[0] == 'M' && p[1] == 'M' && p[2] == 0 && (p[3] == 42 || p[3] == 43))))
    return ImageFileType::kTiff;
  if (n >= 4 && p[0] == 0x76 && p[1] == 0x2f && p[2] == 0x31 && p[3] == 0x01) return ImageFileType::kExr;
  if (n >= 2 && p[0] == 0x01 && p[1] == 0xda) return ImageFileType::kSgi;  // 474, big-endian
  return ImageFileType::kAuto;
}

namespace {

StatusOr<Image> decode_bytes(const std::string& name, const std::vector<uint8_t>& bytes, const ImageLimits& limits) {
  switch (image_type_from_magic(bytes.data(), bytes.size())) {
    case ImageFileType::kPng: return read_png(name, bytes, limits);
    case ImageFileType::kTiff: return read_tiff(name, bytes, limits);
    case ImageFileType::kExr: return read_exr(name, bytes, limits);
    case ImageFileType::kSgi: return read_sgi(name, bytes, limits);
    case ImageFileType::kAuto: break;
  }
  return Unsupported(quoted(name) + ": not a PNG, TIFF, OpenEXR or SGI image (unknown magic bytes)");
}

}  // namespace

StatusOr<Image> read_image(const std::string& path, const ImageLimits& limits) {
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path, limits.max_file_bytes));
  return decode_bytes(path, bytes, limits);
}

StatusOr<Image> decode_image(const uint8_t* data, size_t size, const std::string& name, const ImageLimits& limits) {
  if (size > limits.max_file_bytes)
    return LimitExceeded(quoted(name) + ": " + std::to_string(size) + " bytes, over the limit of " +
                         std::to_string(limits.max_file_bytes));
  return decode_bytes(name, std::vector<uint8_t>(data, data + size), limits);
}

Status write_image(const std::string& path, const Image& image, const ImageWriteOptions& options) {
  SLF_RETURN_IF_ERROR(check_writable(path, image));
  StatusOr<std::vector<uint8_t>> bytes = Status(ErrorCode::kInternal, "unset");
  switch (image_type_from_path(path)) {
    case ImageFileType::kPng: bytes = encode_png(path, image, options); break;
    case ImageFileType::kTiff: bytes = encode_tiff(path, image, options); break;
    case ImageFileType::kExr: bytes = encode_exr(path, image, options); break;
    case ImageFileType::kSgi: bytes = encode_sgi(path, image, options); break;
    case ImageFileType::kAuto:
      return InvalidArgument(quoted(path) + ": unknown image extension (use .png .tif .tiff .exr .rgb .rgba .sgi .bw)");
  }
  if (!bytes.ok()) return bytes.status();
  return write_file_atomic(path, bytes->data(), bytes->size());
}

}  // namespace slf
