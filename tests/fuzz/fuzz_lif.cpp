// libFuzzer target: the .lif (Stanford light field file) reader.
#include <cstddef>
#include <cstdint>

#include "converters/lif.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = slf::fuzz::scratch_path(".lif");
  if (!slf::fuzz::write_scratch(path, data, size)) return 0;
  slf::LifReadOptions options;
  options.order = (size & 1) ? slf::LifSampleOrder::kSFastest : slf::LifSampleOrder::kTFastest;
  options.max_file_bytes = 1 << 20;
  options.max_header_bytes = 1 << 16;
  options.max_samples = 1 << 20;
  (void)slf::read_lif(path, options);
  return 0;
}
