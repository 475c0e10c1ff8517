// Triangle meshes from and to PLY (ASCII, binary little/big-endian), OBJ and Draco files,
// and Draco's byte-level codec for the .slf positional mesh chunk.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "format/core/status.h"

namespace slf {

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<std::array<uint32_t, 3>> triangles;  // polygons are fan-triangulated on read
  std::vector<glm::vec3> normals;                  // empty or one per vertex
  std::vector<std::array<uint8_t, 4>> colours;     // empty or one RGBA8 per vertex
  std::vector<glm::vec2> texcoords;                // empty or one per vertex
  std::string texture_path;                        // OBJ map_Kd / PLY "comment TextureFile"
};

struct MeshLimits {
  uint64_t max_vertices = uint64_t(1) << 26;
  uint64_t max_triangles = uint64_t(1) << 27;
};

// Rotates each triangle so its smallest index comes first (orientation kept), then sorts
// the triangles: the order decode_draco returns, since Draco does not keep face order.
void canonicalize_triangles(Mesh* mesh);

StatusOr<Mesh> read_mesh(const std::string& path, const MeshLimits& limits = {});
// .ply (binary little-endian) or .drc, by extension; atomic.
Status write_mesh(const std::string& path, const Mesh& mesh);

struct DracoOptions {
  int position_bits = 0;  // 0: lossless (no quantization); else 8..30
  int speed = 5;          // Draco encoder speed 0 (best) .. 10 (fastest)
  // Adds a generic int32 attribute holding each vertex's original index, because Draco
  // reorders vertices; decode_draco then restores the original order.
  bool carry_vertex_ids = true;
};

StatusOr<std::vector<uint8_t>> encode_draco(const Mesh& mesh, const DracoOptions& options = {});
// Counts are checked against `limits` before Draco allocates anything it can avoid.
// Vertices come back in their original order (with carry_vertex_ids), triangles in
// canonical order (canonicalize_triangles). Positions, normals and texture coordinates are
// bit-exact when position_bits = 0; colours are always exact.
StatusOr<Mesh> decode_draco(const uint8_t* data, size_t size, const MeshLimits& limits = {});

}  // namespace slf
