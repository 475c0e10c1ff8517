#include <gtest/gtest.h>

#include <zstd.h>

#include "format/container/chunk_io.h"
#include "format/container/chunks.h"
#include "format/container/field_writer.h"
#include "format/container/mesh_chunk.h"
#include "format/core/crc32c.h"
#include "tests/container/field_fixture.h"
#include "tests/container/file_surgery.h"

namespace slf {
namespace {

using namespace container;
using testing::FieldParams;
using testing::read_bytes;
using testing::temp_path;
using testing::write_field;

TEST(Crc32c, CheckValueFromTheSpec) { EXPECT_EQ(crc32c("123456789", 9), 0xE3069283u); }

TEST(Header, RoundTripsAndChecksEachDamageSeparately) {
  Header h;
  h.file_size = 64 + 40;
  h.table_offset = 64;
  h.chunk_count = 1;
  h.table_crc = 0x1234;
  auto b = serialise_header(h);
  auto p = parse_header(b, h.file_size);
  ASSERT_TRUE(p.ok()) << p.status().to_string();
  EXPECT_EQ(p->table_offset, 64u);
  EXPECT_EQ(p->table_crc, 0x1234u);

  auto crlf = b;  // LF -> CRLF conversion shifts everything after byte 5
  crlf[6] = 0x0D;
  EXPECT_EQ(parse_header(crlf, h.file_size).status().code(), ErrorCode::kFormatError);
  EXPECT_NE(parse_header(crlf, h.file_size).status().message().find("text mode"), std::string::npos);

  EXPECT_EQ(parse_header(std::span<const uint8_t>(b.data(), 20), 20).status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(parse_header(b, h.file_size - 8).status().code(), ErrorCode::kTruncated);
  EXPECT_EQ(parse_header(b, h.file_size + 8).status().code(), ErrorCode::kFormatError);

  auto flipped = b;
  flipped[33] ^= 1;
  EXPECT_EQ(parse_header(flipped, h.file_size).status().code(), ErrorCode::kChecksumMismatch);

  Header newer = h;
  newer.version_major = 2;
  auto nb = serialise_header(newer);
  auto r = parse_header(nb, h.file_size);
  EXPECT_EQ(r.status().code(), ErrorCode::kUnsupported);
  EXPECT_NE(r.status().message().find("newer major version 2"), std::string::npos);

  Header minor = h;
  minor.version_minor = 7;
  EXPECT_TRUE(parse_header(serialise_header(minor), h.file_size).ok());

  Header feature = h;
  feature.required_features = 4;
  EXPECT_EQ(parse_header(serialise_header(feature), h.file_size).status().code(), ErrorCode::kUnsupported);
  Header compatible = h;
  compatible.compatible_features = 4;
  EXPECT_TRUE(parse_header(serialise_header(compatible), h.file_size).ok());
}

TEST(Metadata, RoundTripAndRules) {
  std::map<std::string, std::string> m = {{"b", "2"}, {"a", "\xc3\xa9t\xc3\xa9"}, {"c", ""}};
  auto bytes = serialise_metadata(m);
  auto back = parse_metadata(bytes, {});
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  ASSERT_EQ(back->size(), 3u);
  EXPECT_EQ((*back)[0].first, "a");
  EXPECT_EQ((*back)[2].second, "");

  EXPECT_FALSE(validate_metadata_entry("", "x").ok());
  EXPECT_FALSE(validate_metadata_entry("k", std::string("a\0b", 3)).ok());
  EXPECT_FALSE(validate_metadata_entry("k", "\xc0\xaf").ok());      // overlong
  EXPECT_FALSE(validate_metadata_entry("k", "\xed\xa0\x80").ok());  // surrogate
  EXPECT_FALSE(validate_metadata_entry("k", "\xe2\x82").ok());      // cut short

  // Swap the two first records' keys to break the order.
  auto unsorted = serialise_metadata({{"a", "1"}, {"b", "2"}});
  std::swap(unsorted[16], unsorted[16 + 8 + 2]);
  EXPECT_EQ(parse_metadata(unsorted, {}).status().code(), ErrorCode::kFormatError);
  auto dup = serialise_metadata({{"a", "1"}, {"b", "1"}});
  dup[16 + 8 + 2] = 'a';
  EXPECT_EQ(parse_metadata(dup, {}).status().code(), ErrorCode::kFormatError);

  MetadataLimits few;
  few.max_entries = 2;
  EXPECT_EQ(parse_metadata(bytes, few).status().code(), ErrorCode::kLimitExceeded);
  auto huge = bytes;
  huge[0] = 0xFF;
  huge[1] = 0xFF;
  huge[2] = 0xFF;
  EXPECT_FALSE(parse_metadata(huge, {}).ok());
}

TEST(Zstd, DecodeIsExactAboutSizes) {
  std::vector<uint8_t> raw(10000);
  for (size_t i = 0; i < raw.size(); ++i) raw[i] = uint8_t(i * 7 % 13);
  std::vector<uint8_t> z(ZSTD_compressBound(raw.size()));
  z.resize(ZSTD_compress(z.data(), z.size(), raw.data(), raw.size(), 3));
  std::vector<uint8_t> out(raw.size());
  ASSERT_TRUE(zstd_decode_exact(z.data(), z.size(), out.data(), out.size()).ok());
  EXPECT_EQ(out, raw);
  std::vector<uint8_t> small(raw.size() - 1);
  EXPECT_FALSE(zstd_decode_exact(z.data(), z.size(), small.data(), small.size()).ok());
  auto trailing = z;
  trailing.push_back(0);
  EXPECT_FALSE(zstd_decode_exact(trailing.data(), trailing.size(), out.data(), out.size()).ok());
  EXPECT_FALSE(zstd_decode_exact(z.data(), z.size() - 3, out.data(), out.size()).ok());
}

TEST(MeshChunk, RawAndDracoDecodeIdentically) {
  auto sphere = make_positional_sphere(PositionalBase::kIcosahedron, 2);
  ASSERT_TRUE(sphere.ok());
  auto raw = encode_mesh_chunk(*sphere, MeshEncoding::kRaw);
  auto draco = encode_mesh_chunk(*sphere, MeshEncoding::kDraco);
  ASSERT_TRUE(raw.ok() && draco.ok()) << draco.status().to_string();
  auto a = decode_mesh_chunk(*raw, sphere->vertices.size(), {});
  auto b = decode_mesh_chunk(*draco, sphere->vertices.size(), {});
  ASSERT_TRUE(a.ok()) << a.status().to_string();
  ASSERT_TRUE(b.ok()) << b.status().to_string();
  EXPECT_EQ(a->vertices, b->vertices);
  EXPECT_EQ(a->triangles, b->triangles);
  for (size_t i = 0; i < a->vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a->vertices[i][k], double(float(sphere->vertices[i][k])));
  MeshChunkLimits tight;
  tight.max_vertices = 10;
  EXPECT_EQ(decode_mesh_chunk(*raw, sphere->vertices.size(), tight).status().code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(decode_mesh_chunk(*raw, sphere->vertices.size() + 1, {}).status().code(), ErrorCode::kFormatError);
}

TEST(Writer, ByteIdenticalAcrossRuns) {
  for (bool zstd : {false, true}) {
    FieldParams p;
    if (zstd) p.writer = WriterOptions::all_zstd(5);
    const auto a = temp_path("a.slf"), b = temp_path("b.slf");
    write_field(a.string(), p);
    write_field(b.string(), p);
    const auto ba = read_bytes(a), bb = read_bytes(b);
    ASSERT_GT(ba.size(), 64u);
    EXPECT_EQ(ba, bb) << "zstd " << zstd;
  }
}

TEST(Writer, LayoutIsTheSpecsLayout) {
  FieldParams p;
  const auto path = temp_path("layout.slf");
  write_field(path.string(), p);
  const auto bytes = read_bytes(path);
  auto h = parse_header(bytes, bytes.size());
  ASSERT_TRUE(h.ok()) << h.status().to_string();
  auto table = parse_chunk_table(
      std::span<const uint8_t>(bytes.data() + h->table_offset, h->chunk_count * kChunkEntrySize), *h);
  ASSERT_TRUE(table.ok()) << table.status().to_string();
  std::vector<std::string> order;
  for (const auto& e : *table) {
    order.push_back(type_name(e.type));
    EXPECT_EQ(e.offset % 8, 0u);
    EXPECT_EQ(crc32c(bytes.data() + e.offset, e.stored_length), e.crc);
    for (uint64_t i = e.offset + e.stored_length; i < align_up(e.offset + e.stored_length, 8); ++i)
      EXPECT_EQ(bytes[i], 0) << "padding after " << type_name(e.type);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"UDAT", "UIDX", "CTAB", "PMSH", "FDSC", "meta"}));
  const auto& fdsc = (*table)[4];
  auto d = parse_field_description(std::span<const uint8_t>(bytes.data() + fdsc.offset, fdsc.raw_length), 0);
  ASSERT_TRUE(d.ok()) << d.status().to_string();
  EXPECT_EQ(d->vertex_count, 18u);
  EXPECT_EQ(d->unit_count, 3u);
  EXPECT_GT(d->stated_ratio, 1.0);
  EXPECT_GT(d->stated_alpha, 0.0);
  EXPECT_LE(d->stated_beta, 1.0);
}

TEST(Writer, AtomicAndRefusesBadInput) {
  FieldParams p;
  const auto path = temp_path("atomic.slf");
  const auto ref = write_field("", p);  // groups only
  {
    auto w = FieldWriter::Create(path.string(), ref.desc, {});
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->add_group(ref.groups[0]).ok());
    // Destroyed without finish: nothing at the path.
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  {
    auto w = FieldWriter::Create(path.string(), ref.desc, {});
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->add_group(ref.groups[0]).ok());
    EXPECT_EQ((*w)->finish().code(), ErrorCode::kInvalidArgument);  // a group is missing
  }
  EXPECT_FALSE(std::filesystem::exists(path));

