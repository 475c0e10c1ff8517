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

// The chunk table of a whole file, through the parsers a reader uses.
StatusOr<std::vector<ChunkEntry>> table_of(const std::vector<uint8_t>& bytes) {
  SLF_ASSIGN_OR_RETURN(Header h, parse_header(bytes, bytes.size()));
  return parse_chunk_table(
      std::span<const uint8_t>(bytes.data() + h.table_offset, h.chunk_count * kChunkEntrySize), h);
}

std::vector<std::string> types_of(const std::vector<ChunkEntry>& table) {
  std::vector<std::string> order;
  for (const auto& e : table) order.push_back(type_name(e.type));
  return order;
}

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

  Limits few;
  few.max_metadata_entries = 2;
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
  Limits tight;
  tight.max_vertices = 10;
  EXPECT_EQ(decode_mesh_chunk(*raw, sphere->vertices.size(), tight).status().code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(decode_mesh_chunk(*raw, sphere->vertices.size() + 1, {}).status().code(), ErrorCode::kFormatError);
}

TEST(ProxyChunk, RawAndDracoDecodeIdenticallyAndKeepTheOrigin) {
  const TriangleMesh proxy = testing::test_proxy({1e6, -2.5, 3.0}, 40.0);
  std::vector<std::vector<std::array<uint32_t, 3>>> triangles;
  for (MeshEncoding encoding : {MeshEncoding::kRaw, MeshEncoding::kDraco}) {
    auto bytes = encode_proxy_chunk(proxy, ProxyOrigin::kPhotoConsistentHull, encoding);
    ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
    EXPECT_EQ((*bytes)[0], uint8_t(encoding));
    EXPECT_EQ((*bytes)[1], 2);
    auto counts = parse_proxy_head(*bytes, {});
    ASSERT_TRUE(counts.ok()) << counts.status().to_string();
    EXPECT_EQ(counts->vertices, proxy.vertices.size());
    EXPECT_EQ(counts->triangles, proxy.triangles.size());
    auto back = decode_proxy_chunk(*bytes, {});
    ASSERT_TRUE(back.ok()) << back.status().to_string();
    EXPECT_EQ(back->origin, ProxyOrigin::kPhotoConsistentHull);
    EXPECT_EQ(back->encoding, encoding);
    ASSERT_EQ(back->mesh.vertices.size(), proxy.vertices.size());
    for (size_t i = 0; i < proxy.vertices.size(); ++i)  // in order, exactly the f32 values
      for (int k = 0; k < 3; ++k) EXPECT_EQ(back->mesh.vertices[i][k], double(float(proxy.vertices[i][k])));
    auto canonical = proxy.triangles;
    canonicalise_triangles(canonical);
    EXPECT_EQ(back->mesh.triangles, canonical);
    triangles.push_back(back->mesh.triangles);
  }
  EXPECT_EQ(triangles[0], triangles[1]);
}

TEST(ProxyChunk, WriterSideChecksRefuseWhatTheSpecForbids) {
  const TriangleMesh good = testing::test_proxy({0, 0, 0}, 1.0);
  EXPECT_TRUE(check_proxy_mesh(good).ok());
  const auto refused = [](const TriangleMesh& m, const char* why) {
    const Status s = check_proxy_mesh(m);
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << why;
    EXPECT_NE(s.message().find("depth proxy"), std::string::npos) << s.to_string();
    EXPECT_EQ(encode_proxy_chunk(m, ProxyOrigin::kUser, MeshEncoding::kRaw).status().code(),
              ErrorCode::kInvalidArgument)
        << why;
  };
  TriangleMesh m = good;
  m.vertices.resize(2);
  m.triangles = {{0, 1, 0}};
  refused(m, "two vertices");
  m = good;
  m.triangles.clear();
  refused(m, "no triangle");
  m = good;
  m.triangles[3][1] = uint32_t(m.vertices.size());
  refused(m, "index past the vertices");
  m = good;
  m.triangles[2][2] = m.triangles[2][0];
  refused(m, "repeated index");
  m = good;
  m.vertices[4].y = std::nan("");
  refused(m, "NaN");
  m = good;
  m.vertices[4].z = -2e15;
  refused(m, "beyond 1e15");
  m = good;
  m.vertices[4].x = 1e300;  // finite as f64, infinite as f32
  refused(m, "infinite as f32");
  m = good;
  m.vertices[4] = {1e15, -1e15, 0};  // the bound itself (as f32: just below 1e15)
  EXPECT_TRUE(check_proxy_mesh(m).ok());
  EXPECT_EQ(encode_proxy_chunk(good, ProxyOrigin(5), MeshEncoding::kRaw).status().code(), ErrorCode::kInvalidArgument);
}

