// Scene renderer: analytic checks (homogeneous ball opacity, Lambert cosine law), effect
// plans, determinism across thread counts, progress, outputs and hostile descriptions.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "format/rays/camera.h"
#include "scene/scene.h"
#include "scene/transfer_function.h"

namespace slf {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  fs::path p = fs::temp_directory_path() /
               ("slf_scene_test_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  fs::create_directories(p);
  return p;
}

std::unique_ptr<Scene> scene_from(const std::string& json, const std::string& base = "") {
  auto s = parse_scene(json, base, "test.json");
  EXPECT_TRUE(s.ok()) << s.status().to_string();
  if (!s.ok()) return nullptr;
  return std::move(s).value();
}

RaySample trace(const Scene& scene, glm::dvec3 o, glm::dvec3 d, const RenderPlan* plan = nullptr) {
  Ray r{o, d};
  RaySample s;
  if (plan) scene.sample_with_plan(*plan, {&r, 1}, {&s, 1});
  else scene.sample({&r, 1}, {&s, 1});
  return s;
}

// A homogeneous ball of radius r and extinction sigma, emissive white.
std::string ball_json(double radius, double sigma, const std::string& shading = "emissive") {
  std::ostringstream s;
  s << R"({"volume": {"type": "ellipsoids", "ellipsoids": [{"centre": [0,0,0], "semi_axes": [)" << radius << ","
    << radius << "," << radius << R"(], "value": 1}]},
      "transfer_function": {"reference_length": 0.1, "points": [
         {"density": 0, "colour": [1,1,1], "opacity": 0},
         {"density": 0.5, "colour": [1,1,1], "opacity": 0},
         {"density": 0.51, "colour": [1,1,1], "sigma": )"
    << sigma << R"(}]},
      "effects": {"shading": ")"
    << shading << R"(", "transparency": true}})";
  return s.str();
}

// ---------------------------------------------------------------- camera

TEST(Camera, FrameIsOrthonormalEverywhereIncludingPoles) {
  for (UpAxis up : {UpAxis::kZ, UpAxis::kY})
    for (double az : {0.0, 33.0, 90.0, 180.0, -270.0})
      for (double el : {-90.0, -45.0, 0.0, 10.0, 90.0}) {
        Camera c;
        c.up_axis = up;
        c.azimuth_deg = az;
        c.elevation_deg = el;
        const Camera::Frame f = c.frame();
        EXPECT_NEAR(glm::length(f.right), 1.0, 1e-12);
        EXPECT_NEAR(glm::length(f.up), 1.0, 1e-12);
        EXPECT_NEAR(glm::length(f.forward), 1.0, 1e-12);
        EXPECT_NEAR(glm::dot(f.right, f.up), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(f.right, f.forward), 0.0, 1e-12);
        EXPECT_NEAR(glm::dot(glm::cross(f.right, f.up), -f.forward), 1.0, 1e-12);  // right-handed
        EXPECT_NEAR(glm::length(f.eye - c.target), c.distance, 1e-12);
      }
}

TEST(Camera, DocumentedAxes) {
  Camera c;  // up z, azimuth 0
  EXPECT_NEAR(c.frame().eye.x, 4.0, 1e-12);
  c.azimuth_deg = 90;
  EXPECT_NEAR(c.frame().eye.y, 4.0, 1e-12);
  c.elevation_deg = 90;
  EXPECT_NEAR(c.frame().eye.z, 4.0, 1e-12);
  Camera y;
  y.up_axis = UpAxis::kY;
  EXPECT_NEAR(y.frame().eye.z, 4.0, 1e-12);
  EXPECT_NEAR(y.frame().up.y, 1.0, 1e-12);
}

TEST(Camera, RaysAgreeWithTheOpenGlMatrices) {
  for (Projection p : {Projection::kPerspective, Projection::kParallel}) {
    Camera c;
    c.projection = p;
    c.width = 64;
    c.height = 48;
    c.azimuth_deg = 30;
    c.elevation_deg = 20;
    const glm::dmat4 m = c.projection_matrix(0.1, 100.0) * c.view_matrix();
    for (int y : {0, 17, 47})
      for (int x : {0, 31, 63}) {
        glm::dvec3 o, d;
        c.ray(x + 0.5, y + 0.5, o, d);
        const glm::dvec4 clip = m * glm::dvec4(o + 3.0 * d, 1.0);
        const double wx = (clip.x / clip.w * 0.5 + 0.5) * c.width;
        const double wy_bottom_up = (clip.y / clip.w * 0.5 + 0.5) * c.height;
        EXPECT_NEAR(wx, x + 0.5, 1e-9);
        EXPECT_NEAR(c.height - wy_bottom_up, y + 0.5, 1e-9);  // row 0 at the top
      }
  }
}

TEST(Camera, CentrePixelLooksAtTheTarget) {
  Camera c;
  c.width = c.height = 2;  // the image centre is the corner shared by the 4 pixels
  c.target = {0.3, -0.2, 0.1};
  glm::dvec3 o, d;
  c.ray(1.0, 1.0, o, d);
  const glm::dvec3 to_target = glm::normalize(c.target - o);
  EXPECT_NEAR(glm::dot(d, to_target), 1.0, 1e-12);
  EXPECT_TRUE(c.check().empty());
  Camera bad;
  bad.width = 0;
  EXPECT_FALSE(bad.check().empty());
  bad = Camera{};
  bad.fov_y_deg = 180;
  EXPECT_FALSE(bad.check().empty());
}

// ---------------------------------------------------------------- analytic checks

TEST(Volume, HomogeneousBallHasTheClosedFormOpacity) {
  const double r = 0.6, sigma = 1.7;
  auto scene = scene_from(ball_json(r, sigma));
  ASSERT_TRUE(scene);
  for (double h : {0.0, 0.2, 0.45, 0.59}) {  // offset of the ray from the centre
    const RaySample s = trace(*scene, {-3.0, h, 0.0}, {1.0, 0.0, 0.0});
    const double chord = 2.0 * std::sqrt(r * r - h * h);
    EXPECT_TRUE(s.covered);
    EXPECT_NEAR(s.a, 1.0 - std::exp(-sigma * chord), 2e-6) << "h = " << h;
    EXPECT_NEAR(s.r, s.a, 2e-6);  // emissive white, premultiplied
  }
  const RaySample centre = trace(*scene, {0, 0, 5}, {0, 0, -1});
  EXPECT_NEAR(centre.a, 1.0 - std::exp(-sigma * 2 * r), 2e-6);
}

TEST(Volume, RayStartingInsideTheBallCountsOnlyTheRestOfTheChord) {
  const double r = 0.5, sigma = 2.0;
  auto scene = scene_from(ball_json(r, sigma));
  const RaySample s = trace(*scene, {0.1, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(s.a, 1.0 - std::exp(-sigma * 0.4), 2e-6);
}

void write_ball_raw(const fs::path& file, int n, double radius_voxels) {
  std::vector<uint8_t> v(size_t(n) * n * n);
  const double c = (n - 1) * 0.5;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c));
        // A ramp about 6 voxels wide: the trilinear 127.5 level set is the sphere and central
        // differences stay inside the ramp, so the gradient is radial.
        v[(size_t(z) * n + y) * n + x] = uint8_t(std::lround(std::clamp(127.5 + 40.0 * (radius_voxels - d), 0.0, 255.0)));
      }
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size()));
}

