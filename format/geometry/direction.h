// Directions as the geometry takes them: any finite non-zero vector, normalised or not.
// Every function here is total: denormal, huge or unnormalised input neither overflows nor
// loses its direction, and zero, NaN or infinite input has a defined answer.
#pragma once

#include <string>

#include <glm/vec3.hpp>

namespace slf {

// Finite and not the zero vector: a vector that names a direction.
bool is_direction(const glm::dvec3& d);

// `d` scaled by a power of two (exactly) so that its largest component lies in [1, 2); the
// input itself when that component is already in [2^-500, 2^500]. Not a direction: +z.
glm::dvec3 direction_rescaled(const glm::dvec3& d);

// The unit vector along `d`, for every finite non-zero `d` (glm::normalize overflows to
// NaN above about 1e154 and underflows for denormals). Not a direction: +z.
glm::dvec3 unit_direction(const glm::dvec3& d);

// "direction (x, y, z) is zero, NaN or infinite", for error messages.
std::string describe_bad_direction(const glm::dvec3& d);

}  // namespace slf
