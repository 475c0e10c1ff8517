#include "slf/field.h"
#include "slf/advanced.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>

#include <glm/geometric.hpp>

#include "format/codec/unit_layout.h"
#include "format/container/chunk_io.h"
#include "format/container/chunks.h"
#include "format/container/mesh_chunk.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "format/geometry/direction.h"
#include "reader/src/stencil_blend.h"
#include "reader/src/triangle_locator.h"

namespace slf {

using namespace container;

namespace {

Status bad_direction(const glm::dvec3& d) { return InvalidArgument(describe_bad_direction(d)); }

// A chunk's content, loaded, checked and (if zstd) decoded on first use, exactly once.
struct LazyChunk {
  const container::ChunkEntry* entry = nullptr;
  std::once_flag once;
  Status status;
  const uint8_t* data = nullptr;
  std::vector<uint8_t> owned;
};

// kAveragesGood: check_unit_averages passed (LL3 reads only); kGood: check_unit passed.
enum UnitState : uint8_t { kUnchecked = 0, kGood = 1, kBad = 2, kAveragesGood = 3 };

}  // namespace

// The cursor's memos (defined with LookupCursor::Paths below).
struct StencilMemo;
struct StencilBlocks;
struct BlockPixels;
using VertexBlockPixels = std::array<BlockPixels, 4>;

// Hidden although Field is exported: its members are not part of libslf.so's interface.
struct [[gnu::visibility("hidden")]] Field::Impl {
  std::unique_ptr<RandomAccessFile> file;
  OpenOptions options;
  FileHeader info;
  std::vector<container::ChunkEntry> entries;
  FieldDescription desc;
  std::optional<DirectionalSphere> sphere;
  std::optional<UnitLayout> layout;
  std::vector<std::pair<std::string, std::string>> metadata;
  uint64_t group_count = 0;
  uint64_t payload_bytes_per_coefficient = 1;

  LazyChunk udat, uidx, ctab, pmsh, prxy;
  // Framed unit data (spec/slf.md section 8.1; frames.units_per_frame == 0: one frame, 1.0):
  // UDAT's content is assembled frame by frame, each verified and decoded on first use.
  const container::ChunkEntry* ufrm_entry = nullptr;
  UnitFrames frames;
  std::unique_ptr<uint8_t[]> udat_frames;  // the content, where frames are decoded or read to
  std::unique_ptr<std::once_flag[]> frame_once;
  std::vector<Status> frame_status;
  bool mesh_omitted = false;  // required feature bit 1: the mesh is regenerated, not read
  // Bytes held against max_memory_bytes. Shared with the cursors, whose bytes count too and
  // which give them back when they go, even after the field.
  std::shared_ptr<std::atomic<uint64_t>> memory_count = std::make_shared<std::atomic<uint64_t>>(0);
  std::atomic<uint64_t>& memory = *memory_count;
  std::unique_ptr<std::atomic<uint8_t>[]> unit_state;
  std::once_flag bulk_once;
  Status bulk_status;
  std::once_flag mesh_once;
  Status mesh_status;
  TriangleMesh mesh;
  std::once_flag locator_once;
  std::unique_ptr<detail::TriangleLocator> locator;
  std::once_flag proxy_once;
  Status proxy_status;
  std::optional<ProxyMesh> proxy;
  std::once_flag intersector_once;
  Status intersector_status;
  std::optional<MeshIntersector> intersector;

  std::string quoted_path() const { return "'" + info.path + "'"; }
  std::string where() const { return quoted_path() + ": "; }

  Status reserve_memory(uint64_t n, const std::string& what) {
    const Limits& l = options.limits;
    if (n > l.max_chunk_bytes)
      return LimitExceeded(where() + what + " needs " + std::to_string(n) +
                           " bytes, over the chunk limit of " + std::to_string(l.max_chunk_bytes) +
                           " (max_chunk_bytes)");
    return reserve_total(n, what);
  }
  // Against max_memory_bytes only: what is not one chunk's content (a cursor).
  Status reserve_total(uint64_t n, const std::string& what) {
    const Limits& l = options.limits;
    const uint64_t before = memory.fetch_add(n);
    if (before + n > l.max_memory_bytes || before + n < before) {
      memory.fetch_sub(n);
      return LimitExceeded(where() + what + " needs " + std::to_string(n) +
                           " more bytes, over the memory limit of " + std::to_string(l.max_memory_bytes) +
                           " (max_memory_bytes; " + std::to_string(before) + " in use)");
    }
    return Status::Ok();
  }

  Status load_chunk(LazyChunk& c) {
    std::call_once(c.once, [&] { c.status = load_chunk_now(c); });
    return c.status;
  }

  // A chunk that fails to load gives back what was reserved for it: the field stays open and
  // its other chunks may still load within the limit.
  Status load_chunk_now(LazyChunk& c) {
    uint64_t reserved = 0;
    Status s = load_chunk_bytes(c, reserved);
    if (!s.ok()) {
      memory.fetch_sub(reserved);
      c.owned = {};
      c.data = nullptr;
    }
    return s;
  }

  // `reserved` follows what is reserved for c here; on success it is c.owned.size().
  Status load_chunk_bytes(LazyChunk& c, uint64_t& reserved) {
    const container::ChunkEntry& e = *c.entry;
    const std::string name = "chunk '" + type_name(e.type) + "' at offset " + std::to_string(e.offset);
    // Sizes are checked against the limits before a single byte is allocated for them.
    std::vector<uint8_t> stored;
    const uint8_t* stored_ptr = nullptr;
    if (file->mapped()) {
      stored_ptr = file->mapped() + e.offset;
    } else {
      SLF_RETURN_IF_ERROR(reserve_memory(e.stored_length, name));
      reserved += e.stored_length;
      stored.resize(size_t(e.stored_length));
      if (Status s = file->read(e.offset, stored.size(), stored.data()); !s.ok())
        return s.with_context(quoted_path() + ": " + name);
      stored_ptr = stored.data();
    }
    if (options.verify_checksums && crc32c(stored_ptr, size_t(e.stored_length)) != e.crc)
      return ChecksumMismatch(where() + name + ": CRC-32C of the stored bytes does not match");
    if (e.coding == ChunkCoding::kNone) {
      if (file->mapped()) {
        c.data = stored_ptr;
      } else {
        c.owned = std::move(stored);
        c.data = c.owned.data();
      }
      return Status::Ok();
    }
    SLF_RETURN_IF_ERROR(reserve_memory(e.raw_length, name + " (decoded)"));
    reserved += e.raw_length;
    c.owned.resize(size_t(e.raw_length));
    if (Status s = zstd_decode_exact(stored_ptr, size_t(e.stored_length), c.owned.data(), e.raw_length); !s.ok())
      return FormatError(where() + name + ": " + s.message());
    if (!stored.empty()) {
      memory.fetch_sub(stored.size());
      reserved -= stored.size();
      stored = {};
    }
    c.data = c.owned.data();
    return Status::Ok();
  }

  Status open(const std::string& path, const OpenOptions& opts);
  Status check_index();
  Status load_frame_index(const Header& h);
  Status load_frame_now(uint64_t f);
  Status load_bulk();
  Status load_mesh();
  Status regenerate_mesh();
  Status check_mesh_shape(const TriangleMesh& m) const;
  Status load_proxy();
  Status decode_proxy();  // load_proxy's work once the chunk's bytes are loaded
  Status build_locator();

  UnitRecord record(uint64_t u) const { return load_unit_record(uidx.data + u * kUnitRecordSize); }

  UnitView view_unchecked(uint64_t u) const {
    const UnitRecord r = record(u);
    UnitView v;
    v.tags = udat.data + r.data_offset;
    v.flags = v.tags + kSubblockCount;
    v.offsets = v.flags + 8 * size_t(r.nonnull_subblocks);
    v.stream = v.offsets + 2 * size_t(r.nonnull_subblocks);
    v.nonnull_subblocks = r.nonnull_subblocks;
    v.coefficient_count = r.coefficient_count;
    v.channels = desc.channels;
    v.stream_bytes = uint64_t(r.coefficient_count) * payload_bytes_per_coefficient;
    if (desc.vq) {
      const uint8_t* t = ctab.data + (u / uint64_t(desc.group_size)) * colour_table_stride(desc.channels);
      v.table = t + 4;
      v.table_entries = load_u16le(t);
    }
    return v;
  }

