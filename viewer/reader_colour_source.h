// The viewer's adapter onto the reader library (reader/include/slf/field.h): opens a .slf file
// and serves the renderer's batch lookups through slf::Field, keeping one LookupCursor per
// worker so each directional sphere's incremental-decoding stack survives from frame to frame.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "format/core/status.h"
#include "slf/field.h"
#include "slf/lod.h"
#include "viewer/loaded_field.h"

namespace slf {

class ReaderColourSource final : public VertexColourSource {
 public:
  // threads: see resolve_thread_count (0 = all cores). Vertex v is always decoded by worker
  // v / ceil(V / threads), with that worker's cursor: the paper's per-sphere stacks, unbroken.
  ReaderColourSource(std::unique_ptr<Field> field, int threads = 0);

  int64_t vertex_count() const override { return int64_t(field_->vertex_count()); }
  bool has_alpha() const override { return field_->channels() == 4; }
  Status colours_for_direction(const glm::dvec3& direction, std::span<const uint32_t> vertices,
                               ColourFilter filter, std::span<uint8_t> rgba_out) override;
  Status colours_for_directions(std::span<const glm::dvec3> directions,
                                std::span<const uint32_t> vertices, ColourFilter filter,
                                std::span<uint8_t> rgba_out) override;

  const Field& field() const { return *field_; }
  // Level of detail (slf/lod.h): lookups served at directional level L - coarsening, from the
  // coarser wavelet averages only; 0 (the default) is the full field through the cursors.
  Status set_level_of_detail(int coarsening);
  int level_of_detail() const { return lod_->coarsening(); }
  int max_level_of_detail() const;
  // Off: every lookup decodes its sample from scratch (no cursor; the paper's incremental
  // decoding switched off), e.g. to measure what the cursors save. On by default.
  void set_incremental(bool on) { incremental_ = on; }
  // Summed over every worker's cursor since the source was made.
  DecodeStats decode_stats() const;

 private:
  template <typename Batch>
  Status run(std::span<const uint32_t> vertices, std::span<uint8_t> rgba_out, const Batch& batch);

  std::unique_ptr<Field> field_;
  std::optional<FieldLevelOfDetail> lod_;  // always set; coarsening 0 goes straight to field_
  int workers_ = 1;
  uint64_t block_ = 1;  // vertices per worker
  std::vector<std::unique_ptr<LookupCursor>> cursors_;
  bool premultiplied_ = false;
  bool incremental_ = true;
};

struct OpenFieldOptions {
  int threads = 0;  // lookup threads (0: all cores or SLF_THREADS)
  OpenOptions open;
};

// The file's field with its placed positional sphere (centre, radius, world transform).
StatusOr<LoadedField> open_field(const std::string& path, const OpenFieldOptions& options = {});

}  // namespace slf