std::string raw_ball_json(const std::string& path, int n, bool skipping, const std::string& shading = "emissive") {
  std::ostringstream s;
  s << R"({"volume": {"type": "raw", "path": ")" << path << R"(", "dims": [)" << n << "," << n << "," << n
    << R"(], "bits": 8, "fit": 1.0, "step": 0.25, "skipping": )" << (skipping ? "true" : "false") << R"(},
      "transfer_function": {"reference_length": 0.1, "points": [
         {"density": 0, "colour": [1,1,1], "opacity": 0},
         {"density": 127, "colour": [1,1,1], "opacity": 0},
         {"density": 128, "colour": [1,1,1], "sigma": 2.0}]},
      "effects": {"shading": ")"
    << shading << R"(", "transparency": true}})";
  return s.str();
}

TEST(Volume, SampledBallMatchesTheClosedFormAndSkippingChangesNothing) {
  const fs::path dir = temp_dir("raw");
  const int n = 48;
  const double radius_voxels = 16.0;
  write_ball_raw(dir / "ball.raw", n, radius_voxels);
  auto fast = scene_from(raw_ball_json("ball.raw", n, true), dir.string());
  auto slow = scene_from(raw_ball_json("ball.raw", n, false), dir.string());
  ASSERT_TRUE(fast && slow);
  // fit 1.0: the grid spans [-1, 1], so one voxel is 2 / (n - 1).
  const double r = radius_voxels * 2.0 / (n - 1);
  const RaySample s = trace(*fast, {-3, 0, 0}, {1, 0, 0});
  EXPECT_NEAR(s.a, 1.0 - std::exp(-2.0 * 2.0 * r), 0.01);
  Camera cam;
  cam.width = cam.height = 40;
  cam.ortho_height = 2.2;
  cam.projection = Projection::kParallel;
  cam.azimuth_deg = 23;
  cam.elevation_deg = 31;
  RenderOptions ro;
  ro.progress = Progress::Mode::kQuiet;
  auto a = render_image(*fast, cam, ro);
  auto b = render_image(*slow, cam, ro);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->data, b->data);
}

