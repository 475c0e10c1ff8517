#include "viewer/reader_colour_source.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "format/container/field_description.h"  // sphere_samples
#include "format/core/parallel.h"

namespace slf {
namespace {

Filter reader_filter(ColourFilter f) {
  return f == ColourFilter::kInterpolated ? Filter::kInterpolated : Filter::kNearest;
}

// The renderer takes straight alpha; a premultiplied field is divided back out (exact for
// alpha 255 and 0, within rounding elsewhere).
void to_straight(uint8_t* rgba) {
  const unsigned a = rgba[3];
  if (a == 0 || a == 255) return;
  for (int c = 0; c < 3; ++c) rgba[c] = uint8_t(std::min(255u, (rgba[c] * 255u + a / 2) / a));
}

}  // namespace

ReaderColourSource::ReaderColourSource(std::unique_ptr<Field> field, int threads)
    : field_(std::move(field)) {
  const uint64_t n = std::max<uint64_t>(1, field_->vertex_count());
  workers_ = int(std::min<uint64_t>(uint64_t(resolve_thread_count(threads)), n));
  block_ = (n + uint64_t(workers_) - 1) / uint64_t(workers_);
  for (int w = 0; w < workers_; ++w) cursors_.push_back(std::make_unique<LookupCursor>(*field_));
  premultiplied_ = field_->description().alpha_mode == AlphaMode::kPremultiplied;
  lod_.emplace(*FieldLevelOfDetail::Create(*field_, 0));  // coarsening 0 is valid for every field
}

Status ReaderColourSource::set_level_of_detail(int coarsening) {
  SLF_ASSIGN_OR_RETURN(FieldLevelOfDetail lod, FieldLevelOfDetail::Create(*field_, coarsening));
  lod_.emplace(lod);
  return Status::Ok();
}

int ReaderColourSource::max_level_of_detail() const {
  return std::min(kMaxLodCoarsening, field_->description().directional_level);
}

DecodeStats ReaderColourSource::decode_stats() const {
  DecodeStats sum;
  for (const auto& c : cursors_) {
    sum.lookups += c->stats.lookups;
    sum.level_hits += c->stats.level_hits;
    sum.level_misses += c->stats.level_misses;
  }
  return sum;
}

template <typename Batch>
Status ReaderColourSource::run(std::span<const uint32_t> vertices, std::span<uint8_t> rgba_out,
                               const Batch& batch) {
  if (rgba_out.size() != vertices.size() * 4)
    return InvalidArgument("output holds " + std::to_string(rgba_out.size()) + " bytes, need " +
                           std::to_string(vertices.size() * 4));
  if (!std::is_sorted(vertices.begin(), vertices.end()))
    return InvalidArgument("vertices must be in ascending order");
  std::vector<Status> status(static_cast<size_t>(workers_));
  parallel_for(0, workers_, [&](int64_t w) {
    const uint64_t lo = uint64_t(w) * block_, hi = lo + block_;
    const size_t begin = size_t(std::lower_bound(vertices.begin(), vertices.end(), lo) - vertices.begin());
    const size_t end = size_t(std::lower_bound(vertices.begin(), vertices.end(), hi) - vertices.begin());
    if (begin < end) status[size_t(w)] = batch(begin, end, incremental_ ? cursors_[size_t(w)].get() : nullptr);
  }, workers_);
  for (const Status& s : status) SLF_RETURN_IF_ERROR(s);
  if (premultiplied_)
    for (size_t i = 0; i < vertices.size(); ++i) to_straight(&rgba_out[i * 4]);
  return Status::Ok();
}

Status ReaderColourSource::colours_for_direction(const glm::dvec3& direction,
                                                 std::span<const uint32_t> vertices,
                                                 ColourFilter filter, std::span<uint8_t> rgba_out) {
  const Filter f = reader_filter(filter);
  return run(vertices, rgba_out, [&](size_t begin, size_t end, LookupCursor* cursor) -> Status {
    // Runs of consecutive vertices go through lookup_vertices, which locates the direction once.
    std::vector<Rgba> out;
    size_t i = begin;
    while (i < end) {
      size_t j = i + 1;
      while (j < end && vertices[j] == vertices[j - 1] + 1) ++j;
      out.resize(j - i);
      SLF_RETURN_IF_ERROR(lod_->lookup_vertices(direction, vertices[i], out, f, cursor));
      std::memcpy(&rgba_out[i * 4], out.data(), out.size() * 4);
      i = j;
    }
    return Status::Ok();
  });
}

Status ReaderColourSource::colours_for_directions(std::span<const glm::dvec3> directions,
                                                  std::span<const uint32_t> vertices,
                                                  ColourFilter filter, std::span<uint8_t> rgba_out) {
  if (directions.size() != vertices.size())
    return InvalidArgument(std::to_string(directions.size()) + " directions for " +
                           std::to_string(vertices.size()) + " vertices");
  const Filter f = reader_filter(filter);
  return run(vertices, rgba_out, [&](size_t begin, size_t end, LookupCursor* cursor) -> Status {
    std::vector<uint64_t> ids(vertices.begin() + begin, vertices.begin() + end);
    std::vector<Rgba> out(end - begin);
    SLF_RETURN_IF_ERROR(lod_->lookup_pairs(ids, directions.subspan(begin, end - begin), out, f, cursor));
    std::memcpy(&rgba_out[begin * 4], out.data(), out.size() * 4);
    return Status::Ok();
  });
}

StatusOr<LoadedField> open_field(const std::string& path, const OpenFieldOptions& options) {
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> field, Field::Open(path, options.open));
  SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field->mesh());
  const FieldDescription& d = field->description();
  LoadedField out;
  out.geometry.unit_vertices = mesh->vertices;
  out.geometry.triangles = mesh->triangles;
  out.geometry.centre = d.centre;
  out.geometry.radius = d.radius;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col)
      out.geometry.world_from_field[col][row] = d.world_transform[size_t(row * 4 + col)];
  out.srgb = d.colour_space == ColourSpace::kSrgb;
  std::string positional =
      d.positional_kind == PositionalKind::kGenerated
          ? std::string(positional_base_name(d.positional_base)) + " level " +
                std::to_string(d.positional_level)
          : std::string("explicit mesh");
  out.summary = "'" + path + "': " + positional + " (" + std::to_string(d.vertex_count) +
                " vertices), directional level " + std::to_string(d.directional_level) + " (" +
                std::to_string(sphere_samples(d.directional_level)) + " directions), " +
                (d.channels == 4 ? "RGBA" : "RGB") + (out.srgb ? ", sRGB" : ", linear");
  out.source = std::make_unique<ReaderColourSource>(std::move(field), options.threads);
  return out;
}

}  // namespace slf
