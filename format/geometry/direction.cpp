#include "format/geometry/direction.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "format/core/text.h"

namespace slf {

bool is_direction(const glm::dvec3& d) {
  return std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.z) &&
         (d.x != 0 || d.y != 0 || d.z != 0);
}

glm::dvec3 direction_rescaled(const glm::dvec3& d) {
  if (!is_direction(d)) return {0, 0, 1};
  const double m = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
  if (m >= 0x1p-500 && m <= 0x1p500) return d;
  // m is finite and non-zero here, so ilogb is an ordinary exponent in [-1074, 1023].
  const int e = std::ilogb(m);
  return {std::ldexp(d.x, -e), std::ldexp(d.y, -e), std::ldexp(d.z, -e)};
}

glm::dvec3 unit_direction(const glm::dvec3& d) {
  const glm::dvec3 r = direction_rescaled(d);
  return r / std::sqrt(glm::dot(r, r));
}

std::string describe_bad_direction(const glm::dvec3& d) {
  return "direction (" + format_double(d.x) + ", " + format_double(d.y) + ", " + format_double(d.z) +
         ") is zero, NaN or infinite";
}

}  // namespace slf
