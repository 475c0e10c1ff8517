// The built-in benchmark scenes (textured mesh, CT volume): they render, deterministically,
// inside their bounds; the mesh is opaque and high in contrast; the CT volume shows opaque
// structures through a semi-transparent shell. And a 4-channel field from exact rays.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include "converters/field_builder.h"
#include "scene/scene.h"
#include "slf/field.h"

namespace slf {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

std::unique_ptr<Scene> builtin(const std::string& name) {
  auto s = make_builtin_scene(name);
  EXPECT_TRUE(s.ok()) << s.status().to_string();
  return s.ok() ? std::move(s).value() : nullptr;
}

Image render(const RadianceSource& scene, const Camera& cam, int threads = 2) {
  RenderOptions ro;
  ro.threads = threads;
  ro.progress = Progress::Mode::kQuiet;
  auto im = render_image(scene, cam, ro);
  EXPECT_TRUE(im.ok()) << im.status().to_string();
  return im.ok() ? std::move(im).value() : Image{};
}

RaySample trace(const RadianceSource& scene, glm::dvec3 o, glm::dvec3 d) {
  Ray r{o, glm::normalize(d)};
  RaySample s;
  scene.sample({&r, 1}, {&s, 1});
  return s;
}

// Views from eight directions, covering both sides of every axis and the diagonals.
std::vector<Camera> orbit(int size, Projection projection = Projection::kPerspective) {
  std::vector<Camera> cams;
  for (const auto& [az, el] : std::vector<std::pair<double, double>>{
           {0, 0}, {90, 0}, {180, 0}, {270, 0}, {30, 20}, {200, -30}, {0, 89}, {0, -89}}) {
    Camera c;
    c.width = c.height = size;
    c.azimuth_deg = az;
    c.elevation_deg = el;
    c.projection = projection;
    c.ortho_height = 2.4;  // parallel views see [-1.2, 1.2] about the centre
    cams.push_back(c);
  }
  return cams;
}

TEST(BuiltinScenes, NamesDescriptionsAndBounds) {
  for (const std::string& name : builtin_scene_names()) {
    auto scene = builtin(name);
    ASSERT_TRUE(scene);
    EXPECT_EQ(scene->name(), name);
    EXPECT_EQ(scene->describe().rfind(name + ": ", 0), 0u) << scene->describe();
    glm::dvec3 lo, hi;
    ASSERT_TRUE(scene->bounds(lo, hi));
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(lo[k], -1.0) << name;
      EXPECT_LE(hi[k], 1.0) << name;
      EXPECT_NEAR(lo[k] + hi[k], 0.0, 1e-9) << name << ": centred at the origin";
    }
  }
  auto mesh = builtin("textured-mesh");
  EXPECT_NE(mesh->describe().find("surface ("), std::string::npos) << mesh->describe();
  EXPECT_EQ(mesh->plan().to_string(), "lambert");
  // The raw-volume path (trilinear voxels), not the analytic ellipsoids.
  auto ct = builtin("ct-volume");
  EXPECT_NE(ct->describe().find("raw 72x88x88, trilinear"), std::string::npos) << ct->describe();
  EXPECT_EQ(ct->plan().to_string(), "lambert+transparency");
  auto unknown = make_builtin_scene("teapot");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("textured-mesh"), std::string::npos) << unknown.status().message();
}

TEST(BuiltinScenes, DeterministicAcrossBuildsAndThreadCounts) {
  for (const char* name : {"textured-mesh", "ct-volume"}) {
    Camera cam;
    cam.width = cam.height = 40;
    cam.azimuth_deg = 30;
    cam.elevation_deg = 20;
    const Image a = render(*builtin(name), cam, 1);
    const Image b = render(*builtin(name), cam, 3);
    EXPECT_EQ(a.data, b.data) << name;
    size_t visible = 0;
    for (size_t i = 3; i < a.data.size(); i += 4) visible += a.data[i] > 0.0f;
    EXPECT_GT(visible, a.data.size() / 4 / 10) << name << ": the object fills the view";
  }
}