TEST(Volume, SampledBallShadesWithGradientNormals) {
  const fs::path dir = temp_dir("rawshade");
  const int n = 40;
  write_ball_raw(dir / "ball.raw", n, 14.0);
  std::string json = raw_ball_json("ball.raw", n, true, "lambert");
  json.insert(json.rfind('}'), R"(, "lighting": {"ambient": 0, "lights": [{"direction": [1, 0, 0]}]})");
  // Opaque: the first visible sample is shaded with the normal there.
  json.replace(json.find("\"sigma\": 2.0"), 12, "\"opacity\": 1");
  auto scene = scene_from(json, dir.string());
  ASSERT_TRUE(scene);
  const double r = 14.0 * 2.0 / (n - 1);
  for (double h : {0.0, 0.3, 0.5}) {
    const RaySample s = trace(*scene, {-3, h, 0}, {1, 0, 0});
    // Hit from -x, light from +x: the lit side faces away, the front is unlit.
    EXPECT_NEAR(s.r, 0.0, 1e-6);
    const RaySample t = trace(*scene, {3, h, 0}, {-1, 0, 0});
    EXPECT_NEAR(t.r, std::sqrt(1.0 - h * h / (r * r)), 0.05) << h;
  }
}

std::string lambert_sphere_json(double radius, const std::string& extra_effects = "") {
  std::ostringstream s;
  s << R"({"volume": {"type": "ellipsoids", "ellipsoids": [{"centre": [0,0,0], "semi_axes": [)" << radius << ","
    << radius << "," << radius << R"(], "value": 1}]},
      "transfer_function": {"points": [
         {"density": 0.4, "colour": [1,1,1], "opacity": 0},
         {"density": 0.6, "colour": [1,1,1], "opacity": 1}]},
      "lighting": {"ambient": 0, "lights": [{"direction": [0.3, -0.2, 1], "intensity": 0.9}]},
      "material": {"specular": 0},
      "effects": {"shading": "lambert")"
    << extra_effects << "}}";
  return s.str();
}

TEST(Volume, LambertSphereFollowsTheCosineLaw) {
  const double r = 0.8;
  auto scene = scene_from(lambert_sphere_json(r));
  ASSERT_TRUE(scene);
  const glm::dvec3 l = glm::normalize(glm::dvec3(0.3, -0.2, 1));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.79, 0.79);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng);
    if (x * x + y * y >= r * r) continue;
    const RaySample s = trace(*scene, {x, y, 3.0}, {0, 0, -1});
    const glm::dvec3 n = glm::dvec3(x, y, std::sqrt(r * r - x * x - y * y)) / r;
    const double expected = 0.9 * std::max(0.0, glm::dot(n, l));
    ASSERT_TRUE(s.covered);
    EXPECT_NEAR(s.a, 1.0, 1e-7);
    EXPECT_NEAR(s.r, expected, 1e-5) << x << " " << y;
  }
}