  // Ensures the bulk chunks are loaded and unit u is checked; one atomic load after the first
  // time. Threads racing on an unchecked unit each check it: the result is the same.
  Status unit_ready(uint64_t u) {
    if (unit_state[u].load(std::memory_order_acquire) == kGood) return Status::Ok();
    SLF_RETURN_IF_ERROR(load_bulk());
    if (frames.units_per_frame) {
      const uint64_t f = u / frames.units_per_frame;
      std::call_once(frame_once[f], [&] { frame_status[f] = load_frame_now(f); });
      SLF_RETURN_IF_ERROR(frame_status[f]);
    }
    if (Status s = check_unit(view_unchecked(u)); !s.ok()) {
      unit_state[u].store(kBad, std::memory_order_release);
      return FormatError(where() + "unit " + std::to_string(u) + " at UDAT byte " +
                         std::to_string(record(u).data_offset) + ": " + s.message());
    }
    unit_state[u].store(kGood, std::memory_order_release);
    return Status::Ok();
  }

  // As unit_ready for reads of the LL3 averages alone: the unit's frame is loaded and
  // check_unit_averages run (a fraction of check_unit's reads) unless the unit is checked.
  Status averages_ready(uint64_t u) {
    const uint8_t state = unit_state[u].load(std::memory_order_acquire);
    if (state == kGood || state == kAveragesGood) return Status::Ok();
    SLF_RETURN_IF_ERROR(load_bulk());
    if (frames.units_per_frame) {
      const uint64_t f = u / frames.units_per_frame;
      std::call_once(frame_once[f], [&] { frame_status[f] = load_frame_now(f); });
      SLF_RETURN_IF_ERROR(frame_status[f]);
    }
    if (Status s = check_unit_averages(view_unchecked(u)); !s.ok())
      return FormatError(where() + "unit " + std::to_string(u) + " at UDAT byte " +
                         std::to_string(record(u).data_offset) + ": " + s.message());
    // Never over kGood (a thread that checked the whole unit meanwhile).
    uint8_t expected = kUnchecked;
    unit_state[u].compare_exchange_strong(expected, kAveragesGood, std::memory_order_acq_rel);
    return Status::Ok();
  }

  // Memory still reserved for a chunk that is about to be dropped.
  void release(LazyChunk& c) { memory.fetch_sub(c.owned.size()); }

  // The reconstructed sample (row, col) of `vertex`'s sphere into px (channels bytes).
  Status decode_sample(uint64_t vertex, Cell cell, PathCursor* path, DecodeStats* stats, uint8_t* px) {
    const UnitLayout::Location loc = layout->locate(int64_t(vertex), cell.row, cell.col);
    SLF_RETURN_IF_ERROR(unit_ready(uint64_t(loc.unit)));
    const UnitView v = view_unchecked(uint64_t(loc.unit));
    if (path)
      decode_pixel_incremental(v, loc.row, loc.col, *path, px, RankMethod::kPopcount, stats);
    else
      decode_pixel(v, loc.row, loc.col, px);
    return Status::Ok();
  }

