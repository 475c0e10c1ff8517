// OpenEXR through the general FrameBuffer API, in memory both ways. OpenEXR throws; every
// exception stops here and becomes a Status naming the file. The header's data window is
// checked by our own parser before OpenEXR sizes any table from it.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <Imath/half.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <stdexcept>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/image/image_internal.h"

namespace slf::image_detail {
namespace {

class MemoryIStream : public Imf::IStream {
 public:
  MemoryIStream(const std::string& name, const std::vector<uint8_t>& bytes) : Imf::IStream(name.c_str()), b_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || uint64_t(n) > b_.size() - std::min<uint64_t>(pos_, b_.size()))
      throw std::runtime_error("unexpected end of file at offset " + std::to_string(pos_));
    std::memcpy(c, b_.data() + pos_, size_t(n));
    pos_ += uint64_t(n);
    return pos_ < b_.size();
  }
  uint64_t tellg() override { return pos_; }
  void seekg(uint64_t pos) override { pos_ = pos; }

 private:
  const std::vector<uint8_t>& b_;
  uint64_t pos_ = 0;
};

class MemoryOStream : public Imf::OStream {
 public:
  explicit MemoryOStream(const std::string& name) : Imf::OStream(name.c_str()) {}
  void write(const char c[], int n) override {
    const uint64_t end = pos_ + uint64_t(n);
    if (end > out_.size()) out_.resize(end);
    std::memcpy(out_.data() + pos_, c, size_t(n));
    pos_ = end;
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = pos; }
  std::vector<uint8_t>& bytes() { return out_; }

 private:
  std::vector<uint8_t> out_;
  uint64_t pos_ = 0;
};

// Walks the first header's attributes (name\0 type\0 int32 size, value) to find the data
// window; refuses deep data and anything that runs past the file.
Status precheck_exr_header(const std::string& path, const std::vector<uint8_t>& b, const ImageLimits& limits) {
  if (b.size() < 8) return Truncated(quoted(path) + ": OpenEXR file ends inside its 8-byte preamble");
  const uint32_t version = load_u32le(&b[4]);
  if ((version & 0xff) != 2)
    return Unsupported(quoted(path) + ": OpenEXR version " + std::to_string(version & 0xff) + " at offset 4");
  if (version & 0x800) return Unsupported(quoted(path) + ": deep OpenEXR data is not read");
  size_t pos = 8;
  auto read_string = [&](std::string* out) -> bool {
    const size_t start = pos;
    while (pos < b.size() && b[pos] != 0 && pos - start < 256) ++pos;
    if (pos >= b.size() || b[pos] != 0) return false;
    out->assign(reinterpret_cast<const char*>(&b[start]), pos - start);
    ++pos;
    return true;
  };
  bool found = false;
  for (;;) {
    const size_t attribute_offset = pos;
    std::string name, type;
    if (!read_string(&name))
      return Truncated(quoted(path) + ": OpenEXR header attribute name at offset " + std::to_string(attribute_offset) +
                       " is unterminated");
    if (name.empty()) break;
    if (!read_string(&type) || !range_within(pos, 4, b.size()))
      return Truncated(quoted(path) + ": OpenEXR header attribute '" + name + "' at offset " +
                       std::to_string(attribute_offset) + " is cut short");
    const int32_t size = int32_t(load_u32le(&b[pos]));
    pos += 4;
    if (size < 0 || !range_within(pos, uint64_t(size), b.size()))
      return Truncated(quoted(path) + ": OpenEXR header attribute '" + name + "' at offset " +
                       std::to_string(attribute_offset) + " declares " + std::to_string(size) +
                       " bytes, more than the file holds");
    if (name == "dataWindow") {
      if (type != "box2i" || size != 16)
        return FormatError(quoted(path) + ": OpenEXR dataWindow at offset " + std::to_string(attribute_offset) +
                           " is not a box2i");
      const int64_t x0 = int32_t(load_u32le(&b[pos])), y0 = int32_t(load_u32le(&b[pos + 4]));
      const int64_t x1 = int32_t(load_u32le(&b[pos + 8])), y1 = int32_t(load_u32le(&b[pos + 12]));
      if (x1 < x0 || y1 < y0)
        return FormatError(quoted(path) + ": OpenEXR dataWindow (" + std::to_string(x0) + "," + std::to_string(y0) +
                           ")-(" + std::to_string(x1) + "," + std::to_string(y1) + ") is empty");
      SLF_RETURN_IF_ERROR(check_dimensions(path, uint64_t(x1 - x0 + 1), uint64_t(y1 - y0 + 1), 1, limits));
      found = true;
    }
    pos += size_t(size);
  }
  if (!found) return FormatError(quoted(path) + ": OpenEXR header has no dataWindow attribute");
  return Status::Ok();
}

