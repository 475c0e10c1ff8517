// Little-endian encoding of integers and floats, independent of host byte order.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace slf {

inline uint16_t load_u16le(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
inline uint32_t load_u32le(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
inline uint64_t load_u64le(const uint8_t* p) {
  return uint64_t(load_u32le(p)) | (uint64_t(load_u32le(p + 4)) << 32);
}
inline float load_f32le(const uint8_t* p) {
  uint32_t u = load_u32le(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
inline double load_f64le(const uint8_t* p) {
  uint64_t u = load_u64le(p);
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}

inline void store_u16le(uint8_t* p, uint16_t v) { p[0] = uint8_t(v); p[1] = uint8_t(v >> 8); }
inline void store_u32le(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
inline void store_u64le(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}

// Append-only little-endian byte builder for writers.
class ByteWriter {
 public:
  void u8(uint8_t v) { buf_.push_back(v); }
  void u16(uint16_t v) { uint8_t b[2]; store_u16le(b, v); append(b, 2); }
  void u32(uint32_t v) { uint8_t b[4]; store_u32le(b, v); append(b, 4); }
  void u64(uint64_t v) { uint8_t b[8]; store_u64le(b, v); append(b, 8); }
  void f32(float v) { uint32_t u; std::memcpy(&u, &v, 4); u32(u); }
  void f64(double v) { uint64_t u; std::memcpy(&u, &v, 8); u64(u); }
  void append(const void* data, size_t n) {
    auto p = static_cast<const uint8_t*>(data);
    buf_.insert(buf_.end(), p, p + n);
  }
  void pad_to(size_t alignment) { while (buf_.size() % alignment) buf_.push_back(0); }
  size_t size() const { return buf_.size(); }
  std::vector<uint8_t>& bytes() { return buf_; }
  const std::vector<uint8_t>& bytes() const { return buf_; }

 private:
  std::vector<uint8_t> buf_;
};

// Bounds-checked little-endian reader over a byte span; after any overrun ok() is false
// and every further read returns 0, so a parser checks once per structure.
class ByteReader {
 public:
  ByteReader(const uint8_t* data, size_t size) : p_(data), size_(size) {}
  bool ok() const { return ok_; }
  size_t pos() const { return pos_; }
  size_t remaining() const { return ok_ ? size_ - pos_ : 0; }
  uint8_t u8() { return take(1) ? p_[pos_ - 1] : 0; }
  uint16_t u16() { return take(2) ? load_u16le(p_ + pos_ - 2) : 0; }
  uint32_t u32() { return take(4) ? load_u32le(p_ + pos_ - 4) : 0; }
  uint64_t u64() { return take(8) ? load_u64le(p_ + pos_ - 8) : 0; }
  float f32() { return take(4) ? load_f32le(p_ + pos_ - 4) : 0.f; }
  double f64() { return take(8) ? load_f64le(p_ + pos_ - 8) : 0.0; }
  const uint8_t* bytes(size_t n) { return take(n) ? p_ + pos_ - n : nullptr; }

 private:
  bool take(size_t n) {
    if (!ok_ || n > size_ - pos_) { ok_ = false; return false; }
    pos_ += n;
    return true;
  }
  const uint8_t* p_;
  size_t size_;
  size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace slf
