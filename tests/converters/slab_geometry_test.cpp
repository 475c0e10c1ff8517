// Slab geometry: rays <-> (u, v, s, t), orientation, planes at infinity and hard rays.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <glm/geometric.hpp>

#include "converters/slab_geometry.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::quad;

SlabDescription slab(const SlabQuad& uv, const SlabQuad& st) {
  SlabDescription d;
  d.uv = uv;
  d.st = st;
  d.nu = d.nv = 4;
  d.ns = d.nt = 16;
  return d;
}

SlabDescription frontal() {
  return slab(quad({-10, -10, 10}, {10, -10, 10}, {10, 10, 10}, {-10, 10, 10}),
              quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}));
}

TEST(SlabGeometry, SampleRaysIntersectBackToTheirCoordinates) {
  auto g = SlabGeometry::Create(frontal(), {});
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0, 1);
  for (int i = 0; i < 1000; ++i) {
    double u = uni(rng), v = uni(rng), s = uni(rng), t = uni(rng);
    Ray r = g->ray(u, v, s, t);
    SlabHit h;
    ASSERT_TRUE(g->intersect(r, &h));
    EXPECT_NEAR(h.u, u, 1e-12);
    EXPECT_NEAR(h.v, v, 1e-12);
    EXPECT_NEAR(h.s, s, 1e-12);
    EXPECT_NEAR(h.t, t, 1e-12);
    // Any point on the line gives the same coordinates.
    Ray moved{r.origin + r.direction * (uni(rng) * 20 - 20), r.direction * 3.0};
    ASSERT_TRUE(g->intersect(moved, &h));
    EXPECT_NEAR(h.s, s, 1e-9);
    // Past the st plane the slab no longer answers.
    EXPECT_FALSE(g->intersect(Ray{r.origin + r.direction * 30.0, r.direction}, &h));
    // The opposite ray is not one the slab recorded.
    Ray back{r.origin, -r.direction};
    EXPECT_FALSE(g->intersect(back, &h));
  }
}

TEST(SlabGeometry, CornersEdgesAndSampleConventions) {
  auto g = SlabGeometry::Create(frontal(), {});
  Ray corner = g->ray(0, 0, 1, 1);
  EXPECT_NEAR(glm::length(corner.origin - glm::dvec3(-10, -10, 10)), 0, 1e-12);
  SlabHit h;
  ASSERT_TRUE(g->intersect(corner, &h));
  EXPECT_EQ(h.u, 0.0);
  EXPECT_EQ(h.t, 1.0);
  // Default: uv samples on the edges, st samples at pixel centres.
  EXPECT_DOUBLE_EQ(g->uv_position(3, 4), 1.0);
  EXPECT_DOUBLE_EQ(g->st_position(0, 16), 0.5 / 16);
  EXPECT_DOUBLE_EQ(g->st_index(0.5 / 16, 16), 0.0);
  SlabConventions other;
  other.uv = UvSampling::kCellCentres;
  other.st = StSampling::kEdges;
  auto g2 = SlabGeometry::Create(frontal(), other);
  EXPECT_DOUBLE_EQ(g2->uv_position(0, 4), 0.125);
  EXPECT_DOUBLE_EQ(g2->st_position(15, 16), 1.0);
  EXPECT_DOUBLE_EQ(g2->uv_index(0.125, 4), 0.0);
}

TEST(SlabGeometry, HardRaysNeverProduceNaN) {
  auto g = SlabGeometry::Create(frontal(), {});
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  const double tiny = std::numeric_limits<double>::denorm_min();
  SlabHit h;
  // Parallel to both planes.
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 5}, {1, 0, 0}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 5}, {1, 1e-300, 0}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 5}, {0, 0, 0}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 5}, {nan, 0, -1}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{inf, 0, 5}, {0, 0, -1}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 5}, {0, 0, -inf}}, &h));
  // Denormal, unnormalised direction straight down the axis: seen, at the centre.
  ASSERT_TRUE(g->intersect(Ray{{0, 0, 5}, {0, 0, -tiny}}, &h));
  EXPECT_DOUBLE_EQ(h.s, 0.5);
  EXPECT_DOUBLE_EQ(h.u, 0.5);
  // Huge but finite numbers.
  EXPECT_FALSE(g->intersect(Ray{{1e300, 1e300, 5}, {-1, -1, -1e-300}}, &h));
  // Grazing rays just outside the quads.
  EXPECT_FALSE(g->intersect(Ray{{-10.001, 0, 10}, {0.9, 0, -10}}, &h));
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 20000; ++i) {
    Ray r{{n(rng) * 5, n(rng) * 5, n(rng) * 5}, {n(rng), n(rng), n(rng) * 1e-3}};
    if (g->intersect(r, &h)) {
      for (double x : {h.u, h.v, h.s, h.t, h.alignment}) ASSERT_TRUE(std::isfinite(x));
      for (double x : {h.u, h.v, h.s, h.t}) ASSERT_TRUE(x >= 0 && x <= 1);
    }
  }
}

