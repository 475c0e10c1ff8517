// Shared by the per-format mesh readers and writers of slf_mesh; not a public header.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "format/mesh/mesh.h"

namespace slf::mesh_detail {

inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

// A colour component in [0, 1] -> round(v * 255), clamped; NaN -> 0.
inline uint8_t unit_to_u8(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 1.0) return 255;
  return uint8_t(std::lround(v * 255.0));
}

// Per-vertex tables are empty or one per vertex, every index is in range, counts within
// `limits`: what every writer requires and every reader guarantees.
Status check_mesh(const std::string& name, const Mesh& mesh, const MeshLimits& limits);

StatusOr<Mesh> read_ply(const std::string& path, const std::vector<uint8_t>& bytes, const MeshLimits& limits);
StatusOr<std::vector<uint8_t>> encode_ply(const Mesh& mesh);

StatusOr<Mesh> read_obj(const std::string& path, const std::vector<uint8_t>& bytes, const MeshLimits& limits);

// Draco with a name for messages (a file name, or "Draco data").
StatusOr<Mesh> decode_draco_named(const std::string& name, const uint8_t* data, size_t size,
                                  const MeshLimits& limits);

}  // namespace slf::mesh_detail
