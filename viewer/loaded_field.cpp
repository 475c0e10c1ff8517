#include "viewer/loaded_field.h"

#include <string>

namespace slf {

StatusOr<LoadedField> make_demo_field(PositionalBase base, int positional_level,
                                      int directional_level, int threads) {
  SLF_ASSIGN_OR_RETURN(TriangleMesh sphere, make_positional_sphere(base, positional_level));
  SLF_ASSIGN_OR_RETURN(DirectionalSphere directions,
                       DirectionalSphere::Create(directional_level, DirectionalMap::kOctahedral));
  LoadedField field;
  field.geometry.unit_vertices = sphere.vertices;
  field.geometry.triangles = std::move(sphere.triangles);
  field.geometry.centre = glm::dvec3(0.0);
  field.geometry.radius = 1.0;
  const int64_t n = int64_t(field.geometry.unit_vertices.size());
  // spec/slf.md 5.2: the sample is what a ray through the vertex sees ahead of it, so the
  // outward half of each directional sphere holds the (uncovered) background.
  auto colour = [vertices = std::move(sphere.vertices)](uint32_t v, const glm::dvec3& d) {
    const InnerSphere object;
    return object.colour(vertices[v], d);
  };
  field.source = std::make_unique<FunctionColourSource>(n, directions, /*has_alpha=*/true,
                                                        std::move(colour), threads);
  field.srgb = true;
  field.summary = std::string("demo field: ") + positional_base_name(base) + " level " +
                  std::to_string(positional_level) + " (" + std::to_string(n) +
                  " vertices), directional level " + std::to_string(directional_level) +
                  " (" + std::to_string(directions.cell_count()) +
                  " directions), RGBA, analytic inner sphere";
  return field;
}

}  // namespace slf
