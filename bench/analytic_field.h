// The benchmarks' reduced-form field: the analytic inner sphere (viewer/inner_sphere_source.h)
// converted at octahedron level 6 / directional level 5, 15 % of the coefficients, VQ; seconds
// to build. Header-only so each bench_*.cpp stays one executable.
#pragma once

#include <string>

#include "converters/field_builder.h"
#include "viewer/inner_sphere_source.h"

namespace slf::bench {

inline Status build_analytic_field(const std::string& path) {
  BuildOptions b;
  b.positional_level = 6;
  b.directional_level = 5;
  b.centre = glm::dvec3(0.0);
  b.radius = 1.0;
  b.alpha = 0.15;
  b.progress = Progress::Mode::kQuiet;
  auto r = build_field(InnerSphereSource{}, b, path);
  return r.ok() ? Status::Ok() : r.status();
}

}  // namespace slf::bench
