// A field ready for FieldRenderer: its placed positional sphere and a colour source, from a
// .slf file (viewer/reader_colour_source.h) or synthesised in memory (make_demo_field).
#pragma once

#include <memory>
#include <string>

#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"
#include "viewer/field_renderer.h"
#include "viewer/function_colour_source.h"

namespace slf {

struct LoadedField {
  FieldGeometry geometry;
  std::unique_ptr<VertexColourSource> source;
  bool srgb = true;     // colour codes are sRGB-encoded; false: linear
  std::string summary;  // one line for humans
};

// The analytic InnerSphere (radius 0.6) inside a unit positional sphere at the origin, as an
// RGBA field (rays that miss the inner sphere are uncovered), sampled at the directional
// sphere's cell centres exactly as a converter would store it.
StatusOr<LoadedField> make_demo_field(PositionalBase base, int positional_level,
                                      int directional_level, int threads = 0);

}  // namespace slf