// In parallel views along eight directions, every pixel that sees something looks along a
// line through the bounds box, and what is seen reaches near the box's outline (the box is
// not much larger than the object).
TEST(BuiltinScenes, BoundsEncloseWhatIsVisible) {
  for (const char* name : {"textured-mesh", "ct-volume"}) {
    auto scene = builtin(name);
    glm::dvec3 lo, hi;
    scene->bounds(lo, hi);
    const glm::dvec3 centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    for (const Camera& cam : orbit(64, Projection::kParallel)) {
      const Image im = render(*scene, cam);
      const Camera::Frame f = cam.frame();
      // The box's half extent along the image axes, and that of what is visible.
      const double box_x = glm::dot(glm::abs(f.right), half), box_y = glm::dot(glm::abs(f.up), half);
      double seen_x = 0.0, seen_y = 0.0;
      for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
          if (!(im.at(x, y, 3) > 0.0f)) continue;
          glm::dvec3 o, d;
          cam.ray(x + 0.5, y + 0.5, o, d);
          const glm::dvec3 inv(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
          double t0 = -1e300, t1 = 1e300;
          for (int k = 0; k < 3; ++k) {
            if (d[k] == 0.0) {
              EXPECT_TRUE(o[k] >= lo[k] && o[k] <= hi[k]);
              continue;
            }
            const double a = (lo[k] - o[k]) * inv[k], b = (hi[k] - o[k]) * inv[k];
            t0 = std::max(t0, std::min(a, b));
            t1 = std::min(t1, std::max(a, b));
          }
          EXPECT_LE(t0, t1) << name << ": pixel " << x << "," << y << " sees something outside the bounds";
          seen_x = std::max(seen_x, std::abs(glm::dot(o - centre, f.right)));
          seen_y = std::max(seen_y, std::abs(glm::dot(o - centre, f.up)));
        }
      // Along the axes the box's outline is the box's own face: the mesh's silhouette touches
      // it, the head's comes within the grid's air margin (3 voxels). Oblique views see a
      // box outline wider than any silhouette, so they are not held to this.
      if (std::fmod(cam.azimuth_deg, 90.0) != 0.0) continue;
      EXPECT_GT(seen_x, 0.85 * box_x) << name << " az " << cam.azimuth_deg << " el " << cam.elevation_deg;
      EXPECT_GT(seen_y, 0.85 * box_y) << name << " az " << cam.azimuth_deg << " el " << cam.elevation_deg;
    }
  }
  // The CT grid has air at its faces: a ray skimming a face of the box, half a voxel
  // inside, sees nothing, so the box cuts nothing off.
  auto ct = builtin("ct-volume");
  glm::dvec3 lo, hi;
  ct->bounds(lo, hi);
  const double inset = 0.5 * (hi.z - lo.z) / 87.0;
  for (double s : {-0.5, 0.0, 0.5}) {
    EXPECT_EQ(trace(*ct, {-3, s, hi.z - inset}, {1, 0, 0}).a, 0.0f);
    EXPECT_EQ(trace(*ct, {s, -3, lo.z + inset}, {0, 1, 0}).a, 0.0f);
    EXPECT_EQ(trace(*ct, {hi.x - inset, s, -3}, {0, 0, 1}).a, 0.0f);
    EXPECT_EQ(trace(*ct, {s, hi.y - inset, -3}, {0, 0, 1}).a, 0.0f);
  }
}

// The mesh scene is opaque without exception: one ray per pixel and no transparency, so
// alpha is exactly 0 or 1 even at silhouette edges (there is no edge antialiasing to allow
// for), and rays that see nothing carry no colour.
TEST(TexturedMesh, OpaqueAndHighContrast) {
  auto scene = builtin("textured-mesh");
  std::vector<float> luminance;
  for (const Camera& cam : orbit(64)) {
    const Image im = render(*scene, cam);
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const float a = im.at(x, y, 3);
        ASSERT_TRUE(a == 0.0f || a == 1.0f) << "alpha " << a << " at " << x << "," << y;
        if (a == 0.0f) {
          EXPECT_EQ(im.at(x, y, 0) + im.at(x, y, 1) + im.at(x, y, 2), 0.0f);
          continue;
        }
        luminance.push_back(0.2126f * im.at(x, y, 0) + 0.7152f * im.at(x, y, 1) + 0.0722f * im.at(x, y, 2));
      }
  }
  ASSERT_GT(luminance.size(), 1000u);
  std::sort(luminance.begin(), luminance.end());
  // Navy cells against cream ones: the darkest tenth and the brightest tenth are far apart.
  EXPECT_LT(luminance[luminance.size() / 10], 0.15f);
  EXPECT_GT(luminance[luminance.size() * 9 / 10], 0.55f);
  // The post goes through the torus's hole: along the world z axis the first hit is the
  // post's top (z = 0.9), and a ray through the hole beside the post misses everything.
  const RaySample top = trace(*scene, {0.0, 0.0, 3.0}, {0, 0, -1});
  EXPECT_EQ(top.a, 1.0f);
  const glm::dvec3 tilt_axis(std::cos(kPi / 6), std::sin(kPi / 6), 0.0);
  const glm::dvec3 ring_axis = glm::normalize(glm::cross(tilt_axis, glm::dvec3(0, 0, 1)) * std::sin(kPi / 4) +
                                              glm::dvec3(0, 0, 1) * std::cos(kPi / 4));
  // 0.3 from the ring's axis, on the side away from the post's tilt: inside the hole
  // (0.38 wide) and clear of the post.
  const glm::dvec3 aside = 0.3 * tilt_axis;
  EXPECT_EQ(trace(*scene, aside + 3.0 * ring_axis, -ring_axis).a, 0.0f);
  EXPECT_EQ(trace(*scene, aside - 3.0 * ring_axis, ring_axis).a, 0.0f);
  // 0.58 from the axis (the tube's centre line) the same ray meets the ring.
  EXPECT_EQ(trace(*scene, 0.58 * tilt_axis + 3.0 * ring_axis, -ring_axis).a, 1.0f);
}