  // Where one direction falls on the directional sphere, found once per direction.
  struct Probe {
    CellStencil stencil;  // kInterpolated
    Cell nearest;         // kNearest
  };
  Probe probe(const glm::dvec3& omega, Filter filter) const {
    Probe p;
    if (filter == Filter::kInterpolated)
      p.stencil = sphere->stencil(omega);
    else
      p.nearest = sphere->locate_unchecked(omega);
    return p;
  }
  // Ok for no cursor, or one of this field's that has its paths.
  Status usable(const LookupCursor* cursor) const {
    if (!cursor) return Status::Ok();
    if (cursor->owner_ != this) return InvalidArgument("cursor belongs to another field");
    return cursor->status();
  }
  Status lookup_one(uint64_t vertex, Filter filter, LookupCursor* cursor, const Probe& probe, Rgba& out);
  // An interpolated lookup's samples through the cursor's block memo (`blocks` and `pixels`
  // its vertex's), for a stencil not all of whose cells the colour memo holds.
  // known[i]: where the colour memo holds cell i, or -1.
  Status stencil_through_blocks(uint64_t vertex, const CellStencil& st, const StencilMemo& memo,
                                const std::array<int, 4>& known, StencilBlocks& blocks, VertexBlockPixels& pixels,
                                PathCursor& path, DecodeStats* stats, std::array<std::array<uint8_t, 4>, 4>& px);
  // The 16 pixels of the 4 x 4 block holding `loc`, through `path`, which ends on loc's leaf.
  Status decode_block(const UnitLayout::Location& loc, PathCursor& path, DecodeStats* stats, BlockPixels& out);
  // The samples of hit's vertices k with weight[k] > 0, vertex k at probes[k], blended with
  // those weights (straight alpha: colour weighted by alpha too). The weights need not sum
  // to 1; they are renormalised.
  Status blend(const detail::TriangleHit& hit, const std::array<double, 3>& weights,
               const std::array<const Probe*, 3>& probes, Filter filter, LookupCursor* cursor, Rgba& out);
  Status build_intersector();
};

Field::Field(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Field::~Field() = default;

// The samples an interpolated lookup of one vertex blended last. A turntable's next frame
// asks mostly the same cells again (a 1-degree step stays inside a level-4 cell about five
// frames in six), and a stencil's up to four cells share less of the Haar path with each other
// than a nearest lookup shares with its previous frame: without this, every interpolated lookup
// walked the path up to four times (7 x the nearest lookup's steady cost, spec/bench.md).
struct StencilMemo {
  static constexpr uint32_t kNoCell = UINT32_MAX;
  std::array<uint32_t, 4> cell{kNoCell, kNoCell, kNoCell, kNoCell};  // row * width + col
  std::array<std::array<uint8_t, 4>, 4> rgba{};
  int find(uint32_t key) const {
    for (int k = 0; k < 4; ++k)
      if (cell[size_t(k)] == key) return k;
    return -1;
  }
};

// Behind the colour memo, for the lookups it cannot serve: the reconstructed pixels of the
// 4 x 4 blocks (Haar tree level 2 nodes, aligned in the unit) that held the vertex's recent
// stencil cells, most recently used first. A step that brings a new cell into the stencil
// mostly finds it in a block an earlier stencil used (spec/bench.md: the level 7 / 5 turntable
// asks a new cell in two frames of three, a new block in one of six), and a block costs about
// what one cell costs: its 16 pixels' finest details lie in the same three subblocks, so the
// same three chains of dependent reads into the unit (misses, at 65,538 vertices) serve 16
// pixels instead of 4.
struct StencilBlocks {
  static constexpr int kSlots = 4;  // a stencil has at most 4 cells
  static constexpr uint32_t kNoBlock = UINT32_MAX;
  std::array<uint32_t, kSlots> key{kNoBlock, kNoBlock, kNoBlock, kNoBlock};  // most recent first
  std::array<uint8_t, kSlots> slot{0, 1, 2, 3};  // key[k]'s pixels are the vertex's pixels[slot[k]]
};
// 16 pixels, row-major, 4 bytes each (alpha 255 for RGB): one cache line.
struct alignas(64) BlockPixels {
  std::array<std::array<uint8_t, 4>, 16> rgba;
};
static_assert(sizeof(BlockPixels) == 64);
static_assert(std::tuple_size_v<VertexBlockPixels> == StencilBlocks::kSlots);

struct LookupCursor::Paths {
  std::vector<PathCursor> at;     // one per vertex; empty when `status` says why not
  std::vector<StencilMemo> memo;  // one per vertex; empty when `status` says why not
  // One per vertex, allocated (and counted against max_memory_bytes) by the first interpolated
  // lookup given the cursor: empty before, and for good when they did not fit (then lookups go
  // without them, to the same colours).
  std::vector<StencilBlocks> blocks;
  std::vector<VertexBlockPixels> block_pixels;
  bool blocks_tried = false;
  Status status;
  std::shared_ptr<std::atomic<uint64_t>> memory_count;  // the field's, which `bytes` are part of
  uint64_t bytes = 0;
  // The direction lookup_vertices located last: callers that look up one direction in runs of
  // vertices (the viewer, a frame's front vertices run by run) locate it once, which matters
  // for the stencil (a few hundred ns, against tens for a remembered sample). Compared bit for
  // bit: -0 and +0 can fall on different faces.
  std::array<uint64_t, 3> probe_bits{};
  Filter probe_filter = Filter::kNearest;
  bool probe_valid = false;
  Field::Impl::Probe probe;

  ~Paths() {
    if (memory_count) memory_count->fetch_sub(bytes);
  }
  const Field::Impl::Probe& probe_for(const Field::Impl& field, const glm::dvec3& omega, Filter filter) {
    static_assert(sizeof(glm::dvec3) == 3 * sizeof(uint64_t));
    std::array<uint64_t, 3> bits;
    std::memcpy(bits.data(), &omega[0], sizeof(bits));
    if (!probe_valid || bits != probe_bits || filter != probe_filter) {
      probe = field.probe(omega, filter);
      probe_bits = bits;
      probe_filter = filter;
      probe_valid = true;
    }
    return probe;
  }
  // Whether the block memo is there, allocating it the first time it is asked for.
  bool ensure_blocks(Field::Impl& field);
};

// A path and a stencil memo per vertex, 152 bytes.
constexpr uint64_t kCursorBytesPerVertex = sizeof(PathCursor) + sizeof(StencilMemo);
static_assert(kCursorBytesPerVertex == 152, "spec/slf.md section 14 and the headers say 152");
// The block memo, per vertex, from the first interpolated lookup.
constexpr uint64_t kBlockMemoBytesPerVertex = sizeof(StencilBlocks) + sizeof(VertexBlockPixels);
static_assert(kBlockMemoBytesPerVertex == 276, "spec/slf.md section 14 and the headers say 276");

bool LookupCursor::Paths::ensure_blocks(Field::Impl& field) {
  if (!blocks.empty()) return true;
  if (blocks_tried || !status.ok()) return false;
  blocks_tried = true;
  const uint64_t vertices = at.size();
  const std::optional<uint64_t> n = checked_mul(vertices, kBlockMemoBytesPerVertex);
  if (!n || !field.reserve_total(*n, "a LookupCursor's block memo").ok()) return false;
  bytes += *n;  // given back with the paths (memory_count is the field's, set with them)
  blocks.resize(size_t(vertices));
  block_pixels.resize(size_t(vertices));
  return true;
}

// The cursor's state is reserved against max_memory_bytes before it is allocated (vertex_count
// x 152 bytes): at the default max_vertices one cursor would be 9.5 GiB.
LookupCursor::LookupCursor(const Field& field)
    : owner_(field.impl_.get()), paths_(std::make_unique<Paths>()) {
  Field::Impl& m = *field.impl_;
  const uint64_t vertices = field.vertex_count();
  const std::string what = "a LookupCursor (" + std::to_string(vertices) + " vertices x " +
                           std::to_string(kCursorBytesPerVertex) + " bytes)";
  const std::optional<uint64_t> bytes = checked_mul(vertices, kCursorBytesPerVertex);
  paths_->status = bytes ? m.reserve_total(*bytes, what) : LimitExceeded(m.where() + what + " needs more than 2^64 bytes");
  if (!paths_->status.ok()) return;
  paths_->memory_count = m.memory_count;
  paths_->bytes = *bytes;
  paths_->at.resize(size_t(vertices));
  paths_->memo.resize(size_t(vertices));
}
LookupCursor::~LookupCursor() = default;
LookupCursor::LookupCursor(LookupCursor&&) noexcept = default;
LookupCursor& LookupCursor::operator=(LookupCursor&&) noexcept = default;

// A moved-from cursor holds nothing: it answers as unusable instead of dereferencing null.
const Status& LookupCursor::status() const {
  static const Status moved_from = InvalidArgument("the LookupCursor was moved from; it holds no state");
  return paths_ ? paths_->status : moved_from;
}

void LookupCursor::reset() {
  stats = {};
  if (!paths_) return;
  for (PathCursor& p : paths_->at) p.reset();
  std::fill(paths_->memo.begin(), paths_->memo.end(), StencilMemo{});
  std::fill(paths_->blocks.begin(), paths_->blocks.end(), StencilBlocks{});
  paths_->probe_valid = false;
}

Status Field::Impl::open(const std::string& path, const OpenOptions& opts) {
  options = opts;
  info.path = path;
  SLF_ASSIGN_OR_RETURN(file, RandomAccessFile::Open(path, opts.mode == OpenMode::kMmap
                                                              ? RandomAccessFile::Mode::kMmap
                                                              : RandomAccessFile::Mode::kPread));
  const uint64_t size = file->size();
  std::array<uint8_t, kHeaderSize> head{};
  const size_t head_n = size_t(std::min<uint64_t>(size, kHeaderSize));
  SLF_RETURN_IF_ERROR(file->read(0, head_n, head.data()));
  auto header = parse_header(std::span<const uint8_t>(head.data(), head_n), size);
  if (!header.ok()) return header.status().with_context(quoted_path());
  const Header& h = *header;
  info.version_major = h.version_major;
  info.version_minor = h.version_minor;
  info.required_features = h.required_features;
  info.compatible_features = h.compatible_features;
  info.file_size = h.file_size;
  info.table_offset = h.table_offset;
  if (h.chunk_count > opts.limits.max_chunks)
    return LimitExceeded(where() + std::to_string(h.chunk_count) + " chunks exceed the limit of " +
                         std::to_string(opts.limits.max_chunks));
  std::vector<uint8_t> table(size_t(h.chunk_count) * kChunkEntrySize);
  SLF_RETURN_IF_ERROR(file->read(h.table_offset, table.size(), table.data()));
  auto parsed = parse_chunk_table(table, h);
  if (!parsed.ok()) return parsed.status().with_context(quoted_path());
  entries = std::move(*parsed);
  // spec/slf.md section 2: the bytes between a chunk's end and the next 8-byte boundary are
  // zero (validator code 2008), so a file has exactly one valid byte sequence. At most 7
  // bytes a chunk; the table parse already bounded every chunk by table_offset.
  for (const container::ChunkEntry& e : entries) {
    const uint64_t end = e.offset + e.stored_length;
    const size_t n = size_t(align_up(end, 8) - end);
    if (n == 0) continue;
    uint8_t pad[8] = {};
    SLF_RETURN_IF_ERROR(file->read(end, n, pad));
    for (size_t i = 0; i < n; ++i)
      if (pad[i] != 0)
        return FormatError(where() + "padding byte at offset " + std::to_string(end + i) + " after chunk '" +
                           type_name(e.type) + "' is " + std::to_string(pad[i]) + ", not 0");
  }
  const container::ChunkEntry* fdsc = nullptr;
  const container::ChunkEntry* meta = nullptr;
  for (const container::ChunkEntry& e : entries) {
    info.chunks.push_back({type_name(e.type), is_critical(e.type), is_known_type(e.type),
                           coding_name(e.coding), e.crc, e.offset, e.stored_length, e.raw_length});
    if (e.type == kFieldDesc) fdsc = &e;
    if (e.type == kMetadata) meta = &e;
    if (e.type == kUnitData) udat.entry = &e;
    if (e.type == kUnitIndex) uidx.entry = &e;
    if (e.type == kColourTables) ctab.entry = &e;
    if (e.type == kPositionalMesh) pmsh.entry = &e;
    if (e.type == kProxy) prxy.entry = &e;
    if (e.type == kUnitFrames) ufrm_entry = &e;
  }
  // Format 1.1, required feature bit 1: a generated mesh left out of the file (no PMSH).
  mesh_omitted = (h.required_features & kFeatureGeneratedMeshOmitted) != 0;
  if (mesh_omitted && h.version_minor < kVersionMinorGeneratedMeshOmitted)
    return FormatError(where() + "required feature bit 1 (generated mesh omitted) in a version 1." +
                       std::to_string(h.version_minor) + " file: it belongs to 1.1");
  if (mesh_omitted && pmsh.entry)
    return FormatError(where() + "chunk 'PMSH' present although required feature bit 1 says the mesh is omitted");
  for (auto [entry, name] : {std::pair{fdsc, "FDSC"}, {udat.entry, "UDAT"}, {uidx.entry, "UIDX"},
                             {mesh_omitted ? fdsc : pmsh.entry, "PMSH"}})
    if (!entry) return FormatError(where() + "required chunk '" + std::string(name) + "' is missing");

  LazyChunk fdsc_chunk;
  fdsc_chunk.entry = fdsc;
  if (fdsc->raw_length > 4096) return FormatError(where() + "'FDSC' raw_length " + std::to_string(fdsc->raw_length) + " is implausible");
  SLF_RETURN_IF_ERROR(load_chunk(fdsc_chunk));
  auto d = parse_field_description({fdsc_chunk.data, size_t(fdsc->raw_length)}, h.version_minor);
  if (!d.ok()) return d.status().with_context(quoted_path());
  desc = *d;
  release(fdsc_chunk);
  if (mesh_omitted && desc.positional_kind != PositionalKind::kGenerated)
    return FormatError(where() + "required feature bit 1 (generated mesh omitted) with an explicit mesh "
                       "(positional_kind 1), which cannot be regenerated");
  if (desc.vertex_count > opts.limits.max_vertices)
    return LimitExceeded(where() + std::to_string(desc.vertex_count) + " vertices exceed the limit of " +
                         std::to_string(opts.limits.max_vertices));
  if (desc.unit_count > opts.limits.max_units)
    return LimitExceeded(where() + std::to_string(desc.unit_count) + " units exceed the limit of " +
                         std::to_string(opts.limits.max_units));
  if (desc.vq != (ctab.entry != nullptr))
    return FormatError(where() + (desc.vq ? "VQ field without a 'CTAB' chunk" : "'CTAB' chunk in a field without VQ"));
  SLF_ASSIGN_OR_RETURN(DirectionalSphere ds, DirectionalSphere::Create(desc.directional_level, desc.directional_map));
  sphere = ds;
  SLF_ASSIGN_OR_RETURN(UnitLayout ul, UnitLayout::Create(desc.directional_level, int64_t(desc.vertex_count)));
  layout = ul;
  group_count = (desc.unit_count + uint64_t(desc.group_size) - 1) / uint64_t(desc.group_size);
  payload_bytes_per_coefficient = desc.vq ? 1 : uint64_t(desc.channels);

  if (meta) {
    LazyChunk mc;
    mc.entry = meta;
    SLF_RETURN_IF_ERROR(load_chunk(mc));
    auto m = parse_metadata({mc.data, size_t(meta->raw_length)}, opts.limits);
    if (!m.ok()) return m.status().with_context(quoted_path());
    metadata = std::move(*m);
    release(mc);
  }
  SLF_RETURN_IF_ERROR(check_index());
  SLF_RETURN_IF_ERROR(load_frame_index(h));
  SLF_RETURN_IF_ERROR(reserve_memory(desc.unit_count, "unit check flags"));
  unit_state.reset(new std::atomic<uint8_t>[size_t(desc.unit_count)]);
  for (uint64_t u = 0; u < desc.unit_count; ++u) unit_state[u].store(kUnchecked, std::memory_order_relaxed);
  if (opts.eager) {
    for (uint64_t u = 0; u < desc.unit_count; ++u) SLF_RETURN_IF_ERROR(unit_ready(u));
    SLF_RETURN_IF_ERROR(load_mesh());
    SLF_RETURN_IF_ERROR(load_proxy());
  }
  return Status::Ok();
}

Status Field::Impl::check_index() {
  const container::ChunkEntry& e = *uidx.entry;
  auto expected = checked_mul(desc.unit_count, kUnitRecordSize);
  if (!expected || e.raw_length != *expected)
    return FormatError(where() + "'UIDX' raw_length " + std::to_string(e.raw_length) + ", expected 16 * " +
                       std::to_string(desc.unit_count) + " units");
  SLF_RETURN_IF_ERROR(load_chunk(uidx));
  uint64_t offset = 0, coefficients = 0, nonnull = 0;
  for (uint64_t u = 0; u < desc.unit_count; ++u) {
    const uint8_t* p = uidx.data + u * kUnitRecordSize;
    const UnitRecord r = load_unit_record(p);
    const std::string at = where() + "'UIDX' record " + std::to_string(u) + ": ";
    if (load_u16le(p + 14) != 0) return FormatError(at + "reserved field is not 0");
    if (r.coefficient_count > uint32_t(kUnitPixels))
      return FormatError(at + "coefficient_count " + std::to_string(r.coefficient_count) + " > 16384");
    if (r.nonnull_subblocks > kSubblockCount)
      return FormatError(at + "nonnull_subblocks " + std::to_string(r.nonnull_subblocks) + " > 256");
    if (r.data_offset != offset)
      return FormatError(at + "data_offset " + std::to_string(r.data_offset) + ", expected " + std::to_string(offset));
    offset += unit_payload_length(r.coefficient_count, r.nonnull_subblocks, desc.vq, desc.channels);
    coefficients += r.coefficient_count;
    nonnull += r.nonnull_subblocks;
  }
  if (offset != udat.entry->raw_length)
    return FormatError(where() + "the units end at UDAT byte " + std::to_string(offset) + " but 'UDAT' has raw_length " +
                       std::to_string(udat.entry->raw_length));
  if (coefficients != desc.coefficient_total || nonnull != desc.nonnull_total)
    return FormatError(where() + "'FDSC' coefficient_total/nonnull_total disagree with the unit index");
  const double alpha = double(coefficients) / double(uint64_t(kUnitPixels) * desc.unit_count);
  const double beta = double(nonnull) / double(uint64_t(kSubblockCount) * desc.unit_count);
  if (alpha != desc.stated_alpha || beta != desc.stated_beta)
    return FormatError(where() + "'FDSC' stated_alpha/stated_beta disagree with the unit index");
  return Status::Ok();
}

// UFRM: present iff required-feature bit 0 is set. Checked against the unit index, so that
// every frame's raw range is known and (without coding) equals its stored range.
Status Field::Impl::load_frame_index(const Header& h) {
  const bool framed = (h.required_features & kFeatureFramedUnits) != 0;
  if (framed != (ufrm_entry != nullptr))
    return FormatError(where() + (framed ? "required feature 'framed unit data' (bit 0) without a 'UFRM' chunk"
                                         : "'UFRM' chunk without required feature bit 0 (framed unit data)"));
  if (!framed) return Status::Ok();
  const uint64_t most = kUnitFramesHeadSize + kUnitFrameRecordSize * desc.unit_count;
  if (ufrm_entry->raw_length > most)
    return FormatError(where() + "'UFRM' raw_length " + std::to_string(ufrm_entry->raw_length) +
                       " exceeds one frame per unit (" + std::to_string(most) + ")");
  LazyChunk c;
  c.entry = ufrm_entry;
  SLF_RETURN_IF_ERROR(load_chunk(c));
  auto parsed = parse_unit_frames({c.data, size_t(ufrm_entry->raw_length)}, desc.unit_count, udat.entry->stored_length);
  release(c);
  if (!parsed.ok()) return parsed.status().with_context(quoted_path());
  if (udat.entry->coding == ChunkCoding::kNone)
    for (uint64_t f = 0; f < parsed->frame_count(); ++f)
      if (parsed->frames[f].stored_offset != record(parsed->first_unit(f)).data_offset)
        return FormatError(where() + "'UFRM' frame " + std::to_string(f) + ": stored_offset " +
                           std::to_string(parsed->frames[f].stored_offset) + ", but without coding it is unit " +
                           std::to_string(parsed->first_unit(f)) + "'s data_offset " +
                           std::to_string(record(parsed->first_unit(f)).data_offset));
  SLF_RETURN_IF_ERROR(reserve_memory(parsed->frame_count() * (sizeof(std::once_flag) + sizeof(Status)), "frame flags"));
  frames = std::move(*parsed);
  frame_once.reset(new std::once_flag[frames.frame_count()]);
  frame_status.resize(frames.frame_count());
  return Status::Ok();
}

// Frame f of framed unit data: its stored bytes checked against its CRC and decoded (or read)
// into its part of the content. Only unit_ready calls it, once per frame.
Status Field::Impl::load_frame_now(uint64_t f) {
  const container::ChunkEntry& e = *udat.entry;
  const uint64_t first = frames.first_unit(f);
  const uint64_t next = first + frames.units_per_frame;
  const uint64_t raw_begin = record(first).data_offset;
  const uint64_t raw_end = next < desc.unit_count ? record(next).data_offset : e.raw_length;
  const uint64_t stored_begin = frames.frames[f].stored_offset;
  const uint64_t stored_end = frames.stored_end(f, e.stored_length);
  const std::string name = "'UDAT' frame " + std::to_string(f) + " (units " + std::to_string(first) + ".." +
                           std::to_string(std::min(next, desc.unit_count) - 1) + ") at offset " +
                           std::to_string(e.offset + stored_begin);
  const size_t n = size_t(stored_end - stored_begin);
  std::vector<uint8_t> stored;
  const uint8_t* p = nullptr;
  if (file->mapped()) {
    p = file->mapped() + e.offset + stored_begin;
  } else if (e.coding == ChunkCoding::kNone) {
    if (Status s = file->read(e.offset + stored_begin, n, udat_frames.get() + raw_begin); !s.ok())
      return s.with_context(quoted_path() + ": " + name);
    p = udat_frames.get() + raw_begin;
  } else {
    SLF_RETURN_IF_ERROR(reserve_memory(n, name));
    stored.resize(n);
    Status s = file->read(e.offset + stored_begin, n, stored.data());
    memory.fetch_sub(n);
    if (!s.ok()) return s.with_context(quoted_path() + ": " + name);
    p = stored.data();
  }
  if (options.verify_checksums && crc32c(p, n) != frames.frames[f].crc)
    return ChecksumMismatch(where() + name + ": CRC-32C of the stored bytes does not match 'UFRM'");
  if (e.coding == ChunkCoding::kNone) return Status::Ok();  // in place (mapped) or read above
  if (Status s = zstd_decode_exact(p, n, udat_frames.get() + raw_begin, raw_end - raw_begin); !s.ok())
    return FormatError(where() + name + ": " + s.message());
  return Status::Ok();
}

// UDAT and CTAB, the chunks every lookup needs, and the figure that depends on both. Framed
// unit data is only placed here; its frames load as units need them (unit_ready).
Status Field::Impl::load_bulk() {
  std::call_once(bulk_once, [&] {
    bulk_status = [&]() -> Status {
      if (!frames.units_per_frame) {
        SLF_RETURN_IF_ERROR(load_chunk(udat));
      } else if (file->mapped() && udat.entry->coding == ChunkCoding::kNone) {
        udat.data = file->mapped() + udat.entry->offset;
      } else {
        // Not zero-filled: pages no frame reaches are never touched.
        SLF_RETURN_IF_ERROR(reserve_memory(udat.entry->raw_length, "'UDAT' (decoded frames)"));
        udat_frames.reset(new uint8_t[size_t(udat.entry->raw_length)]);
        udat.data = udat_frames.get();
      }
      uint64_t colour_bytes = 0;
      if (desc.vq) {
        const uint64_t stride = colour_table_stride(desc.channels);
        if (ctab.entry->raw_length != group_count * stride)
          return FormatError(where() + "'CTAB' raw_length " + std::to_string(ctab.entry->raw_length) + ", expected " +
                             std::to_string(group_count) + " tables of " + std::to_string(stride) + " bytes");
        SLF_RETURN_IF_ERROR(load_chunk(ctab));
        for (uint64_t g = 0; g < group_count; ++g) {
          const uint8_t* t = ctab.data + g * stride;
          const unsigned entries = load_u16le(t);
          const std::string at = where() + "'CTAB' table " + std::to_string(g) + ": ";
          if (entries < 1 || entries > 256) return FormatError(at + "entries " + std::to_string(entries) + " outside 1..256");
          if (load_u16le(t + 2)) return FormatError(at + "reserved field is not 0");
          for (uint64_t i = 4 + uint64_t(entries) * uint64_t(desc.channels); i < stride; ++i)
            if (t[i]) return FormatError(at + "unused entries are not 0");
          colour_bytes += uint64_t(entries) * uint64_t(desc.channels);
        }
      }
      const uint64_t raw = desc.vertex_count * sphere_samples(desc.directional_level) * uint64_t(desc.channels);
      if (double(raw) / double(udat.entry->raw_length + colour_bytes) != desc.stated_ratio)
        return FormatError(where() + "'FDSC' stated_ratio disagrees with the units and tables");
      return Status::Ok();
    }();
  });
  return bulk_status;
}

Status Field::Impl::load_mesh() {
  std::call_once(mesh_once, [&] {
    mesh_status = [&]() -> Status {
      if (mesh_omitted) return regenerate_mesh();
      if (pmsh.entry->raw_length < kMeshHeaderSize)
        return FormatError(where() + "'PMSH' is shorter than its 24-byte head");
      SLF_RETURN_IF_ERROR(load_chunk(pmsh));
      auto m = decode_mesh_chunk({pmsh.data, size_t(pmsh.entry->raw_length)}, desc.vertex_count, options.limits);
      if (!m.ok()) return m.status().with_context(quoted_path());
      SLF_RETURN_IF_ERROR(check_mesh_shape(*m));
      mesh = std::move(*m);
      release(pmsh);
      pmsh.owned = {};
      return Status::Ok();
    }();
  });
  return mesh_status;
}

// spec/slf.md section 6: closed, outward, star-shaped (validator 6011, 6012) and, with a
// generated sphere, its vertices (6013): what `ray` relies on to find a point's triangle.
Status Field::Impl::check_mesh_shape(const TriangleMesh& m) const {
  const std::string at = where() + "'PMSH' at offset " + std::to_string(pmsh.entry->offset) + ": ";
  const MeshShapeFault f = find_mesh_shape_fault(m.vertices, m.triangles);
  switch (f.kind) {
    case MeshShapeFault::kNone: break;
    case MeshShapeFault::kRepeatedEdge:
      return FormatError(at + "edge " + std::to_string(f.from) + " -> " + std::to_string(f.to) +
                         " is used by two triangles with the same winding");
    case MeshShapeFault::kOpenEdge:
      return FormatError(at + "edge " + std::to_string(f.from) + " -> " + std::to_string(f.to) +
                         " has no opposite edge (open mesh)");
    case MeshShapeFault::kInward:
      return FormatError(at + "triangle " + std::to_string(f.triangle) + " is clockwise or flat seen from outside");
    case MeshShapeFault::kNotStarShaped:
      return FormatError(at + "the triangles cover the sphere " + std::to_string(f.coverings) +
                         " times seen from the origin (not star-shaped)");
  }
  if (desc.positional_kind != PositionalKind::kGenerated) return Status::Ok();
  SLF_ASSIGN_OR_RETURN(TriangleMesh generated, generated_mesh_as_stored(desc.positional_base, desc.positional_level));
  for (size_t i = 0; i < m.vertices.size(); ++i)
    if (m.vertices[i] != generated.vertices[i])
      return FormatError(at + "vertex " + std::to_string(i) + " is not the generated sphere's vertex rounded to f32");
  return Status::Ok();
}

// spec/slf.md section 6: a generated mesh reads as the generated sphere's vertices rounded to
// f32, triangles in canonical order: exactly what a stored PMSH of the same field reads as.
Status Field::Impl::regenerate_mesh() {
  const uint64_t triangles = 2 * desc.vertex_count - 4;  // V = 2 + F / 2
  if (triangles > options.limits.max_triangles)
    return LimitExceeded(where() + "the generated mesh's " + std::to_string(triangles) +
                         " triangles exceed the limit of " + std::to_string(options.limits.max_triangles));
  auto generated = generated_mesh_as_stored(desc.positional_base, desc.positional_level);
  if (!generated.ok()) return generated.status().with_context(where() + "regenerating the positional mesh");
  mesh = std::move(*generated);
  return Status::Ok();
}

Status Field::Impl::load_proxy() {
  if (!prxy.entry) return Status::Ok();
  std::call_once(proxy_once, [&] {
    proxy_status = [&]() -> Status {
      if (prxy.entry->raw_length < kMeshHeaderSize)
        return FormatError(where() + "'prxy' at offset " + std::to_string(prxy.entry->offset) +
                           " is shorter than its 24-byte head");
      SLF_RETURN_IF_ERROR(load_chunk(prxy));
      const Status s = decode_proxy();
      // The chunk's bytes are not needed after decoding, whether it succeeded or not.
      release(prxy);
      prxy.owned = {};
      return s;
    }();
  });
  return proxy_status;
}

Status Field::Impl::decode_proxy() {
  const std::span<const uint8_t> bytes(prxy.data, size_t(prxy.entry->raw_length));
  auto counts = parse_proxy_head(bytes, options.limits);
  if (!counts.ok()) return counts.status().with_context(quoted_path());
  // The decoded mesh stays for the field's life, unlike the chunk's bytes: it is reserved
  // before decoding, from counts the limits have bounded (but not so far that 24 V + 12 T
  // cannot overflow: the limits are the caller's).
  const auto vertex_bytes = checked_mul(counts->vertices, sizeof(glm::dvec3));
  const auto triangle_bytes = checked_mul(counts->triangles, sizeof(std::array<uint32_t, 3>));
  const auto decoded = vertex_bytes && triangle_bytes ? checked_add(*vertex_bytes, *triangle_bytes) : std::nullopt;
  if (!decoded)
    return LimitExceeded(where() + "'prxy': " + std::to_string(counts->vertices) + " vertices and " +
                         std::to_string(counts->triangles) + " triangles need more than 2^64 bytes");
  SLF_RETURN_IF_ERROR(reserve_memory(*decoded, "the depth proxy (decoded)"));
  auto p = decode_proxy_chunk(bytes, options.limits);
  if (!p.ok()) {
    memory.fetch_sub(*decoded);
    return p.status().with_context(quoted_path());
  }
  proxy = std::move(*p);
  return Status::Ok();
}

Status Field::Impl::build_locator() {
  SLF_RETURN_IF_ERROR(load_mesh());
  std::call_once(locator_once, [&] { locator = std::make_unique<detail::TriangleLocator>(mesh); });
  return Status::Ok();
}

StatusOr<std::unique_ptr<Field>> Field::Open(const std::string& path, const OpenOptions& options) {
  auto impl = std::make_unique<Impl>();
  SLF_RETURN_IF_ERROR(impl->open(path, options));
  return std::unique_ptr<Field>(new Field(std::move(impl)));
}

const FieldDescription& Field::description() const { return impl_->desc; }
const FileHeader& Field::file_header() const { return impl_->info; }
int Field::sphere_width() const { return impl_->sphere->width(); }
int Field::sphere_height() const { return impl_->sphere->height(); }
uint64_t Field::vertex_count() const { return impl_->desc.vertex_count; }
uint64_t Field::unit_count() const { return impl_->desc.unit_count; }
uint64_t Field::group_count() const { return impl_->group_count; }
int Field::channels() const { return impl_->desc.channels; }
const std::vector<std::pair<std::string, std::string>>& Field::metadata() const { return impl_->metadata; }
uint64_t Field::memory_in_use() const { return impl_->memory.load(); }

std::optional<std::string_view> Field::metadata_value(std::string_view key) const {
  const auto& m = impl_->metadata;
  auto it = std::lower_bound(m.begin(), m.end(), key, [](const auto& e, std::string_view k) { return e.first < k; });
  if (it == m.end() || it->first != key) return std::nullopt;
  return std::string_view(it->second);
}

Status Field::Impl::lookup_one(uint64_t vertex, Filter filter, LookupCursor* cursor, const Probe& probe,
                               Rgba& out) {
  PathCursor* path = cursor ? &cursor->paths_->at[vertex] : nullptr;
  DecodeStats* stats = cursor ? &cursor->stats : nullptr;
  out = {0, 0, 0, 255};
  if (filter == Filter::kNearest) return decode_sample(vertex, probe.nearest, path, stats, out.data());
  detail::StencilBlend blend(desc.alpha_mode == AlphaMode::kStraight);
  const CellStencil& st = probe.stencil;
  StencilMemo* memo = cursor ? &cursor->paths_->memo[vertex] : nullptr;
  StencilMemo next;
  const uint32_t width = uint32_t(sphere->width());
  std::array<int, 4> known{-1, -1, -1, -1};  // where the colour memo holds each cell
  bool all_known = memo != nullptr;
  for (int i = 0; i < st.count; ++i) {
    const Cell cell = st.cells[size_t(i)];
    next.cell[size_t(i)] = uint32_t(cell.row) * width + uint32_t(cell.col);
    if (memo) known[size_t(i)] = memo->find(next.cell[size_t(i)]);
    all_known = all_known && known[size_t(i)] >= 0;
  }
  if (memo && !all_known && cursor->paths_->ensure_blocks(*this)) {
    auto& paths = *cursor->paths_;
    SLF_RETURN_IF_ERROR(stencil_through_blocks(vertex, st, *memo, known, paths.blocks[vertex],
                                               paths.block_pixels[vertex], *path, stats, next.rgba));
  } else {
    for (int i = 0; i < st.count; ++i) {
      std::array<uint8_t, 4>& px = next.rgba[size_t(i)];
      if (known[size_t(i)] >= 0) {
        px = memo->rgba[size_t(known[size_t(i)])];
        if (stats) {  // counted as a lookup whose whole path was reused
          ++stats->lookups;
          stats->level_hits += kHaarLevels;
        }
      } else {
        px = {0, 0, 0, 255};
        SLF_RETURN_IF_ERROR(decode_sample(vertex, st.cells[size_t(i)], path, stats, px.data()));
      }
    }
  }
  for (int i = 0; i < st.count; ++i) blend.add(st.weights[size_t(i)], next.rgba[size_t(i)].data());
  if (memo) *memo = next;
  blend.result(desc.channels, out);
  return Status::Ok();
}

Status Field::Impl::stencil_through_blocks(uint64_t vertex, const CellStencil& st, const StencilMemo& memo,
                                           const std::array<int, 4>& known, StencilBlocks& blocks,
                                           VertexBlockPixels& pixels, PathCursor& path, DecodeStats* stats,
                                           std::array<std::array<uint8_t, 4>, 4>& px) {
  for (int i = 0; i < st.count; ++i) {
    const Cell cell = st.cells[size_t(i)];
    const UnitLayout::Location loc = layout->locate(int64_t(vertex), cell.row, cell.col);
    // A vertex's units are consecutive and aligned to their count (at most 32, at directional
    // level 8), so the unit's low 6 bits tell them apart; then 5 bits each for the block's row
    // and column in the unit.
    const uint32_t key =
        ((uint32_t(loc.unit) & 63u) << 10) | (uint32_t(loc.row >> 2) << 5) | uint32_t(loc.col >> 2);
    int k = 0;
    while (k < StencilBlocks::kSlots && blocks.key[size_t(k)] != key) ++k;
    const int c = known[size_t(i)];
    if (k == StencilBlocks::kSlots && c < 0) {
      // The least recently used block goes: never one this stencil used (those are in front,
      // at most i of them).
      k = StencilBlocks::kSlots - 1;
      SLF_RETURN_IF_ERROR(decode_block(loc, path, stats, pixels[blocks.slot[size_t(k)]]));
      blocks.key[size_t(k)] = key;
    } else if (stats) {  // counted as a lookup whose whole path was reused
      ++stats->lookups;
      stats->level_hits += kHaarLevels;
    }
    if (k == StencilBlocks::kSlots) {  // a known colour whose block is gone: not worth decoding
      px[size_t(i)] = memo.rgba[size_t(c)];
      continue;
    }
    const uint8_t slot = blocks.slot[size_t(k)];
    for (; k > 0; --k) {
      blocks.key[size_t(k)] = blocks.key[size_t(k - 1)];
      blocks.slot[size_t(k)] = blocks.slot[size_t(k - 1)];
    }
    blocks.key[0] = key;
    blocks.slot[0] = slot;
    // A known colour is the same as its block's pixel; the memo's line is already at hand.
    px[size_t(i)] =
        c >= 0 ? memo.rgba[size_t(c)] : pixels[slot].rgba[size_t((loc.row & 3) * 4 + (loc.col & 3))];
  }
  return Status::Ok();
}

// Each 2 x 2 leaf of the block by one incremental path step: the PathCursor then holds the
// leaf's four reconstructed pixels (unclamped; clamped as decode_pixel_incremental clamps),
// so the colours are the ones a lookup of each pixel would give. The leaf of `loc` goes last,
// leaving the path where a plain lookup of it would.
Status Field::Impl::decode_block(const UnitLayout::Location& loc, PathCursor& path, DecodeStats* stats,
                                 BlockPixels& out) {
  SLF_RETURN_IF_ERROR(unit_ready(uint64_t(loc.unit)));
  const UnitView v = view_unchecked(uint64_t(loc.unit));
  const int r0 = loc.row & ~3, c0 = loc.col & ~3;
  const int own = ((loc.row >> 1) & 1) * 2 + ((loc.col >> 1) & 1);
  for (int n = 0; n < 4; ++n) {
    const int leaf = (own + 1 + n) & 3;  // own last
    const int lr = r0 + 2 * (leaf >> 1), lc = c0 + 2 * (leaf & 1);
    uint8_t ignored[4];
    decode_pixel_incremental(v, lr, lc, path, ignored, RankMethod::kPopcount, stats);
    for (int q = 0; q < 4; ++q) {
      std::array<uint8_t, 4>& px = out.rgba[size_t((lr - r0 + (q >> 1)) * 4 + (lc - c0 + (q & 1)))];
      px = {0, 0, 0, 255};
      for (int c = 0; c < v.channels; ++c) {
        const int32_t x = path.value[kHaarLevels - 1][q][c];
        px[size_t(c)] = uint8_t(x < 0 ? 0 : x > 255 ? 255 : x);
      }
    }
  }
  return Status::Ok();
}

StatusOr<Rgba> Field::lookup(uint64_t vertex, const glm::dvec3& omega, Filter filter, LookupCursor* cursor) const {
  Rgba out{};
  SLF_RETURN_IF_ERROR(lookup_vertices(omega, vertex, std::span<Rgba>(&out, 1), filter, cursor));
  return out;
}

StatusOr<Rgba> Field::sample(uint64_t vertex, Cell cell, LookupCursor* cursor) const {
  Impl& m = *impl_;
  if (vertex >= m.desc.vertex_count) return OutOfRange("vertex " + std::to_string(vertex) + " >= " + std::to_string(m.desc.vertex_count));
  if (cell.row < 0 || cell.row >= m.sphere->height() || cell.col < 0 || cell.col >= m.sphere->width())
    return OutOfRange("cell (" + std::to_string(cell.row) + ", " + std::to_string(cell.col) + ") outside the directional sphere");
  SLF_RETURN_IF_ERROR(m.usable(cursor));
  Rgba out{};
  SLF_RETURN_IF_ERROR(m.lookup_one(vertex, Filter::kNearest, cursor, Impl::Probe{{}, cell}, out));
  return out;
}

Status Field::lookup_vertices(const glm::dvec3& omega, uint64_t first, std::span<Rgba> out, Filter filter,
                              LookupCursor* cursor) const {
  Impl& m = *impl_;
  if (!is_direction(omega)) return bad_direction(omega);
  if (first > m.desc.vertex_count || out.size() > m.desc.vertex_count - first)
    return OutOfRange("vertices " + std::to_string(first) + ".." + std::to_string(first + out.size()) +
                      " outside 0.." + std::to_string(m.desc.vertex_count));
  SLF_RETURN_IF_ERROR(m.usable(cursor));
  const Impl::Probe probe_here = cursor ? Impl::Probe{} : m.probe(omega, filter);
  const Impl::Probe& probe = cursor ? cursor->paths_->probe_for(m, omega, filter) : probe_here;
  for (size_t i = 0; i < out.size(); ++i)
    SLF_RETURN_IF_ERROR(m.lookup_one(first + i, filter, cursor, probe, out[i]));
  return Status::Ok();
}

Status Field::lookup_pairs(std::span<const uint64_t> vertices, std::span<const glm::dvec3> omegas,
                           std::span<Rgba> out, Filter filter, LookupCursor* cursor) const {
  Impl& m = *impl_;
  if (vertices.size() != omegas.size() || vertices.size() != out.size())
    return InvalidArgument("lookup_pairs: vertices, directions and output differ in length");
  SLF_RETURN_IF_ERROR(m.usable(cursor));
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (vertices[i] >= m.desc.vertex_count)
      return OutOfRange("vertex " + std::to_string(vertices[i]) + " >= " + std::to_string(m.desc.vertex_count));
    if (!is_direction(omegas[i])) return bad_direction(omegas[i]);
    const Impl::Probe probe = m.probe(omegas[i], filter);
    SLF_RETURN_IF_ERROR(m.lookup_one(vertices[i], filter, cursor, probe, out[i]));
  }
  return Status::Ok();
}

Status Field::Impl::blend(const detail::TriangleHit& hit, const std::array<double, 3>& weights,
                          const std::array<const Probe*, 3>& probes, Filter filter, LookupCursor* cursor,
                          Rgba& out) {
  const bool straight = desc.alpha_mode == AlphaMode::kStraight;
  double total = 0;
  for (double w : weights) total += w;
  double acc[4] = {0, 0, 0, 0};
  double colour_weight = 0;
  for (int k = 0; k < 3; ++k) {
    if (weights[k] == 0) continue;
    const double w = weights[k] / total;
    Rgba c{};
    SLF_RETURN_IF_ERROR(lookup_one(hit.vertices[k], filter, cursor, *probes[k], c));
    const double wc = straight ? w * c[3] / 255.0 : w;
    for (int i = 0; i < 3; ++i) acc[i] += wc * c[i];
    acc[3] += w * c[3];
    colour_weight += wc;
  }
  if (straight)
    for (int i = 0; i < 3; ++i) acc[i] = colour_weight > 0 ? acc[i] / colour_weight : 0.0;
  for (int i = 0; i < 4; ++i) out[i] = uint8_t(std::clamp(std::lround(acc[i]), 0l, 255l));
  return Status::Ok();
}

StatusOr<Rgba> Field::ray(const glm::dvec3& p, const glm::dvec3& omega, Filter filter, LookupCursor* cursor) const {
  Impl& m = *impl_;
  if (!is_direction(omega)) return bad_direction(omega);
  const glm::dvec3 q = p - m.desc.centre;
  if (!is_direction(q))
    return InvalidArgument("ray: the point is the sphere's centre or not finite");
  SLF_RETURN_IF_ERROR(m.usable(cursor));
  SLF_RETURN_IF_ERROR(m.build_locator());
  const detail::TriangleHit hit = m.locator->locate(q);
  const Impl::Probe probe = m.probe(omega, filter);
  Rgba out{};
  SLF_RETURN_IF_ERROR(m.blend(hit, hit.weights, {&probe, &probe, &probe}, filter, cursor, out));
  return out;
}

StatusOr<Rgba> Field::ray_through(const glm::dvec3& p, const glm::dvec3& omega, const glm::dvec3& x,
                                  Filter filter, LookupCursor* cursor, const MeshIntersector* occluder,
                                  RayThroughInfo* info) const {
  Impl& m = *impl_;
  if (!is_direction(omega)) return bad_direction(omega);
  const glm::dvec3 q = p - m.desc.centre;
  if (!is_direction(q))
    return InvalidArgument("ray_through: the point is the sphere's centre or not finite");
  if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
    return InvalidArgument("ray_through: the surface point is not finite");
  SLF_RETURN_IF_ERROR(m.usable(cursor));
  SLF_RETURN_IF_ERROR(m.build_locator());
  const detail::TriangleHit hit = m.locator->locate(q);
  const glm::dvec3 w = glm::normalize(omega);
  RayThroughInfo local;
  std::array<Impl::Probe, 3> probes;
  std::array<const Impl::Probe*, 3> used{};
  std::array<double, 3> weights = hit.weights;
  const double tolerance = occluder ? kOcclusionTolerance * occluder->scale() : 0.0;
  std::optional<Impl::Probe> plain;
  for (int k = 0; k < 3; ++k) {
    if (weights[k] == 0) continue;
    ++local.vertices;
    const glm::dvec3 pk = m.desc.centre + m.desc.radius * m.mesh.vertices[hit.vertices[k]];
    const glm::dvec3 d = x - pk;
    const double len = glm::length(d);
    if (occluder && len > 2 * tolerance && occluder->occluded(pk, d, tolerance / len, 1.0 - tolerance / len)) {
      weights[k] = 0;
      ++local.occluded;
      continue;
    }
    if (!(len > 0) || !is_direction(d / len)) {
      if (!plain) plain = m.probe(w, filter);
      used[k] = &*plain;
      continue;
    }
    // The line through p_k and x, travelling the way the viewing ray does: when x lies in
    // front of p_k (a proxy outside the sphere), that is from x towards p_k.
    const glm::dvec3 dk = glm::dot(d, w) >= 0 ? d / len : -d / len;
    probes[size_t(k)] = m.probe(dk, filter);
    used[k] = &probes[size_t(k)];
  }
  Rgba out{};
  if (local.occluded == local.vertices) {
    local.fell_back = true;
    const Impl::Probe probe = m.probe(w, filter);
    SLF_RETURN_IF_ERROR(m.blend(hit, hit.weights, {&probe, &probe, &probe}, filter, cursor, out));
  } else {
    SLF_RETURN_IF_ERROR(m.blend(hit, weights, used, filter, cursor, out));
  }
  if (info) *info = local;
  return out;
}

Status Field::Impl::build_intersector() {
  SLF_RETURN_IF_ERROR(load_proxy());
  std::call_once(intersector_once, [&] {
    if (!proxy) return;
    auto built = MeshIntersector::Build(proxy->mesh);
    if (built.ok()) intersector = std::move(built).value();
    else intersector_status = built.status().with_context(where() + "the depth proxy");
  });
  return intersector_status;
}

StatusOr<const MeshIntersector*> Field::proxy_intersector() const {
  SLF_RETURN_IF_ERROR(impl_->build_intersector());
  return impl_->intersector ? &*impl_->intersector : nullptr;
}

StatusOr<std::optional<SurfaceHit>> Field::intersect_proxy(const glm::dvec3& origin,
                                                           const glm::dvec3& direction) const {
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y) || !std::isfinite(origin.z))
    return InvalidArgument("intersect_proxy: the origin is not finite");
  if (!is_direction(direction)) return bad_direction(direction);
  SLF_ASSIGN_OR_RETURN(const MeshIntersector* mesh, proxy_intersector());
  if (!mesh) return std::optional<SurfaceHit>();
  return mesh->first_hit(origin, direction, 0.0, std::numeric_limits<double>::infinity());
}

