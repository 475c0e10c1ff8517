// Depth-corrected rendering on the GPU (viewer/gpu_depth_corrected.h) over OSMesa/llvmpipe
// against the CPU renderer it ports (viewer/depth_corrected_view.h): the same pictures within
// the stated tolerance, and the same pixel counts, on the hard cases of the CPU tests (the
// proxy inside the sphere with grazing rays at its outline, a proxy outside the sphere, a
// plate whose hole has every vertex occluded, the textured mesh's thin post and mutual
// occlusion), both modes, both filters, both projections; and sharper than plain against
// the ground truth.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "tests/viewer/depth_correct_fixtures.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/gpu_depth_corrected.h"
#include "viewer/output_image.h"

namespace slf {
namespace {

using namespace depth_correct_fixtures;
using viewer_test::small_camera;

struct Agreement {
  double psnr = 0;
  double far_fraction = 0;  // pixels with a channel more than 8 codes apart
};

Agreement agreement(const RgbaImage& a, const RgbaImage& b) {
  Agreement out;
  out.psnr = psnr_rgb(a, b);
  size_t far = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) {
    int worst = 0;
    for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])));
    if (worst > 8) ++far;
  }
  out.far_fraction = double(far) / double(a.rgba.size() / 4);
  return out;
}

std::unique_ptr<GpuDepthCorrectedRenderer> gpu_renderer(const Field& field, const MeshIntersector* proxy) {
  auto made = GpuDepthCorrectedRenderer::Create(viewer_test::backend(), field, proxy);
  EXPECT_TRUE(made.ok()) << made.status().to_string();
  return made.ok() ? std::move(made).value() : nullptr;
}

// The stated tolerance: the GPU's doubles round as the CPU's but for the angle penalty's acos
// (float in GLSL) and whatever the shader compiler contracts, so a candidate whose penalty
// ties another's within rounding, or a walk or a box test at an exact edge, can go the other
// way; that moves a pixel, not a picture.
constexpr double kMinPsnr = 40.0;
constexpr double kMaxFarFraction = 0.01;

TEST(GpuDepthCorrect, MatchesTheCpuRendererOnTheHardCases) {
  const Field& field = *inner().field;
  const MeshIntersector* own = *field.proxy_intersector();
  ASSERT_NE(own, nullptr);
  const MeshIntersector outside = intersector(sphere_mesh(glm::dvec3(0.0), 1.3));
  const MeshIntersector plate = intersector(sphere_behind_holed_plate());
  struct Case {
    const char* name;
    const MeshIntersector* proxy;
    std::vector<Camera> cameras;
  };
  const std::vector<Case> cases = {
      {"plain (no proxy)", nullptr, {small_camera(Projection::kPerspective), small_camera(Projection::kParallel)}},
      {"inner sphere", own,
       {small_camera(Projection::kPerspective), small_camera(Projection::kParallel),
        small_camera(Projection::kPerspective, 110, -35)}},
      {"proxy outside", &outside, {small_camera(Projection::kPerspective)}},
      {"plate with a hole", &plate, {through_the_hole()}},
  };
  for (const Case& c : cases) {
    auto gpu = gpu_renderer(field, c.proxy);
    ASSERT_NE(gpu, nullptr);
    DepthCorrectedRenderer cpu(field, c.proxy, 2);
    for (DepthCorrectMode mode : {DepthCorrectMode::kNearestRays, DepthCorrectMode::kVertexDirections})
      for (ColourFilter filter : {ColourFilter::kNearest, ColourFilter::kInterpolated})
        for (const Camera& cam : c.cameras) {
          DepthCorrectOptions o;
          o.mode = mode;
          o.filter = filter;
          DepthCorrectStats gs, cs;
          auto a = gpu->render(cam, o, &gs);
          auto b = cpu.render(cam, o, &cs);
          ASSERT_TRUE(a.ok()) << a.status().to_string();
          ASSERT_TRUE(b.ok());
          const Agreement agree = agreement(*a, *b);
          const std::string what = std::string(c.name) + (mode == DepthCorrectMode::kNearestRays ? ", rays" : ", vertices") +
                                   (filter == ColourFilter::kInterpolated ? ", linear" : ", nearest") +
                                   (cam.projection == Projection::kParallel ? ", parallel" : ", perspective");
          std::printf("%-46s GPU vs CPU %6.2f dB, %.4f of pixels > 8 codes apart; corrected %lld / %lld, "
                      "missed %lld / %lld, all occluded %lld / %lld\n",
                      what.c_str(), agree.psnr, agree.far_fraction, (long long)gs.corrected_pixels,
                      (long long)cs.corrected_pixels, (long long)gs.missed_pixels, (long long)cs.missed_pixels,
                      (long long)gs.occluded_pixels, (long long)cs.occluded_pixels);
          EXPECT_GT(agree.psnr, kMinPsnr) << what;
          EXPECT_LE(agree.far_fraction, kMaxFarFraction) << what;
          EXPECT_EQ(gs.sphere_pixels, cs.sphere_pixels) << what;
          // A pixel whose ray grazes the proxy's outline may hit on one side and miss on the other.
          EXPECT_NEAR(double(gs.corrected_pixels), double(cs.corrected_pixels), 0.01 * double(cs.sphere_pixels) + 2)
              << what;
          EXPECT_NEAR(double(gs.occluded_pixels), double(cs.occluded_pixels), 0.01 * double(cs.sphere_pixels) + 2)
              << what;
          if (c.proxy == &plate) {
            EXPECT_GT(gs.occluded_pixels, 0) << what;
          }
        }
  }
}

