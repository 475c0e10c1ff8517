#include "format/core/crc32c.h"

#include <array>
#include <cstring>
#include <utility>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <nmmintrin.h>
#define SLF_CRC32C_X86 1
#endif

namespace slf {
namespace {

// Slicing-by-8 tables, built once at compile time.
constexpr std::array<std::array<uint32_t, 256>, 8> make_tables() {
  std::array<std::array<uint32_t, 256>, 8> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[0][i] = c;
  }
  for (uint32_t i = 0; i < 256; ++i)
    for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  return t;
}
constexpr auto kTables = make_tables();

// Appending n zero bytes to a CRC register is linear over GF(2): a 32 x 32 bit matrix, applied
// byte by byte through four tables. Lets three streams be summed independently and joined
// (M. Adler's method for crc32c), so the crc32 instruction's latency is hidden.
struct ZerosTables {
  uint32_t t[4][256];
};

uint32_t gf2_times(const uint32_t* mat, uint32_t vec) {
  uint32_t sum = 0;
  for (; vec; vec >>= 1, ++mat)
    if (vec & 1) sum ^= *mat;
  return sum;
}

void gf2_square(uint32_t* square, const uint32_t* mat) {
  for (int n = 0; n < 32; ++n) square[n] = gf2_times(mat, mat[n]);
}

#ifdef SLF_CRC32C_X86
// The operator for len zero bytes (len a power of two).
ZerosTables make_zeros_tables(size_t len) {
  uint32_t even[32], odd[32];
  odd[0] = 0x82F63B78u;  // one zero bit
  for (int n = 1; n < 32; ++n) odd[n] = uint32_t(1) << (n - 1);
  gf2_square(even, odd);  // two bits
  gf2_square(odd, even);  // four bits
  const uint32_t* op = nullptr;
  for (;;) {
    gf2_square(even, odd);  // one byte, then 4, 16, ...
    len >>= 1;
    if (len == 0) {
      op = even;
      break;
    }
    gf2_square(odd, even);
    len >>= 1;
    if (len == 0) {
      op = odd;
      break;
    }
  }
  ZerosTables z;
  for (uint32_t n = 0; n < 256; ++n)
    for (int k = 0; k < 4; ++k) z.t[k][n] = gf2_times(op, n << (8 * k));
  return z;
}

inline uint32_t shift(const ZerosTables& z, uint32_t crc) {
  return z.t[0][crc & 0xFF] ^ z.t[1][(crc >> 8) & 0xFF] ^ z.t[2][(crc >> 16) & 0xFF] ^ z.t[3][crc >> 24];
}

constexpr size_t kLong = 8192, kShort = 256;

// Compiled for SSE4.2 whatever the build's target, and reached only after the CPU check.
__attribute__((target("sse4.2"))) uint32_t crc32c_sse42(const uint8_t* p, size_t n, uint32_t crc) {
  static const ZerosTables long_zeros = make_zeros_tables(kLong), short_zeros = make_zeros_tables(kShort);
  uint64_t c = ~crc;
  while (n > 0 && (reinterpret_cast<uintptr_t>(p) & 7) != 0) {
    c = _mm_crc32_u8(uint32_t(c), *p++);
    --n;
  }
  for (const auto& [block, zeros] : {std::pair{kLong, &long_zeros}, std::pair{kShort, &short_zeros}}) {
    for (; n >= 3 * block; n -= 3 * block, p += 3 * block) {
      uint64_t c1 = 0, c2 = 0;
      for (size_t i = 0; i < block; i += 8) {
        uint64_t w0, w1, w2;
        std::memcpy(&w0, p + i, 8);
        std::memcpy(&w1, p + block + i, 8);
        std::memcpy(&w2, p + 2 * block + i, 8);
        c = _mm_crc32_u64(c, w0);
        c1 = _mm_crc32_u64(c1, w1);
        c2 = _mm_crc32_u64(c2, w2);
      }
      c = shift(*zeros, uint32_t(c)) ^ uint32_t(c1);
      c = shift(*zeros, uint32_t(c)) ^ uint32_t(c2);
    }
  }
  for (; n >= 8; n -= 8, p += 8) {
    uint64_t word;
    std::memcpy(&word, p, 8);
    c = _mm_crc32_u64(c, word);
  }
  while (n--) c = _mm_crc32_u8(uint32_t(c), *p++);
  return ~uint32_t(c);
}
#endif

}  // namespace

uint32_t crc32c_software(const void* data, size_t n, uint32_t crc) {
  auto p = static_cast<const uint8_t*>(data);
  uint32_t c = ~crc;
  while (n >= 8) {
    uint32_t lo = c ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24);
    uint32_t hi = uint32_t(p[4]) | uint32_t(p[5]) << 8 | uint32_t(p[6]) << 16 | uint32_t(p[7]) << 24;
    c = kTables[7][lo & 0xFF] ^ kTables[6][(lo >> 8) & 0xFF] ^ kTables[5][(lo >> 16) & 0xFF] ^
        kTables[4][lo >> 24] ^ kTables[3][hi & 0xFF] ^ kTables[2][(hi >> 8) & 0xFF] ^
        kTables[1][(hi >> 16) & 0xFF] ^ kTables[0][hi >> 24];
    p += 8;
    n -= 8;
  }
  while (n--) c = kTables[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return ~c;
}

bool crc32c_hardware_available() {
#ifdef SLF_CRC32C_X86
  static const bool available = __builtin_cpu_supports("sse4.2");
  return available;
#else
  return false;
#endif
}

uint32_t crc32c_hardware(const void* data, size_t n, uint32_t crc) {
#ifdef SLF_CRC32C_X86
  return crc32c_sse42(static_cast<const uint8_t*>(data), n, crc);
#else
  return crc32c_software(data, n, crc);
#endif
}

uint32_t crc32c_combine(uint32_t crc_a, uint32_t crc_b, uint64_t length_b) {
  if (length_b == 0) return crc_a;
  uint32_t even[32], odd[32];
  odd[0] = 0x82F63B78u;  // one zero bit
  for (int n = 1; n < 32; ++n) odd[n] = uint32_t(1) << (n - 1);
  gf2_square(even, odd);  // two bits
  gf2_square(odd, even);  // four bits
  // Zero bytes appended to A's register, one power of two at a time (zlib's crc32_combine).
  for (;;) {
    gf2_square(even, odd);
    if (length_b & 1) crc_a = gf2_times(even, crc_a);
    length_b >>= 1;
    if (length_b == 0) break;
    gf2_square(odd, even);
    if (length_b & 1) crc_a = gf2_times(odd, crc_a);
    length_b >>= 1;
    if (length_b == 0) break;
  }
  return crc_a ^ crc_b;
}

uint32_t crc32c(const void* data, size_t n, uint32_t crc) {
  return crc32c_hardware_available() ? crc32c_hardware(data, n, crc) : crc32c_software(data, n, crc);
}

}  // namespace slf