TEST(ProxyChunk, DecoderRefusesDamagedHeadsAndPayloads) {
  const TriangleMesh proxy = testing::test_proxy({0, 0, 0}, 1.0);
  const std::vector<uint8_t> good = *encode_proxy_chunk(proxy, ProxyOrigin::kVisualHull, MeshEncoding::kRaw);
  const uint64_t v = proxy.vertices.size();
  const auto code_of = [](const std::vector<uint8_t>& b, const Limits& l = {}) {
    return decode_proxy_chunk(b, l).status().code();
  };
  const auto patched = [&](size_t at, uint8_t value) {
    auto b = good;
    b[at] = value;
    return b;
  };
  EXPECT_EQ(code_of(std::vector<uint8_t>(good.begin(), good.begin() + 20)), ErrorCode::kFormatError);
  EXPECT_EQ(code_of(patched(0, 2)), ErrorCode::kFormatError);   // encoding
  EXPECT_EQ(code_of(patched(1, 5)), ErrorCode::kFormatError);   // origin
  EXPECT_EQ(code_of(patched(7, 1)), ErrorCode::kFormatError);   // reserved
  EXPECT_EQ(code_of(patched(8, 2)), ErrorCode::kFormatError);   // V = 2
  auto no_triangles = good;
  store_u64le(&no_triangles[16], 0);
  EXPECT_EQ(code_of(no_triangles), ErrorCode::kFormatError);
  auto longer = good;
  longer.push_back(0);
  EXPECT_EQ(code_of(longer), ErrorCode::kFormatError);
  auto nan = good;
  store_u32le(&nan[24 + 12 * 3 + 4], 0x7FC00000u);
  const Status s = decode_proxy_chunk(nan, {}).status();
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("'prxy' byte " + std::to_string(24 + 12 * 3) + ": vertex 3"), std::string::npos)
      << s.to_string();
  auto index = good;
  store_u32le(&index[24 + 12 * v + 4], uint32_t(v));
  EXPECT_EQ(code_of(index), ErrorCode::kFormatError);
  Limits few;
  few.max_proxy_vertices = v - 1;
  EXPECT_EQ(code_of(good, few), ErrorCode::kLimitExceeded);
  EXPECT_EQ(parse_proxy_head(good, few).status().code(), ErrorCode::kLimitExceeded);
  few = {};
  few.max_proxy_triangles = proxy.triangles.size() - 1;
  EXPECT_EQ(code_of(good, few), ErrorCode::kLimitExceeded);
  // Limits the caller lifted entirely: 12 (V + T) overflows and is refused, not wrapped.
  Limits none;
  none.max_proxy_vertices = none.max_proxy_triangles = ~uint64_t(0);
  auto huge = good;
  store_u64le(&huge[8], ~uint64_t(0) / 6);
  EXPECT_EQ(code_of(huge, none), ErrorCode::kFormatError);
  // Byte 1 is the origin in prxy but reserved in PMSH.
  EXPECT_EQ(decode_mesh_chunk(good, v, {}).status().code(), ErrorCode::kFormatError);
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
  auto table = table_of(bytes);
  ASSERT_TRUE(table.ok()) << table.status().to_string();
  for (const auto& e : *table) {
    EXPECT_EQ(e.offset % 8, 0u);
    EXPECT_EQ(crc32c(bytes.data() + e.offset, e.stored_length), e.crc);
    for (uint64_t i = e.offset + e.stored_length; i < align_up(e.offset + e.stored_length, 8); ++i)
      EXPECT_EQ(bytes[i], 0) << "padding after " << type_name(e.type);
  }
  EXPECT_EQ(types_of(*table), (std::vector<std::string>{"UDAT", "UIDX", "CTAB", "PMSH", "FDSC", "meta"}));
  const auto& fdsc = (*table)[4];
  auto d = parse_field_description(std::span<const uint8_t>(bytes.data() + fdsc.offset, fdsc.raw_length), 0);
  ASSERT_TRUE(d.ok()) << d.status().to_string();
  EXPECT_EQ(d->vertex_count, 18u);
  EXPECT_EQ(d->unit_count, 3u);
  EXPECT_GT(d->stated_ratio, 1.0);
  EXPECT_GT(d->stated_alpha, 0.0);
  EXPECT_LE(d->stated_beta, 1.0);
}

