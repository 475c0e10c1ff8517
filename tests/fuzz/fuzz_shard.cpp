// libFuzzer target: the shard file reader (format/container/shard.h), the bytes `slf merge`
// reads. Whatever opens must re-encode to bytes that decode to the same header, group and
// coverage records; no input may crash, hang or allocate past a record's checked length.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "format/container/shard.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = slf::fuzz::scratch_path(".shard");
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  auto reader = slf::shard::Reader::Open(path);
  if (!reader.ok()) return 0;
  const std::vector<uint8_t> header = slf::shard::encode_header(reader->header());
  auto again = slf::shard::decode_header(header, "re-encoded header", 0);
  SLF_FUZZ_CHECK(again.ok() && slf::shard::encode_header(*again) == header);
  SLF_FUZZ_CHECK(slf::shard::same_conversion(header, header));
  for (uint64_t g = reader->header().first_group; g < reader->header().end_group; ++g) {
    auto group = reader->next_group(g);
    if (!group.ok()) return 0;
    const std::vector<uint8_t> bytes = slf::shard::encode_group(*group);
    auto group_again = slf::shard::decode_group(bytes, "re-encoded group");
    SLF_FUZZ_CHECK(group_again.ok() && slf::shard::encode_group(*group_again) == bytes);
  }
  auto coverage = reader->coverage();
  if (!coverage.ok()) return 0;
  const std::vector<uint8_t> bytes = slf::shard::encode_coverage(*coverage);
  auto coverage_again = slf::shard::decode_coverage(bytes, "re-encoded coverage");
  SLF_FUZZ_CHECK(coverage_again.ok() && slf::shard::encode_coverage(*coverage_again) == bytes);
  return 0;
}
