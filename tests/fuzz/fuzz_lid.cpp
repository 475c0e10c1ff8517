// libFuzzer target: the .lid (Stanford lightpack description) text parser.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "converters/lightpack.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  slf::LidLimits limits;
  auto slabs = slf::parse_lid_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.lid", limits);
  if (slabs.ok()) (void)slf::format_lid(*slabs);
  return 0;
}
