// The 3-D Shepp-Logan head phantom of Kak & Slaney (Principles of Computerized Tomographic
// Imaging, 1988, table 3.1 / p. 102): ten ellipsoids whose values add up to the density.
// Optionally an eleventh "skin" ellipsoid around the skull (our addition, spec/scene.md),
// so the default classification can show the paper's semi-transparent skin over an
// opaque skull. The whole phantom lies inside [-1, 1]^3; +z is the top of the head.
#pragma once

#include <vector>

#include <glm/vec3.hpp>

namespace slf {

struct Ellipsoid {
  glm::dvec3 centre{0.0};
  glm::dvec3 semi_axes{1.0};
  double angle_deg = 0.0;  // rotation about the z axis (counter-clockwise seen from +z)
  double value = 1.0;      // added to the density inside
};

struct PhantomOptions {
  bool skin = true;
};

// In table order; with skin, the skin ellipsoid comes first and the first ellipsoid's
// value is lowered by the skin's so every density inside the skull is the published one.
std::vector<Ellipsoid> shepp_logan_3d(const PhantomOptions& options = {});

// Densities of the phantom's regions (for transfer functions and tests).
inline constexpr double kPhantomSkinDensity = 0.5;
inline constexpr double kPhantomSkullDensity = 2.0;

}  // namespace slf
