// Sphere fitting and depth-aware resampling: the voxel walk, the smallest enclosing sphere,
// silhouettes (alpha, a given or detected colour, noise, exposure), the fallbacks, and
// depth resampling against quadrilinear on an analytic textured ball.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <limits>
#include <random>

#include <glm/geometric.hpp>

#include "converters/depth/conversion.h"
#include "converters/depth/depth_maps.h"
#include "converters/depth/proxy_refine.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "format/image/image.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::synthetic_slab;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- voxel walk ------------------------------------------------------------------------------

VoxelGrid ball_grid(int n, double r) {
  VoxelGrid g(glm::dvec3(-1.0), 2.0 / n, {n, n, n});
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) g.set(x, y, z, glm::length(g.centre(x, y, z)) <= r);
  return g;
}

TEST(VoxelGrid, FirstHitAlongAxesAndDiagonals) {
  VoxelGrid g = ball_grid(32, 0.5);
  g.prepare();
  double l;
  ASSERT_TRUE(g.first_hit({-3, 0.01, 0.01}, {1, 0, 0}, 0, kInf, &l));
  EXPECT_NEAR(l, 2.5, 2.0 / 32 + 1e-12);
  ASSERT_TRUE(g.first_hit({0.01, 0.01, 5}, {0, 0, -1}, 0, kInf, &l));
  EXPECT_NEAR(l, 4.5, 2.0 / 32 + 1e-12);
  glm::dvec3 d = glm::normalize(glm::dvec3(1, 1, 1));
  ASSERT_TRUE(g.first_hit(-2.0 * d, d, 0, kInf, &l));
  EXPECT_NEAR(l, 1.5, 2 * 2.0 / 32);
  EXPECT_FALSE(g.first_hit({-3, 0.9, 0}, {1, 0, 0}, 0, kInf, &l));   // passes beside the ball
  EXPECT_FALSE(g.first_hit({-3, 0, 0}, {-1, 0, 0}, 0, kInf, &l));    // points away
  EXPECT_FALSE(g.first_hit({-3, 0, 0}, {1, 0, 0}, 0, 2.0, &l));      // stops short
  ASSERT_TRUE(g.first_hit({0, 0, 0}, {0, 1, 0}, 0, kInf, &l));       // starts inside
  EXPECT_EQ(l, 0);
}

TEST(VoxelGrid, FirstHitIsTotalOnHardRays) {
  VoxelGrid g = ball_grid(16, 0.5);
  g.prepare();
  double l = -1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(g.first_hit({-3, 0, 0}, {0, 0, 0}, 0, kInf, &l));
  EXPECT_FALSE(g.first_hit({-3, 0, 0}, {nan, 0, 0}, 0, kInf, &l));
  EXPECT_FALSE(g.first_hit({kInf, 0, 0}, {-1, 0, 0}, 0, kInf, &l));
  EXPECT_FALSE(g.first_hit({-3, 0, 0}, {1, 0, 0}, 1, 0, &l));  // empty interval
  // Denormal components beside a unit one: parallel to two axes in all but name.
  ASSERT_TRUE(g.first_hit({-3, 0.01, 0.01}, {1, 4.9e-324, -4.9e-324}, 0, kInf, &l));
  EXPECT_NEAR(l, 2.5, 0.2);
  // A ray along a voxel boundary plane.
  EXPECT_TRUE(g.first_hit({-3, 0, 0}, {1, 0, 0}, 0, kInf, &l));
  VoxelGrid empty;
  EXPECT_FALSE(empty.first_hit({0, 0, 0}, {1, 0, 0}, 0, kInf, &l));
}

TEST(VoxelGrid, LeapingOverFreeSpaceFindsTheSameVoxels) {
  VoxelGrid walk = ball_grid(48, 0.6);
  VoxelGrid leap = walk;
  for (int i = 0; i < 48; i += 7) walk.set(i, 40, 5, true), leap.set(i, 40, 5, true);  // small islands
  leap.prepare();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int hits = 0;
  for (int i = 0; i < 4000; ++i) {
    glm::dvec3 o(3 * u(rng), 3 * u(rng), 3 * u(rng)), aim(u(rng), u(rng), u(rng));
    if (glm::length(aim - o) < 1e-3) continue;
    glm::dvec3 d = glm::normalize(aim - o);
    double a = -1, b = -1;
    bool ha = walk.first_hit(o, d, 0, kInf, &a), hb = leap.first_hit(o, d, 0, kInf, &b);
    ASSERT_EQ(ha, hb) << i;
    if (ha) {
      ++hits;
      EXPECT_NEAR(a, b, 1e-9) << i;
    }
  }
  EXPECT_GT(hits, 500);
}

TEST(VoxelGrid, SurfaceIsClosedAndOutward) {
  VoxelGrid g = ball_grid(12, 0.6);
  TriangleMesh m = g.surface();
  ASSERT_FALSE(m.triangles.empty());
  // Closed: every edge is shared by exactly two triangles, in opposite directions.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) edges[{t[size_t(k)], t[size_t((k + 1) % 3)]}]++;
  for (const auto& [e, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({e.second, e.first}), 1u);
  }
  // Outward: the signed volume is positive and close to the voxels' volume.
  double volume = 0;
  for (const auto& t : m.triangles)
    volume += glm::dot(m.vertices[t[0]], glm::cross(m.vertices[t[1]], m.vertices[t[2]])) / 6;
  EXPECT_NEAR(volume, double(g.occupied_count()) * std::pow(g.voxel(), 3), 1e-9);
}

// ---- smallest enclosing sphere ----------------------------------------------------------------

