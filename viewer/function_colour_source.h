// An in-memory VertexColourSource: colour = f(vertex, direction) evaluated at the directional
// sphere's sample directions, so nearest and linear filtering behave as they do on a stored
// field. Used by tests, the benchmark and `slf view --demo`.
#pragma once

#include <array>
#include <cstdint>
#include <functional>

#include <glm/vec3.hpp>

#include "format/geometry/directional_sphere.h"
#include "viewer/field_renderer.h"

namespace slf {

// Straight RGBA8 for a vertex and a unit sample direction (field space). Must be thread-safe.
using DirectionalColourFunction =
    std::function<std::array<uint8_t, 4>(uint32_t vertex, const glm::dvec3& direction)>;

class FunctionColourSource final : public VertexColourSource {
 public:
  // threads: see resolve_thread_count (0 = all cores); output does not depend on it.
  FunctionColourSource(int64_t vertex_count, DirectionalSphere sphere, bool has_alpha,
                       DirectionalColourFunction colour, int threads = 0);

  int64_t vertex_count() const override { return vertex_count_; }
  bool has_alpha() const override { return has_alpha_; }
  Status colours_for_direction(const glm::dvec3& direction, std::span<const uint32_t> vertices,
                               ColourFilter filter, std::span<uint8_t> rgba_out) override;
  Status colours_for_directions(std::span<const glm::dvec3> directions,
                                std::span<const uint32_t> vertices, ColourFilter filter,
                                std::span<uint8_t> rgba_out) override;

 private:
  std::array<uint8_t, 4> filtered(uint32_t vertex, const CellStencil& stencil) const;
  Status check(std::span<const uint32_t> vertices, std::span<uint8_t> rgba_out) const;

  int64_t vertex_count_;
  DirectionalSphere sphere_;
  bool has_alpha_;
  DirectionalColourFunction colour_;
  int threads_;
};

// A smooth, direction-dependent test pattern: hue follows the direction, brightness follows
// the vertex's position (unit vertex u), so errors in either show up in an image.
std::array<uint8_t, 4> test_pattern_colour(const glm::dvec3& unit_vertex, const glm::dvec3& direction);

// A lit, banded sphere inside the positional sphere: the light field of an object whose
// ground truth is one ray-sphere intersection, for end-to-end accuracy tests. Rays that miss
// it are uncovered (RGBA 0). Model frame.
struct InnerSphere {
  glm::dvec3 centre{0.0};
  double radius = 0.6;
  std::array<uint8_t, 4> colour(const glm::dvec3& origin, const glm::dvec3& direction) const;
};

}  // namespace slf