// An opaque red structure behind the semi-transparent shell, and the shell alone.
TEST(CtVolume, OpaqueStructuresInsideASemiTransparentShell) {
  auto scene = builtin("ct-volume");
  // Through the lesion (centre (0.26, -0.38, 0.30), radius 0.1) from +x.
  const RaySample lesion = trace(*scene, {3.0, -0.38, 0.30}, {-1, 0, 0});
  EXPECT_GT(lesion.a, 0.99f);
  EXPECT_GT(lesion.r, 1.5f * lesion.g) << "the contrast-filled structures are red";
  // Through skin, bone, brain and bone again, missing every inner structure.
  const RaySample shell = trace(*scene, {3.0, 0.5, -0.4}, {-1, 0, 0});
  EXPECT_GT(shell.a, 0.2f);
  EXPECT_LT(shell.a, 0.9f);
  EXPECT_LT(shell.r, 1.3f * shell.g) << "ivory bone, not red";
  // Outside the head, inside the grid: air.
  EXPECT_EQ(trace(*scene, {3.0, 0.93, 0.0}, {-1, 0, 0}).a, 0.0f);
}

// A 4-channel field from exact rays (slf render-scene --slf --rgba): straight alpha, and
// alpha 0 along every ray that leaves the positional sphere without meeting the object.
TEST(StraightAlpha, FourChannelFieldFromExactRays) {
  auto scene = builtin("ct-volume");
  const StraightAlphaSource straight(*scene);
  // Straight colour times alpha is the scene's premultiplied colour.
  for (const glm::dvec3& d : {glm::dvec3(-1, 0, 0), glm::dvec3(-1, 0.1, 0.05), glm::dvec3(-1, -0.139, 0.109)}) {
    const RaySample p = trace(*scene, {3.0, 0.0, 0.0}, d), s = trace(straight, {3.0, 0.0, 0.0}, d);
    ASSERT_GT(p.a, 0.0f);
    EXPECT_EQ(s.a, p.a);
    EXPECT_NEAR(s.r * s.a, p.r, 1e-6);
    EXPECT_NEAR(s.g * s.a, p.g, 1e-6);
  }
  const fs::path file = fs::temp_directory_path() / ("slf_builtin_rgba_" + std::to_string(::getpid()) + ".slf");
  BuildOptions bo;
  bo.positional_level = 2;
  bo.directional_level = 3;
  bo.rgba = true;
  bo.alpha = 1.0;  // every coefficient kept: alpha 0 stays exactly 0
  bo.vq = false;
  bo.centre = glm::dvec3(0.0);
  bo.radius = 1.0;
  bo.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(build_field(straight, bo, file.string()).ok());
  auto field = Field::Open(file.string());
  ASSERT_TRUE(field.ok()) << field.status().to_string();
  EXPECT_EQ((*field)->channels(), 4);
  EXPECT_EQ((*field)->description().alpha_mode, AlphaMode::kStraight);
  auto vertices = (*field)->model_vertices();
  ASSERT_TRUE(vertices.ok());
  int inward_seen = 0;
  for (uint64_t v = 0; v < vertices->size(); ++v) {
    const glm::dvec3 out = glm::normalize((*vertices)[v]);
    // Leaving the sphere (radius 1, the head within 0.88 of the centre) along the outward
    // normal: nothing there.
    auto away = (*field)->lookup(v, out);
    ASSERT_TRUE(away.ok());
    EXPECT_EQ((*away)[3], 0) << "vertex " << v;
    auto through = (*field)->lookup(v, -out);
    ASSERT_TRUE(through.ok());
    inward_seen += (*through)[3] > 0;
  }
  EXPECT_EQ(inward_seen, int(vertices->size())) << "every ray through the centre meets the head";
  fs::remove(file);
}

