#include "slf/lod.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "format/geometry/direction.h"
#include "reader/src/stencil_blend.h"

namespace slf {

StatusOr<FieldLevelOfDetail> FieldLevelOfDetail::Create(const Field& field, int coarsening) {
  const FieldDescription& d = field.description();
  const int most = std::min(kMaxLodCoarsening, d.directional_level);
  if (coarsening < 0 || coarsening > most)
    return InvalidArgument("level of detail " + std::to_string(coarsening) + ": '" + field.file_header().path +
                           "' has directional level " + std::to_string(d.directional_level) +
                           ", so 0.." + std::to_string(most) + " coarsening steps");
  SLF_ASSIGN_OR_RETURN(DirectionalSphere sphere,
                       DirectionalSphere::Create(d.directional_level - coarsening, d.directional_map));
  SLF_ASSIGN_OR_RETURN(UnitLayout layout, UnitLayout::Create(d.directional_level, int64_t(d.vertex_count)));
  return FieldLevelOfDetail(&field, coarsening, sphere, layout);
}

Status FieldLevelOfDetail::decode(uint64_t vertex, Cell cell, uint8_t* px) const {
  // The level-(L - m) cell is the aligned 2^m block at (row << m, col << m) of the level-L
  // sphere; a slot's corner is a multiple of the sphere's height (>= 2^m since m <= L), so the
  // block is aligned in the unit too, and the codec's level-m average is exactly its mean.
  const int m = coarsening_;
  const UnitLayout::Location loc = layout_.locate(int64_t(vertex), cell.row << m, cell.col << m);
  return advanced::block_average(*field_, uint64_t(loc.unit), loc.row, loc.col, m, px);
}

Status FieldLevelOfDetail::lookup_one(uint64_t vertex, Filter filter, const Cell& nearest,
                                      const CellStencil& stencil, Rgba& out) const {
  out = {0, 0, 0, 255};
  if (filter == Filter::kNearest) return decode(vertex, nearest, out.data());
  detail::StencilBlend blend(field_->description().alpha_mode == AlphaMode::kStraight);
  for (int i = 0; i < stencil.count; ++i) {
    uint8_t px[4] = {0, 0, 0, 255};
    SLF_RETURN_IF_ERROR(decode(vertex, stencil.cells[size_t(i)], px));
    blend.add(stencil.weights[size_t(i)], px);
  }
  blend.result(field_->channels(), out);
  return Status::Ok();
}

StatusOr<Rgba> FieldLevelOfDetail::lookup(uint64_t vertex, const glm::dvec3& omega, Filter filter,
                                          LookupCursor* cursor) const {
  Rgba out{};
  SLF_RETURN_IF_ERROR(lookup_vertices(omega, vertex, std::span<Rgba>(&out, 1), filter, cursor));
  return out;
}

StatusOr<Rgba> FieldLevelOfDetail::sample(uint64_t vertex, Cell cell) const {
  if (vertex >= field_->vertex_count())
    return OutOfRange("vertex " + std::to_string(vertex) + " >= " + std::to_string(field_->vertex_count()));
  if (!sphere_.contains(cell))
    return OutOfRange("cell (" + std::to_string(cell.row) + ", " + std::to_string(cell.col) +
                      ") outside the level-" + std::to_string(level()) + " directional sphere");
  Rgba out{0, 0, 0, 255};
  SLF_RETURN_IF_ERROR(decode(vertex, cell, out.data()));
  return out;
}

Status FieldLevelOfDetail::lookup_vertices(const glm::dvec3& omega, uint64_t first, std::span<Rgba> out,
                                           Filter filter, LookupCursor* cursor) const {
  if (coarsening_ == 0) return field_->lookup_vertices(omega, first, out, filter, cursor);
  if (!is_direction(omega)) return InvalidArgument(describe_bad_direction(omega));
  const uint64_t n = field_->vertex_count();
  if (first > n || out.size() > n - first)
    return OutOfRange("vertices " + std::to_string(first) + ".." + std::to_string(first + out.size()) +
                      " outside 0.." + std::to_string(n));
  const bool nearest = filter == Filter::kNearest;
  const Cell cell = nearest ? sphere_.locate_unchecked(omega) : Cell{};
  const CellStencil stencil = nearest ? CellStencil{} : sphere_.stencil(omega);
  for (size_t i = 0; i < out.size(); ++i) SLF_RETURN_IF_ERROR(lookup_one(first + i, filter, cell, stencil, out[i]));
  return Status::Ok();
}

Status FieldLevelOfDetail::lookup_pairs(std::span<const uint64_t> vertices, std::span<const glm::dvec3> omegas,
                                        std::span<Rgba> out, Filter filter, LookupCursor* cursor) const {
  if (coarsening_ == 0) return field_->lookup_pairs(vertices, omegas, out, filter, cursor);
  if (vertices.size() != omegas.size() || vertices.size() != out.size())
    return InvalidArgument("lookup_pairs: vertices, directions and output differ in length");
  const bool nearest = filter == Filter::kNearest;
  for (size_t i = 0; i < vertices.size(); ++i) {
    if (vertices[i] >= field_->vertex_count())
      return OutOfRange("vertex " + std::to_string(vertices[i]) + " >= " + std::to_string(field_->vertex_count()));
    if (!is_direction(omegas[i])) return InvalidArgument(describe_bad_direction(omegas[i]));
    const Cell cell = nearest ? sphere_.locate_unchecked(omegas[i]) : Cell{};
    const CellStencil stencil = nearest ? CellStencil{} : sphere_.stencil(omegas[i]);
    SLF_RETURN_IF_ERROR(lookup_one(vertices[i], filter, cell, stencil, out[i]));
  }
  return Status::Ok();
}

}  // namespace slf