// slf/advanced.h: the unit- and group-level calls, with the Field's internals.
struct detail::FieldAccess {
  static Field::Impl& impl(const Field& field) { return *field.impl_; }
};

namespace advanced {

const DirectionalSphere& directional_sphere(const Field& field) {
  return *detail::FieldAccess::impl(field).sphere;
}

StatusOr<UnitView> unit_view(const Field& field, uint64_t unit) {
  auto& m = detail::FieldAccess::impl(field);
  if (unit >= m.desc.unit_count)
    return OutOfRange("unit " + std::to_string(unit) + " >= " + std::to_string(m.desc.unit_count));
  SLF_RETURN_IF_ERROR(m.unit_ready(unit));
  return m.view_unchecked(unit);
}

StatusOr<PositionalLocatorTables> positional_locator_tables(const Field& field) {
  auto& m = detail::FieldAccess::impl(field);
  SLF_RETURN_IF_ERROR(m.build_locator());
  const detail::TriangleLocator& l = *m.locator;
  PositionalLocatorTables t;
  t.grid_level = l.grid().level();
  t.max_steps = l.max_steps();
  t.triangles = m.mesh.triangles;
  t.neighbours = l.neighbours();
  t.orientation = l.orientation();
  t.start = l.start();
  return t;
}

Status block_average(const Field& field, uint64_t unit, int row, int col, int coarsening, uint8_t* px) {
  auto& m = detail::FieldAccess::impl(field);
  if (unit >= m.desc.unit_count)
    return OutOfRange("unit " + std::to_string(unit) + " >= " + std::to_string(m.desc.unit_count));
  if (coarsening < 0 || coarsening > kHaarLevels)
    return InvalidArgument("block_average: coarsening " + std::to_string(coarsening) + " outside 0..3");
  if (coarsening == kHaarLevels) SLF_RETURN_IF_ERROR(m.averages_ready(unit));
  else SLF_RETURN_IF_ERROR(m.unit_ready(unit));
  decode_block_average(m.view_unchecked(unit), row, col, coarsening, px);
  return Status::Ok();
}

StatusOr<uint64_t> complete_coarse_checks(const Field& field) {
  auto& m = detail::FieldAccess::impl(field);
  uint64_t done = 0;
  for (uint64_t u = 0; u < m.desc.unit_count; ++u)
    if (m.unit_state[u].load(std::memory_order_acquire) == kAveragesGood) {
      SLF_RETURN_IF_ERROR(m.unit_ready(u));
      ++done;
    }
  return done;
}

StatusOr<UnitImage> decode_unit(const Field& field, uint64_t unit) {
  SLF_ASSIGN_OR_RETURN(UnitView v, unit_view(field, unit));
  UnitImage img;
  img.channels = field.channels();
  img.pixels.resize(size_t(kUnitPixels) * size_t(img.channels));
  slf::decode_unit(v, img.pixels.data());
  return img;
}

}  // namespace advanced

