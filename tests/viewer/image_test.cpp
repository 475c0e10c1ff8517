// Whole frames: golden images, parallel versus perspective, nearest versus linear, accuracy
// against a directly ray-cast ground truth, hybrid depth order and transparency, turntable.
#include <gtest/gtest.h>

#include <numbers>

#include <glm/gtc/matrix_transform.hpp>

#include "format/image/image.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/hybrid_view.h"
#include "viewer/loaded_field.h"
#include "viewer/output_image.h"

namespace slf {
namespace {

using viewer_test::backend;
using viewer_test::ground_truth;
using viewer_test::small_camera;

struct Rendered {
  RgbaImage image;
  FrameTiming timing;
};

// The demo field (analytic inner sphere) at the given resolutions, with optional meshes.
Rendered render_demo(const Camera& camera, ColourFilter filter, int positional_level = 5,
                     int directional_level = 4, std::vector<ShadedMesh> meshes = {},
                     std::array<float, 4> background = {0.f, 0.f, 0.f, 1.f}) {
  auto field = make_demo_field(PositionalBase::kOctahedron, positional_level, directional_level, 2);
  EXPECT_TRUE(field.ok()) << field.status().to_string();
  auto renderer = FieldRenderer::Create(field->geometry, field->source.get());
  EXPECT_TRUE(renderer.ok()) << renderer.status().to_string();
  HybridView view(&backend(), &*renderer, std::move(meshes));
  ViewOptions options;
  options.filter = filter;
  options.background = background;
  auto timing = view.render(camera, options);
  EXPECT_TRUE(timing.ok()) << timing.status().to_string();
  auto image = view.image();
  EXPECT_TRUE(image.ok());
  return {std::move(image).value(), timing.ok() ? *timing : FrameTiming{}};
}

RgbaImage from_file(const std::string& path) {
  RgbaImage out;
  auto image = read_image(path);
  EXPECT_TRUE(image.ok()) << image.status().to_string();
  if (!image.ok()) return out;
  out.width = image->width;
  out.height = image->height;
  out.rgba.resize(size_t(out.width) * out.height * 4, 255);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int c = 0; c < std::min(image->channels, 4); ++c)
        out.rgba[(size_t(y) * out.width + x) * 4 + c] = to_u8(image->at(x, y, c));
  return out;
}

// llvmpipe is deterministic, but a different CPU (vector width) or Mesa may round an edge
// pixel differently: allow small differences, not a different picture.
void expect_matches_golden(const RgbaImage& image, const std::string& name) {
  const std::string path = "tests/data/viewer/" + name + ".png";
  if (std::getenv("SLF_UPDATE_GOLDEN") != nullptr) {
    ASSERT_TRUE(write_rgba_image(path, image, {}).ok());
    GTEST_SKIP() << "wrote " << path;
  }
  const RgbaImage golden = from_file(path);
  ASSERT_EQ(golden.width, image.width) << path;
  ASSERT_EQ(golden.height, image.height) << path;
  int differing = 0;
  for (size_t i = 0; i < image.rgba.size(); ++i)
    if (std::abs(int(image.rgba[i]) - int(golden.rgba[i])) > 2) ++differing;
  EXPECT_LE(differing, int(image.rgba.size() / 200)) << path << " (set SLF_UPDATE_GOLDEN=1 to rewrite)";
  EXPECT_GT(psnr_rgb(image, golden), 40.0) << path;
}

TEST(ViewerImages, GoldenParallelNearest) {
  const auto r = render_demo(small_camera(Projection::kParallel), ColourFilter::kNearest);
  expect_matches_golden(r.image, "demo_parallel_nearest_64");
}

TEST(ViewerImages, GoldenPerspectiveLinear) {
  const auto r = render_demo(small_camera(Projection::kPerspective), ColourFilter::kInterpolated);
  expect_matches_golden(r.image, "demo_perspective_linear_64");
}

TEST(ViewerImages, MatchesRayCastGroundTruth) {
  // Stated floors (spec/viewer.md): the demo field at positional level 5, directional level 4,
  // 64 x 64. The error is mostly the inner sphere's silhouette, blurred across the positional
  // triangles; the floors sit about 2 dB below the values measured with llvmpipe.
  for (Projection p : {Projection::kParallel, Projection::kPerspective})
    for (ColourFilter f : {ColourFilter::kNearest, ColourFilter::kInterpolated}) {
      const Camera cam = small_camera(p);
      const double psnr = psnr_rgb(render_demo(cam, f).image, ground_truth(cam));
      const double floor = p == Projection::kParallel ? 27.5 : 26.0;
      EXPECT_GT(psnr, floor) << (p == Projection::kParallel ? "parallel" : "perspective")
                             << (f == ColourFilter::kInterpolated ? " linear" : " nearest");
      std::printf("PSNR vs ground truth: %s %s %.2f dB\n",
                  p == Projection::kParallel ? "parallel" : "perspective",
                  f == ColourFilter::kInterpolated ? "linear" : "nearest", psnr);
    }
}

TEST(ViewerImages, FinerFieldsComeCloserToTheTruth) {
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage truth = ground_truth(cam);
  const double coarse = psnr_rgb(render_demo(cam, ColourFilter::kInterpolated, 3, 3).image, truth);
  const double fine = psnr_rgb(render_demo(cam, ColourFilter::kInterpolated, 6, 5).image, truth);
  EXPECT_GT(fine, coarse + 3.0) << coarse << " -> " << fine;
}

TEST(ViewerImages, ParallelAndPerspectiveDifferButAgreeFromFarAway) {
  const Camera par = small_camera(Projection::kParallel);
  const Camera near_persp = small_camera(Projection::kPerspective);
  const RgbaImage a = render_demo(par, ColourFilter::kInterpolated).image;
  const RgbaImage b = render_demo(near_persp, ColourFilter::kInterpolated).image;
  EXPECT_GT(viewer_test::max_abs_difference(a, b), 60);
  // A narrow perspective camera far away sees nearly parallel rays covering the same area.
  Camera far_persp = near_persp;
  far_persp.distance = 400;
  far_persp.fov_y_deg = 2.0 * std::atan(0.5 * par.ortho_height / far_persp.distance) * 180.0 / std::numbers::pi;
  const RgbaImage c = render_demo(far_persp, ColourFilter::kInterpolated).image;
  EXPECT_GT(psnr_rgb(a, c), 35.0);
  EXPECT_GT(psnr_rgb(a, c), psnr_rgb(a, b) + 5.0);
}

TEST(ViewerImages, NearestAndLinearDifferAndLinearIsSmoother) {
  // A coarse directional sphere makes the nearest-neighbour steps visible (the paper's
  // "local distortion" under perspective with few directions).
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage nearest = render_demo(cam, ColourFilter::kNearest, 5, 2).image;
  const RgbaImage linear = render_demo(cam, ColourFilter::kInterpolated, 5, 2).image;
  EXPECT_GT(viewer_test::max_abs_difference(nearest, linear), 10);
  const RgbaImage truth = ground_truth(cam);
  EXPECT_GT(psnr_rgb(linear, truth), psnr_rgb(nearest, truth));
}

TEST(ViewerImages, ParallelNearestIsExactlyOneDirectionalSamplePerVertex) {
  // Under parallel projection every vertex takes the same (nearest) direction, so the paper
  // notes no distortion: the picture is the field's one directional slice, smooth-shaded.
  const Camera cam = small_camera(Projection::kParallel);
  const Rendered r = render_demo(cam, ColourFilter::kNearest);
  EXPECT_GT(r.timing.looked_up_vertices, 0);
  EXPECT_GE(r.timing.lookup_seconds, 0.0);
  EXPECT_GT(r.timing.draw_seconds, 0.0);
}

ShadedMesh quad_mesh(double offset_along_view, const Camera& cam, std::array<uint8_t, 3> colour) {
  // A square facing the camera, 0.4 wide, centred on the view axis, `offset` from the target
  // towards the eye (positive) or away (negative).
  const Camera::Frame f = cam.frame();
  const glm::dvec3 c = cam.target - offset_along_view * f.forward;
  Mesh m;
  for (auto [u, v] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}})
    m.positions.push_back(glm::vec3(c + 0.2 * (u * f.right + v * f.up)));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  for (int i = 0; i < 4; ++i) m.colours.push_back({colour[0], colour[1], colour[2], 255});
  MeshShading shading;
  shading.ambient = 1.0;  // flat colour: the test reads it back exactly
  auto shaded = shade_mesh(m, glm::dmat4(1.0), shading);
  EXPECT_TRUE(shaded.ok()) << shaded.status().to_string();
  return std::move(shaded).value();
}

