// The default camera of `slf view`, `slf render-scene`, `slf bench` and `slf-viewer`
// (spec/scene.md, "Camera model"): aimed at a bounding sphere that fills kViewFill of the
// smaller image side, then what the user gave. One function, so that a view and its ground
// truth line up without camera options.
#pragma once

#include <functional>
#include <optional>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "format/rays/camera.h"

namespace slf {

// The bounding sphere's share of the smaller image side in the fitted view.
inline constexpr double kViewFill = 0.9;

struct BoundingSphere {
  glm::dvec3 centre{0.0};
  double radius = 1.0;
};

// Camera::fit_sphere at kViewFill.
inline void fit_view(Camera& camera, const BoundingSphere& sphere) {
  camera.fit_sphere(sphere.centre, sphere.radius, kViewFill);
}

// What the user fixed of the camera's placement; the rest is fitted.
struct CameraPlacement {
  std::optional<glm::dvec3> target;
  double distance = 0;      // 0: fitted
  double ortho_height = 0;  // 0: fitted
};

// Places `camera`, whose projection, size, angles and fov are set: fit_view to `sphere`
// (called only when some part of the placement is not given, so a fully placed camera
// needs no sphere), then the given parts, then Camera::check().
Status place_camera(Camera& camera, const CameraPlacement& given,
                    const std::function<StatusOr<BoundingSphere>()>& sphere);

}  // namespace slf
