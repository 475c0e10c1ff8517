// The OSMesa backend: rows come out top first, depth is shared across draws, premultiplied
// "over" with discard of alpha 0, and malformed draws are refused.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "tests/viewer/viewer_test_util.h"

namespace slf {
namespace {

using viewer_test::backend;

FrameSetup unit_frame(int w, int h) {
  FrameSetup s;
  s.width = w;
  s.height = h;
  // Identity view; the box maps x, y in [-1, 1] to the frame, z in [-1, 1] (eye looks at -z).
  s.projection = glm::ortho(-1.0, 1.0, -1.0, 1.0, -1.0, 1.0);
  s.background = {0.f, 0.f, 0.f, 1.f};
  return s;
}

struct Quad {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices{0, 1, 2, 0, 2, 3};
  std::vector<uint8_t> rgba;
  Quad(float x0, float y0, float x1, float y1, float z, std::array<uint8_t, 4> c) {
    positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
    for (int i = 0; i < 4; ++i) rgba.insert(rgba.end(), c.begin(), c.end());
  }
  ColouredMeshView view() const { return {positions, indices, rgba}; }
};

const uint8_t* pixel(const RgbaImage& image, int x, int y) {
  return &image.rgba[(size_t(y) * image.width + x) * 4];
}

TEST(OsMesaBackend, DescribesItselfAndReadsTopRowFirst) {
  RenderBackend& b = backend();
  EXPECT_NE(b.description().find("OSMesa"), std::string::npos) << b.description();
  ASSERT_TRUE(b.begin_frame(unit_frame(8, 4)).ok());
  // Upper half of the world (y > 0) in red: with row 0 at the top it fills rows 0 and 1.
  Quad top(-1, 0, 1, 1, 0, {255, 0, 0, 255});
  ASSERT_TRUE(b.draw_coloured_mesh(top.view(), {}).ok());
  ASSERT_TRUE(b.finish().ok());
  auto image = b.read_rgba();
  ASSERT_TRUE(image.ok());
  ASSERT_EQ(image->width, 8);
  ASSERT_EQ(image->height, 4);
  EXPECT_EQ(pixel(*image, 3, 0)[0], 255);
  EXPECT_EQ(pixel(*image, 3, 1)[0], 255);
  EXPECT_EQ(pixel(*image, 3, 2)[0], 0);
  EXPECT_EQ(pixel(*image, 3, 3)[0], 0);
  EXPECT_EQ(pixel(*image, 3, 3)[3], 255);  // background alpha
}

TEST(OsMesaBackend, DepthIsSharedAcrossDrawsWhateverTheOrder) {
  RenderBackend& b = backend();
  // glm::ortho with near -1, far 1: larger z is nearer the eye.
  Quad near_quad(-1, -1, 1, 1, 0.5f, {0, 255, 0, 255});
  Quad far_quad(-1, -1, 1, 1, -0.5f, {0, 0, 255, 255});
  for (int order = 0; order < 2; ++order) {
    ASSERT_TRUE(b.begin_frame(unit_frame(4, 4)).ok());
    const Quad& first = order == 0 ? near_quad : far_quad;
    const Quad& second = order == 0 ? far_quad : near_quad;
    ASSERT_TRUE(b.draw_coloured_mesh(first.view(), {}).ok());
    ASSERT_TRUE(b.draw_coloured_mesh(second.view(), {}).ok());
    ASSERT_TRUE(b.finish().ok());
    auto image = b.read_rgba();
    ASSERT_TRUE(image.ok());
    EXPECT_EQ(pixel(*image, 1, 1)[1], 255) << "order " << order;
    EXPECT_EQ(pixel(*image, 1, 1)[2], 0) << "order " << order;
  }
}

TEST(OsMesaBackend, PremultipliedOverBlendsAndDiscardsUncovered) {
  RenderBackend& b = backend();
  FrameSetup setup = unit_frame(4, 4);
  setup.background = {0.f, 0.f, 1.f, 1.f};
  ASSERT_TRUE(b.begin_frame(setup).ok());
  // Half-covered red, premultiplied: (128, 0, 0, 128) over blue -> (128, 0, 127).
  Quad half(-1, -1, 0, 1, 0.5f, {128, 0, 0, 128});
  // Uncovered (alpha 0) in front of everything: must leave no colour and no depth.
  Quad clear(-1, -1, 1, 1, 0.9f, {0, 0, 0, 0});
  Quad behind(0, -1, 1, 1, -0.5f, {0, 255, 0, 255});
  DrawOptions over;
  over.compositing = Compositing::kPremultipliedOver;
  ASSERT_TRUE(b.draw_coloured_mesh(half.view(), over).ok());
  ASSERT_TRUE(b.draw_coloured_mesh(clear.view(), over).ok());
  ASSERT_TRUE(b.draw_coloured_mesh(behind.view(), {}).ok());
  ASSERT_TRUE(b.finish().ok());
  auto image = b.read_rgba();
  ASSERT_TRUE(image.ok());
  const uint8_t* left = pixel(*image, 0, 2);
  EXPECT_NEAR(left[0], 128, 1);
  EXPECT_EQ(left[1], 0);
  EXPECT_NEAR(left[2], 127, 1);
  EXPECT_EQ(left[3], 255);
  const uint8_t* right = pixel(*image, 3, 2);
  EXPECT_EQ(right[1], 255) << "the alpha-0 quad must not have written depth";
}

TEST(OsMesaBackend, OpaqueDrawsWriteAlphaOne) {
  RenderBackend& b = backend();
  FrameSetup setup = unit_frame(2, 2);
  setup.background = {0.f, 0.f, 0.f, 0.f};
  ASSERT_TRUE(b.begin_frame(setup).ok());
  Quad q(-1, -1, 1, 1, 0, {10, 20, 30, 7});
  ASSERT_TRUE(b.draw_coloured_mesh(q.view(), {}).ok());
  ASSERT_TRUE(b.finish().ok());
  auto image = b.read_rgba();
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(pixel(*image, 0, 0)[3], 255);
  EXPECT_EQ(pixel(*image, 0, 0)[2], 30);
}

TEST(OsMesaBackend, BackFaceCullingFollowsWinding) {
  RenderBackend& b = backend();
  Quad q(-1, -1, 1, 1, 0, {255, 255, 255, 255});
  q.indices = {0, 2, 1, 0, 3, 2};  // clockwise as seen
  DrawOptions cull;
  cull.cull_back_faces = true;
  ASSERT_TRUE(b.begin_frame(unit_frame(2, 2)).ok());
  ASSERT_TRUE(b.draw_coloured_mesh(q.view(), cull).ok());
  ASSERT_TRUE(b.finish().ok());
  auto image = b.read_rgba();
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(pixel(*image, 0, 0)[0], 0);
}

TEST(OsMesaBackend, RefusesMalformedDrawsAndSizes) {
  RenderBackend& b = backend();
  EXPECT_FALSE(b.begin_frame(unit_frame(0, 4)).ok());
  EXPECT_FALSE(b.begin_frame(unit_frame(4, kMaxFrameSide + 1)).ok());
  ASSERT_TRUE(b.begin_frame(unit_frame(2, 2)).ok());
  Quad q(-1, -1, 1, 1, 0, {1, 2, 3, 255});
  Quad bad_index = q;
  bad_index.indices[4] = 4;
  EXPECT_EQ(b.draw_coloured_mesh(bad_index.view(), {}).code(), ErrorCode::kInvalidArgument);
  Quad bad_count = q;
  bad_count.indices.pop_back();
  EXPECT_EQ(b.draw_coloured_mesh(bad_count.view(), {}).code(), ErrorCode::kInvalidArgument);
  Quad bad_colours = q;
  bad_colours.rgba.pop_back();
  EXPECT_EQ(b.draw_coloured_mesh(bad_colours.view(), {}).code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(b.finish().ok());
}

}  // namespace
}  // namespace slf
