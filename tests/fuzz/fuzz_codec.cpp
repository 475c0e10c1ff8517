// libFuzzer target: the unit codec, both ways.
//  - Arbitrary bytes as a coded unit (tags, flags, offsets, stream, colour table): check_unit
//    must refuse or accept without reading out of bounds, and an accepted unit decodes to the
//    same pixels through decode_unit, decode_pixel (both rank methods) and the incremental path.
//  - Arbitrary bytes as a unit image: encode, check, decode; every path agrees, and with every
//    coefficient kept and VQ off each channel is within kMaxQuantisationError (spec/codec.md).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "tests/fuzz/fuzz_util.h"
#include "format/codec/unit_codec.h"

namespace {

using namespace slf;

// Every decoding path gives the same pixels; returns the whole-unit decode.
std::vector<uint8_t> decode_every_way(const UnitView& v, const uint8_t* walk, size_t walk_size) {
  const int ch = v.channels;
  std::vector<uint8_t> whole(size_t(kUnitPixels) * size_t(ch));
  decode_unit(v, whole.data());
  PathCursor cursor;
  // A walk of pixels chosen by the input (at least a few), so the cursor sees real sequences.
  const size_t steps = std::max<size_t>(16, std::min<size_t>(walk_size / 2, 512));
  for (size_t i = 0; i < steps; ++i) {
    const int r = walk_size ? walk[(2 * i) % walk_size] % kUnitSize : int(i * 37) % kUnitSize;
    const int c = walk_size ? walk[(2 * i + 1) % walk_size] % kUnitSize : int(i * 11) % kUnitSize;
    uint8_t a[4], b[4], inc[4];
    decode_pixel(v, r, c, a, RankMethod::kPopcount);
    decode_pixel(v, r, c, b, RankMethod::kTable16);
    decode_pixel_incremental(v, r, c, cursor, inc, (i & 1) ? RankMethod::kTable16 : RankMethod::kPopcount);
    const uint8_t* w = &whole[(size_t(r) * kUnitSize + size_t(c)) * size_t(ch)];
    SLF_FUZZ_CHECK(std::memcmp(a, w, size_t(ch)) == 0);
    SLF_FUZZ_CHECK(std::memcmp(b, w, size_t(ch)) == 0);
    SLF_FUZZ_CHECK(std::memcmp(inc, w, size_t(ch)) == 0);
  }
  return whole;
}

void decode_hostile_unit(const uint8_t* data, size_t size) {
  // Layout: [channels/vq byte][u16 nonnull][u32 count][u8 table entries][256 tags][rest...]
  if (size < 8 + kSubblockCount) return;
  const bool vq = data[0] & 1;
  const int channels = (data[0] & 2) ? 4 : 3;
  UnitView v;
  v.channels = channels;
  v.nonnull_subblocks = uint16_t(data[1] | data[2] << 8);
  v.coefficient_count = uint32_t(data[3]) | uint32_t(data[4]) << 8 | uint32_t(data[5]) << 16;
  v.table_entries = vq ? data[6] + 1 : 0;
  v.tags = data + 8;
  const uint8_t* rest = v.tags + kSubblockCount;
  size_t left = size - 8 - kSubblockCount;
  const size_t flag_bytes = 8 * size_t(v.nonnull_subblocks), offset_bytes = 2 * size_t(v.nonnull_subblocks);
  if (left < flag_bytes + offset_bytes) return;
  v.flags = rest;
  v.offsets = rest + flag_bytes;
  rest += flag_bytes + offset_bytes;
  left -= flag_bytes + offset_bytes;
  std::vector<uint8_t> table;
  if (vq) {
    table.assign(size_t(v.table_entries) * size_t(channels), 0x80);
    v.table = table.data();
  }
  v.stream = rest;
  v.stream_bytes = left;
  // The LL3-only check licenses every LL3 read (ASan: in bounds), and is implied by the whole one.
  const bool averages = check_unit_averages(v).ok();
  std::vector<uint8_t> ll3(size_t(kSubblockCount) * size_t(channels));
  if (averages)
    for (int b = 0; b < kSubblockCount; ++b)
      decode_block_average(v, 8 * (b / 16), 8 * (b % 16), 3, &ll3[size_t(b) * size_t(channels)]);
  const bool whole = check_unit(v).ok();
  SLF_FUZZ_CHECK(!whole || averages);
  if (!whole) return;
  decode_every_way(v, rest, left);
}

void encode_and_compare(const uint8_t* data, size_t size) {
  if (size < 2) return;
  const int channels = (data[0] & 1) ? 4 : 3;
  const bool vq = (data[0] & 0x42) == 0x42;  // k-means is slow: a quarter of the inputs
  const bool keep_all = (data[0] & 12) == 0;
  UnitImage img;
  img.channels = channels;
  img.pixels.resize(size_t(kUnitPixels) * size_t(channels));
  // The input repeated over the image, so small inputs still make structured units.
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = data[1 + i % (size - 1)];
  EncodeOptions o;
  o.channels = channels;
  o.vq = vq;
  o.alpha = keep_all ? 1.0 : double(data[0] >> 4) / 16.0;
  o.kmeans_iterations = 0;  // seeding only: the table's quality is not under test here
  o.threads = 1;
  auto group = encode_group(std::span<const UnitImage>(&img, 1), o);
  SLF_FUZZ_CHECK(group.ok());
  const EncodedUnit& unit = group->units[0];
  const std::vector<uint8_t> offsets = serialise_offsets(unit);
  const UnitView v = make_view(unit, offsets, group->table ? &*group->table : nullptr, channels);
  SLF_FUZZ_CHECK(check_unit(v).ok());
  const std::vector<uint8_t> whole = decode_every_way(v, data + 1, size - 1);
  if (keep_all && !vq)
    for (size_t i = 0; i < whole.size(); ++i)
      SLF_FUZZ_CHECK(std::abs(int(whole[i]) - int(img.pixels[i])) <= kMaxQuantisationError);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  // Encoding a unit costs tens of milliseconds under the sanitizers, so only one input in 32
  // (first byte < 8) takes that path; the rest are hostile coded units.
  if (data[0] < 0x08) encode_and_compare(data + 1, size - 1);
  else decode_hostile_unit(data + 1, size - 1);
  return 0;
}
