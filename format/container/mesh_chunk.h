// The chunks that store a triangle mesh (spec/slf.md): PMSH, the positional mesh (section 6),
// and prxy, the depth proxy (section 11). Both have the same head and the same raw or Draco
// payload; they differ in what one head byte means and in the rules on counts and vertices.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "format/container/proxy.h"
#include "format/core/limits.h"
#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"
#include "slf/types.h"  // MeshEncoding, ProxyMesh

namespace slf {

namespace container {

// Vertices are stored as f32; triangles in canonical order (see canonicalise_triangles).
StatusOr<std::vector<uint8_t>> encode_mesh_chunk(const TriangleMesh& mesh, MeshEncoding encoding);

// Checks counts against `expected_vertices` and `limits` (max_vertices, max_triangles) before
// allocating; returns the vertices (f32 values widened) in vertex order and the triangles in
// canonical order.
StatusOr<TriangleMesh> decode_mesh_chunk(std::span<const uint8_t> bytes, uint64_t expected_vertices,
                                         const Limits& limits, MeshEncoding* encoding = nullptr);

// InvalidArgument unless `mesh` can be stored as a depth proxy: at least 3 vertices and one
// triangle, every vertex finite with |component| <= 1e15 once rounded to f32, indices < V
// and distinct within each triangle.
Status check_proxy_mesh(const TriangleMesh& mesh);
StatusOr<std::vector<uint8_t>> encode_proxy_chunk(const TriangleMesh& mesh, ProxyOrigin origin,
                                                  MeshEncoding encoding);

struct MeshChunkCounts {
  uint64_t vertices = 0;
  uint64_t triangles = 0;
};
// Checks the 24-byte head of a prxy chunk (every head rule and the proxy limits) without
// reading the payload: what a caller needs to account for the memory before decoding. Of
// `limits`, the prxy calls use max_proxy_vertices and max_proxy_triangles.
StatusOr<MeshChunkCounts> parse_proxy_head(std::span<const uint8_t> bytes, const Limits& limits);
StatusOr<ProxyMesh> decode_proxy_chunk(std::span<const uint8_t> bytes, const Limits& limits);

// A generated positional mesh as a reader presents it whether it is stored (PMSH) or left out
// (required feature bit 1, spec/slf.md section 3.1): the generated sphere's vertices rounded to
// f32 and widened back, triangles in canonical order.
StatusOr<TriangleMesh> generated_mesh_as_stored(PositionalBase base, int level);

// Each triangle rotated so its smallest index is first (winding kept), then sorted.
void canonicalise_triangles(std::vector<std::array<uint32_t, 3>>& triangles);

}  // namespace container
}  // namespace slf