TEST(EnclosingSphere, KnownSets) {
  glm::dvec3 c;
  double r;
  enclosing_sphere({{1, 2, 3}}, &c, &r);
  EXPECT_EQ(r, 0);
  EXPECT_EQ(c, glm::dvec3(1, 2, 3));
  enclosing_sphere({{-1, 0, 0}, {1, 0, 0}, {0, 0.5, 0}}, &c, &r);
  EXPECT_NEAR(r, 1, 1e-12);
  EXPECT_NEAR(glm::length(c), 0, 1e-12);
  // Collinear and coplanar points, duplicates.
  enclosing_sphere({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {2, 0, 0}, {0.5, 0, 0}}, &c, &r);
  EXPECT_NEAR(r, 1, 1e-12);
  enclosing_sphere({{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}}, &c, &r);
  EXPECT_NEAR(r, std::sqrt(2.0), 1e-12);
  // The vertices of a regular tetrahedron: the circumsphere.
  enclosing_sphere({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}, &c, &r);
  EXPECT_NEAR(r, std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(glm::length(c), 0, 1e-12);
}

TEST(EnclosingSphere, RandomCloudsAreHeldAndTight) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<glm::dvec3> p;
    for (int i = 0; i < 500; ++i) p.push_back({n(rng) + 5, 2 * n(rng), 0.5 * n(rng)});
    glm::dvec3 c;
    double r;
    enclosing_sphere(p, &c, &r);
    int on_boundary = 0;
    for (const auto& q : p) {
      EXPECT_LE(glm::length(q - c), r * (1 + 1e-12));
      if (glm::length(q - c) > r * (1 - 1e-9)) ++on_boundary;
    }
    // A minimal sphere touches at least two points.
    EXPECT_GE(on_boundary, 2);
    // Never larger than the sphere about the box centre.
    glm::dvec3 lo(1e9), hi(-1e9);
    for (const auto& q : p) lo = glm::min(lo, q), hi = glm::max(hi, q);
    double box = 0;
    for (const auto& q : p) box = std::max(box, glm::length(q - (lo + hi) * 0.5));
    EXPECT_LE(r, box + 1e-12);
  }
}

// ---- an analytic textured ball in a lumigraph cube ---------------------------------------------

struct Ball {
  glm::dvec3 centre{0.1, -0.15, 0.05};
  double radius = 0.5;
  glm::vec3 background{0, 0, 0};
  float background_alpha = 0;
  int checks = 8;  // checker squares around the equator
  double flat_above = 2;  // one flat colour where the unit normal's z exceeds this
  // The ray's first hit, or -1.
  double hit(const glm::dvec3& o, const glm::dvec3& d) const {
    glm::dvec3 oc = o - centre;
    double b = glm::dot(oc, d), c = glm::dot(oc, oc) - radius * radius;
    double disc = b * b - c;
    if (disc < 0) return -1;
    double t = -b - std::sqrt(disc);
    return t > 0 ? t : -1;
  }
  glm::vec4 colour(const glm::dvec3& o, const glm::dvec3& d) const {
    double t = hit(o, d);
    if (t < 0) return glm::vec4(background, background_alpha);
    glm::dvec3 p = (o + d * t - centre) / radius;
    if (p.z > flat_above) return glm::vec4(0.6f, 0.5f, 0.4f, 1.0f);
    double phi = std::atan2(p.y, p.x), theta = std::acos(std::clamp(p.z, -1.0, 1.0));
    int a = int(std::floor(phi / (2 * M_PI) * checks + 100)), b = int(std::floor(theta / M_PI * checks / 2 + 100));
    float v = ((a + b) & 1) ? 0.9f : 0.15f;
    return glm::vec4(v, 0.4f + 0.4f * float(p.z), 1.0f - v, 1.0f);
  }
};

std::shared_ptr<const SlabSource> ball_cube(const Ball& ball, int cameras, int pixels, bool rgba,
                                            const std::function<void(LightSlab&, int)>& edit = nullptr) {
  auto pack = testing::synthetic_cube(
      cameras, pixels, rgba ? SlabFormat::kRgba : SlabFormat::kRgb,
      [&](const glm::dvec3& o, const glm::dvec3& dir) { return ball.colour(o, dir); }, edit);
  auto src = SlabSource::Create(pack);
  EXPECT_TRUE(src.ok()) << src.status().message();
  return std::shared_ptr<const SlabSource>(std::move(*src));
}

HullFit fit(const std::shared_ptr<const SlabSource>& src, const SilhouetteOptions& o = {}) {
  CameraRig rig(*src);
  auto f = fit_visual_hull(rig, glm::dvec3(-2.0), glm::dvec3(2.0), o);
  EXPECT_TRUE(f.ok()) << f.status().message();
  return f.ok() ? *f : HullFit{};
}

SilhouetteOptions quiet() {
  SilhouetteOptions o;
  o.progress = Progress::Mode::kQuiet;
  o.resolution = 48;
  o.proxy_resolution = 64;
  return o;
}

void expect_encloses(const HullFit& f, const Ball& ball, double slack) {
  ASSERT_TRUE(f.fitted) << f.reason;
  // Encloses the ball, and hugs it: the box rule would give a radius of 1.73.
  EXPECT_LE(glm::length(f.centre - ball.centre) + ball.radius, f.radius + 1e-9);
  EXPECT_LE(f.radius, ball.radius + slack);
}

TEST(SilhouetteFit, AlphaSilhouettesHugTheObject) {
  Ball ball;
  HullFit f = fit(ball_cube(ball, 4, 48, true), quiet());
  expect_encloses(f, ball, 0.2);
  EXPECT_EQ(f.background.rfind("alpha", 0), 0u);
  EXPECT_GT(f.cameras_closed, 0);
  EXPECT_GT(f.voxels_kept, 0u);
  EXPECT_FALSE(f.proxy.empty());
}

// Rewrites every RGB sample of a slab in (u, v, t, s) order: edit(s, t, rgb) gets the sample
// and changes it in place.
void edit_rgb(LightSlab& slab, const std::function<void(int s, int t, float* rgb)>& edit) {
  const SlabDescription& d = slab.description();
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v)
      for (int t = 0; t < d.nt; ++t)
        for (int x = 0; x < d.ns; ++x) {
          float px[3];
          for (int c = 0; c < 3; ++c) px[c] = slab.sample(u, v, x, t, c);
          edit(x, t, px);
          slab.set_sample(u, v, x, t, px);
        }
}

