// Shared helpers of the viewer tests: one OSMesa backend per process, ground-truth ray casting
// of the demo field's InnerSphere, image comparison and golden files.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "format/image/image.h"
#include "format/rays/camera.h"
#include "viewer/function_colour_source.h"
#include "viewer/render_backend.h"

namespace slf::viewer_test {

inline RenderBackend& backend() {
  static std::unique_ptr<RenderBackend> instance = [] {
    auto made = make_osmesa_backend();
    if (!made.ok()) {
      ADD_FAILURE() << made.status().to_string();
      std::abort();
    }
    return std::move(made).value();
  }();
  return *instance;
}

inline Camera small_camera(Projection projection, double azimuth = 30, double elevation = 20) {
  Camera c;
  c.projection = projection;
  c.azimuth_deg = azimuth;
  c.elevation_deg = elevation;
  c.distance = 3.2;
  c.fov_y_deg = 42;
  c.ortho_height = 2.3;
  c.width = 64;
  c.height = 64;
  return c;
}

// The inner sphere ray-cast directly through every pixel centre, composited over opaque
// black: what a perfect light-field renderer would show.
inline RgbaImage ground_truth(const Camera& camera, const InnerSphere& object = {}) {
  RgbaImage out;
  out.width = camera.width;
  out.height = camera.height;
  out.rgba.resize(size_t(camera.width) * camera.height * 4);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x) {
      glm::dvec3 o, d;
      camera.ray(x + 0.5, y + 0.5, o, d);
      const auto c = object.colour(o, d);
      uint8_t* p = &out.rgba[(size_t(y) * camera.width + x) * 4];
      for (int k = 0; k < 3; ++k) p[k] = uint8_t((unsigned(c[k]) * c[3] + 127) / 255);
      p[3] = 255;
    }
  return out;
}

inline int max_abs_difference(const RgbaImage& a, const RgbaImage& b) {
  if (a.rgba.size() != b.rgba.size()) return 256;
  int worst = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i)
    worst = std::max(worst, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
  return worst;
}

inline std::filesystem::path temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("slf_viewer_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace slf::viewer_test
