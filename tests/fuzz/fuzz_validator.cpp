// libFuzzer target: the validator on arbitrary bytes (must never crash, leak or overrun).
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "tests/fuzz/crc_fixup.h"
#include "validator/validator.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slf::validator::Limits limits;
  limits.max_chunk_bytes = 64 << 20;
  limits.max_decoded_bytes = 128 << 20;
  limits.max_vertices = 1 << 16;
  limits.max_units = 1 << 16;
  limits.max_triangles = 1 << 17;
  const slf::validator::Report report =
      slf::validator::validate_bytes(std::span<const uint8_t>(data, size), limits, "fuzz");
  std::ostringstream out;
  slf::validator::write_text(out, report);
  (void)slf::validator::to_json({report});
  // The same bytes with every checksum made to match: the content checks see the mutation.
  const std::vector<uint8_t> fixed = slf::fuzz::with_fixed_crcs(data, size);
  (void)slf::validator::validate_bytes(fixed, limits, "fuzz-fixed");
  return 0;
}