TEST(SlabGeometry, UvAtInfinityIsOrthographic) {
  // Cameras infinitely far along +(x, y, 1): rays travel along -(x, y, 1).
  auto g = SlabGeometry::Create(slab(quad({-0.5, -0.5, 1}, {0.5, -0.5, 1}, {0.5, 0.5, 1}, {-0.5, 0.5, 1}, 0),
                                     quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0})),
                                {});
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  Ray r = g->ray(0.5, 0.5, 0.25, 0.75);
  EXPECT_NEAR(glm::length(r.direction - glm::dvec3(0, 0, -1)), 0, 1e-12);
  // All rays of one (u, v) are parallel.
  Ray r2 = g->ray(0.5, 0.5, 0.9, 0.1);
  EXPECT_NEAR(glm::length(r.direction - r2.direction), 0, 1e-12);
  SlabHit h;
  ASSERT_TRUE(g->intersect(Ray{{0.2, 0.3, 7}, {0, 0, -1}}, &h));
  EXPECT_NEAR(h.u, 0.5, 1e-12);
  EXPECT_NEAR(h.s, 0.6, 1e-12);
  EXPECT_FALSE(g->intersect(Ray{{0.2, 0.3, 7}, {0, 0, 1}}, &h));       // the other way
  EXPECT_FALSE(g->intersect(Ray{{0.2, 0.3, 7}, {1, 0, -0.1}}, &h));    // outside the cone
  ASSERT_TRUE(g->intersect(Ray{{0, 0, 0}, {0.5, 0.5, -1}}, &h));       // a cone corner
  EXPECT_NEAR(h.u, 0.0, 1e-12);
  EXPECT_NEAR(h.v, 0.0, 1e-12);
  // The other reading of w = 0 corners flips the rays.
  SlabConventions c;
  c.infinite_uv = InfiniteUv::kViewDirection;
  auto flipped = SlabGeometry::Create(slab(quad({-0.5, -0.5, 1}, {0.5, -0.5, 1}, {0.5, 0.5, 1}, {-0.5, 0.5, 1}, 0),
                                           quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0})),
                                      c);
  EXPECT_TRUE(flipped->intersect(Ray{{0.2, 0.3, -7}, {0, 0, 1}}, &h));
}

TEST(SlabGeometry, StAtInfinityHasAFixedFieldOfView) {
  auto g = SlabGeometry::Create(slab(quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}),
                                     quad({-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}, 0)),
                                {});
  ASSERT_TRUE(g.ok());
  SlabHit h;
  ASSERT_TRUE(g->intersect(Ray{{0.5, 0, -3}, {0, 0, 1}}, &h));
  EXPECT_NEAR(h.u, 0.75, 1e-12);
  EXPECT_NEAR(h.s, 0.5, 1e-12);
  ASSERT_TRUE(g->intersect(Ray{{0, 0, 0}, {1, 1, 1}}, &h));
  EXPECT_NEAR(h.s, 1.0, 1e-12);
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 0}, {1.01, 0, 1}}, &h));
  EXPECT_FALSE(g->intersect(Ray{{0, 0, 0}, {0, 0, -1}}, &h));
  Ray r = g->ray(0, 0, 1, 1);
  EXPECT_NEAR(glm::length(r.direction - glm::normalize(glm::dvec3(1, 1, 1))), 0, 1e-12);
}

TEST(SlabGeometry, ProjectiveQuadsMapConsistently) {
  // A trapezoid st quad: the texture map is projective, not affine.
  auto g = SlabGeometry::Create(slab(quad({-10, -10, 10}, {10, -10, 10}, {10, 10, 10}, {-10, 10, 10}),
                                     quad({-1, -1, 0}, {1, -1, 0}, {0.5, 1, 0}, {-0.5, 1, 0})),
                                {});
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  for (double a : {0.0, 0.3, 1.0})
    for (double b : {0.0, 0.6, 1.0}) {
      glm::dvec3 p = g->st().point(a, b);
      double ra, rb;
      ASSERT_TRUE(g->st().coordinates(p, &ra, &rb));
      EXPECT_NEAR(ra, a, 1e-12);
      EXPECT_NEAR(rb, b, 1e-12);
    }
  EXPECT_NEAR(glm::length(g->st().point(1, 1) - glm::dvec3(0.5, 1, 0)), 0, 1e-12);
  // Homogeneous corners with w != 1 name the same points.
  SlabQuad scaled = quad({-2, -2, 0}, {2, -2, 0}, {2, 2, 0}, {-2, 2, 0}, 2);
  auto g2 = SlabGeometry::Create(slab(quad({-10, -10, 10}, {10, -10, 10}, {10, 10, 10}, {-10, 10, 10}), scaled), {});
  ASSERT_TRUE(g2.ok());
  EXPECT_NEAR(glm::length(g2->st().point(1, 1) - glm::dvec3(1, 1, 0)), 0, 1e-12);
}

}  // namespace
}  // namespace slf
