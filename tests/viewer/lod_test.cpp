// Level-of-detail reads (reader/include/slf/lod.h): the premise (a level-(L - m) cell is the
// aligned 2^m block of level-L cells), the codec's block averages (exact means of the decoded
// pixels), the reader's coarse lookups against the full field, and coarse frames.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

#include "converters/field_builder.h"
#include "format/codec/unit_codec.h"
#include "slf/advanced.h"
#include "tests/viewer/viewer_test_util.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"
#include "slf/lod.h"

namespace slf {
namespace {

glm::dvec3 random_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> n;
  glm::dvec3 d;
  do d = {n(rng), n(rng), n(rng)};
  while (glm::dot(d, d) < 1e-6);
  return d;
}

TEST(LevelOfDetail, CoarseCellsAreAlignedBlocksOfFineCells) {
  std::mt19937_64 rng(11);
  for (DirectionalMap map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea})
    for (int level = 1; level <= 6; ++level) {
      auto fine = DirectionalSphere::Create(level, map);
      ASSERT_TRUE(fine.ok());
      for (int m = 1; m <= std::min(3, level); ++m) {
        auto coarse = DirectionalSphere::Create(level - m, map);
        ASSERT_TRUE(coarse.ok());
        for (int i = 0; i < 2000; ++i) {
          const glm::dvec3 d = random_direction(rng);
          const Cell f = fine->locate_unchecked(d), c = coarse->locate_unchecked(d);
          ASSERT_EQ(c.row, f.row >> m) << "level " << level << " m " << m;
          ASSERT_EQ(c.col, f.col >> m) << "level " << level << " m " << m;
        }
      }
    }
}

TEST(LevelOfDetail, BlockAveragesAreTheMeansOfTheDecodedPixels) {
  std::mt19937 rng(5);
  for (bool vq : {false, true}) {
    UnitImage unit{3, std::vector<uint8_t>(size_t(kUnitPixels) * 3)};
    // Smooth mid-range content with noise: nothing the decoder reconstructs is clamped.
    for (int r = 0; r < kUnitSize; ++r)
      for (int c = 0; c < kUnitSize; ++c)
        for (int ch = 0; ch < 3; ++ch)
          unit.pixels[(size_t(r) * kUnitSize + c) * 3 + ch] =
              uint8_t(90 + (r * (ch + 1) + c * 2) % 70 + int(rng() % 9));
    EncodeOptions eo;
    eo.vq = vq;
    eo.alpha = 0.3;
    auto group = encode_group(std::span<const UnitImage>(&unit, 1), eo);
    ASSERT_TRUE(group.ok());
    const auto offsets = serialise_offsets(group->units[0]);
    const UnitView view = make_view(group->units[0], offsets, group->table ? &*group->table : nullptr, 3);
    ASSERT_TRUE(check_unit(view).ok());
    int checked = 0;
    for (int m = 0; m <= 3; ++m) {
      const int b = 1 << m;
      for (int r0 = 0; r0 < kUnitSize; r0 += b)
        for (int c0 = 0; c0 < kUnitSize; c0 += b) {
          int sum[3] = {0, 0, 0};
          bool clamped = false;
          for (int r = r0; r < r0 + b; ++r)
            for (int c = c0; c < c0 + b; ++c) {
              uint8_t px[3];
              decode_pixel(view, r, c, px);
              for (int ch = 0; ch < 3; ++ch) sum[ch] += px[ch], clamped |= px[ch] == 0 || px[ch] == 255;
            }
          if (clamped) continue;
          uint8_t avg[3], other[3];
          decode_block_average(view, r0, c0, m, avg);
          // Any pixel of the block names the same block.
          decode_block_average(view, r0 + b - 1, c0 + b / 2, m, other);
          for (int ch = 0; ch < 3; ++ch) {
            ASSERT_EQ(sum[ch] % (b * b), 0) << "finer details cancel exactly";
            ASSERT_EQ(int(avg[ch]), sum[ch] / (b * b)) << "m " << m << " vq " << vq;
            ASSERT_EQ(avg[ch], other[ch]);
          }
          ++checked;
        }
    }
    EXPECT_GT(checked, 16384 + 4096 + 1024 + 256 - 100);
  }
}

class LevelOfDetailField : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(viewer_test::temp_dir("lod"));
    path_ = new std::string((*dir_ / "inner.slf").string());
    InnerSphereSource source;
    BuildOptions o;
    o.positional_level = 3;
    o.directional_level = 4;
    o.centre = glm::dvec3(0.0);
    o.radius = 1.0;
    o.rgba = true;
    o.alpha = 0.5;
    o.threads = 2;
    o.progress = Progress::Mode::kQuiet;
    auto built = build_field(source, o, *path_);
    ASSERT_TRUE(built.ok()) << built.status().to_string();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete path_;
  }
  static std::filesystem::path* dir_;
  static std::string* path_;
};
std::filesystem::path* LevelOfDetailField::dir_ = nullptr;
std::string* LevelOfDetailField::path_ = nullptr;

