// The camera shared by the scene renderer (ground truth) and the viewer: both derive their
// rays or their OpenGL matrices from this one header, so their images line up pixel for
// pixel. Self-contained (GLM only) on purpose.
//
// Conventions (spec/scene.md, "Camera model"):
//  - The eye orbits `target` at `distance`, placed by azimuth and elevation (degrees).
//    Up = +z: azimuth 0 puts the eye on +x, 90 on +y; elevation 90 is above (+z).
//    Up = +y: azimuth 0 puts the eye on +z, 90 on +x; elevation 90 is above (+y).
//  - The image's right vector depends on the azimuth only, so the frame stays defined at
//    the poles (elevation +-90) without a special case.
//  - Pixel (i, j) has its centre at (i + 0.5, j + 0.5); row 0 is the TOP row; x grows to
//    the right. Normalised device coordinates: ndc_x = 2 x / width - 1,
//    ndc_y = 1 - 2 y / height (the OpenGL convention once rows are flipped bottom-up).
//  - Perspective: `fov_y_deg` is the full vertical field of view; all rays start at the
//    eye. Parallel: `ortho_height` is the full vertical extent of the view in world
//    units; rays start on the plane through the eye orthogonal to the view direction.
//  - Horizontal extent = vertical extent * width / height (square pixels).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace slf {

enum class Projection { kParallel, kPerspective };
enum class UpAxis { kZ, kY };

struct Camera {
  Projection projection = Projection::kPerspective;
  UpAxis up_axis = UpAxis::kZ;
  glm::dvec3 target{0.0};
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  double distance = 4.0;
  double fov_y_deg = 40.0;    // perspective only
  double ortho_height = 2.4;  // parallel only
  int width = 256;
  int height = 256;

  struct Frame {
    glm::dvec3 eye, right, up, forward;  // right, up, forward: orthonormal, right-handed
  };

  // Empty when usable, else why not (names the field).
  std::string check() const {
    auto finite = [](double v) { return std::isfinite(v); };
    if (width <= 0 || height <= 0 || width > (1 << 15) || height > (1 << 15))
      return "camera: image size must be 1..32768 pixels per side";
    if (!finite(azimuth_deg) || !finite(elevation_deg)) return "camera: angles must be finite";
    if (!finite(target.x) || !finite(target.y) || !finite(target.z))
      return "camera: target must be finite";
    if (!(distance > 0.0) || !finite(distance)) return "camera: distance must be positive";
    if (projection == Projection::kPerspective && !(fov_y_deg > 0.0 && fov_y_deg < 179.0))
      return "camera: fov must be in (0, 179) degrees";
    if (projection == Projection::kParallel && !(ortho_height > 0.0 && finite(ortho_height)))
      return "camera: ortho height must be positive";
    return {};
  }

  Frame frame() const {
    const double az = glm::radians(azimuth_deg), el = glm::radians(elevation_deg);
    const double ca = std::cos(az), sa = std::sin(az), ce = std::cos(el), se = std::sin(el);
    glm::dvec3 to_eye, right;
    if (up_axis == UpAxis::kZ) {
      to_eye = {ce * ca, ce * sa, se};
      right = {-sa, ca, 0.0};
    } else {
      to_eye = {ce * sa, se, ce * ca};
      right = {ca, 0.0, -sa};
    }
    Frame f;
    f.forward = -to_eye;
    f.right = right;
    f.up = glm::cross(right, f.forward);
    f.eye = target + distance * to_eye;
    return f;
  }

  double aspect() const { return double(width) / double(height); }

  // Aims at a bounding sphere so that it fills `fill` of the smaller image side: target its
  // centre, the distance (perspective: the sphere's silhouette fills the view; parallel:
  // twice the fitted half height) and the ortho height from its radius. The tools' default
  // fill and what the user fixes are viewer/view_camera.h's (place_camera).
  void fit_sphere(const glm::dvec3& centre, double radius, double fill) {
    target = centre;
    const double half = radius / fill / std::min(1.0, aspect());
    ortho_height = 2.0 * half;
    distance = projection == Projection::kParallel
                   ? 2.0 * half
                   : half / std::sin(0.5 * fov_y_deg * 3.14159265358979323846 / 180.0);
  }

  // The viewing ray through image point (x, y) in pixel units (pixel centres at +0.5).
  void ray(double x, double y, glm::dvec3& origin, glm::dvec3& direction) const {
    const Frame f = frame();
    const double nx = 2.0 * x / width - 1.0, ny = 1.0 - 2.0 * y / height;
    if (projection == Projection::kPerspective) {
      const double th = std::tan(glm::radians(fov_y_deg) * 0.5);
      origin = f.eye;
      direction = glm::normalize(f.forward + f.right * (nx * th * aspect()) + f.up * (ny * th));
    } else {
      const double hh = ortho_height * 0.5;
      origin = f.eye + f.right * (nx * hh * aspect()) + f.up * (ny * hh);
      direction = f.forward;
    }
  }

  // World -> eye space, OpenGL style (eye looks down -z, +y up).
  glm::dmat4 view_matrix() const {
    const Frame f = frame();
    return glm::lookAt(f.eye, f.eye + f.forward, f.up);
  }

  // Eye -> clip space for a symmetric frustum (or box) matching ray() exactly.
  glm::dmat4 projection_matrix(double near_plane, double far_plane) const {
    if (projection == Projection::kPerspective)
      return glm::perspective(glm::radians(fov_y_deg), aspect(), near_plane, far_plane);
    const double hh = ortho_height * 0.5, hw = hh * aspect();
    return glm::ortho(-hw, hw, -hh, hh, near_plane, far_plane);
  }
};

}  // namespace slf
