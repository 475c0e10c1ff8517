#include "format/container/chunks.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "format/codec/unit_layout.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"

namespace slf::container {

bool is_known_type(const ChunkType& t) {
  for (const ChunkType& k :
       {kUnitData, kUnitIndex, kColourTables, kPositionalMesh, kFieldDesc, kMetadata, kProxy, kUnitFrames})
    if (k == t) return true;
  return false;
}

const char* coding_name(ChunkCoding c) {
  switch (c) {
    case ChunkCoding::kNone: return "none";
    case ChunkCoding::kZstd: return "zstd";
  }
  return "?";
}

std::array<uint8_t, kHeaderSize> serialise_header(const Header& h) {
  std::array<uint8_t, kHeaderSize> b{};
  std::memcpy(b.data(), kSignature.data(), 8);
  store_u16le(&b[8], h.version_major);
  store_u16le(&b[10], h.version_minor);
  store_u32le(&b[12], uint32_t(kHeaderSize));
  store_u64le(&b[16], h.required_features);
  store_u64le(&b[24], h.compatible_features);
  store_u64le(&b[32], h.file_size);
  store_u64le(&b[40], h.table_offset);
  store_u32le(&b[48], h.chunk_count);
  store_u32le(&b[52], h.table_crc);
  store_u32le(&b[60], crc32c(b.data(), 60));
  return b;
}

StatusOr<Header> parse_header(std::span<const uint8_t> b, uint64_t file_size) {
  if (b.size() < 8 || std::memcmp(b.data(), kSignature.data(), 8) != 0) {
    std::string why = "not an .slf file: the signature at offset 0 is wrong";
    if (b.size() >= 4 && b[0] == 0x89 && b[1] == 'S' && b[2] == 'L' && b[3] == 'F')
      why += " (line endings altered: transferred in text mode?)";
    else if (b.size() < 8)
      why = "not an .slf file: shorter than the 8-byte signature";
    return FormatError(why);
  }
  if (b.size() < kHeaderSize)
    return Truncated("file is " + std::to_string(file_size) + " bytes, shorter than the 64-byte header");
  if (load_u32le(&b[60]) != crc32c(b.data(), 60))
    return ChecksumMismatch("header: header_crc at offset 60 does not match bytes 0..59");
  Header h;
  h.version_major = load_u16le(&b[8]);
  h.version_minor = load_u16le(&b[10]);
  if (h.version_major > kVersionMajor)
    return Unsupported("newer major version " + std::to_string(h.version_major) + "." +
                       std::to_string(h.version_minor) + " (this reader supports 1.x)");
  if (h.version_major == 0) return FormatError("header: version_major 0 at offset 8 is invalid");
  if (load_u32le(&b[12]) != kHeaderSize)
    return FormatError("header: header_size at offset 12 is " + std::to_string(load_u32le(&b[12])) +
                       ", expected 64");
  h.required_features = load_u64le(&b[16]);
  if (h.required_features & ~kKnownRequiredFeatures) {
    char hex[32];
    std::snprintf(hex, sizeof hex, "0x%llx", (unsigned long long)(h.required_features & ~kKnownRequiredFeatures));
    return Unsupported(std::string("unsupported required feature bits ") + hex + " at offset 16");
  }
  h.compatible_features = load_u64le(&b[24]);
  h.file_size = load_u64le(&b[32]);
  h.table_offset = load_u64le(&b[40]);
  h.chunk_count = load_u32le(&b[48]);
  h.table_crc = load_u32le(&b[52]);
  if (load_u32le(&b[56]) != 0) return FormatError("header: reserved field at offset 56 is not 0");
  if (file_size < h.file_size)
    return Truncated("file is " + std::to_string(file_size) + " bytes but its header says " +
                     std::to_string(h.file_size) + " (cut short)");
  if (file_size > h.file_size)
    return FormatError("file is " + std::to_string(file_size) + " bytes but its header says " +
                       std::to_string(h.file_size) + " (trailing bytes)");
  if (h.chunk_count == 0 || h.chunk_count > kMaxChunkCount)
    return FormatError("header: chunk_count " + std::to_string(h.chunk_count) +
                       " at offset 48 is outside 1..65536");
  const uint64_t table_bytes = uint64_t(h.chunk_count) * kChunkEntrySize;
  auto end = checked_add(h.table_offset, table_bytes);
  if (h.table_offset < kHeaderSize || h.table_offset % 8 != 0 || !end || *end != h.file_size)
    return FormatError("header: table_offset " + std::to_string(h.table_offset) +
                       " at offset 40 is inconsistent with chunk_count and file_size");
  return h;
}

void serialise_chunk_entry(const ChunkEntry& e, uint8_t* p) {
  std::memset(p, 0, kChunkEntrySize);
  std::memcpy(p, e.type.data(), 4);
  p[4] = uint8_t(e.coding);
  store_u32le(p + 8, e.crc);
  store_u64le(p + 16, e.offset);
  store_u64le(p + 24, e.stored_length);
  store_u64le(p + 32, e.raw_length);
}

StatusOr<std::vector<ChunkEntry>> parse_chunk_table(std::span<const uint8_t> t, const Header& h) {
  if (t.size() != uint64_t(h.chunk_count) * kChunkEntrySize)
    return Internal("chunk table span has the wrong size");
  if (crc32c(t.data(), t.size()) != h.table_crc)
    return ChecksumMismatch("chunk table at offset " + std::to_string(h.table_offset) +
                            ": table_crc does not match");
  std::vector<ChunkEntry> out;
  out.reserve(h.chunk_count);
  uint64_t expected_offset = kHeaderSize;
  for (uint32_t i = 0; i < h.chunk_count; ++i) {
    const uint8_t* p = t.data() + uint64_t(i) * kChunkEntrySize;
    const std::string where =
        "chunk table entry " + std::to_string(i) + " at offset " +
        std::to_string(h.table_offset + uint64_t(i) * kChunkEntrySize);
    ChunkEntry e;
    std::memcpy(e.type.data(), p, 4);
    for (char c : e.type)
      if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')))
        return FormatError(where + ": type is not four ASCII letters");
    const std::string name = "'" + type_name(e.type) + "'";
    if (p[4] > 1) return FormatError(where + " " + name + ": unknown coding " + std::to_string(p[4]));
    e.coding = ChunkCoding(p[4]);
    if (p[5] || p[6] || p[7] || load_u32le(p + 12))
      return FormatError(where + " " + name + ": reserved bytes are not 0");
    e.crc = load_u32le(p + 8);
    e.offset = load_u64le(p + 16);
    e.stored_length = load_u64le(p + 24);
    e.raw_length = load_u64le(p + 32);
    if (e.offset != expected_offset)
      return FormatError(where + " " + name + ": offset " + std::to_string(e.offset) + ", expected " +
                         std::to_string(expected_offset) + " (chunks are packed in table order)");
    auto end = checked_add(e.offset, e.stored_length);
    if (!end || *end > h.table_offset)
      return FormatError(where + " " + name + ": stored_length " + std::to_string(e.stored_length) +
                         " runs past the chunk table");
    expected_offset = align_up(*end, 8);
    if (e.coding == ChunkCoding::kNone && e.raw_length != e.stored_length)
      return FormatError(where + " " + name + ": raw_length differs from stored_length without coding");
    if (e.coding == ChunkCoding::kZstd && (e.raw_length == 0 || e.stored_length == 0))
      return FormatError(where + " " + name + ": a zstd chunk must have non-zero lengths");
    if (is_critical(e.type)) {
      if (!is_known_type(e.type))
        return Unsupported(where + ": unsupported critical chunk " + name);
      for (const ChunkEntry& prev : out)
        if (prev.type == e.type) return FormatError(where + ": second critical chunk " + name);
    } else if (e.type == kMetadata || e.type == kProxy) {
      for (const ChunkEntry& prev : out)
        if (prev.type == e.type) return FormatError(where + ": second " + name + " chunk");
    }
    out.push_back(e);
  }
  if (expected_offset != h.table_offset)
    return FormatError("chunk table at offset " + std::to_string(h.table_offset) +
                       ": expected at " + std::to_string(expected_offset) + " after the last chunk");
  return out;
}

std::array<uint8_t, kFieldDescriptionSize> serialise_field_description(const FieldDescription& d) {
  std::array<uint8_t, kFieldDescriptionSize> b{};
  b[0] = uint8_t(d.positional_kind);
  const bool generated = d.positional_kind == PositionalKind::kGenerated;
  b[1] = generated ? uint8_t(d.positional_base) : 0;
  b[2] = generated ? uint8_t(d.positional_level) : 0;
  b[3] = uint8_t(d.directional_level);
  b[4] = uint8_t(d.directional_map);
  b[5] = uint8_t(d.unit_placement);
  b[6] = uint8_t(d.group_size);
  b[7] = d.vq ? 1 : 0;
  b[8] = uint8_t(d.channels);
  b[9] = uint8_t(d.colour_space);
  b[10] = uint8_t(d.alpha_mode);
  store_u64le(&b[16], d.vertex_count);
  store_u64le(&b[24], d.unit_count);
  for (int i = 0; i < 3; ++i) {
    uint64_t u;
    std::memcpy(&u, &d.centre[i], 8);
    store_u64le(&b[32 + 8 * i], u);
  }
  auto put_f64 = [&](size_t off, double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    store_u64le(&b[off], u);
  };
  put_f64(56, d.radius);
  for (int i = 0; i < 16; ++i) put_f64(64 + 8 * i, d.world_transform[i]);
  put_f64(192, d.stated_alpha);
  put_f64(200, d.stated_beta);
  put_f64(208, d.stated_ratio);
  store_u64le(&b[216], d.coefficient_total);
  store_u64le(&b[224], d.nonnull_total);
  return b;
}

StatusOr<FieldDescription> parse_field_description(std::span<const uint8_t> b, uint16_t minor) {
  if (b.size() < kFieldDescriptionSize || (minor == 0 && b.size() != kFieldDescriptionSize))
    return FormatError("'FDSC': raw_length " + std::to_string(b.size()) + ", expected 256");
  auto fail = [](size_t off, const std::string& m) {
    return FormatError("'FDSC' byte " + std::to_string(off) + ": " + m);
  };
  FieldDescription d;
  d.positional_kind = PositionalKind(b[0]);
  d.positional_base = PositionalBase(b[1]);
  d.positional_level = b[2];
  if (b[0] > 1) return fail(0, "positional_kind " + std::to_string(b[0]) + " is not 0 or 1");
  if (b[0] == 1 && (b[1] || b[2])) return fail(1, "base and level must be 0 with an explicit mesh");
  d.directional_level = b[3];
  d.directional_map = DirectionalMap(b[4]);
  d.unit_placement = b[5];
  d.group_size = b[6];
  if (b[7] > 1) return fail(7, "vq must be 0 or 1");
  d.vq = b[7] == 1;
  d.channels = b[8];
  d.colour_space = ColourSpace(b[9]);
  d.alpha_mode = AlphaMode(b[10]);
  for (size_t i = 11; i < 16; ++i)
    if (b[i]) return fail(i, "reserved byte is not 0");
  for (size_t i = 232; i < 256; ++i)
    if (b[i]) return fail(i, "reserved byte is not 0");
  d.vertex_count = load_u64le(&b[16]);
  d.unit_count = load_u64le(&b[24]);
  for (int i = 0; i < 3; ++i) d.centre[i] = load_f64le(&b[32 + 8 * i]);
  d.radius = load_f64le(&b[56]);
  for (int i = 0; i < 16; ++i) d.world_transform[i] = load_f64le(&b[64 + 8 * i]);
  d.stated_alpha = load_f64le(&b[192]);
  d.stated_beta = load_f64le(&b[200]);
  d.stated_ratio = load_f64le(&b[208]);
  d.coefficient_total = load_u64le(&b[216]);
  d.nonnull_total = load_u64le(&b[224]);
  if (Status s = validate_description(d); !s.ok())
    return FormatError("'FDSC': " + s.message().substr(std::string("field description: ").size()));
  auto placement = UnitLayout::Create(d.directional_level, int64_t(d.vertex_count));
  if (!placement.ok()) return FormatError("'FDSC': " + placement.status().message());
  if (uint64_t(placement->unit_count()) != d.unit_count)
    return fail(24, "unit_count " + std::to_string(d.unit_count) + ", expected " +
                        std::to_string(placement->unit_count()));
  return d;
}

void serialise_unit_record(const UnitRecord& r, uint8_t* p) {
  store_u64le(p, r.data_offset);
  store_u32le(p + 8, r.coefficient_count);
  store_u16le(p + 12, r.nonnull_subblocks);
  store_u16le(p + 14, 0);
}

UnitRecord load_unit_record(const uint8_t* p) {
  return {load_u64le(p), load_u32le(p + 8), load_u16le(p + 12)};
}

bool is_valid_utf8(std::string_view s) {
  const auto* p = reinterpret_cast<const uint8_t*>(s.data());
  size_t n = s.size(), i = 0;
  while (i < n) {
    const uint8_t c = p[i];
    if (c < 0x80) { ++i; continue; }
    int len;
    uint32_t cp;
    if ((c & 0xE0) == 0xC0) { len = 2; cp = c & 0x1F; }
    else if ((c & 0xF0) == 0xE0) { len = 3; cp = c & 0x0F; }
    else if ((c & 0xF8) == 0xF0) { len = 4; cp = c & 0x07; }
    else return false;
    if (n - i < size_t(len)) return false;
    for (int k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    static constexpr uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += size_t(len);
  }
  return true;
}

Status validate_metadata_entry(std::string_view key, std::string_view value) {
  if (key.empty()) return InvalidArgument("metadata: empty key");
  if (key.size() > 0xFFFFFFFFu || value.size() > 0xFFFFFFFFu)
    return InvalidArgument("metadata: key or value longer than 2^32 - 1 bytes");
  if (key.find('\0') != std::string_view::npos || !is_valid_utf8(key))
    return InvalidArgument("metadata: key is not UTF-8 without NUL bytes");
  if (value.find('\0') != std::string_view::npos || !is_valid_utf8(value))
    return InvalidArgument("metadata: value of '" + std::string(key) + "' is not UTF-8 without NUL bytes");
  return Status::Ok();
}

std::vector<uint8_t> serialise_metadata(const std::map<std::string, std::string>& entries) {
  ByteWriter w;
  w.u32(uint32_t(entries.size()));
  w.u32(0);
  for (const auto& [k, v] : entries) {
    w.u32(uint32_t(k.size()));
    w.u32(uint32_t(v.size()));
    w.append(k.data(), k.size());
    w.append(v.data(), v.size());
  }
  return std::move(w.bytes());
}

StatusOr<std::vector<std::pair<std::string, std::string>>> parse_metadata(
    std::span<const uint8_t> b, const Limits& limits) {
  ByteReader r(b.data(), b.size());
  const uint32_t count = r.u32();
  const uint32_t reserved = r.u32();
  if (!r.ok()) return FormatError("'meta': shorter than its 8-byte head");
  if (reserved) return FormatError("'meta' byte 4: reserved field is not 0");
  if (count > limits.max_metadata_entries)
    return LimitExceeded("'meta': " + std::to_string(count) + " entries exceed the limit of " +
                         std::to_string(limits.max_metadata_entries));
  // Each record needs at least 9 bytes (lengths and a non-empty key): reject impossible counts
  // before reserving.
  if (uint64_t(count) * 9 > r.remaining())
    return FormatError("'meta': " + std::to_string(count) + " entries cannot fit in " +
                       std::to_string(b.size()) + " bytes");
  std::vector<std::pair<std::string, std::string>> out;
  out.reserve(count);
  for (uint32_t i = 0; i < count; ++i) {
    const size_t at = r.pos();
    const uint32_t kl = r.u32(), vl = r.u32();
    if (!r.ok() || kl > r.remaining() || vl > r.remaining() - kl)
      return FormatError("'meta' byte " + std::to_string(at) + ": entry " + std::to_string(i) +
                         " runs past the chunk");
    const uint8_t* k = r.bytes(kl);
    const uint8_t* v = r.bytes(vl);
    std::string key(reinterpret_cast<const char*>(k), kl), value(reinterpret_cast<const char*>(v), vl);
    if (Status s = validate_metadata_entry(key, value); !s.ok())
      return FormatError("'meta' byte " + std::to_string(at) + ": " + s.message());
    if (!out.empty() && !(out.back().first < key))
      return FormatError("'meta' byte " + std::to_string(at) + ": key '" + key +
                         "' is not after '" + out.back().first + "' (keys are sorted and unique)");
    out.emplace_back(std::move(key), std::move(value));
  }
  if (r.remaining() != 0)
    return FormatError("'meta': " + std::to_string(r.remaining()) + " bytes after the last entry");
  return out;
}

std::vector<uint8_t> serialise_unit_frames(const UnitFrames& f) {
  std::vector<uint8_t> b(size_t(kUnitFramesHeadSize + kUnitFrameRecordSize * f.frames.size()), 0);
  store_u32le(b.data(), f.units_per_frame);
  for (size_t i = 0; i < f.frames.size(); ++i) {
    uint8_t* p = b.data() + kUnitFramesHeadSize + kUnitFrameRecordSize * i;
    store_u64le(p, f.frames[i].stored_offset);
    store_u32le(p + 8, f.frames[i].crc);
  }
  return b;
}

StatusOr<UnitFrames> parse_unit_frames(std::span<const uint8_t> b, uint64_t unit_count,
                                       uint64_t udat_stored_length) {
  if (b.size() < kUnitFramesHeadSize)
    return FormatError("'UFRM' raw_length " + std::to_string(b.size()) + " is shorter than its 8-byte head");
  UnitFrames f;
  f.units_per_frame = load_u32le(b.data());
  if (load_u32le(b.data() + 4) != 0) return FormatError("'UFRM' reserved field at byte 4 is not 0");
  if (f.units_per_frame < 1 || f.units_per_frame > unit_count)
    return FormatError("'UFRM' units_per_frame " + std::to_string(f.units_per_frame) + " outside 1.." +
                       std::to_string(unit_count) + " (the unit count)");
  const uint64_t count = (unit_count + f.units_per_frame - 1) / f.units_per_frame;
  if (b.size() != kUnitFramesHeadSize + kUnitFrameRecordSize * count)
    return FormatError("'UFRM' raw_length " + std::to_string(b.size()) + ", expected 8 + 16 * " +
                       std::to_string(count) + " frames");
  f.frames.resize(size_t(count));
  for (uint64_t i = 0; i < count; ++i) {
    const uint8_t* p = b.data() + kUnitFramesHeadSize + kUnitFrameRecordSize * i;
    const std::string at = "'UFRM' frame " + std::to_string(i) + " (byte " +
                           std::to_string(kUnitFramesHeadSize + kUnitFrameRecordSize * i) + "): ";
    f.frames[size_t(i)].stored_offset = load_u64le(p);
    f.frames[size_t(i)].crc = load_u32le(p + 8);
    if (load_u32le(p + 12) != 0) return FormatError(at + "reserved field is not 0");
    const uint64_t off = f.frames[size_t(i)].stored_offset;
    const uint64_t min = i == 0 ? 0 : f.frames[size_t(i - 1)].stored_offset + 1;
    if ((i == 0 && off != 0) || off < min || off >= udat_stored_length)
      return FormatError(at + "stored_offset " + std::to_string(off) +
                         (i == 0 ? ", expected 0" : ": offsets must increase and stay below UDAT's stored_length " +
                                                        std::to_string(udat_stored_length)));
  }
  return f;
}

}  // namespace slf::container
