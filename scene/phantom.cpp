#include "scene/phantom.h"

namespace slf {

std::vector<Ellipsoid> shepp_logan_3d(const PhantomOptions& options) {
  // Kak & Slaney, 3-D Shepp-Logan: centre (x, y, z), semi-axes (A, B, C), rotation beta
  // about z in degrees, refractive-index value rho.
  std::vector<Ellipsoid> e = {
      {{0.0, 0.0, 0.0}, {0.69, 0.92, 0.9}, 0.0, 2.0},
      {{0.0, 0.0, 0.0}, {0.6624, 0.874, 0.88}, 0.0, -0.98},
      {{-0.22, 0.0, -0.25}, {0.41, 0.16, 0.21}, 108.0, -0.02},
      {{0.22, 0.0, -0.25}, {0.31, 0.11, 0.22}, 72.0, -0.02},
      {{0.0, 0.35, -0.25}, {0.21, 0.25, 0.5}, 0.0, 0.02},
      {{0.0, 0.1, -0.25}, {0.046, 0.046, 0.046}, 0.0, 0.02},
      {{-0.08, -0.65, -0.25}, {0.046, 0.023, 0.02}, 0.0, 0.01},
      {{0.06, -0.65, -0.25}, {0.046, 0.023, 0.02}, 90.0, 0.01},
      {{0.06, -0.105, 0.625}, {0.056, 0.04, 0.1}, 90.0, 0.02},
      {{0.0, 0.1, 0.625}, {0.056, 0.056, 0.1}, 0.0, -0.02},
  };
  if (options.skin) {
    // 6 % of the head's size outside the skull on every axis, still inside [-1, 1]^3.
    e.front().value -= kPhantomSkinDensity;
    e.insert(e.begin(), Ellipsoid{{0.0, 0.0, 0.0}, {0.75, 0.98, 0.96}, 0.0, kPhantomSkinDensity});
  }
  return e;
}

}  // namespace slf
