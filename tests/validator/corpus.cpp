#include "tests/validator/corpus.h"

#include <zstd.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include "format/codec/unit_codec.h"
#include "format/container/field_writer.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "validator/issue_codes.h"

namespace slf::corpus {
namespace {

namespace c = validator::code;

std::filesystem::path temp_path(const std::string& stem) {
  static std::atomic<int> counter{0};
  return std::filesystem::temp_directory_path() /
         (stem + "_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".slf");
}

// Few colours with a textured strip: some subblocks null, some not, and fewer than 256
// distinct coefficient vectors per group so that colour tables have unused entries.
UnitImage make_unit(int u) {
  UnitImage img;
  img.channels = 3;
  img.pixels.resize(size_t(kUnitPixels) * 3);
  for (int r = 0; r < kUnitSize; ++r)
    for (int col = 0; col < kUnitSize; ++col) {
      uint8_t* p = &img.pixels[size_t(r * kUnitSize + col) * 3];
      const int quadrant = (r / 64) * 2 + col / 64;
      const int texture = (r < 16 && col < 32) ? ((r * 3 + col * 5 + u) % 4) * 8 : 0;
      p[0] = uint8_t(40 * quadrant + texture);
      p[1] = uint8_t(200 - 30 * quadrant);
      p[2] = uint8_t(60 + 20 * u);
    }
  return img;
}

// A triangular bipyramid inside the unit sphere, counter-clockwise seen from outside.
TriangleMesh proxy_mesh() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0.8}, {0, 0, -0.8}, {0.5, 0, 0}, {-0.25, 0.433, 0}, {-0.25, -0.433, 0}};
  m.triangles = {{0, 2, 3}, {0, 3, 4}, {0, 4, 2}, {1, 3, 2}, {1, 4, 3}, {1, 2, 4}};
  return m;
}

}  // namespace

StatusOr<Bytes> make_base_file(const BaseOptions& options) {
  FieldDescription d;
  d.positional_kind = PositionalKind::kGenerated;
  d.positional_base = PositionalBase::kOctahedron;
  d.positional_level = uint8_t(options.positional_level);
  d.directional_level = 5;
  d.group_size = 2;
  d.vq = options.vq;
  d.channels = 3;
  d.vertex_count = (uint64_t(4) << (2 * options.positional_level)) + 2;
  WriterOptions wo;
  wo.mesh_encoding = options.draco_mesh ? MeshEncoding::kDraco : MeshEncoding::kRaw;
  wo.store_generated_mesh = !options.omit_mesh;
  wo.units.zstd = options.zstd_units;
  wo.proxy.zstd = options.zstd_proxy;
  wo.unit_frame_units = options.unit_frame_units;
  const auto path = temp_path("slf_corpus");
  {
    SLF_ASSIGN_OR_RETURN(auto writer, FieldWriter::Create(path.string(), d, wo));
    EncodeOptions eo;
    eo.channels = 3;
    eo.vq = options.vq;
    eo.alpha = 0.02;
    eo.threads = 1;
    eo.kmeans_iterations = 4;
    const uint64_t units = writer->unit_count();
    for (uint64_t first = 0; first < units; first += 2) {
      std::vector<UnitImage> images;
      for (uint64_t u = first; u < std::min<uint64_t>(units, first + 2); ++u) images.push_back(make_unit(int(u)));
      SLF_ASSIGN_OR_RETURN(EncodedGroup group, encode_group(images, eo));
      SLF_RETURN_IF_ERROR(writer->add_group(group));
    }
    SLF_RETURN_IF_ERROR(writer->set_metadata("creator", "slf validator corpus"));
    SLF_RETURN_IF_ERROR(writer->set_metadata("source", "synthetic"));
    if (options.proxy) SLF_RETURN_IF_ERROR(writer->set_proxy(proxy_mesh(), ProxyOrigin::kVisualHull));
    SLF_RETURN_IF_ERROR(writer->finish());
  }
  auto bytes = read_file(path.string(), uint64_t(1) << 26);
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return bytes;
}

RawChunk* RawFile::find(const char* type) {
  for (RawChunk& ch : chunks)
    if (std::memcmp(ch.type.data(), type, 4) == 0) return &ch;
  return nullptr;
}

Bytes& RawFile::content(const char* type) { return find(type)->stored; }

RawFile split(const Bytes& file) {
  RawFile r;
  r.version_minor = load_u16le(&file[10]);
  r.required_features = load_u64le(&file[16]);
  const uint64_t table = load_u64le(&file[40]);
  const uint32_t count = load_u32le(&file[48]);
  for (uint32_t i = 0; i < count; ++i) {
    const uint8_t* e = &file[table + 40 * i];
    RawChunk ch;
    std::memcpy(ch.type.data(), e, 4);
    ch.coding = e[4];
    const uint64_t offset = load_u64le(e + 16), stored = load_u64le(e + 24);
    ch.stored.assign(file.begin() + long(offset), file.begin() + long(offset + stored));
    ch.raw_length = load_u64le(e + 32);
    r.chunks.push_back(std::move(ch));
  }
  return r;
}

