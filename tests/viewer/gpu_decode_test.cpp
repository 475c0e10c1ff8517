// GPU decoding (viewer/gpu_decoder.h) over OSMesa/llvmpipe against the CPU path: per-vertex
// colours and whole frames, nearest (bit-exact) and interpolated (stated tolerance), over
// several unit placements (directional levels 2, 4, 6), RGB and RGBA, with and without VQ.
#include <gtest/gtest.h>

#include <filesystem>

#include "converters/field_builder.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/gpu_decoder.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"

namespace slf {
namespace {

struct Case {
  int positional_level;
  int directional_level;
  bool rgba;
  bool vq;
};

std::string name(const Case& c) {
  // Appended, not "o" + to_string(...): GCC 12 warns (-Wrestrict) on the inlined insert.
  std::string n = "o";
  n += std::to_string(c.positional_level);
  n += " d";
  n += std::to_string(c.directional_level);
  n += c.rgba ? " rgba" : " rgb";
  n += c.vq ? " vq" : " raw";
  return n;
}

void compare_paths(const Case& c) {
  SCOPED_TRACE(name(c));
  const auto dir = viewer_test::temp_dir("gpu");
  const std::string path = (dir / "inner.slf").string();
  BuildOptions o;
  o.positional_level = c.positional_level;
  o.directional_level = c.directional_level;
  o.centre = glm::dvec3(0.0);
  o.radius = 1.0;
  o.rgba = c.rgba;
  o.vq = c.vq;
  o.alpha = 0.3;
  o.threads = 2;
  o.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(build_field(InnerSphereSource{}, o, path).ok());
  auto loaded = open_field(path, {.threads = 2, .open = {}});
  ASSERT_TRUE(loaded.ok()) << loaded.status().to_string();
  auto cpu = FieldRenderer::Create(loaded->geometry, loaded->source.get());
  auto gpu = FieldRenderer::Create(loaded->geometry, loaded->source.get());
  ASSERT_TRUE(cpu.ok() && gpu.ok());
  RenderBackend& backend = viewer_test::backend();
  const auto& field = static_cast<ReaderColourSource&>(*loaded->source).field();
  auto decoder = GpuFieldDecoder::Create(backend, field, gpu->field_positions());
  ASSERT_TRUE(decoder.ok()) << decoder.status().to_string();
  gpu->set_gpu_decoder(decoder->get());
  HybridView cpu_view(&backend, &*cpu, {}), gpu_view(&backend, &*gpu, {});
  for (Projection p : {Projection::kParallel, Projection::kPerspective})
    for (ColourFilter f : {ColourFilter::kNearest, ColourFilter::kInterpolated})
      for (double azimuth : {30.0, 137.0}) {
        const bool linear = f == ColourFilter::kInterpolated;
        SCOPED_TRACE(std::string(p == Projection::kParallel ? "parallel" : "perspective") +
                     (linear ? " linear" : " nearest") + " azimuth " + std::to_string(azimuth));
        const Camera camera = viewer_test::small_camera(p, azimuth, 25);
        ViewOptions options;
        options.filter = f;
        auto tc = cpu_view.render(camera, options);
        ASSERT_TRUE(tc.ok()) << tc.status().to_string();
        const RgbaImage cpu_image = *cpu_view.image();
        auto& reader = static_cast<ReaderColourSource&>(*loaded->source);
        const uint64_t cpu_lookups = reader.decode_stats().lookups;
        auto tg = gpu_view.render(camera, options);
        ASSERT_TRUE(tg.ok()) << tg.status().to_string();
        EXPECT_EQ(reader.decode_stats().lookups, cpu_lookups) << "the GPU path looks nothing up on the CPU";
        EXPECT_EQ(tg->lookup_seconds, 0.0);
        EXPECT_EQ(tg->looked_up_vertices, tc->looked_up_vertices);
        const RgbaImage gpu_image = *gpu_view.image();
        auto colours = (*decoder)->read_colours();
        ASSERT_TRUE(colours.ok());
        // Per vertex: every vertex of a front triangle.
        int differing = 0, worst = 0;
        for (uint32_t v : cpu->front_indices())
          for (int ch = 0; ch < 4; ++ch) {
            const int d = std::abs(int((*colours)[size_t(v) * 4 + ch]) - int(cpu->vertex_colours()[size_t(v) * 4 + ch]));
            differing += d != 0;
            worst = std::max(worst, d);
          }
        int lit = 0;
        for (uint32_t v : cpu->front_indices())
          lit += ((*colours)[size_t(v) * 4] | (*colours)[size_t(v) * 4 + 1] | (*colours)[size_t(v) * 4 + 2]) != 0;
        EXPECT_GT(lit, int(cpu->front_indices().size() / 10)) << "decoded colours, not an empty buffer";
        std::printf("%s: %d of %zu channel values differ, worst %d\n", linear ? "linear" : "nearest", differing,
                    cpu->front_indices().size() * 4, worst);
        if (!linear) {
          EXPECT_EQ(differing, 0) << "nearest must be bit-exact (worst " << worst << ")";
          EXPECT_EQ(gpu_image.rgba, cpu_image.rgba) << "nearest frames must be identical";
        } else {
          // Float division and rounding in GLSL need not be IEEE: allow one code.
          EXPECT_LE(worst, 1);
          EXPECT_GT(psnr_rgb(gpu_image, cpu_image), 50.0);
        }
      }
  // Levels of detail: the GPU reads the same coarse samples as FieldLevelOfDetail.
  auto& reader = static_cast<ReaderColourSource&>(*loaded->source);
  for (int m = 1; m <= reader.max_level_of_detail(); ++m)
    for (ColourFilter f : {ColourFilter::kNearest, ColourFilter::kInterpolated}) {
      SCOPED_TRACE("level of detail " + std::to_string(m) + (f == ColourFilter::kInterpolated ? " linear" : " nearest"));
      ASSERT_TRUE(reader.set_level_of_detail(m).ok());
      ASSERT_TRUE((*decoder)->set_level_of_detail(m).ok());
      const Camera camera = viewer_test::small_camera(Projection::kPerspective, 75, 15);
      ViewOptions options;
      options.filter = f;
      ASSERT_TRUE(cpu_view.render(camera, options).ok());
      const RgbaImage cpu_image = *cpu_view.image();
      ASSERT_TRUE(gpu_view.render(camera, options).ok());
      const RgbaImage gpu_image = *gpu_view.image();
      auto colours = (*decoder)->read_colours();
      ASSERT_TRUE(colours.ok());
      int worst = 0;
      for (uint32_t v : cpu->front_indices())
        for (int ch = 0; ch < 4; ++ch)
          worst = std::max(worst, std::abs(int((*colours)[size_t(v) * 4 + ch]) -
                                           int(cpu->vertex_colours()[size_t(v) * 4 + ch])));
      if (f == ColourFilter::kNearest) {
        EXPECT_EQ(worst, 0);
        EXPECT_EQ(gpu_image.rgba, cpu_image.rgba);
      } else {
        EXPECT_LE(worst, 1);
      }
    }
  EXPECT_FALSE((*decoder)->set_level_of_detail(reader.max_level_of_detail() + 1).ok());
  decoder->reset();
  std::filesystem::remove_all(dir);
}

TEST(GpuDecoding, MatchesTheCpuPathLevel4RgbaVq) { compare_paths({4, 4, true, true}); }
TEST(GpuDecoding, MatchesTheCpuPathLevel2RgbRaw) { compare_paths({3, 2, false, false}); }
TEST(GpuDecoding, MatchesTheCpuPathLevel6TiledRgbVq) { compare_paths({1, 6, false, true}); }

TEST(GpuDecoding, RefusesMismatchedPositions) {
  const auto dir = viewer_test::temp_dir("gpu_refuse");
  const std::string path = (dir / "inner.slf").string();
  BuildOptions o;
  o.positional_level = 2;
  o.directional_level = 3;
  o.centre = glm::dvec3(0.0);
  o.radius = 1.0;
  o.threads = 2;
  o.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(build_field(InnerSphereSource{}, o, path).ok());
  auto field = Field::Open(path);
  ASSERT_TRUE(field.ok());
  std::vector<glm::dvec3> too_few(3);
  auto made = GpuFieldDecoder::Create(viewer_test::backend(), **field, too_few);
  EXPECT_EQ(made.status().code(), ErrorCode::kInvalidArgument);
  // No positions at all: the units alone (another program's use_with_field); it decodes nothing.
  auto units_only = GpuFieldDecoder::Create(viewer_test::backend(), **field, {});
  ASSERT_TRUE(units_only.ok()) << units_only.status().to_string();
  const uint32_t vertex = 0;
  const Status refused = (*units_only)->decode({&vertex, 1}, true, glm::dvec3(0.0), glm::dvec3(0, 0, -1), ColourFilter::kNearest);
  EXPECT_EQ(refused.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(refused.message().find("without positions"), std::string::npos);
  EXPECT_EQ((*units_only)->read_colours().status().code(), ErrorCode::kInvalidArgument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace slf
