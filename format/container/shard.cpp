#include "format/container/shard.h"

#include <cstring>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"

namespace slf::shard {
namespace {

// The header's fixed fields in order, to name the one a short payload cuts.
struct FixedField {
  const char* name;
  size_t offset;
};
constexpr FixedField kFixedFields[] = {
    {"field description", kDescriptionOffset}, {"tau flag", kHasTauOffset},
    {"tau", kTauOffset},                       {"alpha", kAlphaOffset},
    {"source fingerprint", kSourceFingerprintOffset}, {"compression", kCompressionOffset},
    {"mesh encoding", kMeshEncodingOffset},    {"unit frame units", kUnitFrameUnitsOffset},
    {"shard index", kShardIndexOffset},        {"shard count", kShardCountOffset},
    {"group count", kGroupCountOffset},        {"first group", kFirstGroupOffset},
    {"end group", kEndGroupOffset},            {"metadata count", kMetadataCountOffset},
};

const char* field_at(size_t offset) {
  const char* name = kFixedFields[0].name;
  for (const auto& f : kFixedFields)
    if (f.offset <= offset) name = f.name;
  return name;
}

void put_string(ByteWriter& w, const std::string& s) {
  w.u32(uint32_t(s.size()));
  w.append(s.data(), s.size());
}

// A length-prefixed string at r's position; false (and r not ok) if it does not fit.
bool get_string(ByteReader& r, std::string* s) {
  uint32_t n = r.u32();
  const uint8_t* p = r.bytes(n);
  if (!r.ok()) return false;
  s->assign(reinterpret_cast<const char*>(p), n);
  return true;
}

void put_description(ByteWriter& w, const FieldDescription& d) {
  for (uint8_t b : {uint8_t(d.positional_kind), uint8_t(d.positional_base), uint8_t(d.positional_level),
                    uint8_t(d.directional_level), uint8_t(d.directional_map), uint8_t(d.unit_placement),
                    uint8_t(d.group_size), uint8_t(d.vq), uint8_t(d.channels), uint8_t(d.colour_space),
                    uint8_t(d.alpha_mode)})
    w.u8(b);
  w.u64(d.vertex_count);
  for (int i = 0; i < 3; ++i) w.f64(d.centre[i]);
  w.f64(d.radius);
  for (double m : d.world_transform) w.f64(m);
}

FieldDescription get_description(ByteReader& r) {
  FieldDescription d;
  d.positional_kind = PositionalKind(r.u8());
  d.positional_base = PositionalBase(r.u8());
  d.positional_level = r.u8();
  d.directional_level = r.u8();
  d.directional_map = DirectionalMap(r.u8());
  d.unit_placement = r.u8();
  d.group_size = r.u8();
  d.vq = r.u8() != 0;
  d.channels = r.u8();
  d.colour_space = ColourSpace(r.u8());
  d.alpha_mode = AlphaMode(r.u8());
  d.vertex_count = r.u64();
  for (int i = 0; i < 3; ++i) d.centre[i] = r.f64();
  d.radius = r.f64();
  for (double& m : d.world_transform) m = r.f64();
  return d;
}

ChunkCompression* compression_slot(WriterOptions& w, size_t i) {
  ChunkCompression* slots[kCompressionCount] = {&w.units, &w.index, &w.tables, &w.mesh, &w.metadata, &w.proxy};
  return slots[i];
}

}  // namespace

uint64_t first_group_of(uint64_t groups, uint32_t index, uint32_t count) {
  return groups * uint64_t(index) / uint64_t(count);
}

std::vector<uint8_t> encode_header(const Header& h) {
  ByteWriter w;
  put_description(w, h.description);
  w.u8(h.tau ? 1 : 0);
  w.f64(h.tau.value_or(0.0));
  w.f64(h.alpha);
  w.u32(h.source_fingerprint);
  WriterOptions writer = h.writer;
  for (size_t i = 0; i < kCompressionCount; ++i) {
    const ChunkCompression& c = *compression_slot(writer, i);
    w.u8(c.zstd ? 1 : 0);
    w.u32(uint32_t(int32_t(c.level)));
  }
  w.u8(uint8_t(uint8_t(h.writer.mesh_encoding) | (h.writer.store_generated_mesh ? 0 : kMeshOmittedBit)));
  w.u32(h.writer.unit_frame_units);
  w.u32(h.shard_index);
  w.u32(h.shard_count);
  w.u64(h.group_count);
  w.u64(h.first_group);
  w.u64(h.end_group);
  w.u32(uint32_t(h.metadata.size()));
  for (const auto& [k, v] : h.metadata) {
    put_string(w, k);
    put_string(w, v);
  }
  return std::move(w.bytes());
}

StatusOr<Header> decode_header(const std::vector<uint8_t>& payload, const std::string& where, uint64_t file_offset) {
  auto at = [&](size_t offset) { return " at offset " + std::to_string(file_offset + offset); };
  auto bad = [&](const char* field, size_t offset, const std::string& m) {
    return FormatError(where + ": " + field + at(offset) + ": " + m);
  };
  if (payload.size() < kHeaderFixedSize)
    return Truncated(where + ": " + field_at(payload.size()) + at(payload.size()) + ": the header is " +
                     std::to_string(payload.size()) + " bytes, its fixed part " + std::to_string(kHeaderFixedSize));
  ByteReader r(payload.data(), payload.size());
  Header h;
  h.description = get_description(r);
  Status valid = validate_description(h.description);
  if (!valid.ok()) return bad("field description", kDescriptionOffset, valid.message());
  const uint8_t has_tau = r.u8();
  if (has_tau > 1) return bad("tau flag", kHasTauOffset, std::to_string(has_tau) + " is not 0 or 1");
  const double tau = r.f64();
  if (has_tau) h.tau = tau;
  h.alpha = r.f64();
  h.source_fingerprint = r.u32();
  for (size_t i = 0; i < kCompressionCount; ++i) {
    ChunkCompression* c = compression_slot(h.writer, i);
    const uint8_t zstd = r.u8();
    if (zstd > 1)
      return bad("compression", kCompressionOffset + i * kCompressionEntrySize, std::to_string(zstd) + " is not 0 or 1");
    c->zstd = zstd != 0;
    c->level = int32_t(r.u32());
  }
  const uint8_t mesh_byte = r.u8();
  const uint8_t mesh_encoding = mesh_byte & uint8_t(~kMeshOmittedBit);
  if (mesh_encoding > uint8_t(MeshEncoding::kDraco))
    return bad("mesh encoding", kMeshEncodingOffset, "unknown encoding " + std::to_string(mesh_encoding));
  h.writer.mesh_encoding = MeshEncoding(mesh_encoding);
  h.writer.store_generated_mesh = (mesh_byte & kMeshOmittedBit) == 0;
  h.writer.unit_frame_units = r.u32();
  h.shard_index = r.u32();
  h.shard_count = r.u32();
  h.group_count = r.u64();
  h.first_group = r.u64();
  h.end_group = r.u64();
  if (h.shard_count < 1 || h.shard_index >= h.shard_count)
    return bad("shard index", kShardIndexOffset,
               "shard " + std::to_string(h.shard_index) + "/" + std::to_string(h.shard_count) + " is not k/N with k < N");
  if (h.first_group != first_group_of(h.group_count, h.shard_index, h.shard_count) ||
      h.end_group != first_group_of(h.group_count, h.shard_index + 1, h.shard_count))
    return bad("first group", kFirstGroupOffset,
               "group range [" + std::to_string(h.first_group) + ", " + std::to_string(h.end_group) +
                   ") does not match shard " + std::to_string(h.shard_index) + "/" + std::to_string(h.shard_count) +
                   " of " + std::to_string(h.group_count) + " groups");
  const uint32_t entries = r.u32();
  for (uint32_t i = 0; i < entries; ++i) {
    const size_t entry = r.pos();
    std::string k, v;
    if (!get_string(r, &k) || !get_string(r, &v))
      return Truncated(where + ": metadata entry " + std::to_string(i) + " of " + std::to_string(entries) + at(entry) +
                       " runs past the header's end" + at(payload.size()));
    h.metadata.emplace_back(std::move(k), std::move(v));
  }
  if (r.remaining() != 0)
    return bad("metadata", r.pos(), std::to_string(r.remaining()) + " bytes after the last entry");
  return h;
}

bool same_conversion(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size() || a.size() < kHeaderFixedSize) return false;
  return std::equal(a.begin(), a.begin() + kConversionSize, b.begin()) &&
         std::equal(a.begin() + kMetadataCountOffset, a.end(), b.begin() + kMetadataCountOffset);
}