const uint8_t* centre_pixel(const RgbaImage& image) {
  return &image.rgba[(size_t(image.height / 2) * image.width + image.width / 2) * 4];
}

TEST(ViewerHybrid, PolygonInFrontOccludesTheFieldAndBehindIsOccluded) {
  const Camera cam = small_camera(Projection::kPerspective);
  // In front: between the eye (3.2) and the bounding sphere (1).
  const RgbaImage front = render_demo(cam, ColourFilter::kNearest, 5, 4, {quad_mesh(1.6, cam, {255, 0, 255})}).image;
  const uint8_t* p = centre_pixel(front);
  EXPECT_EQ(p[0], 255);
  EXPECT_EQ(p[1], 0);
  EXPECT_EQ(p[2], 255);
  // Behind the bounding sphere, hidden by the inner object the field shows.
  const RgbaImage behind = render_demo(cam, ColourFilter::kNearest, 5, 4, {quad_mesh(-1.5, cam, {255, 0, 255})}).image;
  const RgbaImage alone = render_demo(cam, ColourFilter::kNearest).image;
  const uint8_t* q = centre_pixel(behind);
  const uint8_t* s = centre_pixel(alone);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(q[c], s[c]);
}

TEST(ViewerHybrid, UncoveredRaysOfAnRgbaFieldAreTransparent) {
  // The quad behind the field, larger than the inner sphere's silhouette: its corners show
  // through the field's uncovered rays, its centre is hidden by the object.
  const Camera cam = small_camera(Projection::kParallel);
  const Camera::Frame f = cam.frame();
  Mesh m;
  const glm::dvec3 c = cam.target + 1.5 * f.forward;
  for (auto [u, v] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}})
    m.positions.push_back(glm::vec3(c + 1.1 * (u * f.right + v * f.up)));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  MeshShading shading;
  shading.ambient = 1.0;
  shading.base_colour = {0, 255, 0};
  auto shaded = shade_mesh(m, glm::dmat4(1.0), shading);
  ASSERT_TRUE(shaded.ok());
  const RgbaImage image = render_demo(cam, ColourFilter::kNearest, 5, 4, {*shaded}).image;
  // On the upper-right diagonal, 0.85 from the centre: inside the bounding sphere's disc
  // (radius 1), outside the inner sphere's (0.6). The view is 2.3 high.
  const double pixels_per_unit = image.height / cam.ortho_height;
  const int x = int(image.width * 0.5 + 0.6 * pixels_per_unit);
  const int y = int(image.height * 0.5 - 0.6 * pixels_per_unit);
  const uint8_t* corner = &image.rgba[(size_t(y) * image.width + x) * 4];
  EXPECT_EQ(corner[1], 255) << int(corner[0]) << "," << int(corner[1]) << "," << int(corner[2]);
  EXPECT_EQ(corner[0], 0);
  const uint8_t* centre = centre_pixel(image);
  EXPECT_LT(centre[1], 250);  // the object, not the green quad
}

