// Slabs as a RadianceSource against closed-form colours: a textured plane seen through a
// slab, direction-only radiance seen through 4- and 6-slab sets, planes at infinity.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include <glm/geometric.hpp>

#include "converters/slab_source.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::quad;

// A linear texture on the plane z = 0.
glm::vec4 texture(const glm::dvec3& p) { return {float(0.5 + 0.2 * p.x), float(0.5 + 0.15 * p.y), 0.25f, 1.0f}; }
glm::dvec3 on_plane(const glm::dvec3& o, const glm::dvec3& d) { return o + d * (-o.z / d.z); }
// Radiance that depends on direction only.
glm::vec4 sky(const glm::dvec3& d) {
  glm::dvec3 n = glm::normalize(d);
  return {float(0.5 + 0.4 * n.x), float(0.5 + 0.4 * n.y), float(0.5 + 0.4 * n.z), 1.0f};
}

SlabDescription desc(const SlabQuad& uv, const SlabQuad& st, int nuv, int nst, int id = 0) {
  SlabDescription d;
  d.id = id;
  d.basename = std::string("s").append(std::to_string(id));
  d.uv = uv;
  d.st = st;
  d.nu = d.nv = nuv;
  d.ns = d.nt = nst;
  return d;
}

std::unique_ptr<SlabSource> source_of(LightPack pack, SlabSourceOptions o = {}) {
  auto src = SlabSource::Create(std::make_shared<LightPack>(std::move(pack)), o);
  EXPECT_TRUE(src.ok()) << src.status().to_string();
  return std::move(*src);
}

TEST(SlabSource, TexturedPlaneIsReproducedExactly) {
  // st quad on the textured plane: every ray's colour is the texture where it meets z = 0,
  // linear in (s, t) and constant in (u, v), so quadrilinear interpolation is exact.
  SlabDescription d = desc(quad({-4, -4, 6}, {4, -4, 6}, {4, 4, 6}, {-4, 4, 6}),
                           quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}), 5, 32);
  LightPack pack;
  pack.slabs.push_back(testing::synthetic_slab(d, {}, SampleStorage::kF32, [](auto o, auto dir) {
    return texture(on_plane(o, dir));
  }));
  auto src = source_of(std::move(pack));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> in(-1 + 1.0 / 32, 1 - 1.0 / 32), eye(-3.5, 3.5);
  int seen = 0;
  for (int i = 0; i < 2000; ++i) {
    glm::dvec3 target(in(rng), in(rng), 0), from(eye(rng), eye(rng), 6 - 1e-9 * i);
    Ray r{from + (target - from) * 0.3, glm::normalize(target - from)};
    RaySample s = src->sample_one(r);
    ASSERT_TRUE(s.covered);
    ++seen;
    glm::vec4 want = texture(target);
    EXPECT_NEAR(s.r, want.r, 1e-5);
    EXPECT_NEAR(s.g, want.g, 1e-5);
    EXPECT_NEAR(s.b, want.b, 1e-5);
    EXPECT_EQ(s.a, 1.0f);
    EXPECT_EQ(s.source, 0);
  }
  EXPECT_EQ(seen, 2000);
  // Rays the slab does not hold: outside the quads, or the opposite way.
  EXPECT_FALSE(src->sample_one(Ray{{0, 0, 6}, {0, 0, 1}}).covered);
  EXPECT_FALSE(src->sample_one(Ray{{30, 0, 6}, {0, 0, -1}}).covered);
  EXPECT_FALSE(src->sample_one(Ray{{0, 0, 3}, {1, 0, 0}}).covered);
}

TEST(SlabSource, NearestPicksOneSample) {
  SlabDescription d = desc(quad({-4, -4, 6}, {4, -4, 6}, {4, 4, 6}, {-4, 4, 6}),
                           quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}), 3, 4);
  LightPack pack;
  pack.slabs.push_back(testing::synthetic_slab(d, {}, SampleStorage::kU8, [](auto o, auto dir) {
    return texture(on_plane(o, dir));
  }));
  SlabSourceOptions o;
  o.filter = SlabFilter::kNearest;
  auto src = source_of(std::move(pack), o);
  // Ray from camera (1, 1) (the centre, at (0, 0, 6)) to pixel (0, 3)'s centre.
  glm::dvec3 target(-0.75 + 0.1, 0.75 - 0.1, 0);
  glm::dvec3 from(0, 0, 6);
  RaySample s = src->sample_one(Ray{from, glm::normalize(target - from)});
  ASSERT_TRUE(s.covered);
  EXPECT_FLOAT_EQ(s.r, to_u8(texture({-0.75, 0.75, 0}).r) / 255.0f);
  EXPECT_FLOAT_EQ(s.g, to_u8(texture({-0.75, 0.75, 0}).g) / 255.0f);
}