// ---- The scene's surface (Scene::surface): the depth proxy of exact-ray fields.

TEST(SceneSurface, MeshScenesGiveTheirOwnTriangles) {
  auto scene = make_builtin_scene("textured-mesh");
  ASSERT_TRUE(scene.ok());
  auto surface = (*scene)->surface();
  ASSERT_TRUE(surface.ok()) << surface.status().to_string();
  EXPECT_EQ(surface->triangles.size(), 6156u);  // describe() names 6156 triangles
  glm::dvec3 lo, hi;
  (*scene)->bounds(lo, hi);
  for (const glm::dvec3& v : surface->vertices)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(v[k], lo[k] - 1e-12);
      EXPECT_LE(v[k], hi[k] + 1e-12);
    }
}

// A volume's surface is carved from depth maps: a voxel goes where some view saw the first
// hit behind it. For an opaque first hit (the phantom's skull under the thin skin) that is
// the surface every ray sees, to within the voxel size. Where a semi-transparent shell makes
// the first-hit depth depend on the direction (the CT volume's bone: a grazing ray gathers
// the threshold opacity inside it, a steep one only behind it), the carving keeps the
// deepest of them, so some rays meet the mesh late or (past the inner structures) not at all.
TEST(SceneSurface, VolumeSurfaceFollowsTheFirstHitDepth) {
  for (const char* name : {"phantom", "ct-volume"}) {
    const bool opaque_first_hit = std::string(name) == "phantom";
    auto scene = make_builtin_scene(name);
    ASSERT_TRUE(scene.ok());
    SurfaceOptions so;
    so.resolution = 40;
    so.threads = 2;
    auto surface = (*scene)->surface(so);
    ASSERT_TRUE(surface.ok()) << surface.status().to_string();
    ASSERT_GT(surface->triangles.size(), 100u) << name;
    auto mesh = MeshIntersector::Build(*surface);
    ASSERT_TRUE(mesh.ok());
    glm::dvec3 lo, hi;
    (*scene)->bounds(lo, hi);
    const double voxel = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}) / so.resolution;
    const glm::dvec3 centre = 0.5 * (lo + hi);
    int rays = 0, met = 0, close = 0;
    for (int i = 0; i < 24; ++i)
      for (int j = 0; j < 12; ++j) {
        const double az = 2 * M_PI * (i + 0.37) / 24, el = M_PI * ((j + 0.5) / 12 - 0.5);
        const glm::dvec3 from = centre + 4.0 * glm::dvec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const glm::dvec3 aim = centre + 0.25 * glm::dvec3(std::sin(3.0 * i), std::cos(5.0 * j), std::sin(7.0 * (i + j)));
        const Ray ray{from, glm::normalize(aim - from)};
        const double depth = (*scene)->first_hit_depth(ray, so.opacity);
        if (depth < 0) continue;
        ++rays;
        const auto hit = mesh->first_hit(ray.origin, ray.direction, 0.0, 1e30);
        if (!hit) continue;
        ++met;
        if (std::abs(depth - hit->t) < 2.5 * voxel) ++close;
        if (opaque_first_hit) {
          EXPECT_LE(hit->t, depth + 1e-9) << "the carving cut into the surface";
        }
      }
    std::printf("%s: of %d rays that reach the threshold, %d meet the surface, %d within 2.5 voxels of their "
                "first-hit depth\n", name, rays, met, close);
    EXPECT_GT(rays, 100);
    EXPECT_GT(close, rays * (opaque_first_hit ? 95 : 60) / 100) << name;
    if (opaque_first_hit) {
      EXPECT_EQ(met, rays);
    }
  }
}

TEST(SceneSurface, RejectsBadOptions) {
  auto scene = make_builtin_scene("phantom");
  ASSERT_TRUE(scene.ok());
  for (SurfaceOptions o : {SurfaceOptions{.resolution = 2}, SurfaceOptions{.view_level = 9},
                           SurfaceOptions{.opacity = 1.0}, SurfaceOptions{.opacity = 0.0}})
    EXPECT_EQ((*scene)->surface(o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_LT((*scene)->first_hit_depth(Ray{glm::dvec3(5, 0, 0), glm::dvec3(1, 0, 0)}, 0.5), 0.0);  // away
  EXPECT_LT((*scene)->first_hit_depth(Ray{glm::dvec3(5, 0, 0), glm::dvec3(0.0)}, 0.5), 0.0);
}

}  // namespace
}  // namespace slf
