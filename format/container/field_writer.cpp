#include "format/container/field_writer.h"

#include <algorithm>

#include "format/codec/unit_layout.h"
#include "format/container/chunk_io.h"
#include "format/container/chunks.h"
#include "format/container/mesh_chunk.h"
#include "format/core/bytes.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"

namespace slf {

using namespace container;

struct FieldWriter::Impl {
  FieldDescription desc;
  WriterOptions options;
  uint64_t unit_count = 0;
  std::unique_ptr<AtomicFile> file;
  std::unique_ptr<ChunkSink> units;  // UDAT, open while groups arrive
  std::unique_ptr<SpoolFile> index, tables, mesh;
  UnitFrames frames;  // framed unit data: the frame index so far
  std::map<std::string, std::string> metadata;
  std::vector<uint8_t> proxy;  // the encoded prxy chunk; empty: none
  uint64_t units_written = 0;
  uint64_t data_bytes = 0;
  uint64_t colour_bytes = 0;
  bool last_group_short = false;
  bool finished = false;
  Status failure;  // sticky: once a write fails, the writer refuses everything

  // PMSH is written unless the caller left a generated mesh out (WriterOptions).
  bool stores_mesh() const { return options.store_generated_mesh; }

  Status check_group(const EncodedGroup& g) const;
  Status write_group(const EncodedGroup& g);
  Status write_spooled(ChunkType type, SpoolFile& spool, const ChunkCompression& c,
                       std::vector<ChunkEntry>& entries);
  Status write_bytes(ChunkType type, const std::vector<uint8_t>& bytes, const ChunkCompression& c,
                     std::vector<ChunkEntry>& entries);
};

FieldWriter::FieldWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FieldWriter::~FieldWriter() = default;
uint64_t FieldWriter::units_written() const { return impl_->units_written; }
uint64_t FieldWriter::unit_count() const { return impl_->unit_count; }

StatusOr<std::unique_ptr<FieldWriter>> FieldWriter::Create(const std::string& path,
                                                           const FieldDescription& description,
                                                           const WriterOptions& options,
                                                           const TriangleMesh* mesh) {
  const std::string where = "'" + path + "': ";
  if (Status s = validate_description(description); !s.ok()) return s.with_context("'" + path + "'");
  auto impl = std::make_unique<Impl>();
  impl->desc = description;
  // The stated figures are computed from the units added, whatever the caller's copy says.
  impl->desc.coefficient_total = impl->desc.nonnull_total = 0;
  impl->desc.stated_alpha = impl->desc.stated_beta = impl->desc.stated_ratio = 0.0;
  impl->options = options;
  impl->frames.units_per_frame = options.unit_frame_units;
  SLF_ASSIGN_OR_RETURN(UnitLayout layout,
                       UnitLayout::Create(description.directional_level, int64_t(description.vertex_count)));
  impl->unit_count = uint64_t(layout.unit_count());
  if (options.unit_frame_units > impl->unit_count)
    return InvalidArgument(where + "frames of " + std::to_string(options.unit_frame_units) +
                           " units, the field has only " + std::to_string(impl->unit_count));

  // The mesh chunk is encoded now, so nothing of the caller's mesh is kept while units stream.
  TriangleMesh generated;
  if (description.positional_kind == PositionalKind::kExplicitMesh) {
    if (!mesh) return InvalidArgument(where + "an explicit-mesh field needs its mesh");
  } else if (!mesh && impl->stores_mesh()) {
    SLF_ASSIGN_OR_RETURN(generated, make_positional_sphere(description.positional_base,
                                                           description.positional_level));
    mesh = &generated;
  }
  if (mesh && mesh->vertices.size() != description.vertex_count)
    return InvalidArgument(where + "the mesh has " + std::to_string(mesh->vertices.size()) +
                           " vertices, the description says " + std::to_string(description.vertex_count));
  std::vector<uint8_t> mesh_bytes;
  if (!options.store_generated_mesh && description.positional_kind == PositionalKind::kExplicitMesh)
    return InvalidArgument(where + "an explicit mesh cannot be left out of the file (only a generated one)");
  if (impl->stores_mesh()) {
    SLF_ASSIGN_OR_RETURN(mesh_bytes, encode_mesh_chunk(*mesh, options.mesh_encoding));
  }
  generated = {};

  SLF_ASSIGN_OR_RETURN(impl->file, AtomicFile::Create(path));
  // Zeros until finish() writes the real header: an interrupted file never looks valid.
  const std::array<uint8_t, kHeaderSize> zeros{};
  SLF_RETURN_IF_ERROR(impl->file->write(zeros.data(), zeros.size()));
  SLF_ASSIGN_OR_RETURN(impl->index, SpoolFile::Create());
  if (impl->stores_mesh()) {
    SLF_ASSIGN_OR_RETURN(impl->mesh, SpoolFile::Create());
    SLF_RETURN_IF_ERROR(impl->mesh->write(mesh_bytes.data(), mesh_bytes.size()));
  }
  if (description.vq) {
    SLF_ASSIGN_OR_RETURN(impl->tables, SpoolFile::Create());
  }
  SLF_ASSIGN_OR_RETURN(impl->units, ChunkSink::Create(impl->file.get(), kUnitData, options.units.zstd,
                                                      options.units.level));
  return std::unique_ptr<FieldWriter>(new FieldWriter(std::move(impl)));
}

Status FieldWriter::Impl::check_group(const EncodedGroup& g) const {
  const uint64_t G = uint64_t(desc.group_size);
  const uint64_t n = g.units.size();
  const uint64_t left = unit_count - units_written;
  if (n == 0 || n > G) return InvalidArgument("a group holds 1.." + std::to_string(G) + " units, got " + std::to_string(n));
  if (n > left) return InvalidArgument("group of " + std::to_string(n) + " units, only " + std::to_string(left) + " left");
  if (n < G && n != left)
    return InvalidArgument("only the last group may hold fewer than G = " + std::to_string(G) + " units");
  if (g.table.has_value() != desc.vq)
    return InvalidArgument(desc.vq ? "VQ field: the group has no colour table"
                                   : "field without VQ: the group has a colour table");
  if (g.table) {
    const ColourTable& t = *g.table;
    if (t.channels != desc.channels || t.entries < 1 || t.entries > kColourTableEntries ||
        t.data.size() != size_t(t.entries) * size_t(t.channels))
      return InvalidArgument("colour table: wrong channels, entry count or data size");
  }
  for (uint64_t i = 0; i < n; ++i) {
    const EncodedUnit& u = g.units[i];
    const std::string where = "unit " + std::to_string(units_written + i);
    const size_t ns = u.nonnull_subblocks;
    if (ns > size_t(kSubblockCount) || u.coefficient_count > uint32_t(kUnitPixels) ||
        u.flags.size() != 8 * ns || u.offsets.size() != ns ||
        u.stream.size() != size_t(u.coefficient_count) * size_t(desc.vq ? 1 : desc.channels))
      return InvalidArgument(where + ": part sizes disagree with its counts");
    const std::vector<uint8_t> offsets = serialise_offsets(u);
    const UnitView view = make_view(u, offsets, g.table ? &*g.table : nullptr, desc.channels);
    if (Status s = check_unit(view); !s.ok()) return s.with_context(where);
  }
  return Status::Ok();
}

Status FieldWriter::Impl::write_group(const EncodedGroup& g) {
  for (const EncodedUnit& u : g.units) {
    const std::vector<uint8_t> offsets = serialise_offsets(u);
    SLF_RETURN_IF_ERROR(units->write(u.tags.data(), u.tags.size()));
    SLF_RETURN_IF_ERROR(units->write(u.flags.data(), u.flags.size()));
    SLF_RETURN_IF_ERROR(units->write(offsets.data(), offsets.size()));
    SLF_RETURN_IF_ERROR(units->write(u.stream.data(), u.stream.size()));
    uint8_t record[kUnitRecordSize];
    serialise_unit_record({data_bytes, u.coefficient_count, u.nonnull_subblocks}, record);
    SLF_RETURN_IF_ERROR(index->write(record, sizeof record));
    data_bytes += unit_payload_length(u.coefficient_count, u.nonnull_subblocks, desc.vq, desc.channels);
    desc.coefficient_total += u.coefficient_count;
    desc.nonnull_total += u.nonnull_subblocks;
    const uint64_t done = units_written + uint64_t(&u - g.units.data()) + 1;
    if (frames.units_per_frame && (done % frames.units_per_frame == 0 || done == unit_count)) {
      SLF_ASSIGN_OR_RETURN(UnitFrame f, units->end_frame());
      frames.frames.push_back(f);
    }
  }
  if (g.table) {
    std::vector<uint8_t> rec(colour_table_stride(desc.channels), 0);
    store_u16le(rec.data(), uint16_t(g.table->entries));
    std::copy(g.table->data.begin(), g.table->data.end(), rec.begin() + 4);
    SLF_RETURN_IF_ERROR(tables->write(rec.data(), rec.size()));
    colour_bytes += g.table->data.size();
  }
  units_written += g.units.size();
  last_group_short = g.units.size() < size_t(desc.group_size);
  return Status::Ok();
}

Status FieldWriter::add_group(const EncodedGroup& group) {
  Impl& m = *impl_;
  if (m.finished) return InvalidArgument("add_group after finish");
  if (!m.failure.ok()) return m.failure;
  SLF_RETURN_IF_ERROR(m.check_group(group));
  if (Status s = m.write_group(group); !s.ok()) {
    m.failure = s;
    return s;
  }
  return Status::Ok();
}

Status FieldWriter::set_metadata(std::string key, std::string value) {
  SLF_RETURN_IF_ERROR(validate_metadata_entry(key, value));
  impl_->metadata[std::move(key)] = std::move(value);
  return Status::Ok();
}

Status FieldWriter::set_proxy(TriangleMesh mesh, ProxyOrigin origin) {
  Impl& m = *impl_;
  if (m.finished) return InvalidArgument("set_proxy after finish");
  // Encoded now, so that a bad mesh is refused here and not at finish().
  auto bytes = encode_proxy_chunk(mesh, origin, m.options.mesh_encoding);
  if (!bytes.ok()) return bytes.status().with_context("'" + m.file->path() + "'");
  m.proxy = std::move(*bytes);
  return Status::Ok();
}

Status FieldWriter::Impl::write_spooled(ChunkType type, SpoolFile& spool, const ChunkCompression& c,
                                        std::vector<ChunkEntry>& entries) {
  SLF_ASSIGN_OR_RETURN(auto sink, ChunkSink::Create(file.get(), type, c.zstd, c.level, int64_t(spool.size())));
  SLF_RETURN_IF_ERROR(spool.replay(*sink));
  SLF_ASSIGN_OR_RETURN(ChunkEntry e, sink->close());
  entries.push_back(e);
  return Status::Ok();
}

Status FieldWriter::Impl::write_bytes(ChunkType type, const std::vector<uint8_t>& bytes,
                                      const ChunkCompression& c, std::vector<ChunkEntry>& entries) {
  SLF_ASSIGN_OR_RETURN(auto sink, ChunkSink::Create(file.get(), type, c.zstd, c.level, int64_t(bytes.size())));
  SLF_RETURN_IF_ERROR(sink->write(bytes.data(), bytes.size()));
  SLF_ASSIGN_OR_RETURN(ChunkEntry e, sink->close());
  entries.push_back(e);
  return Status::Ok();
}

Status FieldWriter::finish() {
  Impl& m = *impl_;
  const std::string where = "'" + m.file->path() + "': ";
  if (m.finished) return InvalidArgument(where + "finish called twice");
  m.finished = true;
  if (!m.failure.ok()) return m.failure;
  if (m.units_written != m.unit_count)
    return InvalidArgument(where + "finish after " + std::to_string(m.units_written) + " of " +
                           std::to_string(m.unit_count) + " units");
  std::vector<ChunkEntry> entries;
  {
    SLF_ASSIGN_OR_RETURN(ChunkEntry e, m.units->close());
    entries.push_back(e);
    m.units.reset();
  }
  SLF_RETURN_IF_ERROR(m.write_spooled(kUnitIndex, *m.index, m.options.index, entries));
  if (m.frames.units_per_frame)
    SLF_RETURN_IF_ERROR(m.write_bytes(kUnitFrames, serialise_unit_frames(m.frames), m.options.index, entries));
  if (m.desc.vq) SLF_RETURN_IF_ERROR(m.write_spooled(kColourTables, *m.tables, m.options.tables, entries));
  if (m.stores_mesh()) SLF_RETURN_IF_ERROR(m.write_spooled(kPositionalMesh, *m.mesh, m.options.mesh, entries));

  FieldDescription& d = m.desc;
  d.unit_count = m.unit_count;
  d.stated_alpha = double(d.coefficient_total) / double(uint64_t(kUnitPixels) * m.unit_count);
  d.stated_beta = double(d.nonnull_total) / double(uint64_t(kSubblockCount) * m.unit_count);
  const uint64_t raw = d.vertex_count * sphere_samples(d.directional_level) * uint64_t(d.channels);
  d.stated_ratio = double(raw) / double(m.data_bytes + m.colour_bytes);
  const auto fdsc = serialise_field_description(d);
  SLF_RETURN_IF_ERROR(m.write_bytes(kFieldDesc, std::vector<uint8_t>(fdsc.begin(), fdsc.end()), {}, entries));
  if (!m.proxy.empty()) SLF_RETURN_IF_ERROR(m.write_bytes(kProxy, m.proxy, m.options.proxy, entries));
  if (!m.metadata.empty())
    SLF_RETURN_IF_ERROR(m.write_bytes(kMetadata, serialise_metadata(m.metadata), m.options.metadata, entries));

  Header h;
  if (m.frames.units_per_frame) {
    h.version_minor = kVersionMinorFramedUnits;
    h.required_features |= kFeatureFramedUnits;
  }
  if (!m.stores_mesh()) {
    h.version_minor = kVersionMinorGeneratedMeshOmitted;
    h.required_features |= kFeatureGeneratedMeshOmitted;
  }
  h.table_offset = m.file->size();
  h.chunk_count = uint32_t(entries.size());
  std::vector<uint8_t> table(entries.size() * kChunkEntrySize);
  for (size_t i = 0; i < entries.size(); ++i) serialise_chunk_entry(entries[i], &table[i * kChunkEntrySize]);
  h.table_crc = crc32c(table.data(), table.size());
  h.file_size = h.table_offset + table.size();
  SLF_RETURN_IF_ERROR(m.file->write(table.data(), table.size()));
  const auto header = serialise_header(h);
  SLF_RETURN_IF_ERROR(m.file->pwrite(header.data(), header.size(), 0));
  return m.file->commit();
}

}  // namespace slf
