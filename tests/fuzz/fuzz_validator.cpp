// libFuzzer target: the validator on arbitrary bytes (must never crash, leak or overrun), and
// a differential check against the reader, which shares none of its parsing code: a file the
// validator calls valid must open in the reader, pass its verify_all(), and answer lookups.
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "slf/field.h"
#include "tests/fuzz/crc_fixup.h"
#include "tests/fuzz/fuzz_util.h"
#include "validator/validator.h"

namespace {

// The reader's limits are at least the validator's, so a valid file is never over them.
void expect_readable(const uint8_t* data, size_t size, const slf::validator::Limits& limits) {
  const std::string& path = slf::fuzz::scratch_path(".slf");
  if (!slf::fuzz::write_scratch(path, data, size)) return;
  slf::OpenOptions options;
  options.limits = static_cast<const slf::Limits&>(limits);
  // The reader counts more against it than the validator does (unit and frame flags, stored
  // bytes it reads, cursors).
  options.limits.max_memory_bytes = 4 * limits.max_memory_bytes;
  auto field = slf::Field::Open(path, options);
  if (!field.ok()) std::fprintf(stderr, "reader: %s\n", field.status().to_string().c_str());
  SLF_FUZZ_CHECK(field.ok());
  const slf::Status verified = (*field)->verify_all();
  if (!verified.ok()) std::fprintf(stderr, "reader: %s\n", verified.to_string().c_str());
  SLF_FUZZ_CHECK(verified.ok());
  SLF_FUZZ_CHECK((*field)->proxy().ok());
  const uint64_t last = (*field)->vertex_count() - 1;
  for (const glm::dvec3 d : {glm::dvec3(0, 0, 1), glm::dvec3(-0.3, 0.8, -0.1)}) {
    SLF_FUZZ_CHECK((*field)->lookup(0, d).ok());
    SLF_FUZZ_CHECK((*field)->lookup(last, d, slf::Filter::kInterpolated).ok());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slf::validator::Limits limits;
  limits.max_chunk_bytes = 64 << 20;
  limits.max_memory_bytes = 128 << 20;
  limits.max_vertices = 1 << 16;
  limits.max_units = 1 << 16;
  limits.max_triangles = 1 << 17;
  limits.max_proxy_vertices = 1 << 16;
  limits.max_proxy_triangles = 1 << 17;
  const slf::validator::Report report =
      slf::validator::validate_bytes(std::span<const uint8_t>(data, size), limits, "fuzz");
  std::ostringstream out;
  slf::validator::write_text(out, report);
  (void)slf::validator::to_json({report});
  if (report.valid()) expect_readable(data, size, limits);
  // The same bytes with every checksum made to match: the content checks see the mutation.
  const std::vector<uint8_t> fixed = slf::fuzz::with_fixed_crcs(data, size);
  if (slf::validator::validate_bytes(fixed, limits, "fuzz-fixed").valid()) expect_readable(fixed.data(), fixed.size(), limits);
  return 0;
}
