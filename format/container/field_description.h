// What an .slf file describes (spec/slf.md section 5): the positional and directional
// spheres, how spheres sit in units, the colour model and the figures the writer states.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"
#include "slf/types.h"  // FieldDescription and its enums

namespace slf {

// Checks the caller-settable fields (not the stated figures) for consistency; the message names
// the field.
Status validate_description(const FieldDescription& desc);

// A model-frame point in the world frame: world_transform applied to (x, 1) (spec/slf.md 5.2).
glm::dvec3 model_to_world(const FieldDescription& desc, const glm::dvec3& x);

// Samples per directional sphere (8 * 4^L).
uint64_t sphere_samples(int directional_level);

}  // namespace slf
