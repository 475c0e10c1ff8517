#include "viewer/shaded_mesh.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

namespace slf {

StatusOr<ShadedMesh> shade_mesh(const Mesh& mesh, const glm::dmat4& m, const MeshShading& shading) {
  const size_t n = mesh.positions.size();
  if (n == 0 || mesh.triangles.empty()) return InvalidArgument("mesh has no triangles");
  if (n > size_t(UINT32_MAX)) return LimitExceeded("mesh has more than 2^32-1 vertices");
  if (!mesh.normals.empty() && mesh.normals.size() != n)
    return InvalidArgument("mesh has " + std::to_string(mesh.normals.size()) + " normals for " +
                           std::to_string(n) + " vertices");
  if (!mesh.colours.empty() && mesh.colours.size() != n)
    return InvalidArgument("mesh has " + std::to_string(mesh.colours.size()) + " colours for " +
                           std::to_string(n) + " vertices");
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return InvalidArgument("mesh transform is not finite");
  if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
    return InvalidArgument("mesh transform is not affine");
  const glm::dmat3 linear(m);
  if (!(std::abs(glm::determinant(linear)) > 1e-300))
    return InvalidArgument("mesh transform is singular");
  const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(linear));
  const glm::dvec3 light = glm::normalize(shading.light_towards);
  if (!std::isfinite(light.x) || !std::isfinite(light.y) || !std::isfinite(light.z))
    return InvalidArgument("light direction is zero or not finite");

  ShadedMesh out;
  out.positions.resize(n);
  std::vector<glm::dvec3> world(n);
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 p(mesh.positions[i]);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return InvalidArgument("mesh vertex " + std::to_string(i) + " is not finite");
    world[i] = glm::dvec3(m * glm::dvec4(p, 1.0));
    out.positions[i] = glm::vec3(world[i]);
    lo = glm::min(lo, world[i]);
    hi = glm::max(hi, world[i]);
  }
  out.bound_centre = 0.5 * (lo + hi);
  out.bound_radius = 0.5 * glm::length(hi - lo);

  std::vector<glm::dvec3> normals(n, glm::dvec3(0.0));
  out.indices.reserve(mesh.triangles.size() * 3);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (uint32_t v : tri)
      if (v >= n)
        return InvalidArgument("mesh triangle " + std::to_string(t) + " names vertex " +
                               std::to_string(v) + " of " + std::to_string(n));
    out.indices.insert(out.indices.end(), tri.begin(), tri.end());
    if (mesh.normals.empty()) {
      // Area-weighted: the cross product's length is twice the triangle's area.
      const glm::dvec3 face = glm::cross(world[tri[1]] - world[tri[0]], world[tri[2]] - world[tri[0]]);
      for (uint32_t v : tri) normals[v] += face;
    }
  }
  if (!mesh.normals.empty())
    for (size_t i = 0; i < n; ++i) normals[i] = normal_matrix * glm::dvec3(mesh.normals[i]);

  out.rgba.resize(n * 4);
  for (size_t i = 0; i < n; ++i) {
    const double len = glm::length(normals[i]);
    // A vertex without a usable normal (isolated or degenerate) gets the ambient term only.
    const double lambert = (len > 0.0 && std::isfinite(len))
                               ? std::abs(glm::dot(normals[i] / len, light))
                               : 0.0;
    const double k = shading.ambient + (1.0 - shading.ambient) * lambert;
    for (int c = 0; c < 3; ++c) {
      const double base = mesh.colours.empty() ? shading.base_colour[c] : mesh.colours[i][c];
      out.rgba[i * 4 + c] = uint8_t(std::lround(std::clamp(base * k, 0.0, 255.0)));
    }
    out.rgba[i * 4 + 3] = 255;
  }
  return out;
}

}  // namespace slf