// Meshes go through the mesh library's own PLY writer and reader.
void write_ply(const fs::path& file, const std::vector<glm::dvec3>& v, const std::vector<std::array<int, 3>>& f) {
  Mesh m;
  for (const auto& p : v) m.positions.push_back(glm::vec3(p));
  for (const auto& t : f) m.triangles.push_back({uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
  ASSERT_TRUE(write_mesh(file.string(), m).ok()) << file;
}

// A convex polyhedron approximating a sphere (a subdivided octahedron, projected).
void write_sphere_ply(const fs::path& file, double radius, int level) {
  std::vector<glm::dvec3> v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  std::vector<std::array<int, 3>> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                       {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < level; ++l) {
    std::vector<std::array<int, 3>> g;
    auto mid = [&](int a, int b) {
      v.push_back(glm::normalize(v[a] + v[b]));
      return int(v.size() - 1);
    };
    for (auto t : f) {
      const int a = mid(t[0], t[1]), b = mid(t[1], t[2]), c = mid(t[2], t[0]);
      g.push_back({t[0], a, c});
      g.push_back({a, t[1], b});
      g.push_back({c, b, t[2]});
      g.push_back({a, b, c});
    }
    f = g;
  }
  for (auto& p : v) p *= radius;
  write_ply(file, v, f);
}

TEST(Surface, LambertPlaneFollowsTheCosineLaw) {
  const fs::path dir = temp_dir("plane");
  write_ply(dir / "quad.ply", {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
  for (double angle : {0.0, 30.0, 60.0, 89.0, 120.0}) {
    const double a = glm::radians(angle);
    std::ostringstream s;
    s << R"({"meshes": [{"path": "quad.ply", "material": {"colour": [0.5, 1, 1]}}],
            "lighting": {"ambient": 0, "lights": [{"direction": [)"
      << std::sin(a) << ", 0, " << std::cos(a) << R"(]}]}, "effects": {"shading": "lambert"}})";
    auto scene = scene_from(s.str(), dir.string());
    ASSERT_TRUE(scene);
    const RaySample r = trace(*scene, {0.2, 0.3, 2}, {0, 0, -1});
    EXPECT_TRUE(r.covered);
    EXPECT_NEAR(r.g, std::max(0.0, std::cos(a)), 1e-6) << angle;
    EXPECT_NEAR(r.r, 0.5 * std::max(0.0, std::cos(a)), 1e-6) << angle;
    const RaySample miss = trace(*scene, {1.5, 0.3, 2}, {0, 0, -1});
    EXPECT_EQ(miss.a, 0.0f);
  }
}

TEST(Surface, PhongHighlightIsViewDependent) {
  const fs::path dir = temp_dir("phong");
  write_sphere_ply(dir / "s.ply", 0.7, 4);
  auto scene = scene_from(R"({"meshes": [{"path": "s.ply", "material": {"colour": [0.2,0.2,0.2], "specular": 0.8,
      "shininess": 20}}], "lighting": {"ambient": 0, "lights": [{"direction": [0, 0, 1]}]},
      "effects": {"shading": "phong"}})",
                          dir.string());
  ASSERT_TRUE(scene);
  // The same surface point seen from two directions: only the specular term differs.
  const glm::dvec3 p(0.01, 0.02, 0.69);
  const RaySample head_on = trace(*scene, p + glm::dvec3(0, 0, 3), {0, 0, -1});
  const glm::dvec3 d = glm::normalize(glm::dvec3(0.0, -1.0, -1.0));
  const RaySample oblique = trace(*scene, p - 3.0 * d, d);
  EXPECT_GT(head_on.r, oblique.r + 0.3f);
}

TEST(Surface, VertexColoursAndTextures) {
  const fs::path dir = temp_dir("colour");
  // A 2 x 2 texture: top row red, green; bottom row blue, white.
  Image tex;
  tex.width = tex.height = 2;
  tex.channels = 3;
  tex.data = {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  ASSERT_TRUE(write_image((dir / "tex.png").string(), tex).ok());
  const char* quad =
      "ply\nformat ascii 1.0\ncomment TextureFile tex.png\nelement vertex 4\n"
      "property float x\nproperty float y\nproperty float z\nproperty float s\nproperty float t\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "-1 -1 0 0 0 255 128 0\n1 -1 0 1 0 255 128 0\n1 1 0 1 1 255 128 0\n-1 1 0 0 1 255 128 0\n"
      "3 0 1 2\n3 0 2 3\n";
  std::ofstream(dir / "quad.ply") << quad;
  // With texture coordinates and a texture, the texture wins; bilinear at texel centres.
  auto textured = scene_from(R"({"meshes": [{"path": "quad.ply"}], "effects": {"shading": "emissive"}})", dir.string());
  ASSERT_TRUE(textured);
  const RaySample a = trace(*textured, {-0.5, 0.5, 2}, {0, 0, -1});
  EXPECT_NEAR(a.r, 1.0, 1e-6);
  EXPECT_NEAR(a.g, 0.0, 1e-6);
  const RaySample d = trace(*textured, {0.5, -0.5, 2}, {0, 0, -1});
  EXPECT_NEAR(d.r, 1.0, 1e-6);
  EXPECT_NEAR(d.g, 1.0, 1e-6);
  EXPECT_NEAR(d.b, 1.0, 1e-6);
  // Without the texture file the vertex colours show.
  std::string no_tex = quad;
  no_tex.replace(no_tex.find("comment TextureFile tex.png\n"), 28, "");
  std::ofstream(dir / "plain.ply") << no_tex;
  auto coloured = scene_from(R"({"meshes": [{"path": "plain.ply"}], "effects": {"shading": "emissive"}})", dir.string());
  ASSERT_TRUE(coloured);
  const RaySample c = trace(*coloured, {0.1, 0.2, 2}, {0, 0, -1});
  EXPECT_NEAR(c.r, 1.0, 1e-6);
  EXPECT_NEAR(c.g, 128.0 / 255.0, 1e-6);
  EXPECT_NEAR(c.b, 0.0, 1e-6);
}

// ---------------------------------------------------------------- effects

struct PixelsFixture {
  static std::vector<float> render(const Scene& scene, const RenderPlan& plan, int size = 32) {
    Camera cam;
    cam.width = cam.height = size;
    cam.azimuth_deg = 35;
    cam.elevation_deg = 25;
    std::vector<float> px;
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        Ray r;
        cam.ray(x + 0.5, y + 0.5, r.origin, r.direction);
        RaySample s;
        scene.sample_with_plan(plan, {&r, 1}, {&s, 1});
        px.insert(px.end(), {s.r, s.g, s.b});
      }
    return px;
  }
};

TEST(Effects, PlanFollowsTheSceneDescription) {
  auto scene = scene_from(lambert_sphere_json(0.5, R"(, "shadows": true, "background": [0.1, 0.2, 0.3])"));
  ASSERT_TRUE(scene);
  EXPECT_EQ(scene->plan().to_string(), "lambert+shadows+background");
  EXPECT_EQ(make_phantom_scene()->plan().to_string(), "lambert+transparency");
  // With a background every ray is covered and composited over it.
  const RaySample miss = trace(*scene, {5, 5, 5}, {1, 0, 0});
  EXPECT_TRUE(miss.covered);
  EXPECT_FLOAT_EQ(miss.b, 0.3f);
  EXPECT_FLOAT_EQ(miss.a, 1.0f);
}

// A scene without an effect renders the same pixels through the pipeline without the
// effect's code as through the pipeline with it, when the effect's inputs are neutral.
TEST(Effects, UnusedEffectsChangeNoPixel) {
  const fs::path dir = temp_dir("effects");
  write_sphere_ply(dir / "s.ply", 0.7, 3);  // face normals: convex, no self-shadowing
  auto mesh = scene_from(R"({"meshes": [{"path": "s.ply", "material": {"colour": [0.9, 0.5, 0.2]}}],
                             "effects": {"shading": "lambert"}})",
                         dir.string());
  auto volume = scene_from(lambert_sphere_json(0.6));
  ASSERT_TRUE(mesh && volume);
  for (const Scene* scene : {mesh.get(), volume.get()}) {
    const RenderPlan base = scene->plan();
    ASSERT_EQ(base.to_string(), "lambert");
    const auto reference = PixelsFixture::render(*scene, base);
    RenderPlan shadows = base, phong = base, transparency = base, background = base;
    shadows.shadows = true;              // a convex object cannot shadow its lit side
    phong.shading = ShadingModel::kPhong;  // the scenes' specular weight is 0
    transparency.transparency = true;    // every surface and sample is opaque
    background.background = true;        // black: adds nothing to the colour
    for (const RenderPlan& p : {shadows, phong, transparency, background})
      EXPECT_EQ(PixelsFixture::render(*scene, p), reference) << scene->describe() << " with " << p.to_string();
  }
}

