#include "viewer/output_image.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace slf {

double srgb_to_linear(double v) {
  return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

double linear_to_srgb(double v) {
  return v <= 0.0031308 ? v * 12.92 : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

Image frame_to_image(const RgbaImage& frame, ImageFileType type, const OutputEncoding& encoding) {
  bool opaque = true;
  for (size_t i = 3; i < frame.rgba.size(); i += 4) opaque = opaque && frame.rgba[i] == 255;
  const bool exr = type == ImageFileType::kExr;
  Image image;
  image.width = frame.width;
  image.height = frame.height;
  image.channels = opaque ? 3 : 4;
  image.data.resize(size_t(frame.width) * size_t(frame.height) * size_t(image.channels));
  const size_t pixels = size_t(frame.width) * size_t(frame.height);
  for (size_t p = 0; p < pixels; ++p) {
    const uint8_t* in = &frame.rgba[p * 4];
    const double alpha = in[3] / 255.0;
    float* out = &image.data[p * size_t(image.channels)];
    for (int c = 0; c < 3; ++c) {
      // Undo the premultiplication to convert the transfer function on straight values.
      double v = alpha > 0 ? std::min(1.0, in[c] / 255.0 / alpha) : 0.0;
      if (exr && encoding.field_srgb) v = srgb_to_linear(v);
      if (!exr && !encoding.field_srgb) v = linear_to_srgb(v);
      out[c] = float(exr ? v * alpha : v);
    }
    if (!opaque) out[3] = float(alpha);
  }
  return image;
}

Status write_rgba_image(const std::string& path, const RgbaImage& frame, const OutputEncoding& encoding) {
  const ImageFileType type = image_type_from_path(path);
  if (type == ImageFileType::kAuto)
    return InvalidArgument("'" + path + "': unknown image extension (use .png or .exr)");
  ImageWriteOptions options;
  options.bits = type == ImageFileType::kExr ? 16 : 8;
  return write_image(path, frame_to_image(frame, type, encoding), options);
}

RgbaImage image_to_frame(const Image& image) {
  RgbaImage frame;
  frame.width = image.width;
  frame.height = image.height;
  frame.rgba.resize(size_t(image.width) * image.height * 4);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      uint8_t* p = &frame.rgba[(size_t(y) * image.width + x) * 4];
      for (int c = 0; c < 3; ++c) p[c] = to_u8(image.at(x, y, std::min(c, image.channels - 1)));
      p[3] = 255;
    }
  return frame;
}

double psnr_rgb(const RgbaImage& a, const RgbaImage& b) {
  if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size()) return -1.0;
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) {
    if (i % 4 == 3) continue;
    const double d = double(a.rgba[i]) - double(b.rgba[i]);
    sum += d * d;
    ++n;
  }
  if (n == 0 || sum == 0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / (sum / double(n)));
}

}  // namespace slf
