// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as used by iSCSI and ext4.
#pragma once

#include <cstddef>
#include <cstdint>

namespace slf {

// crc32c(data, n) of a whole buffer; pass a previous result as `crc` to continue it.
uint32_t crc32c(const void* data, size_t n, uint32_t crc = 0);

}  // namespace slf