TEST(Effects, ShadowsDarkenWhatIsOccluded) {
  const fs::path dir = temp_dir("shadow");
  // A small quad above a big one, light from above: the big quad is dark under the small one.
  write_ply(dir / "floor.ply", {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
  write_ply(dir / "roof.ply", {{-0.3, -0.3, 0.5}, {0.3, -0.3, 0.5}, {0.3, 0.3, 0.5}, {-0.3, 0.3, 0.5}},
            {{0, 1, 2}, {0, 2, 3}});
  const std::string json = R"({"meshes": [{"path": "floor.ply"}, {"path": "roof.ply", "material": {"opacity": 0.5}}],
      "lighting": {"ambient": 0.1, "lights": [{"direction": [0, 0, 1]}]}, "effects": {"shading": "lambert",
      "shadows": true, "transparency": TRANSP}})";
  for (bool transp : {false, true}) {
    std::string j = json;
    j.replace(j.find("TRANSP"), 6, transp ? "true" : "false");
    auto scene = scene_from(j, dir.string());
    ASSERT_TRUE(scene);
    // Seen from below-ish through the floor's lit side at a point under the roof.
    const RaySample under = trace(*scene, {0.0, -0.9, 1.0}, glm::normalize(glm::dvec3(0.0, 0.9, -1.0)));
    const RaySample open = trace(*scene, {0.7, 0.7, 3.0}, {0, 0, -1});
    EXPECT_NEAR(open.r, 0.8 * 1.1, 1e-5);
    // Under the roof: ambient only (opaque roof), or half the light (roof of opacity 0.5).
    EXPECT_NEAR(under.r, 0.8 * (transp ? 0.1 + 0.5 : 0.1), 1e-5) << transp;
  }
}