StatusOr<std::vector<uint8_t>> Field::decode_sphere(uint64_t vertex) const {
  Impl& m = *impl_;
  if (vertex >= m.desc.vertex_count)
    return OutOfRange("vertex " + std::to_string(vertex) + " >= " + std::to_string(m.desc.vertex_count));
  const int w = m.sphere->width(), h = m.sphere->height(), ch = m.desc.channels;
  const size_t stride = size_t(w) * size_t(ch);
  std::vector<uint8_t> out(size_t(h) * stride);
  // The sphere is one tile of a unit (L <= 5) or a grid of whole units (L >= 6): each piece
  // is decoded once, straight into place (spec/slf.md section 5.3).
  const int piece_h = std::min(h, kUnitSize), piece_w = std::min(w, kUnitSize);
  for (int r0 = 0; r0 < h; r0 += piece_h) {
    for (int c0 = 0; c0 < w; c0 += piece_w) {
      const UnitLayout::Location loc = m.layout->locate(int64_t(vertex), r0, c0);
      SLF_RETURN_IF_ERROR(m.unit_ready(uint64_t(loc.unit)));
      decode_region(m.view_unchecked(uint64_t(loc.unit)), loc.row, loc.col, piece_h, piece_w,
                    out.data() + size_t(r0) * stride + size_t(c0) * size_t(ch), stride);
    }
  }
  return out;
}