// Six slabs on the faces of the cube [-1, 1]^3 (a lumigraph), uv planes at distance `dist`.
LightPack cube(int faces, double dist, int nuv, int nst) {
  LightPack pack;
  const glm::dvec3 axes[6] = {{0, 0, 1}, {1, 0, 0}, {0, 0, -1}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  for (int f = 0; f < faces; ++f) {
    glm::dvec3 n = axes[f];
    glm::dvec3 a = std::fabs(n.y) > 0.5 ? glm::dvec3(1, 0, 0) : glm::cross(glm::dvec3(0, 1, 0), n);
    glm::dvec3 b = glm::cross(n, a);
    double w = dist * 1.5;
    SlabQuad uv = quad(n * dist - a * w - b * w, n * dist + a * w - b * w, n * dist + a * w + b * w, n * dist - a * w + b * w);
    SlabQuad st = quad(n - a - b, n + a - b, n + a + b, n - a + b);
    pack.slabs.push_back(testing::synthetic_slab(desc(uv, st, nuv, nst, f), {}, SampleStorage::kF32,
                                                 [](auto, auto dir) { return sky(dir); }));
  }
  return pack;
}

double max_error_through_centre(const SlabSource& src, int* uncovered, std::vector<int>* parts, bool horizontal) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  double worst = 0;
  *uncovered = 0;
  for (int i = 0; i < 3000; ++i) {
    glm::dvec3 d(n(rng), n(rng), n(rng));
    if (horizontal && std::fabs(d.y) > 0.8 * std::max(std::fabs(d.x), std::fabs(d.z))) continue;
    d = glm::normalize(d);
    glm::dvec3 through(n(rng) * 0.05, n(rng) * 0.05, n(rng) * 0.05);
    RaySample s = src.sample_one(Ray{through - d * 2.0, d});
    if (!s.covered) {
      ++*uncovered;
      continue;
    }
    glm::vec4 want = sky(d);
    worst = std::max({worst, double(std::fabs(s.r - want.r)), double(std::fabs(s.g - want.g)),
                      double(std::fabs(s.b - want.b))});
    if (parts) (*parts)[s.source]++;
  }
  return worst;
}

TEST(SlabSource, SixSlabCubeCoversEveryDirection) {
  auto src = source_of(cube(6, 4, 9, 24));
  int uncovered;
  std::vector<int> parts(6, 0);
  double worst = max_error_through_centre(*src, &uncovered, &parts, false);
  EXPECT_EQ(uncovered, 0);
  // Stated tolerance: direction-only radiance, 9x9 cameras, 24x24 pixels: within 0.02.
  EXPECT_LT(worst, 0.02);
  for (int p : parts) EXPECT_GT(p, 200);
  EXPECT_EQ(src->part_names().size(), 6u);
  glm::dvec3 lo, hi;
  ASSERT_TRUE(src->bounds(lo, hi));
  EXPECT_EQ(lo, glm::dvec3(-1));
  EXPECT_EQ(hi, glm::dvec3(1));
}

TEST(SlabSource, FourSlabsCoverTheHorizonOnly) {
  auto src = source_of(cube(4, 4, 9, 24));
  int uncovered;
  double worst = max_error_through_centre(*src, &uncovered, nullptr, true);
  EXPECT_EQ(uncovered, 0);
  EXPECT_LT(worst, 0.02);
  EXPECT_FALSE(src->sample_one(Ray{{0, 3, 0}, {0, -1, 0}}).covered);  // straight down: no slab
}

TEST(SlabSource, WeightedBlendAgreesWithTheClosedForm) {
  SlabSourceOptions o;
  o.blend = SlabBlend::kWeighted;
  auto src = source_of(cube(6, 4, 9, 24), o);
  int uncovered;
  EXPECT_LT(max_error_through_centre(*src, &uncovered, nullptr, false), 0.02);
  EXPECT_EQ(uncovered, 0);
}

