// Polygon meshes drawn beside a light field (hybrid rendering, the paper's figure 13). They
// are lit once, on load, by a light fixed in the world: a light field's shading is baked in
// the world too, so both stay consistent while the camera moves.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "format/mesh/mesh.h"

namespace slf {

struct MeshShading {
  glm::dvec3 light_towards{0.4, 0.3, 0.87};  // world direction towards the light
  double ambient = 0.3;                       // fraction of the base colour lit regardless
  std::array<uint8_t, 3> base_colour{200, 200, 200};  // when the mesh has no vertex colours
};

// World-space triangles with final vertex colours, ready for RenderBackend.
struct ShadedMesh {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;  // 3 per triangle
  std::vector<uint8_t> rgba;      // 4 per vertex, alpha 255
  glm::dvec3 bound_centre{0.0};   // bounding sphere (world), for the depth range
  double bound_radius = 0.0;
};

// Places `mesh` with `world_from_mesh` (affine, invertible) and lights it: two-sided Lambert
// on the mesh's normals (transformed by the inverse transpose) or, without normals, on
// area-weighted vertex normals. Textures are not applied.
StatusOr<ShadedMesh> shade_mesh(const Mesh& mesh, const glm::dmat4& world_from_mesh,
                                const MeshShading& shading = {});

}  // namespace slf
