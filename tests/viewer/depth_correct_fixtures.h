// Fields and proxies shared by the depth-correction tests (CPU: depth_correct_test.cpp, GPU:
// gpu_depth_correct_test.cpp): the inner sphere sampled from exact rays with its own surface
// as the proxy, and the hard-case proxies.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <memory>
#include <string>

#include "converters/field_builder.h"
#include "scene/scene.h"
#include "format/geometry/positional_sphere.h"
#include "slf/field.h"
#include "slf/mesh_intersector.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/inner_sphere_source.h"

namespace slf::depth_correct_fixtures {

inline TriangleMesh sphere_mesh(const glm::dvec3& centre, double radius, int level = 4) {
  TriangleMesh m = *make_positional_sphere(PositionalBase::kIcosahedron, level);
  for (auto& v : m.vertices) v = centre + radius * v;
  return m;
}

inline void append(TriangleMesh& to, const TriangleMesh& from) {
  const uint32_t base = uint32_t(to.vertices.size());
  to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
  for (auto t : from.triangles) to.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

inline BuildOptions exact_build(int positional_level, int directional_level) {
  BuildOptions o;
  o.positional_level = positional_level;
  o.directional_level = directional_level;
  o.centre = glm::dvec3(0.0);
  o.radius = 1.0;
  o.rgba = true;
  o.alpha = 1.0;  // every coefficient: the test is about rendering, not the codec
  o.threads = 2;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

// The inner sphere (radius 0.6) with its own surface as the stored proxy, shared by the tests.
struct InnerField {
  std::filesystem::path dir;
  std::unique_ptr<Field> field;
  InnerField() {
    dir = viewer_test::temp_dir("depth_correct");
    const std::string path = (dir / "inner.slf").string();
    BuildOptions o = exact_build(4, 4);
    o.proxy = sphere_mesh(glm::dvec3(0.0), 0.6);
    o.proxy_origin = ProxyOrigin::kSceneSurface;
    o.metadata.push_back({kProxySurfaceKey, kProxySurfaceExact});  // an opaque surface, as render-scene marks meshes
    InnerSphereSource source;
    auto built = build_field(source, o, path);
    EXPECT_TRUE(built.ok()) << built.status().to_string();
    auto f = Field::Open(path);
    EXPECT_TRUE(f.ok()) << f.status().to_string();
    if (f.ok()) field = std::move(f).value();
  }
  ~InnerField() { std::filesystem::remove_all(dir); }
};

inline InnerField& inner() {
  static InnerField* f = new InnerField;
  return *f;
}

inline MeshIntersector intersector(const TriangleMesh& m) {
  auto built = MeshIntersector::Build(m);
  EXPECT_TRUE(built.ok()) << built.status().to_string();
  return std::move(built).value();
}

// A plate with a small hole just inside the sphere, in front of the object: pixels that
// look through the hole have every vertex's segment blocked by the plate and fall back to
// the plain lookup; nothing else breaks.
// The hole is 0.04 wide, the vertices about 0.1 apart; off the axis, where a vertex sits.
constexpr double kHoleY = 0.06, kHoleZ = 0.045;

inline TriangleMesh sphere_behind_holed_plate() {
  TriangleMesh proxy = sphere_mesh(glm::dvec3(0.0), 0.6);
  const double x = 0.85, h = 0.02, big = 0.5, hy = kHoleY, hz = kHoleZ;
  TriangleMesh plate;
  const auto quad = [&](double y0, double y1, double z0, double z1) {
    const uint32_t b = uint32_t(plate.vertices.size());
    plate.vertices.insert(plate.vertices.end(), {{x, y0, z0}, {x, y1, z0}, {x, y1, z1}, {x, y0, z1}});
    plate.triangles.push_back({b, b + 1, b + 2});
    plate.triangles.push_back({b, b + 2, b + 3});
  };
  quad(-big, hy - h, -big, big);
  quad(hy + h, big, -big, big);
  quad(hy - h, hy + h, -big, hz - h);
  quad(hy - h, hy + h, hz + h, big);
  append(proxy, plate);
  return proxy;
}

// Looks along -x through the hole, zoomed so that a few pixels see through it.
inline Camera through_the_hole() {
  Camera zoom = viewer_test::small_camera(Projection::kParallel, 0, 0);
  zoom.ortho_height = 0.3;
  zoom.target = {0, kHoleY, kHoleZ};
  return zoom;
}

// The built-in textured mesh (a torus and a thin post through its hole, occluding each other)
// sampled from exact rays at 4 / 4 with its own triangles as the stored, exact proxy: thin
// structures and mutual occlusion.
struct TexturedMeshField {
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Field> field;
  size_t surface_triangles = 0;
  explicit TexturedMeshField(const std::filesystem::path& dir) {
    auto made = make_builtin_scene("textured-mesh");
    EXPECT_TRUE(made.ok());
    if (!made.ok()) return;
    auto surface = (*made)->surface();
    EXPECT_TRUE(surface.ok()) << surface.status().to_string();
    if (!surface.ok()) return;
    surface_triangles = surface->triangles.size();
    const std::string path = (dir / "mesh.slf").string();
    BuildOptions o = exact_build(4, 4);
    o.centre.reset();
    o.radius.reset();
    o.rgba = false;
    o.proxy = *surface;
    o.proxy_origin = ProxyOrigin::kSceneSurface;
    o.metadata.push_back({kProxySurfaceKey, kProxySurfaceExact});
    auto built = build_field(**made, o, path);
    EXPECT_TRUE(built.ok()) << built.status().to_string();
    auto f = Field::Open(path);
    EXPECT_TRUE(f.ok()) << f.status().to_string();
    if (!built.ok() || !f.ok()) return;
    scene = std::move(made).value();
    field = std::move(f).value();
  }
  static Camera camera() {
    Camera cam = viewer_test::small_camera(Projection::kPerspective, 30, 20);
    cam.distance = 4.0;
    cam.fov_y_deg = 30;
    return cam;
  }
};

}  // namespace slf::depth_correct_fixtures