TEST(SlabSource, OrthographicSlabSeesThePlane) {
  // uv at infinity: each image is an orthographic view along -(x, y, 1).
  SlabDescription d = desc(quad({-0.3, -0.3, 1}, {0.3, -0.3, 1}, {0.3, 0.3, 1}, {-0.3, 0.3, 1}, 0),
                           quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}), 5, 32);
  LightPack pack;
  pack.slabs.push_back(testing::synthetic_slab(d, {}, SampleStorage::kF32, [](auto o, auto dir) {
    return texture(on_plane(o, dir));
  }));
  auto src = source_of(std::move(pack));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> in(-0.9, 0.9), tilt(-0.25, 0.25);
  for (int i = 0; i < 500; ++i) {
    glm::dvec3 target(in(rng), in(rng), 0), dir = glm::normalize(glm::dvec3(tilt(rng), tilt(rng), -1));
    RaySample s = src->sample_one(Ray{target - dir * 3.0, dir});
    ASSERT_TRUE(s.covered);
    EXPECT_NEAR(s.r, texture(target).r, 1e-5);
    EXPECT_NEAR(s.g, texture(target).g, 1e-5);
  }
}

// The same pack stored in each sample type (the fast fetch has one loop per type), RGB or
// RGBA (8-bit slabs are read 4 bytes a texel: RGBA as stored, RGB from a padded copy).
LightPack restored(const LightPack& pack, SampleStorage storage, SlabFormat format = SlabFormat::kRgb) {
  LightPack out;
  for (const LightSlab& slab : pack.slabs) {
    SlabDescription d = slab.description();
    d.format = format;
    out.slabs.push_back(testing::synthetic_slab(d, {}, storage, [](auto o, auto dir) {
      return glm::vec4(sky(dir).r, texture(on_plane(o, dir)).g, sky(dir).b, 0.5f + 0.25f * float(dir.z));
    }));
  }
  return out;
}

bool same_bits(const RaySample& a, const RaySample& b) {
  return std::memcmp(&a.r, &b.r, 4 * sizeof(float)) == 0 && a.covered == b.covered && a.source == b.source;
}