  auto w = FieldWriter::Create(path.string(), ref.desc, {});
  ASSERT_TRUE(w.ok());
  EncodedGroup no_table = ref.groups[0];
  no_table.table.reset();
  EXPECT_FALSE((*w)->add_group(no_table).ok());
  EncodedGroup broken = ref.groups[0];
  broken.units[0].tags[0] = 200;
  EXPECT_FALSE((*w)->add_group(broken).ok());
  EXPECT_FALSE((*w)->set_metadata("", "x").ok());

  FieldDescription bad = ref.desc;
  bad.vertex_count = 17;
  EXPECT_EQ(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).status().code(), ErrorCode::kInvalidArgument);
  bad = ref.desc;
  bad.world_transform[12] = 1;
  EXPECT_EQ(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).status().code(), ErrorCode::kInvalidArgument);
  bad = ref.desc;
  bad.radius = std::nan("");
  EXPECT_EQ(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).status().code(), ErrorCode::kInvalidArgument);
  // Finite but outside the bounds that keep squared distances finite (spec/slf.md).
  for (double r : {1e300, 2e15, 1e-300, 1e-16}) {
    bad = ref.desc;
    bad.radius = r;
    const auto w = FieldWriter::Create(temp_path("x.slf").string(), bad, {});
    EXPECT_EQ(w.status().code(), ErrorCode::kInvalidArgument) << r;
    EXPECT_NE(w.status().message().find("radius"), std::string::npos) << w.status().to_string();
  }
  bad = ref.desc;
  bad.centre.y = -1e16;
  EXPECT_EQ(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).status().code(), ErrorCode::kInvalidArgument);
  bad = ref.desc;
  bad.world_transform[5] = 1e16;
  EXPECT_EQ(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).status().code(), ErrorCode::kInvalidArgument);
  bad = ref.desc;
  bad.radius = 1e15;  // the bounds themselves are allowed
  bad.centre = {-1e15, 1e15, 0};
  EXPECT_TRUE(FieldWriter::Create(temp_path("x.slf").string(), bad, {}).ok());
}

TEST(Writer, ShortGroupOnlyAtTheEnd) {
  FieldParams p;
  p.group_size = 2;
  const auto ref = write_field("", p);  // 3 units: groups of 2 and 1
  auto w = FieldWriter::Create(temp_path("short.slf").string(), ref.desc, {});
  ASSERT_TRUE(w.ok());
  EXPECT_EQ((*w)->add_group(ref.groups[1]).code(), ErrorCode::kInvalidArgument);  // 1 unit, not last
  ASSERT_TRUE((*w)->add_group(ref.groups[0]).ok());
  ASSERT_TRUE((*w)->add_group(ref.groups[1]).ok());
  EXPECT_FALSE((*w)->add_group(ref.groups[1]).ok());  // past the end
  EXPECT_TRUE((*w)->finish().ok());
}

}  // namespace
}  // namespace slf
