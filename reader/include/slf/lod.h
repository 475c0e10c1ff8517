// Level-of-detail reads: a field's lookups served at a coarser directional level, decoding
// fewer wavelet levels (spec/viewer.md section 10). Every aligned 2^m x 2^m block of a level-L
// directional sphere is one cell of the level-(L - m) sphere (spec/geometry.md 1.4), and the
// codec's level-m Haar average of that block is its sample: m = 3 reads the LL3 average alone
// (one coefficient, no detail decoding), m = 1, 2 add the coarser details, m = 0 is the full
// field. Built on Field's unit-level calls (slf/advanced.h); the Field must outlive it. Used by
// the viewer; not installed.
#pragma once

#include <cstdint>
#include <span>

#include "format/codec/unit_layout.h"
#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "slf/advanced.h"
#include "slf/field.h"

namespace slf {

// Coarsening steps the codec holds: its three Haar levels.
constexpr int kMaxLodCoarsening = 3;

class FieldLevelOfDetail {
 public:
  // coarsening m in 0 .. min(3, L); outside it kInvalidArgument (the message gives the range).
  static StatusOr<FieldLevelOfDetail> Create(const Field& field, int coarsening);

  int coarsening() const { return coarsening_; }
  // The directional level served: L - m.
  int level() const { return sphere_.level(); }
  const DirectionalSphere& directional_sphere() const { return sphere_; }
  const Field& field() const { return *field_; }

  // As Field's lookups (same checks and straight-alpha blending of interpolated samples), on
  // the level-(L - m) sphere: nearest = the cell containing omega, interpolated = its stencil.
  // The cursor is used at m = 0 (the calls go to Field unchanged) and ignored otherwise: a
  // coarse sample costs at most 7 coefficient fetches.
  StatusOr<Rgba> lookup(uint64_t vertex, const glm::dvec3& omega, Filter filter = Filter::kNearest,
                        LookupCursor* cursor = nullptr) const;
  Status lookup_vertices(const glm::dvec3& omega, uint64_t first_vertex, std::span<Rgba> out,
                         Filter filter = Filter::kNearest, LookupCursor* cursor = nullptr) const;
  Status lookup_pairs(std::span<const uint64_t> vertices, std::span<const glm::dvec3> omegas,
                      std::span<Rgba> out, Filter filter = Filter::kNearest,
                      LookupCursor* cursor = nullptr) const;
  // Cell (row, col) of the level-(L - m) sphere of `vertex`.
  StatusOr<Rgba> sample(uint64_t vertex, Cell cell) const;

 private:
  FieldLevelOfDetail(const Field* field, int coarsening, DirectionalSphere sphere, UnitLayout layout)
      : field_(field), coarsening_(coarsening), sphere_(sphere), layout_(layout) {}
  Status lookup_one(uint64_t vertex, Filter filter, const Cell& nearest, const CellStencil& stencil,
                    Rgba& out) const;
  Status decode(uint64_t vertex, Cell cell, uint8_t* px) const;

  const Field* field_;
  int coarsening_;
  DirectionalSphere sphere_;
  UnitLayout layout_;  // the file's placement, at its full level L
};

}  // namespace slf
