// Internal: the two sphere <-> octahedron-face maps and the triangular lattice of a face.
// Shared by the directional sphere, its tests and its benchmark; not part of the public API.
//
// A base triangle (octant face) has barycentric coordinates (a, b, c), a + b + c = 1:
//   a: weight of the pole (0, 0, sz), b: of (sx, 0, 0), c: of (0, sy, 0).
// Level L cuts it into 4^L leaves of the lattice of size n = 2^L: an upright leaf (i, j, k),
// i + j + k = n - 1, has corners (i+1, j, k), (i, j+1, k), (i, j, k+1) / n; an inverted leaf,
// i + j + k = n - 2, has corners (i, j+1, k+1), (i+1, j, k+1), (i+1, j+1, k) / n.
#pragma once

#include <cstdint>

#include <glm/vec3.hpp>

#include "format/geometry/directional_sphere.h"

namespace slf::geometry_detail {

// Octant face of a direction: bit 0 = x >= 0 (right), bit 1 = y < 0 (bottom), bit 2 = z < 0
// (lower hemisphere). Zero components (either sign) belong to the positive side.
struct FacePoint {
  int base = 0;
  double a = 1, b = 0, c = 0;
};

inline double sign_x(int base) { return (base & 1) ? 1.0 : -1.0; }
inline double sign_y(int base) { return (base & 2) ? -1.0 : 1.0; }
inline double sign_z(int base) { return (base & 4) ? -1.0 : 1.0; }

// Any vector (not a direction: +z, see direction.h). Exact for inputs whose component sum is exact.
FacePoint face_point(const glm::dvec3& direction, DirectionalMap map);
// Unit direction of a face point (a, b, c >= 0, summing to 1).
glm::dvec3 direction_of(const FacePoint& p, DirectionalMap map);

struct LatticeCell {
  int i = 0, j = 0, k = 0;
  bool upright = true;
};

// The leaf of the level-`level` lattice containing (a, b, c), tie rules of spec/geometry.md.
LatticeCell lattice_cell(double a, double b, double c, int level);
// Face-local square position (row lr, column lc; (0, 0) at the pole) <-> array cell.
Cell cell_of_local(int base, int lr, int lc, int level);
int local_of_cell(Cell cell, int level, int* lr, int* lc);  // returns the base
// Lattice cell <-> array cell.
Cell array_cell(int base, const LatticeCell& lc, int level);
LatticeCell lattice_of(Cell cell, int level, int* base);

}  // namespace slf::geometry_detail