std::vector<uint8_t> encode_group(const EncodedGroup& g) {
  ByteWriter w;
  w.u32(uint32_t(g.units.size()));
  w.u8(g.table ? 1 : 0);
  if (g.table) {
    w.u16(uint16_t(g.table->entries));
    w.u8(uint8_t(g.table->channels));
    w.u32(uint32_t(g.table->data.size()));
    w.append(g.table->data.data(), g.table->data.size());
  }
  for (const auto& u : g.units) {
    w.u16(u.nonnull_subblocks);
    w.u32(u.coefficient_count);
    w.append(u.tags.data(), u.tags.size());
    w.u32(uint32_t(u.flags.size()));
    w.append(u.flags.data(), u.flags.size());
    w.u32(uint32_t(u.offsets.size()));
    for (uint16_t o : u.offsets) w.u16(o);
    w.u32(uint32_t(u.stream.size()));
    w.append(u.stream.data(), u.stream.size());
  }
  return std::move(w.bytes());
}

StatusOr<EncodedGroup> decode_group(const std::vector<uint8_t>& bytes, const std::string& where) {
  ByteReader r(bytes.data(), bytes.size());
  auto bad = [&](const std::string& m) { return FormatError(where + ": " + m); };
  EncodedGroup g;
  uint32_t n = r.u32();
  if (!r.ok() || n < 1 || n > 8) return bad("group has " + std::to_string(n) + " units (1..8)");
  uint8_t has_table = r.u8();
  if (has_table > 1) return bad("bad colour-table flag");
  if (has_table) {
    ColourTable t;
    t.entries = r.u16();
    t.channels = r.u8();
    uint32_t len = r.u32();
    if (!r.ok() || (t.channels != 3 && t.channels != 4) || t.entries < 1 || t.entries > kColourTableEntries ||
        len != uint32_t(t.entries * t.channels) || len > r.remaining())
      return bad("malformed colour table");
    const uint8_t* p = r.bytes(len);
    t.data.assign(p, p + len);
    g.table = std::move(t);
  }
  for (uint32_t i = 0; i < n; ++i) {
    EncodedUnit u;
    u.nonnull_subblocks = r.u16();
    u.coefficient_count = r.u32();
    const uint8_t* tags = r.bytes(kSubblockCount);
    uint32_t nf = r.u32();
    if (!r.ok() || !tags || nf > 8 * kSubblockCount || nf > r.remaining()) return bad("malformed unit " + std::to_string(i));
    std::memcpy(u.tags.data(), tags, kSubblockCount);
    const uint8_t* flags = r.bytes(nf);
    u.flags.assign(flags, flags + nf);
    uint32_t no = r.u32();
    if (!r.ok() || no > kSubblockCount || uint64_t(no) * 2 > r.remaining()) return bad("malformed unit " + std::to_string(i));
    u.offsets.resize(no);
    for (auto& o : u.offsets) o = r.u16();
    uint32_t ns = r.u32();
    if (!r.ok() || ns > uint32_t(kUnitPixels) * 4 || ns > r.remaining()) return bad("malformed unit " + std::to_string(i));
    const uint8_t* stream = r.bytes(ns);
    u.stream.assign(stream, stream + ns);
    g.units.push_back(std::move(u));
  }
  if (!r.ok() || r.remaining() != 0) return bad("group record has trailing or missing bytes");
  return g;
}