Bytes build(const RawFile& file) {
  Bytes out(64, 0);
  std::vector<uint8_t> table;
  for (const RawChunk& ch : file.chunks) {
    out.insert(out.end(), size_t(ch.gap_before), 0);
    const uint64_t offset = out.size();
    out.insert(out.end(), ch.stored.begin(), ch.stored.end());
    while (out.size() % 8) out.push_back(ch.padding_byte);
    uint8_t e[40] = {};
    std::memcpy(e, ch.type.data(), 4);
    e[4] = ch.coding;
    store_u32le(e + 8, crc32c(ch.stored.data(), ch.stored.size()));
    store_u64le(e + 16, offset);
    store_u64le(e + 24, ch.stored.size());
    store_u64le(e + 32, ch.raw_length);
    table.insert(table.end(), e, e + 40);
  }
  const uint64_t table_offset = out.size();
  out.insert(out.end(), table.begin(), table.end());
  std::memcpy(out.data(), "\x89SLF\r\n\x1A\n", 8);
  store_u16le(&out[8], 1);
  store_u16le(&out[10], file.version_minor);
  store_u64le(&out[16], file.required_features);
  store_u32le(&out[12], 64);
  store_u64le(&out[32], out.size());
  store_u64le(&out[40], table_offset);
  store_u32le(&out[48], uint32_t(file.chunks.size()));
  fix_table_crc(out);
  return out;
}

void fix_header_crc(Bytes& file) { store_u32le(&file[60], crc32c(file.data(), 60)); }

void fix_table_crc(Bytes& file) {
  const uint64_t table = load_u64le(&file[40]);
  const uint32_t count = load_u32le(&file[48]);
  store_u32le(&file[52], crc32c(&file[table], 40 * size_t(count)));
  fix_header_crc(file);
}

uint64_t entry_offset(const Bytes& file, uint32_t i) { return load_u64le(&file[40]) + 40 * uint64_t(i); }

int find_entry(const Bytes& file, const char* type) {
  const uint32_t count = load_u32le(&file[48]);
  for (uint32_t i = 0; i < count; ++i)
    if (std::memcmp(&file[entry_offset(file, i)], type, 4) == 0) return int(i);
  return -1;
}

namespace {

Bytes zstd_frame(const Bytes& raw, bool content_size) {
  ZSTD_CCtx* cx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cx, ZSTD_c_contentSizeFlag, content_size ? 1 : 0);
  Bytes out(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress2(cx, out.data(), out.size(), raw.data(), raw.size());
  ZSTD_freeCCtx(cx);
  out.resize(ZSTD_isError(n) ? 0 : n);
  return out;
}

Bytes metadata(const std::vector<std::pair<std::string, std::string>>& records, int64_t count = -1) {
  ByteWriter w;
  w.u32(count < 0 ? uint32_t(records.size()) : uint32_t(count));
  w.u32(0);
  for (const auto& [k, v] : records) {
    w.u32(uint32_t(k.size()));
    w.u32(uint32_t(v.size()));
    w.append(k.data(), k.size());
    w.append(v.data(), v.size());
  }
  return w.bytes();
}

// Where unit u's payload starts in the (uncompressed) UDAT content, and its counts.
struct UnitAt {
  uint64_t offset;
  uint32_t nc;
  uint16_t ns;
};
UnitAt unit_at(RawFile& f, uint64_t u) {
  const uint8_t* r = &f.content("UIDX")[16 * u];
  return {load_u64le(r), load_u32le(r + 8), load_u16le(r + 12)};
}

class Maker {
 public:
  Maker(Bytes base, Bytes vq0, Bytes draco, Bytes proxy, Bytes proxy_draco)
      : base_(std::move(base)), vq0_(std::move(vq0)), draco_(std::move(draco)), proxy_(std::move(proxy)),
        proxy_draco_(std::move(proxy_draco)) {}
  std::vector<Case> cases;

  void add(int code, std::string what, Bytes bytes, std::set<int> also = {}, validator::Limits limits = {}) {
    also.insert(code);
    cases.push_back({code, std::to_string(code) + "_" + what, std::move(also), std::move(bytes), limits});
  }
  // Edits at the chunk level, then a fresh layout with correct CRCs.
  Bytes edit(const std::function<void(RawFile&)>& fn, const Bytes* from = nullptr) {
    RawFile f = split(from ? *from : base_);
    fn(f);
    return build(f);
  }
  Bytes edit_content(const char* type, const std::function<void(Bytes&)>& fn, const Bytes* from = nullptr) {
    return edit([&](RawFile& f) { fn(f.content(type)); }, from);
  }
  // Patches of the header (header_crc fixed unless told not to).
  Bytes header(const std::function<void(Bytes&)>& fn, bool fix = true) {
    Bytes b = base_;
    fn(b);
    if (fix) fix_header_crc(b);
    return b;
  }
  // Patches of one table entry (table_crc and header_crc fixed).
  Bytes entry(const char* type, const std::function<void(uint8_t*)>& fn, const Bytes* from = nullptr) {
    Bytes b = from ? *from : base_;
    fn(&b[entry_offset(b, uint32_t(find_entry(b, type)))]);
    fix_table_crc(b);
    return b;
  }
  Bytes fdsc(const std::function<void(uint8_t*)>& fn) {
    return edit_content("FDSC", [&](Bytes& b) { fn(b.data()); });
  }
  Bytes unit(uint64_t u, const std::function<void(uint8_t*, const UnitAt&)>& fn) {
    return edit([&](RawFile& f) {
      const UnitAt at = unit_at(f, u);
      fn(&f.content("UDAT")[at.offset], at);
    });
  }
  Bytes meta(const Bytes& content) {
    return edit([&](RawFile& f) {
      f.find("meta")->stored = content;
      f.find("meta")->raw_length = content.size();
    });
  }
  Bytes with_extra_chunk(const char* type, Bytes content, const std::function<void(RawChunk&)>& fn = {}) {
    return edit([&](RawFile& f) {
      RawChunk ch;
      std::memcpy(ch.type.data(), type, 4);
      ch.stored = std::move(content);
      ch.raw_length = ch.stored.size();
      if (fn) fn(ch);
      f.chunks.push_back(std::move(ch));
    });
  }
  // The meta chunk stored as zstd, its frame and raw_length chosen by the caller.
  Bytes zstd_meta(const std::function<void(RawChunk&, const Bytes& raw)>& fn) {
    return edit([&](RawFile& f) {
      RawChunk& m = *f.find("meta");
      const Bytes raw = m.stored;
      m.coding = 1;
      m.raw_length = raw.size();
      m.stored = zstd_frame(raw, true);
      fn(m, raw);
    });
  }