TEST(SilhouetteFit, DetectsABackgroundColourThroughNoise) {
  Ball ball;
  ball.background = {0.2f, 0.3f, 0.4f};
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> noise(-0.02f, 0.02f);
  auto noisy = [&](LightSlab& s, int) {
    edit_rgb(s, [&](int, int, float* px) {
      for (int c = 0; c < 3; ++c) px[c] += noise(rng);
    });
  };
  HullFit f = fit(ball_cube(ball, 4, 48, false, noisy), quiet());
  expect_encloses(f, ball, 0.2);
  EXPECT_NE(f.background.find("detected"), std::string::npos) << f.background;
}

TEST(SilhouetteFit, CamerasWhoseExposuresDisagreeKeepTheObject) {
  Ball ball;
  ball.background = {0.5f, 0.5f, 0.5f};
  // Half the slabs 30 % darker, background included: a global key colour would call their
  // background foreground and the others' object background.
  auto darker = [](LightSlab& s, int id) {
    if (id % 2) return;
    edit_rgb(s, [](int, int, float* px) {
      for (int c = 0; c < 3; ++c) px[c] *= 0.7f;
    });
  };
  HullFit f = fit(ball_cube(ball, 4, 48, false, darker), quiet());
  expect_encloses(f, ball, 0.25);
}

TEST(SilhouetteFit, GivenKeyColour) {
  Ball ball;
  ball.background = {0, 1, 0};
  SilhouetteOptions o = quiet();
  o.key = BackgroundKey::kColour;
  o.key_colour = std::array<float, 3>{0, 1, 0};
  HullFit f = fit(ball_cube(ball, 3, 40, false), o);
  expect_encloses(f, ball, 0.25);
  EXPECT_NE(f.background.find("colour 0,1,0"), std::string::npos) << f.background;
}

TEST(SilhouetteFit, AllBackgroundIsAnError) {
  Ball ball;
  ball.radius = 0;  // nothing there
  auto src = ball_cube(ball, 2, 16, true);
  CameraRig rig(*src);
  auto f = fit_visual_hull(rig, glm::dvec3(-2.0), glm::dvec3(2.0), quiet());
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("every image is background"), std::string::npos) << f.status().message();
}

TEST(SilhouetteFit, AnObjectCutByEveryImageBorderFallsBack) {
  Ball ball;
  ball.centre = glm::dvec3(0.0);
  ball.radius = 1.6;  // larger than every st quad: cut in every image
  HullFit f = fit(ball_cube(ball, 2, 16, true), quiet());
  EXPECT_FALSE(f.fitted);
  EXPECT_NE(f.reason.find("cut by the image border"), std::string::npos) << f.reason;
}

TEST(SilhouetteFit, ASingleSlabDoesNotBoundDepthAndFallsBack) {
  Ball ball;
  auto pack = std::make_shared<LightPack>();
  SlabDescription d = cube_face_slab("+z", 0, glm::dvec3(0.0), 1.0, 3.0, 3.0);
  d.basename = "one";
  d.nu = d.nv = 4;
  d.ns = d.nt = 32;
  d.format = SlabFormat::kRgba;
  pack->slabs.push_back(synthetic_slab(d, pack->conventions, SampleStorage::kF32,
                                       [&](const glm::dvec3& o, const glm::dvec3& dir) { return ball.colour(o, dir); }));
  auto src = SlabSource::Create(pack);
  ASSERT_TRUE(src.ok());
  HullFit f = fit(std::shared_ptr<const SlabSource>(std::move(*src)), quiet());
  EXPECT_FALSE(f.fitted);
  // One slab looks along one axis: nothing is seen from two.
  EXPECT_NE(f.reason.find("do not surround the object"), std::string::npos) << f.reason;
}

TEST(SilhouetteFit, NoBackgroundFoundIsReported) {
  Ball ball;
  // Every border pixel different: no uniform border anywhere.
  auto scramble = [](LightSlab& s, int) {
    edit_rgb(s, [](int x, int t, float* px) {
      px[0] = float((x * 37 + t * 11) % 17) / 16.f;
      px[1] = float((x * 5 + t * 23) % 13) / 12.f;
      px[2] = 0.5f;
    });
  };
  HullFit f = fit(ball_cube(ball, 2, 16, false, scramble), quiet());
  EXPECT_FALSE(f.fitted);
  EXPECT_NE(f.reason.find("no background colour"), std::string::npos) << f.reason;
}

// ---- depth resampling --------------------------------------------------------------------------

// PSNR of each source against the ball's own colour over novel rays (none is a camera
// ray) from a sphere of radius 2 towards the ball, counting only the rays that every
// source covers (quadrilinear sees only rays within 45 degrees of a face's normal).
std::vector<double> psnr_against_truth(const std::vector<const RadianceSource*>& sources, const Ball& ball,
                                       double origin_radius = 2.0,
                                       const std::function<bool(const Ray&)>& keep = nullptr) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 1);
  std::vector<Ray> rays;
  for (int i = 0; i < 6000; ++i) {
    glm::dvec3 p = glm::normalize(glm::dvec3(n(rng), n(rng), n(rng))) * origin_radius;
    glm::dvec3 aim = ball.centre + glm::dvec3(n(rng), n(rng), n(rng)) * 0.2;
    Ray r{p, glm::normalize(aim - p)};
    if (ball.hit(r.origin, r.direction) >= 0 && (!keep || keep(r))) rays.push_back(r);
  }
  std::vector<std::vector<RaySample>> out(sources.size(), std::vector<RaySample>(rays.size()));
  for (size_t k = 0; k < sources.size(); ++k) sources[k]->sample(rays, out[k]);
  std::vector<double> se(sources.size(), 0.0);
  int count = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    bool all = true;
    for (const auto& o : out) all = all && o[i].covered;
    if (!all) continue;
    glm::vec4 t = ball.colour(rays[i].origin, rays[i].direction);
    for (size_t k = 0; k < sources.size(); ++k)
      se[k] += std::pow(out[k][i].r - t.r, 2) + std::pow(out[k][i].g - t.g, 2) + std::pow(out[k][i].b - t.b, 2);
    count += 3;
  }
  EXPECT_GT(count, 3 * 1000);
  std::vector<double> psnr;
  for (double e : se) psnr.push_back(10 * std::log10(1.0 / (e / std::max(count, 1))));
  return psnr;
}