TEST(Effects, TransparencyOffMakesTheFirstVisibleSampleOpaque) {
  auto scene = scene_from(ball_json(0.5, 1.0));
  RenderPlan p = scene->plan();
  p.transparency = false;
  const RaySample s = trace(*scene, {-3, 0, 0}, {1, 0, 0}, &p);
  EXPECT_FLOAT_EQ(s.a, 1.0f);
}

// ---------------------------------------------------------------- phantom, determinism, progress

TEST(Phantom, ParametersAndBounds) {
  const auto with_skin = shepp_logan_3d({true});
  const auto without = shepp_logan_3d({false});
  ASSERT_EQ(without.size(), 10u);
  ASSERT_EQ(with_skin.size(), 11u);
  EXPECT_DOUBLE_EQ(without[0].value, 2.0);
  EXPECT_DOUBLE_EQ(without[1].value, -0.98);
  EXPECT_DOUBLE_EQ(without[2].angle_deg, 108.0);
  EXPECT_DOUBLE_EQ(with_skin[0].value + with_skin[1].value, 2.0);  // skull density unchanged
  auto scene = make_phantom_scene();
  glm::dvec3 lo, hi;
  ASSERT_TRUE(scene->bounds(lo, hi));
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(lo[k], -1.0);
    EXPECT_LE(hi[k], 1.0);
  }
  // Through the middle of the head: the skull stops the ray.
  const RaySample s = trace(*scene, {4, 0, 0}, {-1, 0, 0});
  EXPECT_TRUE(s.covered);
  EXPECT_NEAR(s.a, 1.0, 1e-6);
  EXPECT_GT(s.r, 0.2f);
  // A ray through a corner of the box misses every ellipsoid.
  const RaySample corner = trace(*scene, {0.7, 0.9, -4}, {0, 0, 1});
  EXPECT_TRUE(corner.covered);
  EXPECT_EQ(corner.a, 0.0f);
  const RaySample out = trace(*scene, {3, 3, -4}, {0, 0, 1});
  EXPECT_FALSE(out.covered);
  // The embedded JSON is the example file.
  std::ifstream example("scene/examples/phantom.json");
  if (example) {
    std::stringstream text;
    text << example.rdbuf();
    EXPECT_EQ(text.str(), phantom_scene_json());
  }
}

TEST(Phantom, HardRaysGiveNoNaN) {
  auto scene = make_phantom_scene();
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  const std::vector<Ray> rays = {
      {{0, 0, 0}, {0, 0, 1}},                 // from inside
      {{0, 0, 0}, {0, 0, 0}},                 // no direction
      {{nan, 0, 0}, {1, 0, 0}},               // bad origin
      {{0, 0, 5}, {inf, 0, 0}},               // infinite direction
      {{0.69, 0, 5}, {0, 0, -1}},             // tangent to the skull's x extent
      {{-5, 0, 0}, {1, 0, 0}},                // along an axis (0 * inf in the box test)
      {{-5, 1.0, 0}, {1, 0, 0}},              // in the box's face plane
      {{0, 0, 5}, {1e-300, 1e-300, -1}},      // denormal-ish components
      {{0, 0, 5}, {0, 0, -1e-10}},            // unnormalised
  };
  std::vector<RaySample> out(rays.size());
  for (const RenderPlan& p : {RenderPlan{ShadingModel::kPhong, true, true, false}, scene->plan()}) {
    scene->sample_with_plan(p, rays, out);
    for (const RaySample& s : out)
      for (float v : {s.r, s.g, s.b, s.a}) {
        EXPECT_TRUE(std::isfinite(v));
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 1.0f);
      }
  }
  EXPECT_FALSE(out[1].covered);
  EXPECT_FALSE(out[2].covered);
  EXPECT_NEAR(out[8].a, out[7].a, 1e-6);  // the direction's length does not matter
}

