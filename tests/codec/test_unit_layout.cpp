#include "format/codec/unit_layout.h"

#include <gtest/gtest.h>

#include <set>
#include <tuple>
#include <vector>

namespace slf {
namespace {

TEST(UnitLayout, PaperLevels) {
  auto l4 = UnitLayout::Create(4, 65538);
  ASSERT_TRUE(l4.ok());
  EXPECT_EQ(l4->spheres_per_unit(), 8);
  EXPECT_EQ(l4->spheres_across(), 2);
  EXPECT_EQ(l4->spheres_down(), 4);
  EXPECT_EQ(l4->units_per_sphere(), 1);
  EXPECT_EQ(l4->unit_count(), (65538 + 7) / 8);
  EXPECT_EQ(l4->default_group_size(), 8);
  // Vertex 11 = unit 1, slot 3: second row of slots, right column.
  const auto at = l4->locate(11, 5, 7);
  EXPECT_EQ(at.unit, 1);
  EXPECT_EQ(at.row, 32 + 5);
  EXPECT_EQ(at.col, 64 + 7);

  auto l5 = UnitLayout::Create(5, 32770);
  ASSERT_TRUE(l5.ok());
  EXPECT_EQ(l5->spheres_per_unit(), 2);
  EXPECT_EQ(l5->spheres_across(), 1);
  EXPECT_EQ(l5->spheres_down(), 2);
  EXPECT_EQ(l5->unit_count(), 16385);
  EXPECT_EQ(l5->default_group_size(), 4);
  EXPECT_EQ(l5->locate(3, 63, 127).row, 127);
}

TEST(UnitLayout, EveryTexelHasExactlyOnePlaceAtEveryLevel) {
  for (int level = 0; level <= 8; ++level) {
    const int64_t vertices = level <= 5 ? 37 : 3;
    auto l = UnitLayout::Create(level, vertices);
    ASSERT_TRUE(l.ok());
    EXPECT_EQ(int64_t(l->spheres_per_unit()) * l->units_per_sphere() * kUnitPixels >=
                  l->sphere_width() * int64_t(l->sphere_height()),
              true);
    std::set<std::tuple<int64_t, int, int>> seen;
    for (int64_t v = 0; v < vertices; ++v)
      for (int r = 0; r < l->sphere_height(); r += (level >= 6 ? 7 : 1))
        for (int c = 0; c < l->sphere_width(); c += (level >= 6 ? 5 : 1)) {
          const auto at = l->locate(v, r, c);
          ASSERT_GE(at.unit, 0);
          ASSERT_LT(at.unit, l->unit_count());
          ASSERT_TRUE(at.row >= 0 && at.row < kUnitSize && at.col >= 0 && at.col < kUnitSize);
          ASSERT_TRUE(seen.insert({at.unit, at.row, at.col}).second) << "level " << level;
          ASSERT_GE(v, l->first_vertex(at.unit));
          ASSERT_LT(v, l->first_vertex(at.unit) + l->vertices_in_unit(at.unit));
        }
  }
}

TEST(UnitLayout, GatherAndScatterRoundTripWithZeroPadding) {
  for (int level : {0, 3, 4, 5, 6, 7}) {
    const int64_t vertices = level <= 5 ? 11 : 2;
    auto l = UnitLayout::Create(level, vertices);
    ASSERT_TRUE(l.ok());
    const size_t sphere_bytes = size_t(l->sphere_width()) * l->sphere_height() * 3;
    std::vector<std::vector<uint8_t>> spheres(static_cast<size_t>(vertices), std::vector<uint8_t>(sphere_bytes));
    for (size_t v = 0; v < spheres.size(); ++v)
      for (size_t i = 0; i < sphere_bytes; ++i) spheres[v][i] = uint8_t(1 + (v * 31 + i * 7) % 250);
    std::vector<std::vector<uint8_t>> back(spheres.size(), std::vector<uint8_t>(sphere_bytes, 0));
    for (int64_t u = 0; u < l->unit_count(); ++u) {
      auto img = l->gather_unit(u, 3, [&](int64_t v) { return spheres[size_t(v)].data(); });
      ASSERT_TRUE(img.ok()) << img.status().to_string();
      // Count padding: texels belonging to no vertex are zero.
      size_t zeros = 0;
      for (uint8_t b : img->pixels) zeros += b == 0;
      const size_t used = size_t(l->vertices_in_unit(u)) * std::min<size_t>(sphere_bytes, size_t(kUnitPixels) * 3);
      EXPECT_EQ(zeros, img->pixels.size() - used) << "level " << level << " unit " << u;
      ASSERT_TRUE(l->scatter_unit(u, 3, img->pixels.data(), [&](int64_t v) { return back[size_t(v)].data(); }).ok());
    }
    EXPECT_EQ(back, spheres) << "level " << level;
  }
}

TEST(UnitLayout, RejectsBadArguments) {
  EXPECT_FALSE(UnitLayout::Create(-1, 10).ok());
  EXPECT_FALSE(UnitLayout::Create(9, 10).ok());
  EXPECT_FALSE(UnitLayout::Create(4, 0).ok());
  EXPECT_FALSE(UnitLayout::Create(4, int64_t(1) << 41).ok());
  auto l = UnitLayout::Create(4, 9);
  ASSERT_TRUE(l.ok());
  EXPECT_EQ(l->unit_count(), 2);
  EXPECT_EQ(l->vertices_in_unit(1), 1);
  EXPECT_FALSE(l->gather_unit(2, 3, [](int64_t) { return nullptr; }).ok());
  EXPECT_FALSE(l->gather_unit(0, 5, [](int64_t) { return nullptr; }).ok());
  EXPECT_FALSE(l->gather_unit(0, 3, [](int64_t) -> const uint8_t* { return nullptr; }).ok());
}

}  // namespace
}  // namespace slf
