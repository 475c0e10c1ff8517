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

// RFC 3629 UTF-8: no overlong forms, no surrogates, nothing above U+10FFFF.
bool valid_utf8(std::string_view s);

}  // namespace slf::validator
