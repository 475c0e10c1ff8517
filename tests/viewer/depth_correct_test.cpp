// Depth-corrected rendering (viewer/depth_corrected_view.h, spec/viewer.md section 8) on real
// files: the analytic inner sphere and the built-in textured mesh, sampled from exact rays,
// rendered plain and depth-corrected and compared with ray-cast ground truth; the hard cases
// (wrong proxies, proxies outside the sphere, occluders, thread counts).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "converters/field_builder.h"
#include "scene/scene.h"
#include "tests/viewer/depth_correct_fixtures.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"

namespace slf {
namespace {

using viewer_test::small_camera;
using namespace depth_correct_fixtures;

RgbaImage render_dc(const Field& field, const MeshIntersector* proxy, const Camera& cam,
                    ColourFilter filter = ColourFilter::kInterpolated, DepthCorrectStats* stats = nullptr,
                    int threads = 2, bool occlusion = true,
                    DepthCorrectMode mode = DepthCorrectMode::kNearestRays) {
  DepthCorrectOptions o;
  o.filter = filter;
  o.occlusion = occlusion;
  o.mode = mode;
  auto image = render_depth_corrected(field, proxy, cam, o, threads, stats);
  EXPECT_TRUE(image.ok()) << image.status().to_string();
  return image.ok() ? std::move(image).value() : RgbaImage{};
}

TEST(DepthCorrect, SharperThanPlainOnTheInnerSphere) {
  const Field& field = *inner().field;
  const MeshIntersector* proxy = *field.proxy_intersector();
  ASSERT_NE(proxy, nullptr);
  for (Projection projection : {Projection::kPerspective, Projection::kParallel}) {
    const Camera cam = small_camera(projection);
    const RgbaImage truth = viewer_test::ground_truth(cam);
    for (ColourFilter filter : {ColourFilter::kNearest, ColourFilter::kInterpolated}) {
      DepthCorrectStats stats;
      const double plain = psnr_rgb(render_dc(field, nullptr, cam, filter), truth);
      const double corrected = psnr_rgb(render_dc(field, proxy, cam, filter, &stats), truth);
      std::printf("inner sphere 4/4, %s, %s: plain %.2f dB, depth-corrected %.2f dB (%lld corrected, %lld missed)\n",
                  projection == Projection::kParallel ? "parallel" : "perspective",
                  filter == ColourFilter::kInterpolated ? "linear" : "nearest", plain, corrected,
                  (long long)stats.corrected_pixels, (long long)stats.missed_pixels);
      EXPECT_GT(corrected, plain + 1.0);
      EXPECT_GT(stats.corrected_pixels, 0);
      EXPECT_GT(stats.missed_pixels, 0);  // the corners of the image miss the object
    }
  }
}

// Pixels whose ray misses the proxy (around the object's outline) blend stored rays that
// miss it too: the plain lookup's vertex rays there meet the object and smear its colour
// past the outline.
TEST(DepthCorrect, MissedPixelsKeepTheOutline) {
  const Field& field = *inner().field;
  const MeshIntersector* proxy = *field.proxy_intersector();
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage truth = viewer_test::ground_truth(cam);
  const RgbaImage plain = render_dc(field, nullptr, cam);
  const RgbaImage corrected = render_dc(field, proxy, cam);
  // Off (the default for proxies not marked exact): those pixels are the plain lookup's.
  DepthCorrectOptions off;
  off.filter = ColourFilter::kInterpolated;
  off.select_misses = false;
  const auto unselected = render_depth_corrected(field, proxy, cam, off, 2);
  ASSERT_TRUE(unselected.ok());
  double se_plain = 0, se_corrected = 0, se_unselected = 0;
  int missed = 0;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      glm::dvec3 o, d;
      cam.ray(x + 0.5, y + 0.5, o, d);
      if (proxy->first_hit(o, d, 0.0, 1e30)) continue;
      ++missed;
      for (int c = 0; c < 3; ++c) {
        const size_t i = (size_t(y) * cam.width + x) * 4 + c;
        se_plain += std::pow(double(plain.rgba[i]) - truth.rgba[i], 2);
        se_corrected += std::pow(double(corrected.rgba[i]) - truth.rgba[i], 2);
        se_unselected += std::pow(double(unselected->rgba[i]) - truth.rgba[i], 2);
      }
    }
  std::printf("pixels missing the proxy (%d): squared error plain %.0f, depth-corrected %.0f\n", missed, se_plain,
              se_corrected);
  ASSERT_GT(missed, 0);
  EXPECT_LT(se_corrected, 0.7 * se_plain);
  EXPECT_EQ(se_unselected, se_plain);
}

TEST(DepthCorrect, PerPixelPlainAgreesWithTheGlViewer) {
  auto loaded = open_field((inner().dir / "inner.slf").string(), {.threads = 2, .open = {}});
  ASSERT_TRUE(loaded.ok()) << loaded.status().to_string();
  auto renderer = FieldRenderer::Create(loaded->geometry, loaded->source.get());
  ASSERT_TRUE(renderer.ok());
  HybridView view(&viewer_test::backend(), &*renderer, {});
  const Camera cam = small_camera(Projection::kPerspective);
  ViewOptions vo;
  vo.filter = ColourFilter::kInterpolated;
  ASSERT_TRUE(view.render(cam, vo).ok());
  const RgbaImage gl = *view.image();
  // Not identical: GL interpolates over the flat triangle in screen space, the CPU path over
  // the sphere at the ray's entry point; both blend the same vertex colours.
  const double agree = psnr_rgb(render_dc(*inner().field, nullptr, cam), gl);
  std::printf("per-pixel plain vs GL plain: %.2f dB\n", agree);
  EXPECT_GT(agree, 30.0);
}

TEST(DepthCorrect, ThreadCountDoesNotChangeThePicture) {
  const Field& field = *inner().field;
  const MeshIntersector* proxy = *field.proxy_intersector();
  const Camera cam = small_camera(Projection::kPerspective, 75, -30);
  const RgbaImage one = render_dc(field, proxy, cam, ColourFilter::kInterpolated, nullptr, 1);
  EXPECT_EQ(one.rgba, render_dc(field, proxy, cam, ColourFilter::kInterpolated, nullptr, 3).rgba);
  DepthCorrectedRenderer reused(field, proxy, 2);
  DepthCorrectOptions o;
  o.filter = ColourFilter::kInterpolated;
  ASSERT_TRUE(reused.render(small_camera(Projection::kParallel), o).ok());
  EXPECT_EQ(one.rgba, reused.render(cam, o)->rgba);  // cursors kept between frames change nothing
}

// A bare visual hull that slf convert found not photo-consistent (a translucent volume's) is
// not corrected through: every pixel is the plain lookup, in both modes, unless asked. The
// same hull without that record (or accepted) is used as before.
TEST(DepthCorrect, RejectedHullGivesThePlainPicture) {
  const std::filesystem::path dir = viewer_test::temp_dir("depth_correct_rejected");
  auto build = [&](const char* name, bool rejected) {
    BuildOptions o = exact_build(4, 4);
    o.proxy = sphere_mesh(glm::dvec3(0.0), 0.6);
    o.proxy_origin = ProxyOrigin::kVisualHull;
    o.metadata.push_back({kProxyRefineKey, std::string("photo-consistent: 1 of 642 hull vertices confident, 1 moved, "
                                                       "mean 0.001") + (rejected ? kProxyRefineRejected : "")});
    InnerSphereSource source;
    const std::string path = (dir / name).string();
    auto built = build_field(source, o, path);
    EXPECT_TRUE(built.ok()) << built.status().to_string();
    auto f = Field::Open(path);
    EXPECT_TRUE(f.ok()) << f.status().to_string();
    return std::move(f).value();
  };
  const std::unique_ptr<Field> rejected = build("rejected.slf", true), kept = build("kept.slf", false);
  EXPECT_TRUE(*proxy_rejected(*rejected));
  EXPECT_FALSE(*proxy_rejected(*kept));
  EXPECT_FALSE(*proxy_rejected(*inner().field));  // an exact scene surface
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage plain = render_dc(*rejected, nullptr, cam);
  const MeshIntersector* proxy = *rejected->proxy_intersector();
  for (DepthCorrectMode mode : {DepthCorrectMode::kNearestRays, DepthCorrectMode::kVertexDirections}) {
    DepthCorrectStats stats;
    EXPECT_EQ(plain.rgba, render_dc(*rejected, proxy, cam, ColourFilter::kInterpolated, &stats, 2, true, mode).rgba);
    EXPECT_TRUE(stats.proxy_skipped);
    EXPECT_EQ(stats.corrected_pixels, 0);
  }
  // Asked for, or a proxy given apart from the file: corrected through it.
  DepthCorrectOptions o;
  o.filter = ColourFilter::kInterpolated;
  o.use_rejected_proxy = true;
  DepthCorrectStats forced;
  auto image = render_depth_corrected(*rejected, proxy, cam, o, 2, &forced);
  ASSERT_TRUE(image.ok());
  EXPECT_FALSE(forced.proxy_skipped);
  EXPECT_GT(forced.corrected_pixels, 0);
  EXPECT_EQ(image->rgba, render_dc(*kept, *kept->proxy_intersector(), cam).rgba);
  const MeshIntersector apart = intersector(sphere_mesh(glm::dvec3(0.0), 0.6));
  DepthCorrectStats given;
  render_dc(*rejected, &apart, cam, ColourFilter::kInterpolated, &given);
  EXPECT_FALSE(given.proxy_skipped);
  EXPECT_GT(given.corrected_pixels, 0);
  std::filesystem::remove_all(dir);
}

// A proxy wrong by a known offset or scale: quality falls off smoothly, towards (and for
// large errors below) the plain method. The numbers are in spec/viewer.md section 8.
TEST(DepthCorrect, WrongProxyDegradesGracefully) {
  const Field& field = *inner().field;
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage truth = viewer_test::ground_truth(cam);
  const double plain = psnr_rgb(render_dc(field, nullptr, cam), truth);
  const glm::dvec3 towards_eye = glm::normalize(cam.frame().eye);
  double exact = 0;
  for (double offset : {0.0, 0.02, 0.05, 0.1, 0.2}) {
    const MeshIntersector proxy = intersector(sphere_mesh(-offset * towards_eye, 0.6));
    const double shifted = psnr_rgb(render_dc(field, &proxy, cam), truth);
    if (offset == 0) exact = shifted;
    std::printf("proxy moved %.2f away from the eye: %.2f dB (plain %.2f)\n", offset, shifted, plain);
    if (offset <= 0.05) {
      EXPECT_GT(shifted, plain) << offset;
    }
    EXPECT_GT(shifted, plain - 3.0) << offset;
    EXPECT_LE(shifted, exact + 0.5) << offset;
  }
  for (double scale : {0.9, 1.1, 1.25}) {
    const MeshIntersector proxy = intersector(sphere_mesh(glm::dvec3(0.0), 0.6 * scale));
    const double scaled = psnr_rgb(render_dc(field, &proxy, cam), truth);
    std::printf("proxy radius x %.2f: %.2f dB\n", scale, scaled);
    EXPECT_GT(scaled, plain - 3.0) << scale;
  }
}

// A proxy that pokes out of the positional sphere (x in front of p) or lies behind it:
// each vertex still looks along its line through x, oriented along the viewing ray. A
// wall far behind the object is the worst wrong proxy: vertex directions become nearly
// parallel (the plain method again), while ray selection blends rays that converge on the
// wall and so see other parts of the object in front of it (the angle penalty bounds how
// far they stray).
TEST(DepthCorrect, ProxyOutsideOrBehindTheSphere) {
  const Field& field = *inner().field;
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage truth = viewer_test::ground_truth(cam);
  const double plain = psnr_rgb(render_dc(field, nullptr, cam), truth);
  // Larger than the positional sphere: every ray meets it before the sphere.
  const MeshIntersector outside = intersector(sphere_mesh(glm::dvec3(0.0), 1.3));
  DepthCorrectStats stats;
  const double out = psnr_rgb(render_dc(field, &outside, cam, ColourFilter::kInterpolated, &stats), truth);
  EXPECT_GT(stats.corrected_pixels, 0);
  // A plane far behind the sphere: the lines are nearly parallel, the plain method again.
  TriangleMesh wall;
  const Camera::Frame f = cam.frame();
  const glm::dvec3 c = -2.5 * glm::normalize(f.eye);
  wall.vertices = {c + 20.0 * f.right, c - 20.0 * (f.right + f.up), c - 20.0 * (f.right - f.up)};
  wall.triangles = {{0, 1, 2}};
  const MeshIntersector behind = intersector(wall);
  const double far = psnr_rgb(render_dc(field, &behind, cam), truth);
  const double far_vertex = psnr_rgb(render_dc(field, &behind, cam, ColourFilter::kInterpolated, nullptr, 2, true,
                                               DepthCorrectMode::kVertexDirections),
                                     truth);
  std::printf("proxy outside the sphere: %.2f dB, behind it: %.2f dB (vertex directions %.2f dB), plain %.2f dB\n",
              out, far, far_vertex, plain);
  EXPECT_GT(far_vertex, plain - 1.5);
  EXPECT_GT(far, plain - 6.0);
  EXPECT_GT(out, 10.0);  // wrong depth, but a picture of the object, not noise
}

TEST(DepthCorrect, AllVerticesOccludedFallsBack) {
  const Field& field = *inner().field;
  const MeshIntersector mesh = intersector(sphere_behind_holed_plate());
  DepthCorrectStats stats;
  const Camera zoom = through_the_hole();
  const RgbaImage image = render_dc(field, &mesh, zoom, ColourFilter::kInterpolated, &stats);
  EXPECT_GT(stats.occluded_pixels, 0);
  std::printf("plate with a hole: %lld pixels fell back (all vertices occluded), %lld corrected\n",
              (long long)stats.occluded_pixels, (long long)stats.corrected_pixels);
  // Without occlusion tests the plate's pixels are corrected onto the plate instead.
  DepthCorrectStats none;
  render_dc(field, &mesh, zoom, ColourFilter::kInterpolated, &none, 2, /*occlusion=*/false);
  EXPECT_EQ(none.occluded_pixels, 0);
  EXPECT_EQ(none.occluded_vertices, 0);
}

// The built-in textured mesh (a torus and a thin post through its hole, occluding each
// other) from exact rays, its own triangles as the proxy: occlusion and thin structures.
TEST(DepthCorrect, TexturedMeshWithItsOwnSurface) {
  const auto dir = viewer_test::temp_dir("depth_correct_mesh");
  TexturedMeshField mesh(dir);
  ASSERT_TRUE(mesh.scene && mesh.field);
  const auto& scene = mesh.scene;
  const auto& field = mesh.field;
  const MeshIntersector* proxy = *field->proxy_intersector();
  ASSERT_NE(proxy, nullptr);
  EXPECT_EQ(proxy->triangle_count(), mesh.surface_triangles);
  const Camera cam = TexturedMeshField::camera();
  RenderOptions ro;
  ro.threads = 2;
  ro.progress = Progress::Mode::kQuiet;
  auto t = render_image(*scene, cam, ro);
  ASSERT_TRUE(t.ok());
  RgbaImage truth;
  truth.width = t->width;
  truth.height = t->height;
  truth.rgba.resize(size_t(truth.width) * truth.height * 4, 255);
  for (int y = 0; y < truth.height; ++y)
    for (int x = 0; x < truth.width; ++x)
      for (int c = 0; c < 3; ++c) truth.rgba[(size_t(y) * truth.width + x) * 4 + c] = to_u8(t->at(x, y, c));
  DepthCorrectStats stats;
  const double plain = psnr_rgb(render_dc(*field, nullptr, cam), truth);
  const double corrected = psnr_rgb(render_dc(*field, proxy, cam, ColourFilter::kInterpolated, &stats), truth);
  std::printf("textured mesh 4/4 exact rays: plain %.2f dB, depth-corrected %.2f dB, %lld vertices occluded\n",
              plain, corrected, (long long)stats.occluded_vertices);
  EXPECT_GT(corrected, plain);
  EXPECT_GT(stats.occluded_vertices, 0);  // the torus hides the post and itself
  // The nearest-vertex walks' per-cell warm starts (the fast path) give the reference's
  // pixels, byte for byte: an exact proxy (no angle penalty, rays that miss it selected too)
  // and a proxy that is not (angle penalty, plain lookups for misses), several views, one
  // renderer kept across them as the viewer keeps it.
  for (const bool exact : {true, false}) {
    DepthCorrectedRenderer fast(*field, proxy, 2), reference(*field, proxy, 1);
    DepthCorrectOptions fo, ro;
    fo.filter = ro.filter = ColourFilter::kInterpolated;
    if (!exact) fo.angle_penalty = ro.angle_penalty = kAnglePenalty;
    fo.select_misses = ro.select_misses = exact;
    ro.reference = true;
    for (double azimuth : {30.0, 75.0, 200.0}) {
      Camera c = cam;
      c.azimuth_deg = azimuth;
      auto a = fast.render(c, fo);
      auto b = reference.render(c, ro);
      ASSERT_TRUE(a.ok() && b.ok());
      EXPECT_EQ(a->rgba, b->rgba) << "azimuth " << azimuth << (exact ? ", exact" : ", angle penalty");
    }
  }
  std::filesystem::remove_all(dir);
}

// The fast paths (per-cell warm starts, settled walks, the hit's normal from its leaf) give
// the reference's pixels byte for byte on the hard cases: the proxy inside the sphere with
// grazing rays at its outline (both projections), a proxy outside the sphere, and the plate
// whose hole has every vertex occluded; exact proxy and angle penalty alike.
TEST(DepthCorrect, FastPathsMatchTheReferenceOnHardCases) {
  const Field& field = *inner().field;
  const MeshIntersector* own = *field.proxy_intersector();
  ASSERT_NE(own, nullptr);
  const MeshIntersector outside = intersector(sphere_mesh(glm::dvec3(0.0), 1.3));
  const MeshIntersector plate = intersector(sphere_behind_holed_plate());
  const Camera zoom = through_the_hole();
  struct Case {
    const char* name;
    const MeshIntersector* proxy;
    std::vector<Camera> cameras;
  };
  const std::vector<Case> cases = {
      {"inner sphere", own,
       {small_camera(Projection::kPerspective), small_camera(Projection::kParallel),
        small_camera(Projection::kPerspective, 110, -35)}},
      {"proxy outside", &outside, {small_camera(Projection::kPerspective)}},
      {"plate with a hole", &plate, {zoom}},
  };
  for (const Case& c : cases)
    for (const bool penalty : {false, true}) {
      DepthCorrectedRenderer fast(field, c.proxy, 2), reference(field, c.proxy, 1);
      DepthCorrectOptions fo, ro;
      fo.filter = ro.filter = ColourFilter::kInterpolated;
      fo.angle_penalty = ro.angle_penalty = penalty ? kAnglePenalty : 0.0;
      ro.reference = true;
      DepthCorrectStats fs, rs;
      for (const Camera& cam : c.cameras) {
        auto a = fast.render(cam, fo, &fs);
        auto b = reference.render(cam, ro, &rs);
        ASSERT_TRUE(a.ok() && b.ok());
        EXPECT_EQ(a->rgba, b->rgba) << c.name << (penalty ? ", angle penalty" : "");
        EXPECT_EQ(fs.occluded_pixels, rs.occluded_pixels) << c.name;
        EXPECT_EQ(fs.occluded_vertices, rs.occluded_vertices) << c.name;
        if (c.proxy == &plate) {
          EXPECT_GT(fs.occluded_pixels, 0);
        }
      }
    }
}

TEST(DepthCorrect, RefusesAnEyeInsideAndBadProxyFiles) {
  const Field& field = *inner().field;
  Camera cam = small_camera(Projection::kPerspective);
  cam.distance = 0.5;
  EXPECT_EQ(render_depth_corrected(field, nullptr, cam).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_FALSE(load_proxy_mesh((inner().dir / "missing.ply").string()).ok());
}

}  // namespace
}  // namespace slf