std::vector<uint8_t> encode_coverage(const Coverage& c) {
  ByteWriter w;
  w.u64(c.rays);
  w.u64(c.covered);
  w.u32(uint32_t(c.part_names.size()));
  for (size_t i = 0; i < c.part_names.size(); ++i) {
    put_string(w, c.part_names[i]);
    w.u64(c.part_covered[i]);
  }
  return std::move(w.bytes());
}

StatusOr<Coverage> decode_coverage(const std::vector<uint8_t>& bytes, const std::string& where) {
  ByteReader r(bytes.data(), bytes.size());
  Coverage c;
  c.rays = r.u64();
  c.covered = r.u64();
  uint32_t parts = r.u32();
  if (!r.ok() || parts > kMaxCoverageParts) return FormatError(where + ": malformed coverage record");
  for (uint32_t i = 0; i < parts; ++i) {
    std::string name;
    if (!get_string(r, &name)) return FormatError(where + ": malformed coverage record");
    c.part_names.push_back(std::move(name));
    c.part_covered.push_back(r.u64());
  }
  if (!r.ok() || r.remaining() != 0) return FormatError(where + ": malformed coverage record");
  return c;
}

StatusOr<std::unique_ptr<Writer>> Writer::Create(const std::string& path, const Header& header,
                                                 const std::vector<uint8_t>& proxy_chunk) {
  std::unique_ptr<Writer> s(new Writer());
  SLF_ASSIGN_OR_RETURN(s->file_, AtomicFile::Create(path));
  SLF_RETURN_IF_ERROR(s->file_->write(kMagic.data(), kMagicSize));
  SLF_RETURN_IF_ERROR(s->write_record(encode_header(header)));
  SLF_RETURN_IF_ERROR(s->write_record(proxy_chunk));
  return s;
}

