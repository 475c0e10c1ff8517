// The positional sphere: a tessellated polyhedron around the object whose vertices carry
// directional spheres. See spec/geometry.md for the bases, the subdivision and the order.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "slf/types.h"  // PositionalBase, TriangleMesh

namespace slf {

constexpr int kMaxPositionalLevel = 10;

// Base subdivided `level` times, projected to the unit sphere, vertices in the documented
// spatially coherent order. level in [0, kMaxPositionalLevel].
StatusOr<TriangleMesh> make_positional_sphere(PositionalBase base, int level);
// Its vertices alone, in the same order (cheaper: the triangles are not renumbered or sorted).
StatusOr<std::vector<glm::dvec3>> positional_sphere_vertices(PositionalBase base, int level);

// Vertex/triangle counts without building the mesh.
int64_t positional_vertex_count(PositionalBase base, int level);
int64_t positional_triangle_count(PositionalBase base, int level);

const char* positional_base_name(PositionalBase base);  // "octahedron", "icosahedron", "bipyramid16"

// Coherence of a vertex order: mean angle (radians) between consecutive vertices, and the
// same for a fixed pseudo-random permutation of them (deterministic for a given seed).
double mean_consecutive_angle(const std::vector<glm::dvec3>& vertices);
double mean_random_order_angle(const std::vector<glm::dvec3>& vertices, uint64_t seed = 1);

// spec/slf.md section 6: a positional mesh is closed and consistently wound (every directed
// edge in one triangle, its reverse in one other: validator 6011), every triangle faces
// outward (det(p0, p1, p2) > 0) and the solid angles seen from the origin cover the sphere
// once (6012). The first fault found, in this order; kind kNone for a good mesh. Indices
// must already be < V (one that is not is reported as an open edge) and distinct per
// triangle, vertices finite and non-zero.
struct MeshShapeFault {
  enum Kind { kNone, kRepeatedEdge, kOpenEdge, kInward, kNotStarShaped } kind = kNone;
  uint32_t from = 0, to = 0;  // the edge (kRepeatedEdge, kOpenEdge)
  uint64_t triangle = 0;      // kInward
  double coverings = 0;       // kNotStarShaped: the solid angles' sum over 4 pi
};
MeshShapeFault find_mesh_shape_fault(const std::vector<glm::dvec3>& vertices,
                                     const std::vector<std::array<uint32_t, 3>>& triangles);

}  // namespace slf
