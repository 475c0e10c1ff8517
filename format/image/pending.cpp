// Formats not implemented yet: they fail honestly until their own files replace this one.
#include "format/image/image_internal.h"

namespace slf::image_detail {

StatusOr<Image> read_tiff(const std::string& path, const std::vector<uint8_t>&, const ImageLimits&) {
  return Unsupported(quoted(path) + ": TIFF reading is not implemented yet");
}
StatusOr<std::vector<uint8_t>> encode_tiff(const std::string& path, const Image&, const ImageWriteOptions&) {
  return Unsupported(quoted(path) + ": TIFF writing is not implemented yet");
}
StatusOr<Image> read_exr(const std::string& path, const std::vector<uint8_t>&, const ImageLimits&) {
  return Unsupported(quoted(path) + ": OpenEXR reading is not implemented yet");
}
StatusOr<std::vector<uint8_t>> encode_exr(const std::string& path, const Image&, const ImageWriteOptions&) {
  return Unsupported(quoted(path) + ": OpenEXR writing is not implemented yet");
}
StatusOr<Image> read_sgi(const std::string& path, const std::vector<uint8_t>&, const ImageLimits&) {
  return Unsupported(quoted(path) + ": SGI reading is not implemented yet");
}
StatusOr<std::vector<uint8_t>> encode_sgi(const std::string& path, const Image&, const ImageWriteOptions&) {
  return Unsupported(quoted(path) + ": SGI writing is not implemented yet");
}

}  // namespace slf::image_detail
