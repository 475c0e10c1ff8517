// The shard file (format/container/shard.h, spec/slf.md section 15): the bytes at the named
// offsets, a round trip, and hostile headers and records refused with file, field and offset.
#include <gtest/gtest.h>

#include "format/container/shard.h"
#include "format/core/bytes.h"
#include "format/core/crc32c.h"
#include "tests/container/field_fixture.h"

namespace slf {
namespace {

using testing::read_bytes;
using testing::temp_path;
using testing::write_bytes;

struct ShardCase {
  shard::Header header;
  std::vector<EncodedGroup> groups;
  shard::Coverage coverage{1000, 420, {"front", "back"}, {300, 120}};
};

ShardCase make_case(uint32_t index = 1, uint32_t count = 2) {
  testing::FieldParams p;
  auto field = testing::write_field("", p);
  ShardCase c;
  shard::Header& h = c.header;
  h.description = field.desc;
  h.tau = 2.5;
  h.alpha = 0.2;
  h.source_fingerprint = 0xA1B2C3D4u;
  h.writer = WriterOptions::all_zstd(5);
  h.writer.unit_frame_units = 4;
  h.writer.store_generated_mesh = false;
  h.shard_index = index;
  h.shard_count = count;
  h.group_count = field.groups.size();
  h.first_group = shard::first_group_of(h.group_count, index, count);
  h.end_group = shard::first_group_of(h.group_count, index + 1, count);
  h.metadata = {{"creator", "slf tests"}, {"source", "synthetic"}};
  c.groups.assign(field.groups.begin() + ptrdiff_t(h.first_group), field.groups.begin() + ptrdiff_t(h.end_group));
  return c;
}

std::string write_case(const ShardCase& c, const std::string& name, const std::vector<uint8_t>& proxy = {}) {
  std::string path = temp_path(name).string();
  auto w = shard::Writer::Create(path, c.header, proxy);
  EXPECT_TRUE(w.ok()) << w.status().to_string();
  for (const auto& g : c.groups) EXPECT_TRUE((*w)->add_group(g).ok());
  EXPECT_TRUE((*w)->finish(c.coverage).ok());
  return path;
}

// The header record's payload starts after the magic and the record's length and CRC.
constexpr size_t kPayload = shard::kHeaderRecordOffset + shard::kRecordHeadSize;

TEST(Shard, BytesSitAtTheNamedOffsets) {
  ShardCase c = make_case();
  auto bytes = read_bytes(write_case(c, "a.shard"));
  ASSERT_GT(bytes.size(), kPayload + shard::kHeaderFixedSize);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "SLFSHRD3");
  const uint64_t header_len = load_u64le(&bytes[shard::kHeaderRecordOffset + shard::kRecordLengthOffset]);
  EXPECT_EQ(header_len, shard::encode_header(c.header).size());
  EXPECT_EQ(load_u32le(&bytes[shard::kHeaderRecordOffset + shard::kRecordCrcOffset]),
            crc32c(&bytes[kPayload], size_t(header_len)));
  const uint8_t* h = &bytes[kPayload];
  EXPECT_EQ(h[shard::kHasTauOffset], 1);
  EXPECT_EQ(load_f64le(h + shard::kTauOffset), 2.5);
  EXPECT_EQ(load_f64le(h + shard::kAlphaOffset), 0.2);
  EXPECT_EQ(load_u32le(h + shard::kSourceFingerprintOffset), 0xA1B2C3D4u);
  for (size_t i = 0; i < shard::kCompressionCount; ++i) {
    EXPECT_EQ(h[shard::kCompressionOffset + i * shard::kCompressionEntrySize], 1);
    EXPECT_EQ(load_u32le(h + shard::kCompressionOffset + i * shard::kCompressionEntrySize + 1), 5u);
  }
  EXPECT_EQ(h[shard::kMeshEncodingOffset], uint8_t(MeshEncoding::kDraco) | shard::kMeshOmittedBit);
  EXPECT_EQ(load_u32le(h + shard::kUnitFrameUnitsOffset), 4u);
  EXPECT_EQ(load_u32le(h + shard::kShardIndexOffset), 1u);
  EXPECT_EQ(load_u32le(h + shard::kShardCountOffset), 2u);
  EXPECT_EQ(load_u64le(h + shard::kGroupCountOffset), c.header.group_count);
  EXPECT_EQ(load_u64le(h + shard::kFirstGroupOffset), c.header.first_group);
  EXPECT_EQ(load_u64le(h + shard::kEndGroupOffset), c.header.end_group);
  EXPECT_EQ(load_u32le(h + shard::kMetadataCountOffset), 2u);
  // The proxy record follows, empty here.
  EXPECT_EQ(load_u64le(&bytes[kPayload + header_len]), 0u);
}

TEST(Shard, RoundTrips) {
  ShardCase c = make_case();
  const std::vector<uint8_t> proxy = {1, 2, 3, 4, 5};
  auto r = shard::Reader::Open(write_case(c, "b.shard", proxy));
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  const shard::Header& h = r->header();
  EXPECT_EQ(h.description.vertex_count, c.header.description.vertex_count);
  EXPECT_EQ(h.description.centre, c.header.description.centre);
  EXPECT_EQ(h.tau, c.header.tau);
  EXPECT_EQ(h.alpha, c.header.alpha);
  EXPECT_EQ(h.source_fingerprint, c.header.source_fingerprint);
  EXPECT_EQ(h.writer.proxy.level, 5);
  EXPECT_FALSE(h.writer.store_generated_mesh);
  EXPECT_EQ(h.writer.unit_frame_units, 4u);
  EXPECT_EQ(h.metadata, c.header.metadata);
  EXPECT_EQ(r->header_bytes(), shard::encode_header(c.header));
  EXPECT_EQ(r->proxy_chunk(), proxy);
  for (uint64_t g = h.first_group; g < h.end_group; ++g) {
    auto group = r->next_group(g);
    ASSERT_TRUE(group.ok()) << group.status().to_string();
    EXPECT_EQ(shard::encode_group(*group), shard::encode_group(c.groups[size_t(g - h.first_group)]));
  }
  auto cov = r->coverage();
  ASSERT_TRUE(cov.ok()) << cov.status().to_string();
  EXPECT_EQ(cov->rays, 1000u);
  EXPECT_EQ(cov->covered, 420u);
  EXPECT_EQ(cov->part_names, c.coverage.part_names);
  EXPECT_EQ(cov->part_covered, c.coverage.part_covered);

  // One conversion: equal headers but for the shard's name.
  EXPECT_TRUE(shard::same_conversion(shard::encode_header(make_case(0, 2).header), r->header_bytes()));
  ShardCase other = make_case();
  other.header.alpha = 0.3;
  EXPECT_FALSE(shard::same_conversion(shard::encode_header(other.header), r->header_bytes()));
}

// Rewrites the header payload of a shard file (its CRC too, so only the lie is left).
std::string with_header(const std::string& good, const std::vector<uint8_t>& payload, const std::string& name) {
  auto bytes = read_bytes(good);
  const uint64_t old_len = load_u64le(&bytes[shard::kHeaderRecordOffset]);
  std::vector<uint8_t> out(bytes.begin(), bytes.begin() + shard::kHeaderRecordOffset);
  uint8_t head[shard::kRecordHeadSize];
  store_u64le(head, payload.size());
  store_u32le(head + 8, crc32c(payload.data(), payload.size()));
  out.insert(out.end(), head, head + sizeof head);
  out.insert(out.end(), payload.begin(), payload.end());
  out.insert(out.end(), bytes.begin() + ptrdiff_t(kPayload + old_len), bytes.end());
  std::string path = temp_path(name).string();
  write_bytes(path, out);
  return path;
}

void expect_refused(const std::string& path, ErrorCode code, const std::vector<std::string>& words) {
  auto r = shard::Reader::Open(path);
  ASSERT_FALSE(r.ok()) << path;
  EXPECT_EQ(r.status().code(), code) << r.status().to_string();
  EXPECT_NE(r.status().message().find("'" + path + "'"), std::string::npos) << r.status().to_string();
  for (const auto& w : words) EXPECT_NE(r.status().message().find(w), std::string::npos) << w << " in " << r.status().to_string();
}

TEST(Shard, HostileHeadersNameFileFieldAndOffset) {
  ShardCase c = make_case();
  const std::string good = write_case(c, "good.shard");
  const auto header = shard::encode_header(c.header);

  // Cut inside the fixed part: the field it cuts and where.
  auto cut = header;
  cut.resize(shard::kShardCountOffset + 2);
  expect_refused(with_header(good, cut, "cut.shard"), ErrorCode::kTruncated,
                 {"shard count", "offset " + std::to_string(kPayload + shard::kShardCountOffset + 2)});
  cut.resize(3);
  expect_refused(with_header(good, cut, "cut3.shard"), ErrorCode::kTruncated, {"field description", "offset 23"});

  // A shard index past the count.
  auto lie = header;
  store_u32le(&lie[shard::kShardIndexOffset], 7);
  expect_refused(with_header(good, lie, "index.shard"), ErrorCode::kFormatError,
                 {"shard index", "offset " + std::to_string(kPayload + shard::kShardIndexOffset), "7/2"});
  // A group range that is not this shard's.
  lie = header;
  store_u64le(&lie[shard::kEndGroupOffset], c.header.end_group + 1);
  expect_refused(with_header(good, lie, "range.shard"), ErrorCode::kFormatError,
                 {"first group", "offset " + std::to_string(kPayload + shard::kFirstGroupOffset), "does not match"});
  // Flags that are not flags, an unknown mesh encoding.
  lie = header;
  lie[shard::kHasTauOffset] = 2;
  expect_refused(with_header(good, lie, "tau.shard"), ErrorCode::kFormatError,
                 {"tau flag", "offset " + std::to_string(kPayload + shard::kHasTauOffset)});
  lie = header;
  lie[shard::kMeshEncodingOffset] = 9;
  expect_refused(with_header(good, lie, "mesh.shard"), ErrorCode::kFormatError,
                 {"mesh encoding", "offset " + std::to_string(kPayload + shard::kMeshEncodingOffset)});
  // A description the writer would refuse.
  lie = header;
  store_u64le(&lie[shard::kDescriptionOffset + shard::kDescriptionBytes], 5);  // vertex count
  expect_refused(with_header(good, lie, "desc.shard"), ErrorCode::kFormatError, {"field description", "offset 20"});
  // More metadata entries than bytes, and an entry whose length lies.
  lie = header;
  store_u32le(&lie[shard::kMetadataCountOffset], 1000000);
  expect_refused(with_header(good, lie, "count.shard"), ErrorCode::kTruncated,
                 {"metadata entry 2 of 1000000", "offset " + std::to_string(kPayload + header.size())});
  lie = header;
  store_u32le(&lie[shard::kHeaderFixedSize], 0xFFFFFFF0u);
  expect_refused(with_header(good, lie, "key.shard"), ErrorCode::kTruncated,
                 {"metadata entry 0 of 2", "offset " + std::to_string(kPayload + shard::kHeaderFixedSize)});
  // Bytes after the last entry.
  lie = header;
  lie.push_back(0);
  expect_refused(with_header(good, lie, "tail.shard"), ErrorCode::kFormatError, {"1 bytes after the last entry"});
}

TEST(Shard, HostileRecordsAreRefusedBeforeAllocating) {
  ShardCase c = make_case();
  const std::string good = write_case(c, "good.shard");
  auto bytes = read_bytes(good);

  auto damaged = bytes;
  damaged[0] = 'X';
  write_bytes(good + ".magic", damaged);
  expect_refused(good + ".magic", ErrorCode::kFormatError, {"bad signature at offset 0"});

  // A header record longer than the file (and than any header may be).
  damaged = bytes;
  store_u64le(&damaged[shard::kHeaderRecordOffset], uint64_t(1) << 40);
  write_bytes(good + ".len", damaged);
  expect_refused(good + ".len", ErrorCode::kFormatError, {"header record at offset 8", "impossible length"});

  damaged = bytes;
  damaged[kPayload + shard::kAlphaOffset] ^= 0x01;
  write_bytes(good + ".crc", damaged);
  expect_refused(good + ".crc", ErrorCode::kChecksumMismatch, {"header record at offset 8"});

  damaged.assign(bytes.begin(), bytes.begin() + 14);
  write_bytes(good + ".short", damaged);
  expect_refused(good + ".short", ErrorCode::kTruncated, {"header record at offset 8", "truncated"});

  // Cut inside the last group: the header opens, the group read fails, nothing past it is read.
  damaged.assign(bytes.begin(), bytes.end() - 100);
  write_bytes(good + ".groups", damaged);
  auto r = shard::Reader::Open(good + ".groups");
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  Status last = Status::Ok();
  for (uint64_t g = r->header().first_group; g < r->header().end_group && last.ok(); ++g)
    last = r->next_group(g).status();
  if (last.ok()) last = r->coverage().status();
  ASSERT_FALSE(last.ok());
  EXPECT_NE(last.message().find("'" + good + ".groups'"), std::string::npos) << last.to_string();
  EXPECT_NE(last.message().find("at offset"), std::string::npos) << last.to_string();

  // Trailing bytes after the coverage record.
  damaged = bytes;
  damaged.push_back(0);
  write_bytes(good + ".tail", damaged);
  r = shard::Reader::Open(good + ".tail");
  ASSERT_TRUE(r.ok());
  for (uint64_t g = r->header().first_group; g < r->header().end_group; ++g) ASSERT_TRUE(r->next_group(g).ok());
  auto cov = r->coverage();
  ASSERT_FALSE(cov.ok());
  EXPECT_NE(cov.status().message().find("trailing bytes"), std::string::npos) << cov.status().to_string();
}

}  // namespace
}  // namespace slf
