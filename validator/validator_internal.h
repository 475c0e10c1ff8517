// Building blocks of the checker, exposed for its unit tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace slf::validator {

enum class DecodeOutcome { kOk, kCorrupt, kTooLong, kTooShort, kTrailing };
struct DecodeResult {
  DecodeOutcome outcome = DecodeOutcome::kOk;
  uint64_t produced = 0;  // bytes written to out
  uint64_t consumed = 0;  // input bytes of the frame
  std::string detail;
};

// Decodes exactly one zstd frame of src into out[0, raw_length): never writes past raw_length
// and never allocates from sizes in src; the decoder window is capped at 2^window_log_max.
DecodeResult decode_zstd_exact(const uint8_t* src, size_t size, uint8_t* out, uint64_t raw_length,
                               int window_log_max);

// The same decoding, handed out piecewise into a caller's (reused) buffer: the same result as
// decode_zstd_exact for the same frame, outcome and detail included, however the reads are cut.
class ZstdExactReader {
 public:
  ZstdExactReader(const uint8_t* src, size_t size, uint64_t raw_length, int window_log_max);
  ~ZstdExactReader();
  ZstdExactReader(const ZstdExactReader&) = delete;
  ZstdExactReader& operator=(const ZstdExactReader&) = delete;
  // Writes up to cap (> 0) bytes of the frame's output to out; 0 once the frame is finished.
  size_t read(uint8_t* out, size_t cap);
  bool done() const { return done_; }
  const DecodeResult& result() const { return result_; }  // once done()

 private:
  void* ctx_ = nullptr;  // ZSTD_DCtx
  const uint8_t* src_;
  size_t size_, in_pos_ = 0;
  uint64_t raw_length_, produced_ = 0;
  bool done_ = false;
  DecodeResult result_;
};

// FDSC field offsets (spec/slf.md section 5), the validator's own copy of the layout: it
// reads the bytes without the container parser. A test checks them against the spec's table.
namespace fdsc {
constexpr uint64_t kPositionalKind = 0, kPositionalBase = 1, kPositionalLevel = 2, kDirectionalLevel = 3;
constexpr uint64_t kDirectionalMap = 4, kUnitPlacement = 5, kGroupSize = 6, kVq = 7, kChannels = 8;
constexpr uint64_t kColourSpace = 9, kAlphaMode = 10, kReserved0 = 11, kReserved0End = 16;
constexpr uint64_t kVertexCount = 16, kUnitCount = 24, kCentre = 32, kRadius = 56, kWorldTransform = 64;
constexpr uint64_t kStatedAlpha = 192, kStatedBeta = 200, kStatedRatio = 208, kCoefficientTotal = 216;
constexpr uint64_t kNonnullTotal = 224, kReserved1 = 232, kSize = 256;
// world_transform element M[row][col], row-major.
constexpr uint64_t world_transform_element(int row, int col) { return kWorldTransform + 8 * uint64_t(4 * row + col); }
}  // namespace fdsc

// RFC 3629 UTF-8: no overlong forms, no surrogates, nothing above U+10FFFF.
bool valid_utf8(std::string_view s);

}  // namespace slf::validator
