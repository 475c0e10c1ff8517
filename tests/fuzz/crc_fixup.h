// Makes fuzzed .slf bytes pass their checksums (chunk CRCs, table_crc, header_crc) where the
// table allows, so that mutations reach the content checks instead of stopping at a CRC.
#pragma once

#include <cstdint>
#include <vector>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"

namespace slf::fuzz {

inline std::vector<uint8_t> with_fixed_crcs(const uint8_t* data, size_t size) {
  std::vector<uint8_t> b(data, data + size);
  if (b.size() < 64) return b;
  const uint64_t table = load_u64le(&b[40]);
  const uint32_t count = load_u32le(&b[48]);
  if (count <= 65536 && range_within(table, 40 * uint64_t(count), b.size())) {
    for (uint32_t i = 0; i < count; ++i) {
      uint8_t* e = &b[table + 40 * i];
      const uint64_t offset = load_u64le(e + 16), stored = load_u64le(e + 24);
      if (range_within(offset, stored, b.size())) store_u32le(e + 8, crc32c(&b[offset], size_t(stored)));
    }
    store_u32le(&b[52], crc32c(&b[table], 40 * size_t(count)));
  }
  store_u32le(&b[60], crc32c(b.data(), 60));
  return b;
}

}  // namespace slf::fuzz