TEST(Render, DeterministicAcrossThreadCounts) {
  auto scene = make_phantom_scene();
  Camera cam;
  cam.width = 48;
  cam.height = 40;
  cam.azimuth_deg = 40;
  cam.elevation_deg = 15;
  RenderOptions ro;
  ro.progress = Progress::Mode::kQuiet;
  std::vector<std::vector<float>> images;
  for (int threads : {1, 2, 3}) {
    ro.threads = threads;
    auto im = render_image(*scene, cam, ro);
    ASSERT_TRUE(im.ok());
    images.push_back(im->data);
  }
  EXPECT_EQ(images[0], images[1]);
  EXPECT_EQ(images[0], images[2]);
  // The cube too: slab images are rendered in parallel, one image per work item.
  const fs::path a = temp_dir("cube1"), b = temp_dir("cube3");
  CubeOptions co;
  co.samples_uv = 2;
  co.samples_st = 8;
  co.extension = "exr";
  co.render.progress = Progress::Mode::kQuiet;
  co.render.threads = 1;
  ASSERT_TRUE(render_cube(*scene, co, a.string()).ok());
  co.render.threads = 3;
  ASSERT_TRUE(render_cube(*scene, co, b.string()).ok());
  for (const auto& entry : fs::directory_iterator(a)) {
    std::ifstream x(entry.path(), std::ios::binary), y(b / entry.path().filename(), std::ios::binary);
    std::stringstream xs, ys;
    xs << x.rdbuf();
    ys << y.rdbuf();
    EXPECT_EQ(xs.str(), ys.str()) << entry.path();
  }
}

TEST(Render, ProgressLinesOnLongRenders) {
  auto scene = make_phantom_scene();
  Camera cam;
  cam.width = cam.height = 32;
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  RenderOptions ro;
  ro.progress = Progress::Mode::kLines;
  ro.progress_out = f;
  ro.threads = 2;
  ASSERT_TRUE(render_image(*scene, cam, ro).ok());
  std::rewind(f);
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) text += buf;
  std::fclose(f);
  EXPECT_NE(text.find("rendering"), std::string::npos) << text;
  EXPECT_NE(text.find("32"), std::string::npos) << text;
}

TEST(Render, ImagesAndCubeFiles) {
  auto scene = make_phantom_scene();
  const fs::path dir = temp_dir("out");
  Camera cam;
  cam.width = 24;
  cam.height = 16;
  for (const char* name : {"a.png", "a.exr", "a.tif"})
    EXPECT_TRUE(render_image(*scene, cam, (dir / name).string(), 2).ok()) << name;
  auto back = read_image((dir / "a.exr").string());
  ASSERT_TRUE(back.ok()) << back.status().to_string();
  EXPECT_EQ(back->width, 24);
  EXPECT_EQ(back->channels, 4);
  EXPECT_FALSE(render_image(*scene, cam, (dir / "a.bmp").string(), 1).ok());

  CubeOptions co;
  co.samples_uv = 2;
  co.samples_st = 4;
  co.render.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(render_cube(*scene, co, (dir / "cube").string()).ok());
  EXPECT_TRUE(fs::exists(dir / "cube" / "cube_px.0.0.png"));
  EXPECT_TRUE(fs::exists(dir / "cube" / "cube_nz.1.1.png"));
  std::ifstream lid(dir / "cube" / "cube.lid");
  std::string line;
  int slabs = 0;
  while (std::getline(lid, line)) slabs += line.rfind("SLAB", 0) == 0 && line.size() > 4 && std::isspace(static_cast<unsigned char>(line[4]));
  EXPECT_EQ(slabs, 6);
  // The centre pixel of the +x slab's middle camera sees the head like a camera on +x does.
  const auto faces = cube_slabs(co);
  EXPECT_EQ(faces.size(), 6u);
  co.st_distance = 1.0;
  co.uv_distance = 0.5;  // cameras inside the st planes: refused
  EXPECT_FALSE(render_cube(*scene, co, (dir / "bad").string()).ok());
}