TEST_F(LevelOfDetailField, CoarseSamplesAreBlockMeansAndLevelZeroIsTheField) {
  auto field = Field::Open(*path_);
  ASSERT_TRUE(field.ok()) << field.status().to_string();
  const DirectionalSphere& fine = slf::advanced::directional_sphere(**field);
  ASSERT_EQ(fine.level(), 4);
  EXPECT_FALSE(FieldLevelOfDetail::Create(**field, -1).ok());
  const auto too_far = FieldLevelOfDetail::Create(**field, 4);
  ASSERT_FALSE(too_far.ok());
  EXPECT_NE(too_far.status().message().find("0..3"), std::string::npos) << too_far.status().message();

  std::mt19937_64 rng(3);
  auto full = FieldLevelOfDetail::Create(**field, 0);
  ASSERT_TRUE(full.ok());
  for (int i = 0; i < 300; ++i) {
    const uint64_t v = rng() % (*field)->vertex_count();
    const glm::dvec3 d = random_direction(rng);
    for (Filter f : {Filter::kNearest, Filter::kInterpolated})
      ASSERT_EQ(*full->lookup(v, d, f), *(*field)->lookup(v, d, f));
  }
  for (int m = 1; m <= 3; ++m) {
    auto lod = FieldLevelOfDetail::Create(**field, m);
    ASSERT_TRUE(lod.ok());
    EXPECT_EQ(lod->level(), 4 - m);
    const int b = 1 << m;
    int exact = 0, compared = 0;
    for (uint64_t v = 0; v < (*field)->vertex_count(); v += 7)
      for (int r = 0; r < lod->directional_sphere().height(); ++r)
        for (int c = 0; c < lod->directional_sphere().width(); ++c) {
          auto coarse = lod->sample(v, {r, c});
          ASSERT_TRUE(coarse.ok());
          ++compared;
          bool same = true;
          for (int ch = 0; ch < 4; ++ch) {
            int sum = 0;
            bool low = false, high = false;
            for (int y = r * b; y < (r + 1) * b; ++y)
              for (int x = c * b; x < (c + 1) * b; ++x) {
                const int s = (*(*field)->sample(v, {y, x}))[size_t(ch)];
                sum += s, low |= s == 0, high |= s == 255;
              }
            // The block average is the mean of the unclamped pixels: exact when none is clamped;
            // clamping at 0 only raises the decoded mean, at 255 only lowers it.
            const double mean = double(sum) / (b * b), got = (*coarse)[size_t(ch)];
            if (!low && !high) {
              ASSERT_EQ(got, mean) << "m " << m << " v " << v << " ch " << ch;
            } else if (!high) {
              ASSERT_LE(got, std::ceil(mean)) << "m " << m << " v " << v;
            } else if (!low) {
              ASSERT_GE(got, std::floor(mean)) << "m " << m << " v " << v;
            }
            same &= got == mean;
          }
          exact += same;
        }
    EXPECT_GT(exact, compared / 4) << "m " << m;
    // A direction's coarse nearest sample is the one of the cell that contains it.
    for (int i = 0; i < 200; ++i) {
      const uint64_t v = rng() % (*field)->vertex_count();
      const glm::dvec3 d = random_direction(rng);
      EXPECT_EQ(*lod->lookup(v, d), *lod->sample(v, lod->directional_sphere().locate_unchecked(d)));
      auto interpolated = lod->lookup(v, d, Filter::kInterpolated);
      ASSERT_TRUE(interpolated.ok());
    }
    EXPECT_FALSE(lod->lookup((*field)->vertex_count(), {0, 0, 1}).ok());
    EXPECT_FALSE(lod->lookup(0, {0, 0, 0}).ok());
    EXPECT_FALSE(lod->sample(0, {0, lod->directional_sphere().width()}).ok());
  }
}

TEST_F(LevelOfDetailField, CoarserFramesDepartFurtherFromTheFullOne) {
  auto loaded = open_field(*path_, {.threads = 2, .open = {}});
  ASSERT_TRUE(loaded.ok());
  auto* source = static_cast<ReaderColourSource*>(loaded->source.get());
  EXPECT_EQ(source->max_level_of_detail(), 3);
  EXPECT_FALSE(source->set_level_of_detail(4).ok());
  auto renderer = FieldRenderer::Create(loaded->geometry, source);
  ASSERT_TRUE(renderer.ok());
  HybridView view(&viewer_test::backend(), &*renderer, {});
  const Camera camera = viewer_test::small_camera(Projection::kPerspective);
  std::vector<RgbaImage> frames;
  for (int m = 0; m <= 3; ++m) {
    ASSERT_TRUE(source->set_level_of_detail(m).ok());
    EXPECT_EQ(source->level_of_detail(), m);
    ViewOptions options;
    options.filter = ColourFilter::kInterpolated;
    ASSERT_TRUE(view.render(camera, options).ok());
    frames.push_back(*view.image());
  }
  double previous = std::numeric_limits<double>::infinity();
  for (int m = 1; m <= 3; ++m) {
    const double psnr = psnr_rgb(frames[size_t(m)], frames[0]);
    std::printf("LOD %d vs full: %.2f dB\n", m, psnr);
    EXPECT_LT(psnr, previous) << "m " << m;
    EXPECT_GT(psnr, 15.0) << "still the same picture, m " << m;
    previous = psnr;
  }
}

}  // namespace
}  // namespace slf