// Thin structures and mutual occlusion: the textured mesh's torus and post, its own surface
// as the exact proxy, several views, both modes (linear), and the angle penalty as for a
// proxy that is not exact.
TEST(GpuDepthCorrect, MatchesTheCpuRendererOnTheTexturedMesh) {
  const auto dir = viewer_test::temp_dir("gpu_depth_correct_mesh");
  TexturedMeshField mesh(dir);
  ASSERT_TRUE(mesh.field);
  const MeshIntersector* proxy = *mesh.field->proxy_intersector();
  ASSERT_NE(proxy, nullptr);
  auto gpu = gpu_renderer(*mesh.field, proxy);
  ASSERT_NE(gpu, nullptr);
  DepthCorrectedRenderer cpu(*mesh.field, proxy, 2);
  for (DepthCorrectMode mode : {DepthCorrectMode::kNearestRays, DepthCorrectMode::kVertexDirections})
    for (const bool penalty : {false, true})
      for (double azimuth : {30.0, 200.0}) {
        Camera cam = TexturedMeshField::camera();
        cam.azimuth_deg = azimuth;
        DepthCorrectOptions o;
        o.mode = mode;
        o.filter = ColourFilter::kInterpolated;
        if (penalty) o.angle_penalty = kAnglePenalty;
        DepthCorrectStats gs, cs;
        auto a = gpu->render(cam, o, &gs);
        auto b = cpu.render(cam, o, &cs);
        ASSERT_TRUE(a.ok() && b.ok());
        const Agreement agree = agreement(*a, *b);
        std::printf("textured mesh, %s%s, azimuth %.0f: GPU vs CPU %6.2f dB, %.4f of pixels > 8 codes apart, "
                    "occluded rays or vertices %lld / %lld\n",
                    mode == DepthCorrectMode::kNearestRays ? "rays" : "vertices", penalty ? ", angle penalty" : "",
                    azimuth, agree.psnr, agree.far_fraction, (long long)gs.occluded_vertices,
                    (long long)cs.occluded_vertices);
        EXPECT_GT(agree.psnr, kMinPsnr);
        EXPECT_LE(agree.far_fraction, kMaxFarFraction);
        EXPECT_EQ(gs.sphere_pixels, cs.sphere_pixels);
        EXPECT_NEAR(double(gs.occluded_vertices), double(cs.occluded_vertices), 0.01 * double(cs.occluded_vertices) + 2);
        EXPECT_GT(gs.occluded_vertices, 0);  // the torus hides the post and itself
      }
  std::filesystem::remove_all(dir);
}

TEST(GpuDepthCorrect, SharperThanPlainAgainstTheTruth) {
  const Field& field = *inner().field;
  const MeshIntersector* proxy = *field.proxy_intersector();
  auto plain = gpu_renderer(field, nullptr);
  auto corrected = gpu_renderer(field, proxy);
  ASSERT_TRUE(plain && corrected);
  const Camera cam = small_camera(Projection::kPerspective);
  const RgbaImage truth = viewer_test::ground_truth(cam);
  DepthCorrectOptions o;
  o.filter = ColourFilter::kInterpolated;
  const double p = psnr_rgb(*plain->render(cam, o), truth);
  const double c = psnr_rgb(*corrected->render(cam, o), truth);
  std::printf("GPU: plain %.2f dB, depth-corrected %.2f dB against the truth\n", p, c);
  EXPECT_GT(c, p + 1.0);
}

TEST(GpuDepthCorrect, RefusesAnEyeInsideTheSphere) {
  const Field& field = *inner().field;
  auto gpu = gpu_renderer(field, *field.proxy_intersector());
  ASSERT_NE(gpu, nullptr);
  Camera cam = small_camera(Projection::kPerspective);
  cam.distance = 0.5;
  auto image = gpu->render(cam, {});
  ASSERT_FALSE(image.ok());
  EXPECT_NE(image.status().message().find("inside the field's bounding sphere"), std::string::npos);
}

}  // namespace
}  // namespace slf
