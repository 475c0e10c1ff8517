// The cube the scene writes, read back by the converters' .lid loader and sampled by their
// slab source, shows what the scene shows: the two areas agree on every convention.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "converters/lightpack.h"
#include "converters/slab_source.h"
#include "scene/scene.h"

namespace slf {
namespace {

TEST(CubeRoundTrip, SlabSourceReproducesTheScene) {
  const auto dir = std::filesystem::temp_directory_path() / ("slf_scene_cube_rt_" + std::to_string(::getpid()));
  auto scene = make_phantom_scene();
  CubeOptions co;
  co.samples_uv = 6;
  co.samples_st = 48;
  co.extension = "exr";
  co.render.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(render_cube(*scene, co, dir.string()).ok());
  auto pack = load_lid((dir / "cube.lid").string());
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  ASSERT_EQ(pack->slabs.size(), 6u);
  auto source = SlabSource::Create(std::make_shared<const LightPack>(std::move(pack).value()));
  ASSERT_TRUE(source.ok()) << source.status().to_string();
  for (double azimuth : {0.0, 37.0, 135.0}) {
    Camera cam;
    cam.width = cam.height = 48;
    cam.azimuth_deg = azimuth;
    cam.elevation_deg = 20;
    RenderOptions ro;
    ro.progress = Progress::Mode::kQuiet;
    auto truth = render_image(*scene, cam, ro);
    auto from_slabs = render_image(**source, cam, ro);
    ASSERT_TRUE(truth.ok() && from_slabs.ok());
    double se = 0.0;
    size_t n = 0;
    for (size_t i = 0; i < truth->data.size(); ++i) {
      if (i % 4 == 3) continue;  // colour only
      const double d = truth->data[i] - from_slabs->data[i];
      se += d * d;
      ++n;
    }
    const double psnr = 10.0 * std::log10(1.0 / std::max(se / double(n), 1e-12));
    // 6 x 6 cameras blur by parallax (about 24-33 dB); a mirrored or rotated face
    // convention would give under 16 dB.
    EXPECT_GT(psnr, 21.0) << "azimuth " << azimuth;
    RecordProperty("psnr_az" + std::to_string(int(azimuth)), std::to_string(psnr));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace slf
