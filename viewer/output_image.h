// Writing a rendered frame: the frame buffer holds premultiplied 8-bit codes in the field's
// colour space; PNG (and TIFF, SGI) get straight alpha in sRGB, OpenEXR premultiplied linear.
#pragma once

#include <string>

#include "format/core/status.h"
#include "format/image/image.h"
#include "viewer/render_backend.h"

namespace slf {

struct OutputEncoding {
  bool field_srgb = true;  // the frame's codes are sRGB-encoded (else linear)
};

// The frame as an Image for `type`: 3 channels if it is opaque everywhere, else 4.
Image frame_to_image(const RgbaImage& frame, ImageFileType type, const OutputEncoding& encoding);

// The inverse for an image read from a file: 8-bit codes of its first three channels (grey
// repeated), opaque -- a ground truth as the viewer's frame, for psnr_rgb.
RgbaImage image_to_frame(const Image& image);

// By extension; atomic.
Status write_rgba_image(const std::string& path, const RgbaImage& frame, const OutputEncoding& encoding);

// IEC 61966-2-1 transfer functions on [0, 1].
double srgb_to_linear(double v);
double linear_to_srgb(double v);

// Peak signal-to-noise ratio over the RGB channels of two equally sized frames, in dB
// (infinity when identical); a negative value if the sizes differ.
double psnr_rgb(const RgbaImage& a, const RgbaImage& b);

}  // namespace slf
