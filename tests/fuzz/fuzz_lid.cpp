// libFuzzer target: the .lid (Stanford lightpack description) text parser, round trip:
// whatever parses must print (format_lid) to a text that parses back to the same slabs.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "converters/lightpack.h"
#include "tests/fuzz/fuzz_util.h"

namespace {

// Bitwise, so -0.0 and NaN payloads count (%.17g must carry every double exactly).
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same(const slf::SlabCorner& a, const slf::SlabCorner& b) {
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z) && same(a.w, b.w) && same(a.s, b.s) &&
         same(a.t, b.t);
}

bool same(const slf::SlabDescription& a, const slf::SlabDescription& b) {
  for (int k = 0; k < 4; ++k)
    if (!same(a.uv[size_t(k)], b.uv[size_t(k)]) || !same(a.st[size_t(k)], b.st[size_t(k)])) return false;
  return a.id == b.id && a.basename == b.basename && a.nu == b.nu && a.nv == b.nv && a.ns == b.ns &&
         a.nt == b.nt && a.format == b.format;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slf::LidLimits limits;
  auto slabs = slf::parse_lid_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.lid", limits);
  if (!slabs.ok()) return 0;
  const std::string text = slf::format_lid(*slabs);
  auto again = slf::parse_lid_text(text, "formatted.lid", limits);
  SLF_FUZZ_CHECK(again.ok() && again->size() == slabs->size());
  for (size_t i = 0; i < slabs->size(); ++i) SLF_FUZZ_CHECK(same((*slabs)[i], (*again)[i]));
  return 0;
}