  const Bytes& base() const { return base_; }
  const Bytes& vq0() const { return vq0_; }
  const Bytes& draco() const { return draco_; }
  const Bytes& proxy() const { return proxy_; }  // with a raw prxy
  const Bytes& proxy_draco() const { return proxy_draco_; }

 private:
  Bytes base_, vq0_, draco_, proxy_, proxy_draco_;
};

void store_f64(uint8_t* p, double v) {
  uint64_t u;
  std::memcpy(&u, &v, 8);
  store_u64le(p, u);
}

void header_cases(Maker& m) {
  m.add(c::kSignature, "signature", m.header([](Bytes& b) { b[1] = 's'; }, false));
  m.add(c::kHeaderTruncated, "header_truncated", Bytes(m.base().begin(), m.base().begin() + 40));
  m.add(c::kHeaderCrc, "header_crc", m.header([](Bytes& b) { b[60] ^= 1; }, false));
  m.add(c::kVersionMajor, "version_major", m.header([](Bytes& b) { store_u16le(&b[8], 2); }));
  m.add(c::kVersionMinorNewer, "version_minor", m.header([](Bytes& b) { store_u16le(&b[10], 2); }));
  m.add(c::kHeaderSize, "header_size", m.header([](Bytes& b) { store_u32le(&b[12], 128); }));
  m.add(c::kRequiredFeatures, "required_features", m.header([](Bytes& b) { store_u64le(&b[16], 4); }));
  // Bit 1 (1.1: the generated mesh omitted) in a 1.0 file whose PMSH is still there.
  m.add(c::kFeatureVersion, "feature_version", m.header([](Bytes& b) { store_u64le(&b[16], 2); }),
        {c::kMeshOmittedPresent});
  m.add(c::kCompatibleFeatures, "compatible_features", m.header([](Bytes& b) { store_u64le(&b[24], 4); }));
  m.add(c::kHeaderReserved, "header_reserved", m.header([](Bytes& b) { store_u32le(&b[56], 1); }));
  m.add(c::kFileTruncated, "file_truncated", Bytes(m.base().begin(), m.base().end() - 40));
  {
    Bytes b = m.base();
    b.insert(b.end(), 8, 0);
    m.add(c::kTrailingBytes, "trailing_bytes", b);
  }
  m.add(c::kChunkCount, "chunk_count_zero", m.header([](Bytes& b) { store_u32le(&b[48], 0); }));
  m.add(c::kChunkCount, "chunk_count_huge", m.header([](Bytes& b) { store_u32le(&b[48], 0xFFFFFFFFu); }));
  m.add(c::kTableEnd, "table_end", m.header([](Bytes& b) { store_u32le(&b[48], load_u32le(&b[48]) + 1); }));
  m.add(c::kTableEnd, "table_end_overflow", m.header([](Bytes& b) { store_u64le(&b[40], ~uint64_t(7)); }));
  m.add(c::kTableOffset, "table_offset", m.header([](Bytes& b) { store_u64le(&b[40], load_u64le(&b[40]) + 4); }));
  m.add(c::kTableCrc, "table_crc", m.header([](Bytes& b) { b[52] ^= 1; }));
}

void table_cases(Maker& m) {
  const Bytes small(16, 0);
  m.add(c::kChunkTypeLetters, "chunk_type", m.with_extra_chunk("zz1z", small), {c::kUnknownAncillary});
  m.add(c::kChunkCoding, "chunk_coding", m.entry("meta", [](uint8_t* e) { e[4] = 7; }));
  m.add(c::kChunkEntryReserved, "chunk_entry_reserved", m.entry("meta", [](uint8_t* e) { e[6] = 1; }));
  m.add(c::kChunkMisaligned, "chunk_misaligned",
        m.entry("meta", [](uint8_t* e) {
          store_u64le(e + 16, load_u64le(e + 16) + 1);
          store_u64le(e + 24, load_u64le(e + 24) - 1);
          store_u64le(e + 32, load_u64le(e + 32) - 1);
        }),
        {c::kChunkGap});
  m.add(c::kChunkOutOfBounds, "chunk_out_of_bounds", m.entry("meta", [](uint8_t* e) {
          store_u64le(e + 24, load_u64le(e + 24) + 4096);
          store_u64le(e + 32, load_u64le(e + 32) + 4096);
        }));
  m.add(c::kChunkOutOfBounds, "chunk_length_2_64", m.entry("meta", [](uint8_t* e) {
          store_u64le(e + 24, ~uint64_t(0));
          store_u64le(e + 32, ~uint64_t(0));
        }));
  {
    // The extra chunk claims 8 bytes of the previous chunk's padding-free end: its CRC is
    // fixed, so only the layout is wrong.
    Bytes b = m.with_extra_chunk("abcd", small);
    uint8_t* e = &b[entry_offset(b, uint32_t(find_entry(b, "abcd")))];
    const uint64_t off = load_u64le(e + 16) - 8;
    store_u64le(e + 16, off);
    store_u64le(e + 24, 24);
    store_u64le(e + 32, 24);
    store_u32le(e + 8, crc32c(&b[off], 24));
    fix_table_crc(b);
    m.add(c::kChunkOverlap, "chunk_overlap", b, {c::kUnknownAncillary});
  }
  m.add(c::kChunkGap, "chunk_gap", m.edit([](RawFile& f) { f.find("meta")->gap_before = 8; }));
  m.add(c::kChunkPadding, "chunk_padding", m.edit([](RawFile& f) {
          RawChunk& meta = *f.find("meta");
          meta.stored = metadata({{"creator", "slf"}, {"source", "x"}});  // 8 + 18 + 9 = 35 bytes
          meta.raw_length = meta.stored.size();
          meta.padding_byte = 0xAA;
        }));
  m.add(c::kChunkCrc, "chunk_crc", m.entry("meta", [](uint8_t* e) { e[8] ^= 0x10; }));
  m.add(c::kRawLengthUncoded, "raw_length_uncoded",
        m.entry("meta", [](uint8_t* e) { store_u64le(e + 32, load_u64le(e + 32) + 1); }));
  m.add(c::kZstdEmpty, "zstd_empty", m.entry("meta", [](uint8_t* e) {
          e[4] = 1;
          store_u64le(e + 32, 0);
        }));
  m.add(c::kUnknownCritical, "unknown_critical", m.with_extra_chunk("ABCD", small));
  m.add(c::kUnknownAncillary, "unknown_ancillary", m.with_extra_chunk("abcd", small));
  m.add(c::kDuplicateChunk, "duplicate_meta",
        m.with_extra_chunk("meta", metadata({{"a", "b"}})));
  m.add(c::kDuplicateChunk, "duplicate_fdsc", m.edit([](RawFile& f) { f.chunks.push_back(*f.find("FDSC")); }));
  m.add(c::kMissingChunk, "missing_pmsh", m.edit([](RawFile& f) {
          std::erase_if(f.chunks, [](const RawChunk& ch) { return std::memcmp(ch.type.data(), "PMSH", 4) == 0; });
        }));
  const auto omit_mesh = [](Bytes b) {  // required feature bit 1, version 1.1
    store_u16le(&b[10], 1);
    store_u64le(&b[16], 2);
    fix_header_crc(b);
    return b;
  };
  m.add(c::kMeshOmittedPresent, "mesh_omitted_present", omit_mesh(m.base()));
  m.add(c::kMeshOmittedExplicit, "mesh_omitted_explicit", omit_mesh(m.edit([](RawFile& f) {
          std::erase_if(f.chunks, [](const RawChunk& ch) { return std::memcmp(ch.type.data(), "PMSH", 4) == 0; });
          Bytes& d = f.content("FDSC");
          d[0] = 1;  // explicit mesh: base and level 0
          d[1] = d[2] = 0;
        })));
  m.add(c::kMissingChunk, "missing_ctab", m.edit([](RawFile& f) {
          std::erase_if(f.chunks, [](const RawChunk& ch) { return std::memcmp(ch.type.data(), "CTAB", 4) == 0; });
        }));
  {
    RawFile with = split(m.base());
    const RawChunk ctab = *with.find("CTAB");
    m.add(c::kUnexpectedColourTables, "unexpected_ctab",
          m.edit([&](RawFile& f) { f.chunks.insert(f.chunks.begin() + 2, ctab); }, &m.vq0()));
  }
  m.add(c::kChunkLimit, "raw_length_2_40",
        m.zstd_meta([](RawChunk& ch, const Bytes&) { ch.raw_length = uint64_t(1) << 40; }));
  m.add(c::kZstdNotAFrame, "zstd_not_a_frame", m.zstd_meta([](RawChunk& ch, const Bytes& raw) { ch.stored = raw; }));
  m.add(c::kZstdNotAFrame, "zstd_skippable", m.zstd_meta([](RawChunk& ch, const Bytes&) {
          Bytes skip = {0x50, 0x2A, 0x4D, 0x18, 0, 0, 0, 0};
          ch.stored.insert(ch.stored.begin(), skip.begin(), skip.end());
        }));
  m.add(c::kZstdContentSize, "zstd_content_size",
        m.zstd_meta([](RawChunk& ch, const Bytes&) { ch.raw_length += 1; }));
  m.add(c::kZstdCorrupt, "zstd_corrupt", m.zstd_meta([](RawChunk& ch, const Bytes&) { ch.stored.erase(ch.stored.end() - 3, ch.stored.end()); }));
  m.add(c::kZstdLength, "zstd_too_long", m.zstd_meta([](RawChunk& ch, const Bytes& raw) {
          ch.stored = zstd_frame(raw, false);
          ch.raw_length -= 1;
        }));
  m.add(c::kZstdLength, "zstd_too_short", m.zstd_meta([](RawChunk& ch, const Bytes& raw) {
          ch.stored = zstd_frame(raw, false);
          ch.raw_length += 1;
        }));
  m.add(c::kZstdTrailing, "zstd_trailing", m.zstd_meta([](RawChunk& ch, const Bytes&) {
          for (int i = 0; i < 5; ++i) ch.stored.push_back(0);
        }));
}

void description_cases(Maker& m) {
  m.add(c::kFdscLength, "fdsc_length", m.edit([](RawFile& f) {
          f.content("FDSC").resize(264, 0);
          f.find("FDSC")->raw_length = 264;
        }));
  m.add(c::kPositionalKind, "positional_kind", m.fdsc([](uint8_t* b) { b[0] = 2; }));
  m.add(c::kPositionalBase, "positional_base", m.fdsc([](uint8_t* b) { b[1] = 3; }));
  m.add(c::kPositionalLevel, "positional_level", m.fdsc([](uint8_t* b) { b[2] = 11; }));
  m.add(c::kDirectionalLevel, "directional_level", m.fdsc([](uint8_t* b) { b[3] = 9; }));
  m.add(c::kDirectionalMap, "directional_map", m.fdsc([](uint8_t* b) { b[4] = 2; }));
  m.add(c::kUnitPlacement, "unit_placement", m.fdsc([](uint8_t* b) { b[5] = 1; }));
  m.add(c::kGroupSize, "group_size", m.fdsc([](uint8_t* b) { b[6] = 9; }));
  m.add(c::kVqFlag, "vq", m.fdsc([](uint8_t* b) { b[7] = 2; }));
  m.add(c::kChannels, "channels", m.fdsc([](uint8_t* b) { b[8] = 5; }));
  m.add(c::kColourSpace, "colour_space", m.fdsc([](uint8_t* b) { b[9] = 2; }));
  m.add(c::kAlphaMode, "alpha_mode", m.fdsc([](uint8_t* b) { b[10] = 1; }));
  m.add(c::kFdscReserved, "fdsc_reserved", m.fdsc([](uint8_t* b) { b[240] = 1; }));
  m.add(c::kVertexCount, "vertex_count", m.fdsc([](uint8_t* b) { store_u64le(b + 16, 7); }), {c::kMeshVertexCount});
  m.add(c::kUnitCount, "unit_count", m.fdsc([](uint8_t* b) { store_u64le(b + 24, 4); }));
  m.add(c::kUnitCount, "unit_count_2_32", m.fdsc([](uint8_t* b) { store_u64le(b + 24, uint64_t(1) << 32); }));
  m.add(c::kCentre, "centre", m.fdsc([](uint8_t* b) { store_f64(b + 40, std::nan("")); }));
  m.add(c::kRadius, "radius", m.fdsc([](uint8_t* b) { store_f64(b + 56, 0.0); }));
  // Finite but past the bounds that keep squared distances finite (spec/slf.md).
  m.add(c::kCentre, "centre_far", m.fdsc([](uint8_t* b) { store_f64(b + 32, -2e15); }));
  m.add(c::kRadius, "radius_huge", m.fdsc([](uint8_t* b) { store_f64(b + 56, 1e300); }));
  m.add(c::kRadius, "radius_tiny", m.fdsc([](uint8_t* b) { store_f64(b + 56, 1e-300); }));
  m.add(c::kWorldTransform, "world_transform", m.fdsc([](uint8_t* b) { store_f64(b + 64 + 8 * 12, 1.0); }));
  m.add(c::kWorldTransform, "world_transform_huge", m.fdsc([](uint8_t* b) { store_f64(b + 64, 1e20); }));
  m.add(c::kWorldTransform, "world_transform_singular", m.fdsc([](uint8_t* b) { store_f64(b + 64, 0.0); store_f64(b + 64 + 40, 0.0); }));
  m.add(c::kStatedNotFinite, "stated_not_finite", m.fdsc([](uint8_t* b) { store_f64(b + 192, INFINITY); }));
  validator::Limits few_units;
  few_units.max_units = 2;
  m.add(c::kFieldLimit, "field_limit", m.base(), {}, few_units);
}

void unit_cases(Maker& m) {
  m.add(c::kUidxLength, "uidx_length", m.edit([](RawFile& f) {
          f.content("UIDX").resize(f.content("UIDX").size() + 16, 0);
          f.find("UIDX")->raw_length += 16;
        }));
  m.add(c::kUnitRecordReserved, "unit_record_reserved",
        m.edit_content("UIDX", [](Bytes& b) { b[16 + 14] = 1; }));
  m.add(c::kCoefficientCount, "coefficient_count",
        m.edit_content("UIDX", [](Bytes& b) { store_u32le(&b[32 + 8], 16385); }),
        {c::kUdatLength, c::kCoefficientTotal, c::kStatedAlpha});
  m.add(c::kNonnullCount, "nonnull_subblocks",
        m.edit_content("UIDX", [](Bytes& b) { store_u16le(&b[32 + 12], 257); }),
        {c::kUdatLength, c::kNonnullTotal, c::kStatedBeta});
  m.add(c::kDataOffset, "data_offset",
        m.edit_content("UIDX", [](Bytes& b) { store_u64le(&b[16], load_u64le(&b[16]) + 1); }));
  m.add(c::kUdatLength, "udat_length", m.edit([](RawFile& f) {
          f.content("UDAT").push_back(0);
          f.find("UDAT")->raw_length += 1;
        }));
  m.add(c::kTagOrder, "tag_order", m.unit(0, [](uint8_t* p, const UnitAt&) {
          for (int sb = 0; sb < 256; ++sb)
            if (p[sb]) { p[sb] = 2; break; }
        }));
  m.add(c::kTagCount, "tag_count", m.unit(0, [](uint8_t* p, const UnitAt&) {
          for (int sb = 255; sb >= 0; --sb)
            if (p[sb]) { p[sb] = 0; break; }
        }));
  m.add(c::kEmptyFlagBlock, "empty_flag_block",
        m.unit(0, [](uint8_t* p, const UnitAt&) { std::memset(p + 256, 0, 8); }), {c::kSubblockOffset});
  m.add(c::kSubblockOffset, "subblock_offset", m.unit(0, [](uint8_t* p, const UnitAt& at) {
          uint8_t* o = p + 256 + 8 * at.ns + 2;
          store_u16le(o, uint16_t(load_u16le(o) + 1));
        }));
  m.add(c::kStreamLength, "stream_length", m.unit(0, [](uint8_t* p, const UnitAt& at) {
          uint8_t* last = p + 256 + 8 * (at.ns - 1);
          uint64_t flags = load_u64le(last);
          flags |= uint64_t(1) << std::countr_one(flags);
          store_u64le(last, flags);
        }));
}

void table_content_cases(Maker& m) {
  const uint64_t stride = 4 + 256 * 3;
  m.add(c::kCtabLength, "ctab_length", m.edit([](RawFile& f) {
          f.content("CTAB").resize(f.content("CTAB").size() + 4, 0);
          f.find("CTAB")->raw_length += 4;
        }));
  m.add(c::kTableEntries, "table_entries", m.edit_content("CTAB", [](Bytes& b) { store_u16le(&b[0], 0); }));
  m.add(c::kTableEntries, "table_entries_257", m.edit_content("CTAB", [&](Bytes& b) { store_u16le(&b[stride], 257); }));
  m.add(c::kTableReserved, "table_reserved", m.edit_content("CTAB", [](Bytes& b) { store_u16le(&b[2], 1); }));
  m.add(c::kUnusedEntry, "unused_entry", m.edit_content("CTAB", [&](Bytes& b) { b[stride - 1] = 1; }));
  m.add(c::kColourIndex, "colour_index", m.edit([](RawFile& f) {
          const uint16_t entries = load_u16le(&f.content("CTAB")[0]);
          const UnitAt at = unit_at(f, 0);
          f.content("UDAT")[at.offset + 256 + 10 * at.ns] = uint8_t(entries);
        }));
}

void mesh_cases(Maker& m) {
  m.add(c::kMeshTruncated, "mesh_truncated", m.edit([](RawFile& f) {
          f.content("PMSH").resize(16);
          f.find("PMSH")->raw_length = 16;
        }));
  m.add(c::kMeshEncoding, "mesh_encoding", m.edit_content("PMSH", [](Bytes& b) { b[0] = 2; }));
  m.add(c::kMeshReserved, "mesh_reserved", m.edit_content("PMSH", [](Bytes& b) { b[3] = 1; }));
  m.add(c::kMeshVertexCount, "mesh_vertex_count", m.edit_content("PMSH", [](Bytes& b) { store_u64le(&b[8], 7); }));
  m.add(c::kMeshTriangleCount, "mesh_triangle_count", m.edit_content("PMSH", [](Bytes& b) { store_u64le(&b[16], 3); }));
  m.add(c::kMeshRawLength, "mesh_raw_length", m.edit([](RawFile& f) {
          f.content("PMSH").resize(f.content("PMSH").size() + 4, 0);
          f.find("PMSH")->raw_length += 4;
        }));
  m.add(c::kDracoDecode, "draco_decode", m.edit([](RawFile& f) {
          Bytes& b = f.content("PMSH");
          b.resize(24 + (b.size() - 24) / 2);
          f.find("PMSH")->raw_length = b.size();
        }, &m.draco()));
  m.add(c::kDracoCounts, "draco_counts",
        m.edit_content("PMSH", [](Bytes& b) { store_u64le(&b[16], load_u64le(&b[16]) + 1); }, &m.draco()));
  m.add(c::kMeshVertex, "mesh_vertex", m.edit_content("PMSH", [](Bytes& b) { std::memset(&b[24], 0, 12); }));
  m.add(c::kMeshVertex, "mesh_vertex_nan", m.edit_content("PMSH", [](Bytes& b) { store_u32le(&b[28], 0x7FC00000u); }));
  const uint64_t tri = 24 + 12 * 6;
  m.add(c::kMeshIndex, "mesh_index", m.edit_content("PMSH", [&](Bytes& b) { store_u32le(&b[tri], 99); }));
  m.add(c::kMeshIndex, "mesh_index_repeated",
        m.edit_content("PMSH", [&](Bytes& b) { store_u32le(&b[tri], load_u32le(&b[tri + 4])); }));
  m.add(c::kMeshNotClosed, "mesh_not_closed", m.edit_content("PMSH", [&](Bytes& b) {
          const uint32_t x = load_u32le(&b[tri + 4]);
          store_u32le(&b[tri + 4], load_u32le(&b[tri + 8]));
          store_u32le(&b[tri + 8], x);
        }));
  m.add(c::kMeshOrientation, "mesh_inward", m.edit_content("PMSH", [&](Bytes& b) {
          for (uint64_t t = 0; t < 8; ++t) {
            uint8_t* p = &b[tri + 12 * t];
            const uint32_t x = load_u32le(p + 4);
            store_u32le(p + 4, load_u32le(p + 8));
            store_u32le(p + 8, x);
          }
        }));
  m.add(c::kMeshNotGenerated, "mesh_not_generated", m.edit_content("PMSH", [](Bytes& b) {
          for (int k = 0; k < 3; ++k) {
            const float v = load_f32le(&b[24 + 4 * k]) * 2.0f;
            uint32_t u;
            std::memcpy(&u, &v, 4);
            store_u32le(&b[24 + 4 * k], u);
          }
        }));
  m.add(c::kMeshLimit, "mesh_triangles_2_40",
        m.edit_content("PMSH", [](Bytes& b) { store_u64le(&b[16], uint64_t(1) << 40); }));
}

void metadata_cases(Maker& m) {
  m.add(c::kMetaOverrun, "meta_overrun", m.meta(metadata({{"a", "b"}}, 2)));
  m.add(c::kMetaOverrun, "meta_length_2_32", m.meta([] {
          Bytes b = metadata({{"a", "b"}});
          store_u32le(&b[12], 0xFFFFFFFFu);
          return b;
        }()));
  m.add(c::kMetaTrailing, "meta_trailing", m.meta([] {
          Bytes b = metadata({{"a", "b"}});
          b.insert(b.end(), 3, 0);
          return b;
        }()));
  m.add(c::kMetaReserved, "meta_reserved", m.meta([] {
          Bytes b = metadata({{"a", "b"}});
          b[4] = 1;
          return b;
        }()));
  m.add(c::kMetaEmptyKey, "meta_empty_key", m.meta(metadata({{"", "x"}, {"a", "b"}})));
  m.add(c::kMetaUtf8, "meta_overlong", m.meta(metadata({{"a", "\xC0\xAF"}})));
  m.add(c::kMetaUtf8, "meta_surrogate", m.meta(metadata({{"a\xED\xA0\x80", "x"}})));
  m.add(c::kMetaNul, "meta_nul", m.meta(metadata({{"a", std::string("x\0y", 3)}})));
  m.add(c::kMetaOrder, "meta_order", m.meta(metadata({{"b", "1"}, {"a", "2"}})));
  m.add(c::kMetaDuplicate, "meta_duplicate", m.meta(metadata({{"a", "1"}, {"a", "2"}})));
  m.add(c::kMetaLimit, "meta_limit", m.meta(metadata({{"a", "1"}}, 1 << 30)));
}

void cross_cases(Maker& m) {
  m.add(c::kCoefficientTotal, "coefficient_total",
        m.fdsc([](uint8_t* b) { store_u64le(b + 216, load_u64le(b + 216) + 1); }));
  m.add(c::kNonnullTotal, "nonnull_total", m.fdsc([](uint8_t* b) { store_u64le(b + 224, load_u64le(b + 224) + 1); }));
  const auto nudge = [](uint8_t* p) { store_f64(p, std::nextafter(load_f64le(p), 2.0 * load_f64le(p) + 1)); };
  m.add(c::kStatedAlpha, "stated_alpha", m.fdsc([&](uint8_t* b) { nudge(b + 192); }));
  m.add(c::kStatedBeta, "stated_beta", m.fdsc([&](uint8_t* b) { nudge(b + 200); }));
  m.add(c::kStatedRatio, "stated_ratio", m.fdsc([&](uint8_t* b) { nudge(b + 208); }));
}

void proxy_cases(Maker& m) {
  const Bytes* raw = &m.proxy();
  const Bytes* draco = &m.proxy_draco();
  const auto proxy = [&](const std::function<void(Bytes&)>& fn, const Bytes* from) {
    return m.edit_content("prxy", fn, from);
  };
  m.add(c::kProxyTruncated, "proxy_truncated", m.edit([](RawFile& f) {
          f.content("prxy").resize(16);
          f.find("prxy")->raw_length = 16;
        }, raw));
  m.add(c::kProxyEncoding, "proxy_encoding", proxy([](Bytes& b) { b[0] = 2; }, raw));
  m.add(c::kProxyOrigin, "proxy_origin", proxy([](Bytes& b) { b[1] = 5; }, raw));
  m.add(c::kProxyReserved, "proxy_reserved", proxy([](Bytes& b) { b[5] = 1; }, raw));
  m.add(c::kProxyVertexCount, "proxy_vertex_count", proxy([](Bytes& b) { store_u64le(&b[8], 2); }, raw));
  m.add(c::kProxyTriangleCount, "proxy_triangle_count", proxy([](Bytes& b) { store_u64le(&b[16], 0); }, raw));
  m.add(c::kProxyRawLength, "proxy_raw_length", m.edit([](RawFile& f) {
          f.content("prxy").resize(f.content("prxy").size() + 4, 0);
          f.find("prxy")->raw_length += 4;
        }, raw));
  m.add(c::kProxyDracoDecode, "proxy_draco_decode", m.edit([](RawFile& f) {
          Bytes& b = f.content("prxy");
          b.resize(24 + (b.size() - 24) / 2);
          f.find("prxy")->raw_length = b.size();
        }, draco));
  m.add(c::kProxyDracoCounts, "proxy_draco_counts",
        proxy([](Bytes& b) { store_u64le(&b[16], load_u64le(&b[16]) + 1); }, draco));
  m.add(c::kProxyVertex, "proxy_vertex_nan", proxy([](Bytes& b) { store_u32le(&b[28], 0x7FC00000u); }, raw));
  m.add(c::kProxyVertex, "proxy_vertex_far", proxy([](Bytes& b) {
          const float far = 2e15f;  // finite, but past the bound that keeps squared distances finite
          uint32_t u;
          std::memcpy(&u, &far, 4);
          store_u32le(&b[24], u);
        }, raw));
  const uint64_t tri = 24 + 12 * 5;
  m.add(c::kProxyIndex, "proxy_index", proxy([&](Bytes& b) { store_u32le(&b[tri], 5); }, raw));
  m.add(c::kProxyIndex, "proxy_index_repeated",
        proxy([&](Bytes& b) { store_u32le(&b[tri], load_u32le(&b[tri + 4])); }, raw));
  m.add(c::kProxyLimit, "proxy_triangles_2_40", proxy([](Bytes& b) { store_u64le(&b[16], uint64_t(1) << 40); }, raw));
  m.add(c::kDuplicateChunk, "duplicate_prxy", m.edit([](RawFile& f) { f.chunks.push_back(*f.find("prxy")); }, raw));
}


// Framed unit data (format 1.1): UFRM without its feature bit, the bit without UFRM, a bad
// frame offset, and a frame whose CRC does not match (raw and zstd units).
void frame_cases(Maker& m) {
  auto framed = make_base_file({.unit_frame_units = 2});
  auto framed_zstd = make_base_file({.zstd_units = true, .unit_frame_units = 1});
  if (!framed.ok() || !framed_zstd.ok()) std::abort();
  m.add(c::kUnitFrames, "unit_frames_without_bit", m.edit([](RawFile& f) { f.required_features = 0; }, &*framed));
  m.add(c::kUnitFrames, "unit_frames_bit_without_ufrm", m.edit([](RawFile& f) {
    f.chunks.erase(std::find_if(f.chunks.begin(), f.chunks.end(), [](const RawChunk& ch) {
      return std::memcmp(ch.type.data(), "UFRM", 4) == 0;
    }));
  }, &*framed));
  m.add(c::kUnitFrames, "unit_frames_offset", m.edit([](RawFile& f) { store_u64le(&f.content("UFRM")[8 + 16], 7); }, &*framed));
  m.add(c::kUnitFrames, "unit_frames_per_frame_0", m.edit([](RawFile& f) { store_u32le(&f.content("UFRM")[0], 0); }, &*framed));
  m.add(c::kUnitFrameCrc, "unit_frame_crc", m.edit([](RawFile& f) { f.content("UFRM")[8 + 8] ^= 1; }, &*framed));
  m.add(c::kUnitFrameCrc, "unit_frame_crc_zstd", m.edit([](RawFile& f) { f.content("UFRM")[8 + 16 + 8] ^= 1; }, &*framed_zstd));
  // A valid framed file (raw and zstd units) reports nothing: checked as their own cases.
}

}  // namespace

StatusOr<std::vector<Case>> make_corpus() {
  SLF_ASSIGN_OR_RETURN(Bytes base, make_base_file());
  SLF_ASSIGN_OR_RETURN(Bytes vq0, make_base_file({.vq = false}));
  SLF_ASSIGN_OR_RETURN(Bytes draco, make_base_file({.draco_mesh = true}));
  SLF_ASSIGN_OR_RETURN(Bytes proxy, make_base_file({.proxy = true}));
  SLF_ASSIGN_OR_RETURN(Bytes proxy_draco, make_base_file({.draco_mesh = true, .proxy = true}));
  Maker m(std::move(base), std::move(vq0), std::move(draco), std::move(proxy), std::move(proxy_draco));
  header_cases(m);
  table_cases(m);
  description_cases(m);
  unit_cases(m);
  table_content_cases(m);
  mesh_cases(m);
  metadata_cases(m);
  cross_cases(m);
  proxy_cases(m);
  frame_cases(m);
  return std::move(m.cases);
}

}  // namespace slf::corpus