// Which file channels fill our channels, in order.
StatusOr<std::vector<std::string>> choose_channels(const std::string& path, const Imf::ChannelList& list) {
  auto has = [&](const char* n) { return list.findChannel(n) != nullptr; };
  std::vector<std::string> names;
  if (has("R") && has("G") && has("B")) names = {"R", "G", "B"};
  else if (has("Y")) names = {"Y"};
  if (!names.empty()) {
    if (has("A")) names.push_back("A");
    return names;
  }
  std::vector<std::string> all;
  for (auto it = list.begin(); it != list.end(); ++it) all.push_back(it.name());
  if (all.size() == 1) return all;
  std::string listed;
  for (const auto& n : all) listed += (listed.empty() ? "" : ", ") + n;
  return Unsupported(quoted(path) + ": OpenEXR channels {" + listed + "}: R,G,B[,A], Y[,A] or a single channel are read");
}

}  // namespace

StatusOr<Image> read_exr(const std::string& path, const std::vector<uint8_t>& bytes, const ImageLimits& limits) {
  SLF_RETURN_IF_ERROR(precheck_exr_header(path, bytes, limits));
  try {
    MemoryIStream stream(path, bytes);
    Imf::InputFile file(stream);
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t width = int64_t(dw.max.x) - dw.min.x + 1, height = int64_t(dw.max.y) - dw.min.y + 1;
    SLF_ASSIGN_OR_RETURN(std::vector<std::string> names, choose_channels(path, file.header().channels()));
    SLF_RETURN_IF_ERROR(check_dimensions(path, uint64_t(width), uint64_t(height), names.size(), limits));
    bool all_half = true;
    for (const auto& n : names) {
      const Imf::Channel* c = file.header().channels().findChannel(n.c_str());
      if (c->xSampling != 1 || c->ySampling != 1)
        return Unsupported(quoted(path) + ": OpenEXR channel " + n + " is subsampled (" + std::to_string(c->xSampling) +
                           " x " + std::to_string(c->ySampling) + ")");
      all_half = all_half && c->type == Imf::HALF;
    }
    Image image;
    image.width = int(width);
    image.height = int(height);
    image.channels = int(names.size());
    image.source_bits = all_half ? 16 : 32;
    image.source_float = true;
    image.data.resize(size_t(width) * size_t(height) * names.size());
    Imf::FrameBuffer fb;
    const size_t xstride = sizeof(float) * names.size();
    for (size_t c = 0; c < names.size(); ++c)
      fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, image.data.data() + c, dw, xstride, xstride * size_t(width)));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    for (size_t i = 0; i < image.data.size(); ++i) {
      float v = image.data[i];
      if (std::isfinite(v)) continue;
      size_t pixel = i / names.size();
      return FormatError(quoted(path) + ": OpenEXR sample at pixel (" + std::to_string(pixel % size_t(width)) + ", " +
                         std::to_string(pixel / size_t(width)) + ") channel " + names[i % names.size()] + " is " +
                         (std::isnan(v) ? "NaN" : v > 0 ? "+infinity" : "-infinity") +
                         " (x from the left, y from the top of the data window)");
    }
    return image;
  } catch (const std::exception& e) {
    return FormatError(quoted(path) + ": OpenEXR: " + e.what());
  } catch (...) {
    return FormatError(quoted(path) + ": OpenEXR: unknown error");
  }
}

StatusOr<std::vector<uint8_t>> encode_exr(const std::string& path, const Image& image,
                                          const ImageWriteOptions& options) {
  if (options.bits != 16 && options.bits != 32)
    return InvalidArgument(quoted(path) + ": OpenEXR is written with 16 (half) or 32 (float) bits, not " +
                           std::to_string(options.bits));
  static const char* kNames[5][4] = {{}, {"Y"}, {"Y", "A"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  const int ch = image.channels;
  const size_t n = image.data.size();
  // Finite values only: NaN becomes 0, infinities the largest finite value of the type.
  const float max_value = options.bits == 16 ? float(HALF_MAX) : std::numeric_limits<float>::max();
  std::vector<float> clean(n);
  for (size_t i = 0; i < n; ++i) {
    const float v = image.data[i];
    clean[i] = std::isnan(v) ? 0.f : std::clamp(v, -max_value, max_value);
  }
  std::vector<Imath::half> halves;
  if (options.bits == 16) {
    halves.resize(n);
    for (size_t i = 0; i < n; ++i) halves[i] = Imath::half(clean[i]);
  }
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    const Imf::PixelType type = options.bits == 16 ? Imf::HALF : Imf::FLOAT;
    Imf::FrameBuffer fb;
    const size_t elem = options.bits == 16 ? sizeof(Imath::half) : sizeof(float);
    char* base = options.bits == 16 ? reinterpret_cast<char*>(halves.data()) : reinterpret_cast<char*>(clean.data());
    for (int c = 0; c < ch; ++c) {
      header.channels().insert(kNames[ch][c], Imf::Channel(type));
      fb.insert(kNames[ch][c], Imf::Slice(type, base + size_t(c) * elem, elem * size_t(ch),
                                          elem * size_t(ch) * size_t(image.width)));
    }
    MemoryOStream stream(path);
    {
      Imf::OutputFile file(stream, header);
      file.setFrameBuffer(fb);
      file.writePixels(image.height);
    }
    return std::move(stream.bytes());
  } catch (const std::exception& e) {
    return Internal(quoted(path) + ": OpenEXR encoder: " + e.what());
  }
}

}  // namespace slf::image_detail