TEST(Writer, ProxyComesAfterTheDescriptionOnlyWhenSet) {
  FieldParams p;
  p.writer.mesh_encoding = MeshEncoding::kRaw;
  const auto without = temp_path("no-proxy.slf"), with = temp_path("proxy.slf");
  write_field(without.string(), p);
  p.proxy = testing::test_proxy(p.centre, p.radius);
  p.proxy_origin = ProxyOrigin::kSceneSurface;
  write_field(with.string(), p);
  const auto a = read_bytes(without), b = read_bytes(with);
  auto ta = table_of(a), tb = table_of(b);
  ASSERT_TRUE(ta.ok() && tb.ok()) << ta.status().to_string() << tb.status().to_string();
  EXPECT_EQ(types_of(*ta), (std::vector<std::string>{"UDAT", "UIDX", "CTAB", "PMSH", "FDSC", "meta"}));
  const std::vector<ChunkEntry>& table = *tb;
  ASSERT_EQ(types_of(table), (std::vector<std::string>{"UDAT", "UIDX", "CTAB", "PMSH", "FDSC", "prxy", "meta"}));
  // Between the header and the proxy the bytes are the same: a proxy adds a chunk, nothing else.
  EXPECT_TRUE(std::equal(a.begin() + 64, a.begin() + long(table[5].offset), b.begin() + 64));
  const auto& prxy = table[5];
  auto proxy = decode_proxy_chunk(std::span<const uint8_t>(b.data() + prxy.offset, prxy.raw_length), {});
  ASSERT_TRUE(proxy.ok()) << proxy.status().to_string();
  EXPECT_EQ(proxy->origin, ProxyOrigin::kSceneSurface);
  EXPECT_EQ(proxy->mesh.vertices.size(), p.proxy->vertices.size());
  // all_zstd covers the proxy too.
  EXPECT_TRUE(WriterOptions::all_zstd(3).proxy.zstd);
}

TEST(Writer, SetProxyRefusesBadMeshesAndLateCalls) {
  FieldParams p;
  const auto ref = write_field("", p);
  const auto path = temp_path("proxy-bad.slf");
  auto w = FieldWriter::Create(path.string(), ref.desc, {});
  ASSERT_TRUE(w.ok());
  TriangleMesh bad = testing::test_proxy(p.centre, p.radius);
  bad.vertices[2].x = INFINITY;
  const Status s = (*w)->set_proxy(bad, ProxyOrigin::kUser);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(s.message().find(path.filename().string()), std::string::npos) << s.to_string();
  EXPECT_EQ((*w)->set_proxy(testing::test_proxy(p.centre, p.radius), ProxyOrigin(9)).code(),
            ErrorCode::kInvalidArgument);
  // A refused proxy leaves none: the file is written without a prxy chunk.
  for (const auto& g : ref.groups) ASSERT_TRUE((*w)->add_group(g).ok());
  ASSERT_TRUE((*w)->finish().ok());
  EXPECT_EQ((*w)->set_proxy(testing::test_proxy(p.centre, p.radius), ProxyOrigin::kUser).code(),
            ErrorCode::kInvalidArgument);
  const auto bytes = read_bytes(path);
  const auto loose = testing::take_apart(bytes);
  for (const auto& c : loose.chunks) EXPECT_NE(type_name(c.entry.type), "prxy");
}

TEST(ChunkTable, SecondProxyIsRefused) {
  FieldParams p;
  p.proxy = testing::test_proxy(p.centre, p.radius);
  const auto path = temp_path("two-proxies.slf");
  write_field(path.string(), p);
  testing::LooseFile f = testing::take_apart(read_bytes(path));
  f.chunks.push_back(*testing::find_chunk(f, kProxy));
  auto table = table_of(testing::assemble(f));
  EXPECT_EQ(table.status().code(), ErrorCode::kFormatError);
  EXPECT_NE(table.status().message().find("second 'prxy'"), std::string::npos) << table.status().to_string();
  EXPECT_TRUE(is_known_type(kProxy));
  EXPECT_FALSE(is_critical(kProxy));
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