Status Writer::write_record(const std::vector<uint8_t>& payload) {
  uint8_t head[kRecordHeadSize];
  store_u64le(head + kRecordLengthOffset, payload.size());
  store_u32le(head + kRecordCrcOffset, crc32c(payload.data(), payload.size()));
  SLF_RETURN_IF_ERROR(file_->write(head, sizeof head));
  return file_->write(payload.data(), payload.size());
}

Status Writer::add_group(const EncodedGroup& g) { return write_record(encode_group(g)); }

Status Writer::finish(const Coverage& coverage) {
  SLF_RETURN_IF_ERROR(write_record(encode_coverage(coverage)));
  return file_->commit();
}

StatusOr<Reader> Reader::Open(const std::string& path) {
  Reader r;
  r.path_ = path;
  SLF_ASSIGN_OR_RETURN(r.file_, RandomAccessFile::Open(path, RandomAccessFile::Mode::kPread));
  uint8_t magic[kMagicSize];
  Status st = r.file_->read(0, kMagicSize, magic);
  if (!st.ok() || std::memcmp(magic, kMagic.data(), kMagicSize) != 0)
    return FormatError("'" + path + "': not an slf shard file (bad signature at offset 0)");
  r.pos_ = kHeaderRecordOffset;
  SLF_ASSIGN_OR_RETURN(r.header_bytes_, r.record("header", kMaxRecordBytes));
  SLF_ASSIGN_OR_RETURN(r.header_, decode_header(r.header_bytes_, "'" + path + "': header record",
                                                kHeaderRecordOffset + kRecordHeadSize));
  SLF_ASSIGN_OR_RETURN(r.proxy_, r.record("proxy", kMaxProxyRecordBytes));
  return r;
}

StatusOr<std::vector<uint8_t>> Reader::record(const char* what, uint64_t max_bytes) {
  uint8_t head[kRecordHeadSize];
  if (!file_->read(pos_, kRecordHeadSize, head).ok())
    return Truncated("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) + " is truncated");
  uint64_t n = load_u64le(head + kRecordLengthOffset);
  if (n > max_bytes || !range_within(pos_ + kRecordHeadSize, n, file_->size()))
    return FormatError("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) +
                       " has an impossible length " + std::to_string(n));
  std::vector<uint8_t> payload(n);
  SLF_RETURN_IF_ERROR(file_->read(pos_ + kRecordHeadSize, n, payload.data()));
  if (crc32c(payload.data(), n) != load_u32le(head + kRecordCrcOffset))
    return ChecksumMismatch("'" + path_ + "': " + what + " record at offset " + std::to_string(pos_) +
                            ": CRC-32C mismatch");
  pos_ += kRecordHeadSize + n;
  return payload;
}

StatusOr<EncodedGroup> Reader::next_group(uint64_t g) {
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, record("group", kMaxRecordBytes));
  return decode_group(bytes, "'" + path_ + "' group " + std::to_string(g));
}

StatusOr<Coverage> Reader::coverage() {
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, record("coverage", kMaxRecordBytes));
  SLF_ASSIGN_OR_RETURN(Coverage c, decode_coverage(bytes, "'" + path_ + "'"));
  if (pos_ != file_->size()) return FormatError("'" + path_ + "': trailing bytes after the coverage record");
  return c;
}

}  // namespace slf::shard
