// The PMSH chunk (spec/slf.md section 6): the positional mesh, raw or Draco with vertex ids.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"

namespace slf {

enum class MeshEncoding : uint8_t { kRaw = 0, kDraco = 1 };

struct MeshChunkLimits {
  uint64_t max_vertices = uint64_t(1) << 26;
  uint64_t max_triangles = uint64_t(1) << 27;
};

namespace container {

// Vertices are stored as f32; triangles in canonical order (see canonicalise_triangles).
StatusOr<std::vector<uint8_t>> encode_mesh_chunk(const TriangleMesh& mesh, MeshEncoding encoding);

// Checks counts against `expected_vertices` and `limits` before allocating; returns the
// vertices (f32 values widened) in vertex order and the triangles in canonical order.
StatusOr<TriangleMesh> decode_mesh_chunk(std::span<const uint8_t> bytes, uint64_t expected_vertices,
                                         const MeshChunkLimits& limits, MeshEncoding* encoding = nullptr);

// Each triangle rotated so its smallest index is first (winding kept), then sorted.
void canonicalise_triangles(std::vector<std::array<uint32_t, 3>>& triangles);

}  // namespace container
}  // namespace slf