StatusOr<EncodedGroup> advanced::encoded_group(const Field& field, uint64_t group) {
  auto& m = detail::FieldAccess::impl(field);
  if (group >= m.group_count)
    return OutOfRange("group " + std::to_string(group) + " >= " + std::to_string(m.group_count));
  EncodedGroup g;
  const uint64_t first = group * uint64_t(m.desc.group_size);
  const uint64_t last = std::min(m.desc.unit_count, first + uint64_t(m.desc.group_size));
  for (uint64_t u = first; u < last; ++u) {
    SLF_ASSIGN_OR_RETURN(UnitView v, unit_view(field, u));
    EncodedUnit e;
    e.nonnull_subblocks = v.nonnull_subblocks;
    e.coefficient_count = v.coefficient_count;
    std::memcpy(e.tags.data(), v.tags, kSubblockCount);
    e.flags.assign(v.flags, v.flags + 8 * size_t(v.nonnull_subblocks));
    e.offsets.resize(v.nonnull_subblocks);
    for (size_t i = 0; i < e.offsets.size(); ++i) e.offsets[i] = load_u16le(v.offsets + 2 * i);
    e.stream.assign(v.stream, v.stream + v.stream_bytes);
    g.units.push_back(std::move(e));
    if (m.desc.vq && u == first) {
      ColourTable t;
      t.channels = m.desc.channels;
      t.entries = v.table_entries;
      t.data.assign(v.table, v.table + size_t(t.entries) * size_t(t.channels));
      g.table = std::move(t);
    }
  }
  return g;
}