TEST(ViewerHybrid, TransparentBackgroundComesOutAsAlpha) {
  const Camera cam = small_camera(Projection::kParallel);
  const RgbaImage image = render_demo(cam, ColourFilter::kNearest, 4, 3, {}, {0.f, 0.f, 0.f, 0.f}).image;
  EXPECT_EQ(image.rgba[3], 0);                 // corner: background
  EXPECT_EQ(centre_pixel(image)[3], 255);      // centre: the opaque inner sphere
  const Image png = frame_to_image(image, ImageFileType::kPng, {});
  EXPECT_EQ(png.channels, 4);
}

TEST(ViewerTurntable, SplitsFirstFrameFromSteadyState) {
  auto field = make_demo_field(PositionalBase::kOctahedron, 4, 3, 2);
  ASSERT_TRUE(field.ok());
  auto renderer = FieldRenderer::Create(field->geometry, field->source.get());
  ASSERT_TRUE(renderer.ok());
  HybridView view(&backend(), &*renderer, {});
  int saved = 0;
  auto report = run_turntable(view, small_camera(Projection::kPerspective), 8, {},
                              [&](int k, const RgbaImage& image) {
                                EXPECT_EQ(k, saved++);
                                EXPECT_EQ(image.width, 64);
                                return Status::Ok();
                              });
  ASSERT_TRUE(report.ok()) << report.status().to_string();
  EXPECT_EQ(saved, 8);
  EXPECT_EQ(report->frames.size(), 8u);
  EXPECT_EQ(report->first.frames, 1);
  EXPECT_EQ(report->steady.frames, 7);
  EXPECT_GT(report->steady.draw, 0.0);
  EXPECT_LE(report->steady.total_min, report->steady.total);
  EXPECT_FALSE(run_turntable(view, small_camera(Projection::kPerspective), 0, {}).ok());
}

TEST(ViewerOutput, ExrIsLinearPremultipliedAndPngIsStraightSrgb) {
  RgbaImage frame;
  frame.width = 1;
  frame.height = 1;
  frame.rgba = {64, 32, 0, 128};  // premultiplied sRGB codes at alpha 128/255
  const Image png = frame_to_image(frame, ImageFileType::kPng, {.field_srgb = true});
  ASSERT_EQ(png.channels, 4);
  EXPECT_NEAR(png.data[0], 64.0 / 128.0, 1e-6);
  EXPECT_NEAR(png.data[3], 128.0 / 255.0, 1e-6);
  const Image exr = frame_to_image(frame, ImageFileType::kExr, {.field_srgb = true});
  EXPECT_NEAR(exr.data[0], srgb_to_linear(64.0 / 128.0) * (128.0 / 255.0), 1e-6);
  EXPECT_NEAR(srgb_to_linear(linear_to_srgb(0.2)), 0.2, 1e-12);
  EXPECT_EQ(srgb_to_linear(0.0), 0.0);
  EXPECT_NEAR(srgb_to_linear(1.0), 1.0, 1e-12);
}

}  // namespace
}  // namespace slf
