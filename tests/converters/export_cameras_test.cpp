// slf export --only: a field exported into a slab geometry for chosen cameras only. Only
// their images are written, and the PSNR counts only their samples: checked against a PSNR
// summed here from the image files themselves.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <glm/geometric.hpp>

#include "converters/exporters.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "converters/lightpack.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::TempDir;

// A light field: colour from the ray's line (its direction and its point nearest the
// centre), so every camera sees something else and the field can hold it.
glm::vec4 scene_colour(const glm::dvec3& o, const glm::dvec3& d) {
  const glm::dvec3 n = glm::normalize(d), p = o - glm::dot(o, n) * n;
  return {float(0.5 + 0.4 * n.x), float(0.5 + 0.3 * n.y + 0.1 * std::sin(3 * p.x)),
          float(0.5 + 0.3 * n.z + 0.1 * std::cos(2 * p.y)), 1.0f};
}

class ColourSource final : public RadianceSource {
 public:
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
    for (size_t i = 0; i < rays.size(); ++i) {
      const glm::vec4 c = scene_colour(rays[i].origin, rays[i].direction);
      out[i] = RaySample{c.r, c.g, c.b, 1.0f, true, 0};
    }
  }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = glm::dvec3(-1.0);
    hi = glm::dvec3(1.0);
    return true;
  }
};

std::vector<SlabDescription> two_faces(int nu, int nv) {
  std::vector<SlabDescription> g;
  int id = 0;
  for (const char* face : {"+x", "-z"}) {
    SlabDescription d = cube_face_slab(face, id++, glm::dvec3(0.0), 1.0, 4.0, 6.0);
    d.basename = std::string("face") + (face[0] == '+' ? "p" : "n") + face[1];
    d.nu = nu;
    d.nv = nv;
    d.ns = d.nt = 12;
    g.push_back(d);
  }
  return g;
}

// Sum of squared RGB differences between two image files, and the sample count.
void add_image_error(const std::string& a, const std::string& b, double* sum, uint64_t* n) {
  auto x = read_image(a), y = read_image(b);
  ASSERT_TRUE(x.ok()) << x.status().to_string();
  ASSERT_TRUE(y.ok()) << y.status().to_string();
  ASSERT_EQ(x->width, y->width);
  ASSERT_EQ(x->height, y->height);
  for (int j = 0; j < x->height; ++j)
    for (int i = 0; i < x->width; ++i)
      for (int c = 0; c < 3; ++c) {
        const double e = double(x->at(i, j, c)) - double(y->at(i, j, c));
        *sum += e * e;
        ++*n;
      }
}

double psnr(double sum, uint64_t n) { return 10.0 * std::log10(1.0 / (sum / double(n))); }