StatusOr<const TriangleMesh*> Field::mesh() const {
  SLF_RETURN_IF_ERROR(impl_->load_mesh());
  return &impl_->mesh;
}

StatusOr<std::vector<glm::dvec3>> Field::model_vertices() const {
  SLF_ASSIGN_OR_RETURN(const TriangleMesh* m, mesh());
  std::vector<glm::dvec3> out(m->vertices.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = impl_->desc.centre + impl_->desc.radius * m->vertices[i];
  return out;
}

StatusOr<std::vector<glm::dvec3>> Field::world_vertices() const {
  SLF_ASSIGN_OR_RETURN(std::vector<glm::dvec3> out, model_vertices());
  for (glm::dvec3& v : out) v = model_to_world(impl_->desc, v);
  return out;
}

StatusOr<const ProxyMesh*> Field::proxy() const {
  SLF_RETURN_IF_ERROR(impl_->load_proxy());
  return impl_->proxy ? &*impl_->proxy : nullptr;
}

Status Field::verify_all() const {
  for (uint64_t u = 0; u < impl_->desc.unit_count; ++u) SLF_RETURN_IF_ERROR(impl_->unit_ready(u));
  SLF_RETURN_IF_ERROR(impl_->load_mesh());
  return impl_->load_proxy();
}

}  // namespace slf