TEST(DepthSource, BeatsQuadrilinearBetweenSparseCameras) {
  Ball ball;
  ball.checks = 4;
  auto slabs = ball_cube(ball, 4, 64, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted);
  DepthResampleOptions o;
  o.progress = Progress::Mode::kQuiet;
  auto depth = DepthSource::Create(slabs, f.proxy, o);
  ASSERT_TRUE(depth.ok()) << depth.status().message();
  auto psnr = psnr_against_truth({slabs.get(), depth->get()}, ball);
  double quad = psnr[0], dep = psnr[1];
  // Measured: quadrilinear 8.0 dB (it assumes the ball on the cube's faces, 2 units between
  // cameras), depth through the carved hull 18.4 dB, through the exact ball 21.2 dB.
  EXPECT_GT(dep, quad + 6) << "quadrilinear " << quad << " dB, depth " << dep << " dB";
  EXPECT_GT(dep, 16.5);
}

// A carved hull only bounds the object: inside a loose one (a ball of radius 0.9 around
// the textured ball of radius 0.5, its surface 6 to 13 voxels deep) photo-consistency must
// search the ray's whole chord, as it must for what a translucent volume shows anywhere inside.
TEST(DepthSource, ALooseHullIsSearchedThroughItsWholeChord) {
  Ball ball;
  ball.checks = 4;
  auto slabs = ball_cube(ball, 4, 64, true);
  const VoxelGrid loose = ball_grid(64, 0.9);
  DepthResampleOptions o;
  o.progress = Progress::Mode::kQuiet;
  o.refine_steps = 16;
  auto near = DepthSource::Create(slabs, loose, o);
  o.search_chord = true;
  auto chord = DepthSource::Create(slabs, loose, o);
  ASSERT_TRUE(near.ok() && chord.ok());
  auto psnr = psnr_against_truth({near->get(), chord->get()}, ball);
  // Measured: 4 voxels behind the loose surface 12.1 dB, its whole chord 17.5 dB.
  EXPECT_GT(psnr[1], psnr[0] + 4) << "near " << psnr[0] << " dB, chord " << psnr[1] << " dB";
  EXPECT_GT(psnr[1], 16.0);
}

// Rays that miss a proxy carved too tight (a ball of radius 0.3 inside the textured ball of
// radius 0.5; a translucent rim that the silhouettes cut away) but pass through the sphere
// about its voxels are blended at the depth their cameras agree on, not resampled
// quadrilinearly (which focuses on the cube's st planes through the centre: a doubled rim).
TEST(DepthSource, RaysThatGrazeATightProxyAreStillBlended) {
  Ball ball;
  ball.checks = 4;
  auto slabs = ball_cube(ball, 4, 64, true);
  DepthResampleOptions o;
  o.progress = Progress::Mode::kQuiet;
  o.refine_steps = 16;
  const VoxelGrid proxy = ball_grid(64, 0.3);
  auto tight = DepthSource::Create(slabs, proxy, o);
  ASSERT_TRUE(tight.ok());
  auto misses = [&](const Ray& r) {
    double l;
    return !proxy.first_hit(r.origin, r.direction, 0.0, kInf, &l);
  };
  auto psnr = psnr_against_truth({slabs.get(), tight->get()}, ball, 2.0, misses);
  // Measured, over the rays that see the ball but miss the proxy: quadrilinear 7.5 dB,
  // blended 8.7 dB (those farther out than the sphere about the proxy's voxels stay
  // quadrilinear); over every ray that sees the ball, 11.1 dB before this fallback, 12.0 after.
  EXPECT_GT(psnr[1], psnr[0] + 0.8) << "quadrilinear " << psnr[0] << " dB, tight proxy " << psnr[1] << " dB";
}

TEST(DepthSource, OrthographicCamerasWithTheUvPlaneAtInfinity) {
  Ball ball;
  ball.checks = 4;
  auto pack = std::make_shared<LightPack>();
  int id = 0;
  for (const char* face : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    // st quads that span the search box: parallel rays see nothing beside their image.
    SlabDescription d = cube_face_slab(face, id, glm::dvec3(0.0), 2.0, 3.0, 3.0);
    d.basename = "ortho" + std::to_string(id++);
    // Camera directions within 30 degrees of the face normal.
    glm::dvec3 n(d.uv[0].x + d.uv[2].x, d.uv[0].y + d.uv[2].y, d.uv[0].z + d.uv[2].z);
    n = glm::normalize(n);
    for (auto& c : d.uv) {
      glm::dvec3 p(c.x, c.y, c.z);
      glm::dvec3 side = p - n * glm::dot(p, n);
      glm::dvec3 dir = glm::normalize(n + 0.5 * glm::normalize(side));
      c = SlabCorner{dir.x, dir.y, dir.z, 0, c.s, c.t};
    }
    d.nu = d.nv = 3;
    d.ns = d.nt = 96;
    d.format = SlabFormat::kRgba;
    pack->slabs.push_back(synthetic_slab(d, pack->conventions, SampleStorage::kF32,
                                         [&](const glm::dvec3& o, const glm::dvec3& dir) { return ball.colour(o, dir); }));
  }
  auto src = SlabSource::Create(pack);
  ASSERT_TRUE(src.ok()) << src.status().message();
  std::shared_ptr<const SlabSource> slabs(std::move(*src));
  HullFit f = fit(slabs, quiet());
  expect_encloses(f, ball, 0.3);
  DepthResampleOptions o;
  o.progress = Progress::Mode::kQuiet;
  auto depth = DepthSource::Create(slabs, f.proxy, o);
  ASSERT_TRUE(depth.ok()) << depth.status().message();
  auto psnr = psnr_against_truth({slabs.get(), depth->get()}, ball, 4.0);
  EXPECT_GT(psnr[1], psnr[0] + 2) << "quadrilinear " << psnr[0] << " dB, depth " << psnr[1] << " dB";
}

