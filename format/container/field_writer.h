// The streaming .slf writer (spec/slf.md section 13): groups of coded units go to the file as
// they are produced; only running totals stay in memory (index records and colour tables are
// spooled to an anonymous temporary file). Deterministic and atomic.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "format/codec/unit_codec.h"
#include "format/container/field_description.h"
#include "format/container/mesh_chunk.h"
#include "format/container/proxy.h"
#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"

namespace slf {

struct ChunkCompression {
  bool zstd = false;
  int level = 3;  // zstd level (1..22; negative levels are the fast modes)
};

struct WriterOptions {
  ChunkCompression units;     // UDAT
  ChunkCompression index;     // UIDX
  ChunkCompression tables;    // CTAB
  ChunkCompression mesh;      // PMSH
  ChunkCompression metadata;  // meta
  ChunkCompression proxy;     // prxy
  MeshEncoding mesh_encoding = MeshEncoding::kDraco;  // PMSH and prxy
  // Framed unit data (spec/slf.md section 8.1, version 1.1, required-feature bit 0): UDAT as
  // independent frames of this many units (each its own zstd frame with units.zstd), indexed
  // by a UFRM chunk, so a reader decodes and verifies only the frames a lookup touches.
  // 0: one frame for the whole chunk, the version 1.0 layout.
  uint32_t unit_frame_units = 0;
  // false: a generated positional mesh (kind 0) is left out of the file (no PMSH; required
  // feature bit 1, version 1.1) and readers regenerate it. Readers of 1.0 cannot read such a
  // file (they refuse the unknown feature bit), hence not the default. InvalidArgument with
  // an explicit mesh, which cannot be regenerated.
  bool store_generated_mesh = true;

  // Every chunk but FDSC through zstd at `level`.
  static WriterOptions all_zstd(int level) {
    WriterOptions o;
    o.units = o.index = o.tables = o.mesh = o.metadata = o.proxy = {true, level};
    return o;
  }
};

class FieldWriter {
 public:
  // `mesh`: the positional mesh on the normalised sphere, vertex i carrying sphere i. Required
  // for PositionalKind::kExplicitMesh; for kGenerated pass nullptr and the writer generates it
  // (a mesh given for kGenerated must have the generated vertex count).
  static StatusOr<std::unique_ptr<FieldWriter>> Create(const std::string& path,
                                                       const FieldDescription& description,
                                                       const WriterOptions& options = {},
                                                       const TriangleMesh* mesh = nullptr);
  ~FieldWriter();
  FieldWriter(const FieldWriter&) = delete;
  FieldWriter& operator=(const FieldWriter&) = delete;

  // The next group in unit order: exactly G units (fewer only for the last group), with a
  // colour table iff the description says vq. Every unit is checked (check_unit) first.
  Status add_group(const EncodedGroup& group);
  // Replaces any earlier value for `key`. Keys/values: UTF-8 without NUL, keys non-empty.
  Status set_metadata(std::string key, std::string value);
  // The depth proxy (spec/slf.md section 11), in the model frame; replaces an earlier one.
  // Any time before finish(). InvalidArgument unless check_proxy_mesh accepts it and the
  // origin is known. Without a call the file has no prxy chunk.
  Status set_proxy(TriangleMesh mesh, ProxyOrigin origin);
  // Writes index, tables, mesh, description, proxy, metadata, chunk table and header, then renames
  // the file into place. Fails (and leaves no file) unless every unit was added.
  Status finish();

  uint64_t units_written() const;
  uint64_t unit_count() const;

  struct Impl;

 private:
  explicit FieldWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace slf
