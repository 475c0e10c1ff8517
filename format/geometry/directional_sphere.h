// The directional sphere (paper section 2.2): the octahedron's 8 octant triangles, each
// subdivided recursively into 4, reordered into a 2-D array. See spec/geometry.md.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "slf/types.h"  // DirectionalMap, Cell

namespace slf {

constexpr int kMaxDirectionalLevel = 8;

// Up to four cells with non-negative weights that sum to 1, for interpolated lookup; only the
// first `count` entries are used, and none of them has weight 0.
struct CellStencil {
  std::array<Cell, 4> cells{};
  std::array<float, 4> weights{};
  int count = 0;
};

class DirectionalSphere {
 public:
  // level in [0, 8]; anything else is kInvalidArgument.
  static StatusOr<DirectionalSphere> Create(int level, DirectionalMap map);

  int level() const { return level_; }
  DirectionalMap map() const { return map_; }
  int width() const { return 4 << level_; }   // 2^(L+2)
  int height() const { return 2 << level_; }  // 2^(L+1)
  int64_t cell_count() const { return int64_t(width()) * height(); }  // 8 * 4^L

  // The leaf containing `direction` (any finite non-zero vector, normalised or not).
  // Zero, NaN or infinite input is kInvalidArgument. Ties on boundaries follow spec/geometry.md.
  StatusOr<Cell> locate(const glm::dvec3& direction) const;
  // Hot-path form: the caller checks the direction; zero, NaN or infinite input gives the
  // cell of +z rather than an error.
  Cell locate_unchecked(const glm::dvec3& direction) const;

  // Interpolation stencil over the samples neighbouring `direction`: 3 cells (4 next to the
  // octahedron's vertices), weights >= 0 summing to 1, continuous in the direction and equal
  // to 1 on a cell at its sample position (spec/geometry.md, "Interpolation"). Zero, NaN or
  // infinite input gives the stencil of +z.
  CellStencil stencil(const glm::dvec3& direction) const;

  // Whether `cell` lies inside the array. The functions below clamp a cell outside it.
  bool contains(Cell cell) const;

  // Unit direction of the leaf's sample (the image of its face triangle's centroid).
  glm::dvec3 centre(Cell cell) const;
  // The leaf's three corners on the unit sphere, counter-clockwise seen from outside.
  std::array<glm::dvec3, 3> corners(Cell cell) const;
  // Solid angle of the leaf's region on the unit sphere (steradians).
  double solid_angle(Cell cell) const;

  // Quadtree naming: base triangle index (0..7, see spec) and the concatenated 2-bit child
  // labels, most significant first; bijective with Cell.
  struct LeafCode { int base = 0; uint32_t path = 0; };
  LeafCode code(Cell cell) const;
  Cell cell(LeafCode code) const;

 private:
  DirectionalSphere(int level, DirectionalMap map) : level_(level), map_(map) {}
  Cell clamped(Cell cell) const;
  int level_ = 0;
  DirectionalMap map_ = DirectionalMap::kOctahedral;
};

}  // namespace slf
