#include "format/container/field_description.h"

#include <cmath>
#include <string>

#include "format/core/text.h"

namespace slf {
namespace {

bool is_finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

double det3(const std::array<double, 16>& m) {
  return m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
         m[2] * (m[4] * m[9] - m[5] * m[8]);
}

}  // namespace

Status validate_description(const FieldDescription& d) {
  auto bad = [](const std::string& m) { return InvalidArgument("field description: " + m); };
  if (d.positional_kind != PositionalKind::kGenerated && d.positional_kind != PositionalKind::kExplicitMesh)
    return bad("positional_kind must be 0 (generated) or 1 (explicit mesh)");
  if (d.positional_kind == PositionalKind::kGenerated) {
    if (uint8_t(d.positional_base) > 2) return bad("positional_base must be 0, 1 or 2");
    if (d.positional_level < 0 || d.positional_level > kMaxPositionalLevel)
      return bad("positional_level must be in 0..10");
    const int64_t n = positional_vertex_count(d.positional_base, d.positional_level);
    if (n <= 0 || uint64_t(n) != d.vertex_count)
      return bad("vertex_count " + std::to_string(d.vertex_count) + " differs from the generated sphere's " +
                 std::to_string(n));
  }
  if (d.directional_level < 0 || d.directional_level > kMaxDirectionalLevel)
    return bad("directional_level must be in 0..8");
  if (uint8_t(d.directional_map) > 1) return bad("directional_map must be 0 or 1");
  if (d.unit_placement != 0) return bad("unit_placement must be 0");
  if (d.group_size < 1 || d.group_size > 8) return bad("group_size must be in 1..8");
  if (d.channels != 3 && d.channels != 4) return bad("channels must be 3 or 4");
  if (uint8_t(d.colour_space) > 1) return bad("colour_space must be 0 (sRGB) or 1 (linear)");
  if (d.channels == 3 ? d.alpha_mode != AlphaMode::kNone
                      : (d.alpha_mode != AlphaMode::kStraight && d.alpha_mode != AlphaMode::kPremultiplied))
    return bad("alpha_mode must be 0 with RGB8 and 1 or 2 with RGBA8");
  if (d.vertex_count == 0) return bad("vertex_count must be at least 1");
  if (d.vertex_count > (uint64_t(1) << 32)) return bad("vertex_count must be at most 2^32");
  if (!is_finite_all(&d.centre[0], 3)) return bad("centre must be finite");
  for (int i = 0; i < 3; ++i)
    if (std::fabs(d.centre[i]) > kMaxCoordinate)
      return bad("centre component " + format_double(d.centre[i]) + " is outside [-1e15, 1e15]");
  if (!(d.radius >= kMinRadius && d.radius <= kMaxCoordinate))
    return bad("radius " + format_double(d.radius) + " is outside [1e-15, 1e15]");
  if (!is_finite_all(d.world_transform.data(), 16)) return bad("world_transform must be finite");
  for (double v : d.world_transform)
    if (std::fabs(v) > kMaxCoordinate) return bad("world_transform element " + format_double(v) + " is outside [-1e15, 1e15]");
  const auto& m = d.world_transform;
  if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
    return bad("world_transform must be affine (last row 0 0 0 1)");
  if (!(std::fabs(det3(m)) > 1e-300)) return bad("world_transform's 3x3 block must be invertible");
  return Status::Ok();
}

glm::dvec3 model_to_world(const FieldDescription& d, const glm::dvec3& v) {
  const auto& t = d.world_transform;
  return {t[0] * v.x + t[1] * v.y + t[2] * v.z + t[3], t[4] * v.x + t[5] * v.y + t[6] * v.z + t[7],
          t[8] * v.x + t[9] * v.y + t[10] * v.z + t[11]};
}

uint64_t sphere_samples(int directional_level) { return uint64_t(8) << (2 * directional_level); }

}  // namespace slf
