// Finds the positional triangle a direction from the centre passes through (for ray(p, omega)):
// a coarse directional grid gives a start triangle, then a walk across edges towards the
// target; a bounded walk that fails falls back to testing every triangle.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"

namespace slf::detail {

struct TriangleHit {
  uint32_t triangle = 0;
  std::array<uint32_t, 3> vertices{};
  std::array<double, 3> weights{};  // barycentric, >= 0, sum 1
};

class TriangleLocator {
 public:
  // `mesh` must outlive the locator; it is star-shaped about the origin (spec/slf.md 6).
  explicit TriangleLocator(const TriangleMesh& mesh);
  // `d` finite and non-zero.
  TriangleHit locate(const glm::dvec3& d) const;
  // Its tables (slf/advanced.h's positional_locator_tables).
  const std::vector<std::array<uint32_t, 3>>& neighbours() const { return neighbours_; }
  const std::vector<int8_t>& orientation() const { return orientation_; }
  const DirectionalSphere& grid() const { return grid_; }
  const std::vector<uint32_t>& start() const { return start_; }
  uint32_t max_steps() const { return max_steps_; }

 private:
  // Signed volumes of d against the triangle's three edge planes, oriented so that all three
  // are >= 0 inside.
  std::array<double, 3> edge_sides(uint32_t t, const glm::dvec3& d) const;
  TriangleHit hit(uint32_t t, const glm::dvec3& d) const;
  bool walk(uint32_t start, const glm::dvec3& d, uint32_t* found) const;

  const TriangleMesh& mesh_;
  std::vector<std::array<uint32_t, 3>> neighbours_;  // across edge (v0 v1), (v1 v2), (v2 v0)
  std::vector<int8_t> orientation_;                  // +1 counter-clockwise from outside
  DirectionalSphere grid_;
  std::vector<uint32_t> start_;  // per grid cell, a triangle near its centre
  uint32_t max_steps_ = 0;
};

}  // namespace slf::detail
