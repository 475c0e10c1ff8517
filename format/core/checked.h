// Overflow-checked size arithmetic for parsers of untrusted input: every size that
// decides an allocation or an offset goes through these.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

namespace slf {

inline std::optional<uint64_t> checked_add(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
  return r;
}

inline std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b) {
  uint64_t r;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

inline std::optional<uint64_t> checked_mul3(uint64_t a, uint64_t b, uint64_t c) {
  auto ab = checked_mul(a, b);
  return ab ? checked_mul(*ab, c) : std::nullopt;
}

// True when [offset, offset + length) lies inside [0, size), computed without overflow.
inline bool range_within(uint64_t offset, uint64_t length, uint64_t size) {
  return offset <= size && length <= size - offset;
}

inline uint64_t align_up(uint64_t v, uint64_t alignment) {  // alignment: power of two
  return (v + alignment - 1) & ~(alignment - 1);
}

}  // namespace slf