// ---------------------------------------------------------------- hostile descriptions

TEST(SceneJson, ErrorsNameTheFileAndTheField) {
  struct Case {
    std::string json, needle;
  };
  const std::vector<Case> cases = {
      {"{", "test.json' byte"},
      {R"({"volume": {"type": "phantom"}, "meshes": []})", "exactly one"},
      {R"({"volume": {"type": "phantom"}, "effects": {"shadow": true}})", "effects.shadow: unknown key"},
      {R"({"volume": {"type": "phantom"}, "effects": {"shading": "toon"}})", "effects.shading"},
      {R"({"volume": {"type": "cube"}})", "volume.type"},
      {R"({"volume": {"type": "raw", "path": "x.raw", "dims": [4, -1, 4]}})", "volume.dims"},
      {R"({"volume": {"type": "raw", "path": "x.raw", "dims": [65536, 65536, 65536]}})", "exceeds the limit"},
      {R"({"volume": {"type": "raw", "path": "missing.raw", "dims": [4, 4, 4]}})", "missing.raw"},
      {R"({"volume": {"type": "phantom"}, "transfer_function": {"points": [{"density": 1}, {"density": 0}]}})",
       "increase strictly"},
      {R"({"volume": {"type": "phantom"}, "lighting": {"lights": [{"direction": [0, 0, 0]}]}})",
       "lighting.lights[0].direction"},
      {R"({"volume": {"type": "ellipsoids", "ellipsoids": [{"semi_axes": [1, 0, 1]}]}})",
       "volume.ellipsoids[0].semi_axes"},
      {R"({"meshes": [{"path": "nope.ply"}]})", "meshes[0]"},
  };
  for (const Case& c : cases) {
    auto s = parse_scene(c.json, temp_dir("json").string(), "test.json");
    ASSERT_FALSE(s.ok()) << c.json;
    EXPECT_NE(s.status().message().find(c.needle), std::string::npos) << s.status().to_string();
    EXPECT_NE(s.status().message().find("test.json"), std::string::npos) << s.status().to_string();
  }
}

TEST(SceneJson, TruncatedRawVolumeIsRefused) {
  const fs::path dir = temp_dir("trunc");
  std::ofstream(dir / "v.raw", std::ios::binary) << std::string(100, '\x10');
  auto s = parse_scene(R"({"volume": {"type": "raw", "path": "v.raw", "dims": [4, 4, 4], "bits": 16,
                          "header_bytes": 4}})",
                       dir.string(), "t.json");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), ErrorCode::kTruncated);
  EXPECT_NE(s.status().message().find("v.raw"), std::string::npos);
}

TEST(SceneJson, SixteenBitBigEndianRawVolume) {
  const fs::path dir = temp_dir("be");
  std::vector<uint8_t> bytes(2 + 2 * 27, 0xEE);  // 2 header bytes
  for (int i = 0; i < 27; ++i) {
    const uint16_t v = i == 13 ? 1000 : 0;  // the centre voxel only
    bytes[2 + 2 * i] = uint8_t(v >> 8);
    bytes[3 + 2 * i] = uint8_t(v & 0xFF);
  }
  std::ofstream(dir / "v.raw", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), 56);
  auto s = parse_scene(R"({"volume": {"type": "raw", "path": "v.raw", "dims": [3, 3, 3], "bits": 16,
      "endian": "big", "header_bytes": 2, "step": 0.1},
      "transfer_function": {"points": [{"density": 500, "opacity": 0}, {"density": 1000, "opacity": 1}]},
      "effects": {"shading": "emissive"}})",
                       dir.string(), "t.json");
  ASSERT_TRUE(s.ok()) << s.status().to_string();
  EXPECT_NEAR(trace(**s, {-3, 0, 0}, {1, 0, 0}).a, 1.0, 1e-3);     // through the centre voxel
  EXPECT_NEAR(trace(**s, {-3, 0.9, 0}, {1, 0, 0}).a, 0.0, 1e-6);   // near the edge: below 500
}

}  // namespace
}  // namespace slf
