// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as used by iSCSI and ext4.
#pragma once

#include <cstddef>
#include <cstdint>

namespace slf {

// crc32c(data, n) of a whole buffer; pass a previous result as `crc` to continue it.
// Uses the SSE4.2 crc32 instruction where the CPU has it (checked once), else slicing-by-8.
uint32_t crc32c(const void* data, size_t n, uint32_t crc = 0);

// crc32c of A followed by B from crc32c(A), crc32c(B) and B's length (so pieces of one buffer
// can be summed apart, e.g. on several threads, and joined).
uint32_t crc32c_combine(uint32_t crc_a, uint32_t crc_b, uint64_t length_b);

// The two implementations behind crc32c(), for tests and benchmarks. crc32c_hardware may be
// called only when crc32c_hardware_available() (x86-64 with SSE4.2).
uint32_t crc32c_software(const void* data, size_t n, uint32_t crc = 0);
bool crc32c_hardware_available();
uint32_t crc32c_hardware(const void* data, size_t n, uint32_t crc = 0);

}  // namespace slf