TEST(SlabSource, FastPathsMatchTheReferenceBitForBit) {
  // Rays as the converter casts them (runs from one origin, unit directions) and odd ones
  // (non-unit, zero, non-finite, -0.0 origins), through cubes and planes at infinity, every
  // storage, filter and blend: sample() and sample_one() must give sample_reference()'s bits.
  LightPack infinite;
  infinite.slabs.push_back(testing::synthetic_slab(
      desc(quad({-0.3, -0.3, 1}, {0.3, -0.3, 1}, {0.3, 0.3, 1}, {-0.3, 0.3, 1}, 0),
           quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}), 5, 16), {}, SampleStorage::kF32,
      [](auto o, auto dir) { return texture(on_plane(o, dir)); }));
  infinite.slabs.push_back(testing::synthetic_slab(
      desc(quad({-4, -4, -6}, {4, -4, -6}, {4, 4, -6}, {-4, 4, -6}),
           quad({-1, -1, 0.5}, {1, -1, 0.5}, {1, 1, 0.5}, {-1, 1, 0.5}, 0), 4, 1, 1), {}, SampleStorage::kF32,
      [](auto, auto dir) { return sky(dir); }));
  std::vector<LightPack> packs;
  for (SampleStorage storage : {SampleStorage::kU8, SampleStorage::kU16, SampleStorage::kF32}) {
    packs.push_back(restored(cube(6, 4, 5, 12), storage));
    packs.push_back(restored(infinite, storage));
  }
  packs.push_back(restored(cube(6, 4, 5, 12), SampleStorage::kU8, SlabFormat::kRgba));
  packs.push_back(restored(infinite, SampleStorage::kU8, SlabFormat::kRgba));
  for (LightPack pack : {restored(cube(6, 4, 5, 12), SampleStorage::kU8), restored(infinite, SampleStorage::kU8)}) {
    // The other sampling conventions (fetch's index arithmetic has both).
    pack.conventions.uv = UvSampling::kEdges;
    pack.conventions.st = StSampling::kEdges;
    packs.push_back(std::move(pack));
  }
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0, 1);
  std::vector<Ray> rays;
  for (int v = 0; v < 40; ++v) {
    // Outside the cube's st faces, inside its camera planes (where the converter's sphere is).
    glm::dvec3 origin = glm::normalize(glm::dvec3(n(rng), n(rng), n(rng))) * 2.5;
    if (v == 1) origin = glm::dvec3(0.0, -0.0, 0.0);
    if (v == 2) origin = glm::dvec3(-0.0, 0.0, -0.0);
    for (int i = 0; i < 300; ++i) {
      glm::dvec3 d = glm::dvec3(n(rng), n(rng), n(rng)) * 0.6 - origin * 0.3;
      rays.push_back(Ray{origin, i % 7 == 0 ? d * 3.5 : glm::normalize(d)});
    }
    rays.push_back(Ray{origin, glm::dvec3(0.0)});
    rays.push_back(Ray{origin, glm::dvec3(0.0, 0.0, std::numeric_limits<double>::infinity())});
    rays.push_back(Ray{glm::dvec3(origin.x, std::numeric_limits<double>::quiet_NaN(), 0.0), glm::dvec3(0, 0, 1)});
    rays.push_back(Ray{origin * 4.0, glm::dvec3(0, 0, -1)});
  }
  // sample_directions(): one set of directions cast from every origin above, with the odd
  // directions and ones halfway between two or three slab axes (equal alignments: the
  // lower slab index must win, as in blend_slabs).
  std::vector<glm::dvec3> directions;
  std::vector<glm::dvec3> origins;
  for (const Ray& r : rays) {
    if (origins.empty() || std::memcmp(&origins.back(), &r.origin, sizeof r.origin) != 0) origins.push_back(r.origin);
    if (directions.size() < 304) directions.push_back(r.direction);
  }
  for (glm::dvec3 d : {glm::dvec3(1, 1, 0), glm::dvec3(-1, 0, 1), glm::dvec3(1, -1, 1), glm::dvec3(0, -1, -1),
                       glm::dvec3(-1, -1, -1)}) {
    for (glm::dvec3 u : {glm::normalize(d), -glm::normalize(d)}) {
      directions.push_back(u);
      // Through the edge or corner of the cube's st faces that the tied slabs share, so
      // that both see the ray.
      glm::dvec3 e;
      for (int k = 0; k < 3; ++k) e[k] = u[k] > 0 ? -1.0 : u[k] < 0 ? 1.0 : 0.2;
      origins.push_back(e - 2.5 * u);
    }
  }
  ASSERT_GE(origins.size(), 80u);
  for (const LightPack& base : packs) {
    for (SlabFilter filter : {SlabFilter::kLinear, SlabFilter::kNearest}) {
      for (SlabBlend blend : {SlabBlend::kMostAligned, SlabBlend::kWeighted})
      for (int budget = 0; budget < 3; ++budget) {  // float texels: every slab, none, the first slab only
        SlabSourceOptions o;
        o.filter = filter;
        o.blend = blend;
        const SlabDescription& first = base.slabs[0].description();
        if (budget == 1) o.float_texel_bytes = 0;
        if (budget == 2) o.float_texel_bytes = size_t(first.nu) * first.nv * first.ns * first.nt * 16;
        auto src = source_of(base, o);
        std::vector<RaySample> batch(rays.size());
        src->sample(rays, batch);
        int covered = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
          const RaySample ref = src->sample_reference(rays[i]);
          covered += ref.covered;
          ASSERT_TRUE(same_bits(batch[i], ref)) << "ray " << i;
          ASSERT_TRUE(same_bits(src->sample_one(rays[i]), ref)) << "ray " << i;
        }
        auto set = src->prepare_directions(directions);
        std::vector<RaySample> fan(directions.size());
        for (const glm::dvec3& origin : origins) {
          src->sample_directions(origin, *set, fan);
          for (size_t i = 0; i < directions.size(); ++i)
            ASSERT_TRUE(same_bits(fan[i], src->sample_reference(Ray{origin, directions[i]}))) << "direction " << i;
        }
        EXPECT_GT(covered, int(rays.size()) / 20);  // the cube: ~1/3, planes at infinity: ~1/13
      }
    }
  }
}

TEST(SlabSource, RejectsBadPacks) {
  EXPECT_FALSE(SlabSource::Create(std::make_shared<LightPack>()).ok());
  SlabSourceOptions o;
  o.tolerance = -1;
  EXPECT_FALSE(SlabSource::Create(std::make_shared<LightPack>(cube(1, 4, 2, 2)), o).ok());
}

}  // namespace
}  // namespace slf