TEST(ExportCameras, PsnrOverOnlyTheChosenCamerasMatchesTheImageFiles) {
  TempDir dir;
  const std::vector<SlabDescription> geometry = two_faces(4, 3);
  // The "photographs": the source's exact colours, as .lid + 8-bit PNG.
  LightPack photos;
  for (const auto& d : geometry)
    photos.slabs.push_back(testing::synthetic_slab(d, {}, SampleStorage::kU8, scene_colour));
  ASSERT_TRUE(write_lid(dir.file("photos.lid"), photos).ok());
  auto reference = load_lid(dir.file("photos.lid"));
  ASSERT_TRUE(reference.ok()) << reference.status().to_string();

  // A lossy field of the same source, so the export differs from the photographs.
  ColourSource source;
  BuildOptions bo;
  bo.positional_level = 3;
  bo.directional_level = 3;
  bo.alpha = 0.2;
  bo.centre = glm::dvec3(0.0);
  bo.radius = 1.8;
  bo.progress = Progress::Mode::kQuiet;
  ASSERT_TRUE(build_field(source, bo, dir.file("f.slf")).ok());
  auto field = Field::Open(dir.file("f.slf"));
  ASSERT_TRUE(field.ok()) << field.status().to_string();
  FieldSource from_field(**field, Filter::kInterpolated);

  SlabExportOptions options;
  options.cameras.only = {{1, 2}, {3, 0}};
  options.threads = 2;
  CoverageMask covered;
  auto pack = resample_slabs(from_field, geometry, options, &covered);
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  std::filesystem::create_directories(dir.path() / "out");
  ASSERT_TRUE(write_lid_cameras(dir.file("out/out.lid"), *pack, options.cameras).ok());

  // Only the chosen cameras' images, and a .lid of the whole geometry.
  auto written = parse_lid(dir.file("out/out.lid"));
  ASSERT_TRUE(written.ok()) << written.status().to_string();
  ASSERT_EQ(written->size(), 2u);
  EXPECT_EQ((*written)[0].nu, 4);
  EXPECT_EQ((*written)[0].nv, 3);
  int images = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "out")) images += e.path().extension() == ".png";
  EXPECT_EQ(images, 4);

  auto score = score_slabs(*reference, *pack, covered, options.cameras);
  ASSERT_TRUE(score.ok()) << score.status().to_string();
  uint64_t n = 0;
  std::vector<double> slab_sum(geometry.size(), 0.0);
  for (size_t i = 0; i < geometry.size(); ++i)
    for (const auto& c : options.cameras.only) {
      const std::string name = geometry[i].basename + "." + std::to_string(c[0]) + "." + std::to_string(c[1]) + ".png";
      ASSERT_TRUE(std::filesystem::exists(dir.path() / "out" / name)) << name;
      add_image_error(dir.file(name), dir.file("out/" + name), &slab_sum[i], &n);
    }
  const double sum = slab_sum[0] + slab_sum[1];
  ASSERT_EQ(n, uint64_t(2 * 2 * 12 * 12 * 3));
  EXPECT_EQ(score->all.samples, n);
  // Equal but for float rounding: the pack scales 8-bit codes by 1/255, the PNG reader divides.
  EXPECT_NEAR(score->all.psnr, psnr(sum, n), 1e-5);
  for (size_t i = 0; i < geometry.size(); ++i) {
    EXPECT_EQ(score->slab_all[i].samples, n / 2);
    EXPECT_NEAR(score->slab_all[i].psnr, psnr(slab_sum[i], n / 2), 1e-5) << "slab " << i;
  }
  // Every ray of these slabs meets the positional sphere and the source covers them all.
  EXPECT_EQ(score->covered.samples, n);
  EXPECT_NEAR(score->covered.psnr, score->all.psnr, 1e-12);
  EXPECT_GT(score->all.psnr, 20.0);
  EXPECT_TRUE(std::isfinite(score->all.psnr));

  // Without a filter every camera counts: the same as compare_packs over a full export.
  auto full = resample_slabs(from_field, geometry, SlabExportOptions{}, &covered);
  ASSERT_TRUE(full.ok());
  auto all = score_slabs(*reference, *full, covered);
  auto plain = compare_packs(*reference, *full);
  ASSERT_TRUE(all.ok() && plain.ok());
  EXPECT_EQ(all->all.samples, uint64_t(2 * 4 * 3 * 12 * 12 * 3));
  EXPECT_NEAR(all->all.psnr, plain->psnr, 1e-9);
}

TEST(ExportCameras, OutOfRangeCameraNamesTheSlabAndItsGrid) {
  std::vector<SlabDescription> geometry = two_faces(4, 4);
  geometry[1].nu = 3;
  geometry[1].nv = 5;
  CameraFilter cameras;
  cameras.only = {{0, 4}};
  Status st = check_camera_filter(cameras, geometry);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(st.message().find("camera 0,4 is outside slab 0 'facepx' (4 x 4 cameras"), std::string::npos)
      << st.message();
  cameras.only = {{3, 1}};
  st = check_camera_filter(cameras, geometry);
  EXPECT_NE(st.message().find("slab 1 'facenz' (3 x 5 cameras"), std::string::npos) << st.message();
  cameras.only = {{-1, 0}};
  EXPECT_FALSE(check_camera_filter(cameras, geometry).ok());
  cameras.only = {{2, 3}};
  EXPECT_TRUE(check_camera_filter(cameras, geometry).ok());
  // resample_slabs refuses before sampling anything.
  ColourSource source;
  SlabExportOptions options;
  options.cameras.only = {{3, 4}};
  EXPECT_EQ(resample_slabs(source, geometry, options).status().code(), ErrorCode::kInvalidArgument);
}

TEST(ExportCameras, CameraMaskMarksOnlyTheChosenCameras) {
  const std::vector<SlabDescription> geometry = two_faces(4, 3);
  CameraFilter cameras;
  cameras.only = {{2, 1}};
  const CoverageMask m = camera_mask(geometry, cameras);
  ASSERT_EQ(m.size(), 2u);
  for (size_t i = 0; i < m.size(); ++i) {
    const size_t per_camera = 12 * 12;
    ASSERT_EQ(m[i].size(), 4 * 3 * per_camera);
    for (size_t k = 0; k < m[i].size(); ++k) {
      const size_t camera = k / per_camera;  // u * nv + v
      EXPECT_EQ(m[i][k], camera == 2 * 3 + 1 ? 1 : 0);
    }
  }
  EXPECT_TRUE(cameras.selects(2, 1));
  EXPECT_FALSE(cameras.selects(1, 2));
  EXPECT_TRUE(CameraFilter{}.selects(3, 2));
}

}  // namespace
}  // namespace slf