TEST(DepthSource, NeverNaNOnHardRays) {
  Ball ball;
  auto slabs = ball_cube(ball, 3, 24, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted) << f.reason;
  DepthResampleOptions o;
  o.progress = Progress::Mode::kQuiet;
  auto depth = DepthSource::Create(slabs, f.proxy, o);
  ASSERT_TRUE(depth.ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Ray& r : {Ray{{0, 0, 0}, {0, 0, 0}}, Ray{{nan, 0, 0}, {1, 0, 0}}, Ray{{0, 0, 0}, {nan, 1, 0}},
                       Ray{{0.1, 0.1, 0.1}, {1, 0, 0}} /* inside the proxy */, Ray{{-3, 0, 0}, {1, 1e-310, 0}},
                       Ray{{1e300, 0, 0}, {-1, 0, 0}}, Ray{{-3, 0, 0}, {kInf, 0, 0}}}) {
    RaySample s = (*depth)->sample_one(r);
    EXPECT_FALSE(std::isnan(s.r) || std::isnan(s.g) || std::isnan(s.b) || std::isnan(s.a));
  }
}

TEST(DepthSource, HeldOutCamerasAreNeverUsed) {
  Ball ball;
  auto pack = std::make_shared<LightPack>();
  std::shared_ptr<const SlabSource> base = ball_cube(ball, 4, 24, true);
  *pack = base->pack();
  ASSERT_TRUE(hold_out_cameras(*pack, {{{1, 2}}}).ok());
  EXPECT_TRUE(pack->is_held_out(1, 2));
  // The gap is filled by the mean of the neighbours in u and v.
  const LightSlab& s = pack->slabs[0];
  float mean = (s.sample(0, 2, 5, 7, 0) + s.sample(2, 2, 5, 7, 0) + s.sample(1, 1, 5, 7, 0) + s.sample(1, 3, 5, 7, 0)) / 4;
  EXPECT_NEAR(s.sample(1, 2, 5, 7, 0), mean, 1e-6);
  auto src = SlabSource::Create(pack);
  ASSERT_TRUE(src.ok());
  CameraRig rig(**src);
  EXPECT_EQ(rig.cameras().size(), size_t(6 * 15));
  for (int k = 0; k < 6; ++k) EXPECT_EQ(rig.index(k, 1, 2), -1);
  // Out of range names the slab.
  Status bad = hold_out_cameras(*pack, {{{4, 0}}});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("4 x 4 cameras"), std::string::npos) << bad.message();
}

TEST(Conversion, FitsByDefaultAndRecordsItsChoices) {
  Ball ball;
  auto slabs = ball_cube(ball, 3, 32, true);
  ConversionOptions co;
  co.silhouette = quiet();
  co.depth.progress = Progress::Mode::kQuiet;
  auto p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->fit, "silhouette");
  EXPECT_EQ(p->resample, "depth");
  EXPECT_LT(p->radius, 1.0);
  ASSERT_TRUE(p->proxy.has_value());
  EXPECT_FALSE(p->proxy->triangles.empty());
  // The stored proxy is the hull refined by photo-consistency.
  EXPECT_EQ(p->proxy_origin, ProxyOrigin::kPhotoConsistentHull);
  EXPECT_GT(p->refine.moved, 0u);
  bool has_fit = false;
  for (const auto& [k, v] : p->metadata) has_fit = has_fit || (k == "fit" && v == "silhouette");
  EXPECT_TRUE(has_fit);
  // The user's sphere wins.
  co.centre = glm::dvec3(0.0);
  co.radius = 1.25;
  p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->fit, "given");
  EXPECT_EQ(p->radius, 1.25);
  // Box and quadrilinear when asked.
  co = ConversionOptions{};
  co.fit = FitMode::kBox;
  co.resample = ResampleMode::kQuadrilinear;
  p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->fit, "box");
  EXPECT_EQ(p->resample, "quadrilinear");
  EXPECT_NEAR(p->radius, std::sqrt(3.0), 1e-9);
}

TEST(Conversion, AnObjectPhotoConsistencyCannotPlaceKeepsTheBareHull) {
  Ball ball;
  ball.flat_above = -2;  // one flat colour: no vertex can move
  auto slabs = ball_cube(ball, 3, 32, true);
  ConversionOptions co;
  co.silhouette = quiet();
  co.depth.progress = Progress::Mode::kQuiet;
  co.refine.progress = Progress::Mode::kQuiet;
  auto p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok()) << p.status().message();
  ASSERT_TRUE(p->proxy.has_value());
  EXPECT_EQ(p->proxy_origin, ProxyOrigin::kVisualHull);
  EXPECT_TRUE(p->proxy->vertices == p->hull.proxy.surface().vertices);
  bool noted = false;
  for (const auto& [k, v] : p->metadata) noted = noted || (k == "proxy_refine" && v.find("bare hull") != std::string::npos);
  EXPECT_TRUE(noted);
}

