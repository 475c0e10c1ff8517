// What an .slf file describes (spec/slf.md section 5): the positional and directional
// spheres, how spheres sit in units, the colour model and the figures the writer states.
#pragma once

#include <array>
#include <cstdint>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"

namespace slf {

enum class PositionalKind : uint8_t { kGenerated = 0, kExplicitMesh = 1 };
enum class ColourSpace : uint8_t { kSrgb = 0, kLinear = 1 };
enum class AlphaMode : uint8_t { kNone = 0, kStraight = 1, kPremultiplied = 2 };

inline constexpr std::array<double, 16> kIdentityTransform = {1, 0, 0, 0, 0, 1, 0, 0,
                                                              0, 0, 1, 0, 0, 0, 0, 1};

// Bounds of spec/slf.md (field description): with them every model- and world-frame
// coordinate, distance and squared distance is finite and normal in binary64.
constexpr double kMaxCoordinate = 1e15;  // |centre_i|, radius and |world_transform_ij| at most
constexpr double kMinRadius = 1e-15;

struct FieldDescription {
  PositionalKind positional_kind = PositionalKind::kGenerated;
  PositionalBase positional_base = PositionalBase::kOctahedron;  // kGenerated only
  int positional_level = 0;                                       // kGenerated only
  int directional_level = 4;
  DirectionalMap directional_map = DirectionalMap::kOctahedral;
  int unit_placement = 0;  // 0: spec/slf.md section 5.3 (the only one in 1.0)
  int group_size = 8;      // G: units per colour table, 1..8
  bool vq = true;
  int channels = 3;  // 3 = RGB8, 4 = RGBA8
  ColourSpace colour_space = ColourSpace::kSrgb;
  AlphaMode alpha_mode = AlphaMode::kNone;  // kNone iff channels == 3
  uint64_t vertex_count = 0;
  glm::dvec3 centre{0.0, 0.0, 0.0};  // model frame, the source's world units; |c_i| <= kMaxCoordinate
  double radius = 1.0;               // kMinRadius..kMaxCoordinate
  std::array<double, 16> world_transform = kIdentityTransform;  // row-major, affine

  // Figures computed by the writer from the coded units (inputs to FieldWriter are ignored).
  uint64_t unit_count = 0;
  uint64_t coefficient_total = 0;
  uint64_t nonnull_total = 0;
  double stated_alpha = 0.0;
  double stated_beta = 0.0;
  double stated_ratio = 0.0;
};

// Checks the caller-settable fields (not the stated figures) for consistency; the message names
// the field.
Status validate_description(const FieldDescription& desc);

// A model-frame point in the world frame: world_transform applied to (x, 1) (spec/slf.md 5.2).
glm::dvec3 model_to_world(const FieldDescription& desc, const glm::dvec3& x);

// Samples per directional sphere (8 * 4^L).
uint64_t sphere_samples(int directional_level);

}  // namespace slf
