// The viewer on real files: the analytic inner sphere and the embedded phantom scene are
// converted to .slf (converters' build_field), opened through the reader adapter and rendered;
// the pictures are compared with the in-memory source and with the scene renderer's ground
// truth (scene/scene.h render_image) under the same camera.
#include <gtest/gtest.h>

#include <filesystem>

#include "converters/field_builder.h"
#include "scene/scene.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"

namespace slf {
namespace {

using viewer_test::backend;
using viewer_test::small_camera;

BuildOptions small_build(int positional_level, int directional_level, bool rgba) {
  BuildOptions o;
  o.positional_level = positional_level;
  o.directional_level = directional_level;
  o.centre = glm::dvec3(0.0);
  o.radius = 1.0;
  o.rgba = rgba;
  o.alpha = 0.5;  // keep half the coefficients: the test is about the viewer, not the codec
  o.threads = 2;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

RgbaImage render(VertexColourSource& source, const FieldGeometry& geometry, const Camera& cam,
                 ColourFilter filter) {
  auto renderer = FieldRenderer::Create(geometry, &source);
  EXPECT_TRUE(renderer.ok()) << renderer.status().to_string();
  HybridView view(&backend(), &*renderer, {});
  ViewOptions options;
  options.filter = filter;
  auto t = view.render(cam, options);
  EXPECT_TRUE(t.ok()) << t.status().to_string();
  auto image = view.image();
  EXPECT_TRUE(image.ok());
  return std::move(image).value();
}

TEST(ViewerReader, FileRenderMatchesTheInMemorySource) {
  const auto dir = viewer_test::temp_dir("reader");
  const std::string path = (dir / "inner.slf").string();
  InnerSphereSource source;
  auto built = build_field(source, small_build(4, 3, /*rgba=*/true), path);
  ASSERT_TRUE(built.ok()) << built.status().to_string();

  auto file_field = open_field(path, {.threads = 2, .open = {}});
  ASSERT_TRUE(file_field.ok()) << file_field.status().to_string();
  EXPECT_TRUE(file_field->source->has_alpha());
  EXPECT_NE(file_field->summary.find("octahedron level 4"), std::string::npos) << file_field->summary;
  auto memory_field = make_demo_field(PositionalBase::kOctahedron, 4, 3, 2);
  ASSERT_TRUE(memory_field.ok());
  ASSERT_EQ(file_field->geometry.unit_vertices.size(), memory_field->geometry.unit_vertices.size());

  for (Projection p : {Projection::kParallel, Projection::kPerspective})
    for (ColourFilter f : {ColourFilter::kNearest, ColourFilter::kInterpolated}) {
      const Camera cam = small_camera(p);
      const RgbaImage from_file = render(*file_field->source, file_field->geometry, cam, f);
      const RgbaImage from_memory = render(*memory_field->source, memory_field->geometry, cam, f);
      // Only the unit codec's loss separates them.
      const double psnr = psnr_rgb(from_file, from_memory);
      std::printf("file vs memory: %s %s %.2f dB\n", p == Projection::kParallel ? "parallel" : "perspective",
                  f == ColourFilter::kInterpolated ? "linear" : "nearest", psnr);
      EXPECT_GT(psnr, 35.0)
          << (p == Projection::kParallel ? "parallel" : "perspective")
          << (f == ColourFilter::kInterpolated ? " linear" : " nearest");
    }
  // The cursors carry decoding state between frames: a second identical frame reuses paths.
  auto* reader_source = static_cast<ReaderColourSource*>(file_field->source.get());
  const DecodeStats before = reader_source->decode_stats();
  (void)render(*file_field->source, file_field->geometry, small_camera(Projection::kParallel),
               ColourFilter::kNearest);
  const DecodeStats after = reader_source->decode_stats();
  EXPECT_GT(after.lookups, before.lookups);
  EXPECT_GT(after.level_hits, before.level_hits);
  std::filesystem::remove_all(dir);
}

TEST(ViewerReader, ThreadCountDoesNotChangeThePicture) {
  const auto dir = viewer_test::temp_dir("threads");
  const std::string path = (dir / "inner.slf").string();
  InnerSphereSource source;
  ASSERT_TRUE(build_field(source, small_build(3, 3, true), path).ok());
  RgbaImage reference;
  for (int threads : {1, 2, 3}) {
    auto field = open_field(path, {.threads = threads, .open = {}});
    ASSERT_TRUE(field.ok());
    const RgbaImage image = render(*field->source, field->geometry,
                                   small_camera(Projection::kPerspective), ColourFilter::kInterpolated);
    if (reference.rgba.empty()) reference = image;
    EXPECT_EQ(image.rgba, reference.rgba) << threads << " threads";
  }
  std::filesystem::remove_all(dir);
}

TEST(ViewerReader, RefusesMissingAndDamagedFiles) {
  EXPECT_FALSE(open_field("/nonexistent/x.slf").ok());
  const auto dir = viewer_test::temp_dir("damaged");
  const std::string path = (dir / "bad.slf").string();
  { std::FILE* f = std::fopen(path.c_str(), "wb"); std::fputs("not a light field", f); std::fclose(f); }
  EXPECT_FALSE(open_field(path).ok());
  std::filesystem::remove_all(dir);
}

// The embedded phantom scene (scene/scene.h make_phantom_scene), converted and viewed, against
// the scene renderer's own image under the same camera. The field is small to keep the test
// fast (positional level 4, directional level 4); the floor is stated in spec/viewer.md.
TEST(ViewerReader, PhantomSceneAgainstGroundTruth) {
  const auto dir = viewer_test::temp_dir("phantom");
  const std::string path = (dir / "phantom.slf").string();
  auto scene = make_phantom_scene();
  BuildOptions o = small_build(4, 4, /*rgba=*/false);
  o.centre.reset();
  o.radius.reset();  // derived from the scene's bounds, as `slf convert` does
  o.alpha = 0.15;    // the paper's "competitive with ray casting" setting
  auto built = build_field(*scene, o, path);
  ASSERT_TRUE(built.ok()) << built.status().to_string();
  auto field = open_field(path, {.threads = 2, .open = {}});
  ASSERT_TRUE(field.ok()) << field.status().to_string();

  Camera cam = small_camera(Projection::kParallel, 30, 10);
  cam.target = field->geometry.centre;
  cam.distance = 3.0 * field->geometry.radius;
  cam.ortho_height = 2.1 * field->geometry.radius;
  RenderOptions ro;
  ro.threads = 2;
  ro.progress = Progress::Mode::kQuiet;
  auto truth_image = render_image(*scene, cam, ro);
  ASSERT_TRUE(truth_image.ok()) << truth_image.status().to_string();
  // Over black, like the viewer's default background (the scene's rgb is premultiplied).
  RgbaImage truth;
  truth.width = truth_image->width;
  truth.height = truth_image->height;
  truth.rgba.resize(size_t(truth.width) * truth.height * 4, 255);
  for (int y = 0; y < truth.height; ++y)
    for (int x = 0; x < truth.width; ++x)
      for (int c = 0; c < 3; ++c)
        truth.rgba[(size_t(y) * truth.width + x) * 4 + c] = to_u8(truth_image->at(x, y, c));
  for (ColourFilter f : {ColourFilter::kNearest, ColourFilter::kInterpolated}) {
    const RgbaImage viewed = render(*field->source, field->geometry, cam, f);
    const double psnr = psnr_rgb(viewed, truth);
    std::printf("phantom, parallel, %s: %.2f dB\n", f == ColourFilter::kInterpolated ? "linear" : "nearest", psnr);
    // Measured with llvmpipe: 24.4 dB nearest, 28.3 dB linear; floors about 2 dB below.
    EXPECT_GT(psnr, f == ColourFilter::kInterpolated ? 26.0 : 22.5);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace slf