TEST(Conversion, AProxyThatMissesTheObjectWarns) {
  Ball ball;
  auto slabs = ball_cube(ball, 3, 32, true);
  ConversionOptions co;
  co.silhouette = quiet();
  co.depth.progress = Progress::Mode::kQuiet;
  // A small cube far from the ball's centre.
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({0.7 + 0.1 * (i & 1), 0.7 + 0.1 * ((i >> 1) & 1), 0.1 * (i >> 2)});
  m.triangles = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                 {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
  co.proxy_mesh = m;
  auto p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_EQ(p->resample, "depth");
  ASSERT_FALSE(p->warnings.empty());
  EXPECT_NE(p->warnings.back().find("proxy misses"), std::string::npos) << p->warnings.back();
  // Still a complete source: the missed rays fall back to quadrilinear.
  Ray ray{{0.1, -0.15, 2}, {0, 0, -1}};
  RaySample s;
  p->source->sample(std::span<const Ray>(&ray, 1), std::span<RaySample>(&s, 1));
  EXPECT_EQ(s.covered, slabs->sample_one(ray).covered);
  EXPECT_EQ(s.r, slabs->sample_one(ray).r);
}

TEST(Conversion, OutputDoesNotDependOnTheThreadCount) {
  Ball ball;
  auto slabs = ball_cube(ball, 3, 24, true);
  testing::TempDir dir;
  std::vector<std::vector<uint8_t>> files;
  for (int threads : {1, 2, 3}) {
    ConversionOptions co;
    co.silhouette = quiet();
    co.silhouette.threads = threads;
    co.depth.progress = Progress::Mode::kQuiet;
    co.depth.threads = threads;
    auto p = prepare_conversion(slabs, co);
    ASSERT_TRUE(p.ok());
    BuildOptions bo;
    bo.positional_level = 2;
    bo.directional_level = 3;
    bo.centre = p->centre;
    bo.radius = p->radius;
    bo.rgba = true;
    bo.threads = threads;
    bo.progress = Progress::Mode::kQuiet;
    std::string path = dir.file("t" + std::to_string(threads) + ".slf");
    ASSERT_TRUE(build_field(*p->source, bo, path).ok());
    std::ifstream in(path, std::ios::binary);
    files.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  EXPECT_EQ(files[0], files[1]);
  EXPECT_EQ(files[0], files[2]);
}


// ---- the refined proxy -----------------------------------------------------------------------

// Mean distance of the mesh's vertices from the ball's surface.
double sphere_error(const TriangleMesh& m, const Ball& ball) {
  double sum = 0;
  for (const auto& v : m.vertices) sum += std::fabs(glm::length(v - ball.centre) - ball.radius);
  return m.vertices.empty() ? 0 : sum / double(m.vertices.size());
}

ProxyRefineOptions quiet_refine() {
  ProxyRefineOptions o;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

TEST(ProxyRefine, MovesTheHullOntoTheSurface) {
  Ball ball;
  auto slabs = ball_cube(ball, 4, 64, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted);
  const TriangleMesh hull = f.proxy.surface();
  ProxyRefineStats st;
  const TriangleMesh refined = refine_proxy(CameraRig(*slabs), f.proxy, hull, quiet_refine(), &st);
  ASSERT_EQ(refined.vertices.size(), hull.vertices.size());
  EXPECT_EQ(refined.triangles, hull.triangles);
  const double before = sphere_error(hull, ball), after = sphere_error(refined, ball);
  // Measured: the hull's vertices 0.064 from the surface on average, refined 0.018 (voxel 0.042).
  EXPECT_LT(after, 0.4 * before) << "hull " << before << ", refined " << after << ", voxel " << f.proxy.voxel();
  EXPECT_GT(st.confident, st.vertices / 2);
  // Never outside the hull: every vertex moved inwards along its normal or stayed.
  for (size_t i = 0; i < hull.vertices.size(); ++i)
    EXPECT_LE(glm::length(refined.vertices[i] - ball.centre), glm::length(hull.vertices[i] - ball.centre) + 1e-9);
}

TEST(ProxyRefine, TexturelessRegionsKeepTheHull) {
  Ball ball;
  ball.flat_above = 0.2;  // the top cap one flat colour
  auto slabs = ball_cube(ball, 4, 64, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted);
  const TriangleMesh hull = f.proxy.surface();
  ProxyRefineStats st;
  const TriangleMesh refined = refine_proxy(CameraRig(*slabs), f.proxy, hull, quiet_refine(), &st);
  EXPECT_GT(st.textureless, 0u) << st.vertices << " vertices, " << st.confident << " confident, " << st.unseen
                                << " unseen, " << st.moved << " moved";
  TriangleMesh top_hull, top_refined, bottom_hull, bottom_refined;
  for (size_t i = 0; i < hull.vertices.size(); ++i) {
    const double z = glm::normalize(hull.vertices[i] - ball.centre).z;
    if (z > 0.5) {
      // Fused from confident neighbours at most: far inside the cap, the hull itself.
      if (z > 0.8) {
        EXPECT_EQ(refined.vertices[i], hull.vertices[i]) << i;
      }
      top_hull.vertices.push_back(hull.vertices[i]);
      top_refined.vertices.push_back(refined.vertices[i]);
    } else if (z < -0.2) {
      bottom_hull.vertices.push_back(hull.vertices[i]);
      bottom_refined.vertices.push_back(refined.vertices[i]);
    }
  }
  ASSERT_FALSE(top_hull.vertices.empty());
  EXPECT_LT(sphere_error(bottom_refined, ball), 0.5 * sphere_error(bottom_hull, ball));
  // The cap as a whole stays the hull, but for its rim's vertices fused from textured
  // neighbours (measured: 0.0628 against the hull's 0.0625).
  EXPECT_LE(sphere_error(top_refined, ball), 1.01 * sphere_error(top_hull, ball));

  // All flat: nothing moves (patches that reach past the outline see alpha 0 and do not
  // count, or the outline's edge against the background would correlate).
  ball.flat_above = -2;
  auto flat = ball_cube(ball, 4, 64, true);
  HullFit g = fit(flat, quiet());
  ASSERT_TRUE(g.fitted);
  const TriangleMesh flat_hull = g.proxy.surface();
  const TriangleMesh flat_refined = refine_proxy(CameraRig(*flat), g.proxy, flat_hull, quiet_refine(), &st);
  EXPECT_EQ(st.confident, 0u);
  EXPECT_EQ(st.moved, 0u);
  EXPECT_TRUE(flat_refined.vertices == flat_hull.vertices);
}

TEST(ProxyRefine, CamerasBehindTheSurfaceAreNotUsed) {
  Ball ball;
  auto slabs = ball_cube(ball, 4, 64, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted);
  // Only the +z face's cameras: the ball's far side faces none of them.
  auto pack = std::make_shared<LightPack>(slabs->pack());
  pack->slabs.erase(pack->slabs.begin() + 5);
  pack->slabs.erase(pack->slabs.begin(), pack->slabs.begin() + 4);
  ASSERT_EQ(pack->slabs.size(), 1u);
  auto one = SlabSource::Create(pack);
  ASSERT_TRUE(one.ok()) << one.status().message();
  const TriangleMesh hull = f.proxy.surface();
  ProxyRefineStats st;
  const TriangleMesh refined = refine_proxy(CameraRig(**one), f.proxy, hull, quiet_refine(), &st);
  EXPECT_GT(st.unseen, 0u);
  TriangleMesh front_hull, front_refined;
  for (size_t i = 0; i < hull.vertices.size(); ++i) {
    const double z = (hull.vertices[i].z - ball.centre.z) / ball.radius;
    if (z < -0.5) {
      EXPECT_EQ(refined.vertices[i], hull.vertices[i]) << i;
    }
    if (z > 0.5) {
      front_hull.vertices.push_back(hull.vertices[i]);
      front_refined.vertices.push_back(refined.vertices[i]);
    }
  }
  EXPECT_LT(sphere_error(front_refined, ball), 0.5 * sphere_error(front_hull, ball));
}

TEST(ProxyRefine, DoesNotDependOnTheThreadCount) {
  Ball ball;
  auto slabs = ball_cube(ball, 3, 32, true);
  HullFit f = fit(slabs, quiet());
  ASSERT_TRUE(f.fitted);
  const TriangleMesh hull = f.proxy.surface();
  std::vector<TriangleMesh> out;
  for (int threads : {1, 3}) {
    ProxyRefineOptions o = quiet_refine();
    o.threads = threads;
    out.push_back(refine_proxy(CameraRig(*slabs), f.proxy, hull, o));
  }
  EXPECT_EQ(out[0].vertices, out[1].vertices);
}

// ---- per-camera depth maps (PFM) -------------------------------------------------------------

// A grey PFM of `depth` (row 0 = top), little- or big-endian, with the file's bottom-first rows.
std::vector<uint8_t> pfm_bytes(int w, int h, const std::vector<float>& depth, bool little = true,
                               const std::string& magic = "Pf") {
  const std::string header = magic + "\n" + std::to_string(w) + " " + std::to_string(h) + "\n" + (little ? "-1.0" : "1.0") + "\n";
  std::vector<uint8_t> out(header.begin(), header.end());
  for (int row = h - 1; row >= 0; --row)
    for (int x = 0; x < w; ++x) {
      uint32_t bits;
      std::memcpy(&bits, &depth[size_t(row) * w + x], 4);
      for (int k = 0; k < 4; ++k) out.push_back(uint8_t(bits >> (little ? 8 * k : 8 * (3 - k))));
    }
  return out;
}

TEST(DepthMaps, PfmBothEndiansTopRowFirst) {
  const std::vector<float> d = {1, 2, 3, 4, 5, 6};  // 3 x 2, top row 1 2 3
  for (bool little : {true, false}) {
    auto map = parse_pfm_depth(pfm_bytes(3, 2, d, little), "d.pfm");
    ASSERT_TRUE(map.ok()) << map.status().to_string();
    EXPECT_EQ(map->width, 3);
    EXPECT_EQ(map->height, 2);
    EXPECT_EQ(map->at(0, 0), 1.f);
    EXPECT_EQ(map->at(2, 1), 6.f);
  }
}

TEST(DepthMaps, HostilePfmIsRefusedWithReasons) {
  const std::vector<float> d(6, 1.f);
  auto message = [](const std::vector<uint8_t>& bytes) {
    auto r = parse_pfm_depth(bytes, "bad.pfm");
    EXPECT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("bad.pfm"), std::string::npos) << r.status().message();
    return r.status().message();
  };
  EXPECT_NE(message(pfm_bytes(3, 2, d, true, "PF")).find("colour PFM"), std::string::npos);
  EXPECT_NE(message(pfm_bytes(3, 2, d, true, "P6")).find("not a PFM"), std::string::npos);
  std::vector<uint8_t> cut = pfm_bytes(3, 2, d);
  cut.pop_back();
  EXPECT_NE(message(cut).find("expected 24"), std::string::npos);
  std::vector<uint8_t> extra = pfm_bytes(3, 2, d);
  extra.push_back(0);
  EXPECT_NE(message(extra).find("expected 24"), std::string::npos);
  const std::string huge = "Pf\n100000 100000\n-1\n";
  auto limit = parse_pfm_depth(std::vector<uint8_t>(huge.begin(), huge.end()), "bad.pfm");
  EXPECT_EQ(limit.status().code(), ErrorCode::kLimitExceeded);  // before any allocation
  for (const std::string h : {"Pf\n-3 2\n-1\n", "Pf\n3 0\n-1\n", "Pf\n3 2\n0\n", "Pf\n3 2\nnan\n", "Pf\n3x 2\n-1\n", "Pf\n3"}) {
    auto r = parse_pfm_depth(std::vector<uint8_t>(h.begin(), h.end()), "bad.pfm");
    EXPECT_EQ(r.status().code(), ErrorCode::kFormatError) << h;
  }
  // Non-finite samples name the pixel (x, y from the top).
  std::vector<float> nan = d, inf = d;
  nan[size_t(1) * 3 + 2] = std::numeric_limits<float>::quiet_NaN();
  inf[1] = std::numeric_limits<float>::infinity();
  EXPECT_NE(message(pfm_bytes(3, 2, nan)).find("NaN depth at pixel (2, 1)"), std::string::npos);
  EXPECT_NE(message(pfm_bytes(3, 2, inf)).find("infinite depth at pixel (1, 0)"), std::string::npos);
}

// A 3 x 3 HCI folder whose scene is the plane z = -depth: every depth map is that plane's
// z-depth, so the proxy must lie on it.
void write_hci_folder(const testing::TempDir& dir, double focus, bool per_view, float depth) {
  testing::write_text(dir.file("parameters.cfg"),
                      "[intrinsics]\nfocal_length_mm = 100\nimage_resolution_x_px = 16\nimage_resolution_y_px = 12\n"
                      "sensor_size_mm = 35\n[extrinsics]\nnum_cams_x = 3\nnum_cams_y = 3\nbaseline_mm = 60\n"
                      "focus_distance_m = " + std::to_string(focus) + "\n");
  Image img;
  img.width = 16;
  img.height = 12;
  img.channels = 3;
  img.data.assign(16 * 12 * 3, 0.5f);
  const std::vector<float> d(16 * 12, depth);
  for (int i = 0; i < 9; ++i) {
    char name[40];
    std::snprintf(name, sizeof name, "input_Cam%03d.png", i);
    ASSERT_TRUE(write_image(dir.file(name), img).ok());
    if (per_view) {
      std::snprintf(name, sizeof name, "gt_depth_lowres_Cam%03d.pfm", i);
      std::ofstream(dir.file(name), std::ios::binary).write(reinterpret_cast<const char*>(pfm_bytes(16, 12, d).data()),
                                                            std::streamsize(pfm_bytes(16, 12, d).size()));
    }
  }
  if (!per_view)
    std::ofstream(dir.file("gt_depth_lowres.pfm"), std::ios::binary)
        .write(reinterpret_cast<const char*>(pfm_bytes(16, 12, d).data()), std::streamsize(pfm_bytes(16, 12, d).size()));
}

TEST(DepthMaps, HciDepthMapsMakeAProxyOnTheSurface) {
  for (bool per_view : {true, false}) {
    testing::TempDir dir;
    write_hci_folder(dir, 2.0, per_view, 3.0f);
    InputOptions in;
    in.hci.scale = 2.0;  // lengths and depths alike
    auto pack = load_input(dir.path().string(), in);
    ASSERT_TRUE(pack.ok()) << pack.status().to_string();
    auto shipped = shipped_depth_proxy(dir.path().string(), in, *pack);
    ASSERT_TRUE(shipped.ok()) << shipped.status().to_string();
    ASSERT_TRUE(shipped->has_value());
    const TriangleMesh& mesh = (*shipped)->mesh;
    // 16 x 12 samples, every neighbour joined: 2 * 15 * 11 triangles per map.
    EXPECT_EQ(mesh.triangles.size(), size_t(per_view ? 9 : 1) * 2 * 15 * 11) << (*shipped)->summary;
    for (const glm::dvec3& v : mesh.vertices) EXPECT_NEAR(v.z, -6.0, 1e-9);
    // Counter-clockwise seen from the cameras (on z = 0, looking down -z): normals towards +z.
    const auto& t = mesh.triangles.front();
    const glm::dvec3 n = glm::cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    EXPECT_GT(n.z, 0);
    // Held-out cameras' own maps are not used.
    if (per_view) {
      LightPack held = *pack;
      ASSERT_TRUE(hold_out_cameras(held, {{1, 1}}).ok());
      auto without = shipped_depth_proxy(dir.path().string(), in, held);
      ASSERT_TRUE(without.ok());
      EXPECT_EQ((*without)->mesh.triangles.size(), size_t(8) * 2 * 15 * 11);
    }
  }
  // A slab light field with no maps has no shipped proxy.
  testing::TempDir plain;
  write_hci_folder(plain, 2.0, true, 3.0f);
  for (int i = 0; i < 9; ++i) {
    char name[40];
    std::snprintf(name, sizeof name, "gt_depth_lowres_Cam%03d.pfm", i);
    std::filesystem::remove(plain.file(name));
  }
  auto pack = load_input(plain.path().string());
  ASSERT_TRUE(pack.ok());
  auto none = shipped_depth_proxy(plain.path().string(), {}, *pack);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
}

TEST(DepthMaps, MeshRefusesWrongSizesAndBridgesNoDepthEdges) {
  testing::TempDir dir;
  write_hci_folder(dir, 2.0, false, 3.0f);
  auto pack = load_input(dir.path().string());
  ASSERT_TRUE(pack.ok());
  CameraDepthMap cam;
  cam.u = cam.v = 1;
  cam.name = "step";
  cam.map.width = 16;
  cam.map.height = 12;
  // Left half at depth 2, right half at depth 4 (a depth edge), one pixel without depth.
  for (int y = 0; y < 12; ++y)
    for (int x = 0; x < 16; ++x) cam.map.depth.push_back(x < 8 ? 2.f : 4.f);
  cam.map.depth[0] = 0.f;
  auto mesh = depth_maps_mesh(*pack, std::span<const CameraDepthMap>(&cam, 1));
  ASSERT_TRUE(mesh.ok()) << mesh.status().to_string();
  // Per half: (7 x 11) and (7 x 11) cells, 2 triangles each, minus the 1 triangle touching
  // the pixel without depth at the corner (the cell's other triangle does not use it).
  EXPECT_EQ(mesh->triangles.size(), size_t(2 * (2 * 7 * 11)) - 1);
  cam.map.width = 15;
  auto wrong = depth_maps_mesh(*pack, std::span<const CameraDepthMap>(&cam, 1));
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("16 x 12"), std::string::npos) << wrong.status().message();
  cam.map.width = 16;
  cam.u = 3;
  EXPECT_FALSE(depth_maps_mesh(*pack, std::span<const CameraDepthMap>(&cam, 1)).ok());
  cam.u = 1;
  std::fill(cam.map.depth.begin(), cam.map.depth.end(), -1.f);
  EXPECT_NE(depth_maps_mesh(*pack, std::span<const CameraDepthMap>(&cam, 1)).status().message().find("no surface"),
            std::string::npos);
}

}  // namespace
}  // namespace slf
