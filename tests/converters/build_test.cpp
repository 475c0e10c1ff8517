// The field builder against closed forms, thread-count independence, shards + merge, and
// the memory bound (a counting allocator in memory_test.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>

#include <glm/geometric.hpp>

#include "converters/exporters.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "converters/slab_geometry.h"
#include "converters/slab_source.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"
#include "format/core/file_io.h"
#include "slf/advanced.h"
#include "slf/field.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

using testing::TempDir;

glm::vec4 sky(const glm::dvec3& d) {
  glm::dvec3 n = glm::normalize(d);
  return {float(0.5 + 0.4 * n.x), float(0.5 + 0.4 * n.y), float(0.5 + 0.4 * n.z), 1.0f};
}

// Radiance that depends on direction only, everywhere.
class SkySource final : public RadianceSource {
 public:
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
    for (size_t i = 0; i < rays.size(); ++i) {
      glm::vec4 c = sky(rays[i].direction);
      out[i] = RaySample{c.r, c.g, c.b, c.a, true, 0};
    }
  }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = glm::dvec3(-1);
    hi = glm::dvec3(1);
    return true;
  }
};

BuildOptions small_options() {
  BuildOptions o;
  o.positional_level = 2;
  o.directional_level = 4;
  o.progress = Progress::Mode::kQuiet;
  o.threads = 2;
  return o;
}

std::vector<uint8_t> file_bytes(const std::string& p) { return std::move(*read_file(p, 1 << 30)); }

struct Errors {
  double max = 0, mean = 0;
};

enum class Expect { kSkip, kSky, kBackground };

// Compares decoded spheres with the closed form over the cells `use(p, omega)` selects.
template <typename Use>
Errors compare(const std::string& path, Use use, glm::vec4 background = glm::vec4(0)) {
  auto field = Field::Open(path);
  EXPECT_TRUE(field.ok()) << field.status().to_string();
  if (!field.ok()) return {1e9, 1e9};
  const auto& dir = slf::advanced::directional_sphere(**field);
  auto verts = (*field)->model_vertices();
  Errors e;
  uint64_t n = 0;
  for (uint64_t v = 0; v < (*field)->vertex_count(); ++v) {
    auto sphere = (*field)->decode_sphere(v);
    EXPECT_TRUE(sphere.ok());
    for (int r = 0; r < dir.height(); ++r)
      for (int c = 0; c < dir.width(); ++c) {
        glm::dvec3 omega = dir.centre(Cell{r, c});
        Expect x = use((*verts)[v], omega);
        if (x == Expect::kSkip) continue;
        glm::vec4 want = x == Expect::kSky ? sky(omega) : background;
        const uint8_t* px = &(*sphere)[(size_t(r) * dir.width() + c) * (*field)->channels()];
        for (int k = 0; k < 3; ++k) {
          double err = std::fabs(px[k] / 255.0 - want[k]);
          e.max = std::max(e.max, err);
          e.mean += err;
          ++n;
        }
      }
  }
  e.mean /= double(std::max<uint64_t>(n, 1));
  return e;
}

Expect everywhere(const glm::dvec3&, const glm::dvec3&) { return Expect::kSky; }

// What a slab cube around [-1, 1]^3 shows along the viewing ray (p, omega): the sky if the
// ray enters the cube ahead of p (unless it grazes the entry face: the uv quads are finite),
// the background if the line misses the cube or the cube lies behind p.
Expect cube_view(const glm::dvec3& p, const glm::dvec3& omega) {
  double t0 = -1e300, t1 = 1e300;
  int axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(omega[k]) < 1e-12) {
      if (std::fabs(p[k]) > 1) return Expect::kBackground;
      continue;
    }
    double a = (-1 - p[k]) / omega[k], b = (1 - p[k]) / omega[k];
    if (a > b) std::swap(a, b);
    if (a > t0) {
      t0 = a;
      axis = k;
    }
    t1 = std::min(t1, b);
  }
  if (t0 > t1 + 1e-6 || t1 < -1e-6) return Expect::kBackground;
  if (t0 > t1 - 1e-3 || t0 < 1e-6 || axis < 0) return Expect::kSkip;  // edges, corners
  return std::fabs(omega[axis]) > 0.35 ? Expect::kSky : Expect::kSkip;
}

TEST(BuildField, DirectionOnlyRadianceMatchesTheClosedForm) {
  TempDir dir;
  SkySource sky_source;
  BuildOptions o = small_options();
  o.vq = false;
  o.alpha = 1.0;  // keep every coefficient: only 8-bit rounding and the Haar's byte storage
  auto report = build_field(sky_source, o, dir.file("exact.slf"));
  ASSERT_TRUE(report.ok()) << report.status().to_string();
  EXPECT_EQ(report->covered, report->rays);
  EXPECT_NEAR(report->radius, std::sqrt(3.0), 1e-12);
  Errors exact = compare(dir.file("exact.slf"), everywhere);
  // Stated tolerance: 3/255 per channel without thresholding or VQ.
  EXPECT_LT(exact.max, 3.0 / 255) << exact.max * 255;

  o = small_options();  // the paper's defaults: VQ, 10 % of coefficients
  ASSERT_TRUE(build_field(sky_source, o, dir.file("coded.slf")).ok());
  Errors coded = compare(dir.file("coded.slf"), everywhere);
  // Stated tolerance with VQ and 10 % of the coefficients: mean error below 0.03.
  EXPECT_LT(coded.mean, 0.03) << coded.mean * 255;
}

std::unique_ptr<SlabSource> sky_cube(int faces) {
  auto pack = std::make_shared<LightPack>();
  const char* names[6] = {"+x", "-x", "+z", "-z", "+y", "-y"};
  for (int f = 0; f < faces; ++f) {
    SlabDescription d = cube_face_slab(names[f], f, glm::dvec3(0.0), 1.0, 4.0, 10.0);
    d.basename = names[f];
    d.nu = d.nv = 17;
    d.ns = d.nt = 24;
    pack->slabs.push_back(testing::synthetic_slab(d, {}, SampleStorage::kF32, [](auto, auto dir) { return sky(dir); }));
  }
  auto src = SlabSource::Create(pack);
  EXPECT_TRUE(src.ok());
  return std::move(*src);
}

TEST(BuildField, SixSlabCubeGivesTheInwardHalfAndBackgroundOutside) {
  TempDir dir;
  auto cube = sky_cube(6);
  BuildOptions o = small_options();
  o.vq = false;
  o.alpha = 1.0;
  auto report = build_field(*cube, o, dir.file("cube.slf"));
  ASSERT_TRUE(report.ok()) << report.status().to_string();
  // The derived sphere holds the st quads' box [-1, 1]^3.
  EXPECT_NEAR(report->radius, std::sqrt(3.0), 1e-12);
  // Covered: the rays that enter the cube ahead of their vertex; every slab contributes.
  EXPECT_GT(report->coverage(), 0.10);
  EXPECT_LT(report->coverage(), 0.5);
  ASSERT_EQ(report->part_covered.size(), 6u);
  for (uint64_t c : report->part_covered) EXPECT_GT(c, report->covered / 10);
  // Stated tolerance: 0.03 + 3/255 (slab interpolation of 17x17 cameras, 24x24 pixels), and
  // the background exactly where no slab sees the ray.
  Errors seen = compare(dir.file("cube.slf"), cube_view);
  EXPECT_LT(seen.max, 0.03 + 3.0 / 255) << seen.max;
}

TEST(BuildField, FourSlabsAndRgbaBackground) {
  TempDir dir;
  auto ring = sky_cube(4);
  BuildOptions o = small_options();
  o.rgba = true;
  o.vq = false;
  o.alpha = 1.0;
  auto report = build_field(*ring, o, dir.file("ring.slf"));
  ASSERT_TRUE(report.ok()) << report.status().to_string();
  auto field = Field::Open(dir.file("ring.slf"));
  ASSERT_TRUE(field.ok());
  EXPECT_EQ((*field)->channels(), 4);
  // Looking straight down at the top vertex: no slab sees it, alpha 0.
  auto verts = (*field)->model_vertices();
  uint64_t top = 0;
  for (uint64_t v = 0; v < verts->size(); ++v)
    if ((*verts)[v].y > (*verts)[top].y) top = v;
  auto down = (*field)->lookup(top, glm::dvec3(0, -1, 0));
  ASSERT_TRUE(down.ok());
  EXPECT_LE((*down)[3], 2);
  // A horizontal inward ray at an equator vertex is covered, alpha 1.
  uint64_t east = 0;
  for (uint64_t v = 0; v < verts->size(); ++v)
    if ((*verts)[v].x > (*verts)[east].x) east = v;
  auto west = (*field)->lookup(east, glm::dvec3(-1, 0, 0));
  ASSERT_TRUE(west.ok());
  EXPECT_GE((*west)[3], 253);
  EXPECT_NEAR((*west)[0], 255 * sky({-1, 0, 0}).r, 6);
}

TEST(BuildField, OutputIsIndependentOfTheThreadCount) {
  TempDir dir;
  auto cube = sky_cube(6);
  std::vector<std::vector<uint8_t>> files;
  for (int threads : {1, 2, 3, 4}) {
    BuildOptions o = small_options();
    o.threads = threads;
    // The window of groups built ahead of the writer: narrower than the threads, and not a
    // multiple of them.
    o.groups_in_flight = threads == 3 ? 1 : threads == 4 ? 3 : 0;
    std::string p = dir.file(std::string("t").append(std::to_string(threads)).append(".slf"));
    auto r = build_field(*cube, o, p);
    ASSERT_TRUE(r.ok()) << r.status().to_string();
    files.push_back(file_bytes(p));
  }
  EXPECT_EQ(files[0], files[1]);
  EXPECT_EQ(files[0], files[2]);
  EXPECT_EQ(files[0], files[3]);
}

TEST(BuildField, ShardsMergeIntoTheOnePassFile) {
  TempDir dir;
  auto cube = sky_cube(6);
  BuildOptions o = small_options();
  o.positional_level = 3;
  o.metadata = {{"source", "sky cube"}};
  auto whole = build_field(*cube, o, dir.file("whole.slf"));
  ASSERT_TRUE(whole.ok()) << whole.status().to_string();
  std::vector<std::string> shards;
  for (int k = 2; k >= 0; --k) {  // any order
    BuildOptions s = o;
    s.shard_index = k;
    s.shard_count = 3;
    s.threads = 1 + k;
    std::string p = dir.file(std::string("part").append(std::to_string(k)).append(".shard"));
    auto r = build_field(*cube, s, p);
    ASSERT_TRUE(r.ok()) << r.status().to_string();
    EXPECT_LT(r->rays, whole->rays);
    shards.push_back(p);
  }
  auto merged = merge_shards(shards, dir.file("merged.slf"));
  ASSERT_TRUE(merged.ok()) << merged.status().to_string();
  EXPECT_EQ(file_bytes(dir.file("merged.slf")), file_bytes(dir.file("whole.slf")));
  EXPECT_EQ(merged->rays, whole->rays);
  EXPECT_EQ(merged->covered, whole->covered);
  EXPECT_EQ(merged->part_covered, whole->part_covered);

  // Missing, duplicated, foreign and damaged shards are refused.
  EXPECT_FALSE(merge_shards({shards[0], shards[1]}, dir.file("m2.slf")).ok());
  EXPECT_FALSE(merge_shards({shards[0], shards[0], shards[1]}, dir.file("m3.slf")).ok());
  BuildOptions other = o;
  other.alpha = 0.2;
  other.shard_index = 0;
  other.shard_count = 3;
  ASSERT_TRUE(build_field(*cube, other, dir.file("foreign.shard")).ok());
  auto foreign = merge_shards({shards[0], shards[1], dir.file("foreign.shard")}, dir.file("m4.slf"));
  EXPECT_FALSE(foreign.ok());
  auto bytes = file_bytes(shards[1]);
  bytes[bytes.size() / 2] ^= 0x40;
  ASSERT_TRUE(write_file_atomic(dir.file("bad.shard"), bytes.data(), bytes.size()).ok());
  auto damaged = merge_shards({shards[0], dir.file("bad.shard"), shards[2]}, dir.file("m5.slf"));
  ASSERT_FALSE(damaged.ok());
  EXPECT_EQ(damaged.status().code(), ErrorCode::kChecksumMismatch) << damaged.status().to_string();
  EXPECT_FALSE(std::filesystem::exists(dir.file("m5.slf")));
  bytes = file_bytes(shards[1]);
  bytes.resize(bytes.size() - 7);
  ASSERT_TRUE(write_file_atomic(dir.file("short.shard"), bytes.data(), bytes.size()).ok());
  EXPECT_FALSE(merge_shards({shards[0], dir.file("short.shard"), shards[2]}, dir.file("m6.slf")).ok());
}

TEST(BuildField, SlabToFieldToSlabRoundTrip) {
  TempDir dir;
  auto cube = sky_cube(6);
  BuildOptions o = small_options();
  o.positional_level = 4;
  o.vq = false;
  o.alpha = 1.0;
  // RGBA: uncovered rays are stored as alpha 0, so the export can tell which slab rays the
  // field saw whole. The RGB values are those of the RGB field (binary alpha, black background).
  o.rgba = true;
  ASSERT_TRUE(build_field(*cube, o, dir.file("rt.slf")).ok());
  auto field = Field::Open(dir.file("rt.slf"));
  ASSERT_TRUE(field.ok());
  FieldSource back(**field, Filter::kInterpolated);
  std::vector<SlabDescription> geometry;
  for (const auto& s : cube->pack().slabs) {
    geometry.push_back(s.description());
    geometry.back().format = SlabFormat::kRgba;
  }
  CoverageMask mask;
  auto pack = resample_slabs(back, geometry, {}, {0, 0, 0, 0}, 2, &mask);
  ASSERT_TRUE(pack.ok()) << pack.status().to_string();
  // The slab rays every one of whose field samples (3 vertices x the directional stencil) was
  // covered come back with alpha 1.
  CoverageMask whole(pack->slabs.size());
  uint64_t whole_rays = 0, rays = 0;
  for (size_t i = 0; i < pack->slabs.size(); ++i) {
    const auto& d = pack->slabs[i].description();
    whole[i].resize(mask[i].size());
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v)
        for (int t = 0; t < d.nt; ++t)
          for (int s = 0; s < d.ns; ++s) {
            const bool w = pack->slabs[i].sample(u, v, s, t, 3) >= 1.0f;
            whole[i][((size_t(u) * d.nv + v) * d.nt + t) * d.ns + s] = w;
            whole_rays += w;
            ++rays;
          }
  }
  auto cmp = compare_packs(cube->pack(), *pack);
  auto inside = compare_packs(cube->pack(), *pack, &mask);
  auto seen = compare_packs(cube->pack(), *pack, &whole);
  ASSERT_TRUE(cmp.ok() && inside.ok() && seen.ok());
  const double whole_fraction = double(whole_rays) / double(rays);
  std::printf("slab -> slf -> slab PSNR %.2f dB over all, %.2f dB covered, %.2f dB over the %.1f %% seen whole\n",
              cmp->psnr, inside->psnr, seen->psnr, 100 * whole_fraction);
  // Where the field saw every sample it blends, only the directional sampling (level 4),
  // 8 bits and the slabs' own interpolation remain: measured 49.0 dB.
  EXPECT_GT(seen->psnr, 45.0);
  // The slabs' uv quads are finite: a ray grazing its face at the edge of the cone a face's
  // cameras see, or a line grazing the cube, has neighbouring field samples that no slab saw
  // (57 % of the slab rays touch one). They are transparent in this RGBA field, and the reader
  // blends straight alpha weighted by alpha, so they add no colour: measured 37.7 dB over all
  // (16.1 dB when their black was blended in; see spec/converters.md 5).
  EXPECT_GT(whole_fraction, 0.40);
  EXPECT_GT(cmp->psnr, 35.0);
  EXPECT_GE(inside->psnr, cmp->psnr);
  EXPECT_LE(inside->samples, cmp->samples);
  // Rays through the middle of each face come back close to the closed form.
  const SlabGeometry g = *SlabGeometry::Create(geometry[0], {});
  Ray r = g.ray(0.5, 0.5, 0.5, 0.5);
  RaySample s;
  back.sample(std::span<const Ray>(&r, 1), std::span<RaySample>(&s, 1));
  EXPECT_TRUE(s.covered);
  EXPECT_NEAR(s.r, sky(r.direction).r, 0.05);
  // Images and meshes out of the field.
  auto img = sphere_image(**field, 3);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->width, 64);
  EXPECT_EQ(img->height, 32);
  auto unit = unit_image(**field, 0);
  ASSERT_TRUE(unit.ok());
  EXPECT_EQ(unit->width, 128);
  EXPECT_FALSE(sphere_image(**field, 1u << 30).ok());
  auto mesh = view_mesh(**field, glm::dvec3(0, 0, -1), Filter::kNearest);
  ASSERT_TRUE(mesh.ok());
  EXPECT_EQ(mesh->positions.size(), (*field)->vertex_count());
  EXPECT_EQ(mesh->colours.size(), (*field)->vertex_count());
  EXPECT_TRUE(write_mesh(dir.file("view.ply"), *mesh).ok());
}

// A uniform half-transparent field written directly (the builder writes straight alpha only).
std::string uniform_field(const TempDir& dir, AlphaMode mode, const std::array<uint8_t, 4>& rgba) {
  FieldDescription d;
  d.positional_level = 1;
  d.directional_level = 1;
  d.vq = false;
  d.channels = 4;
  d.alpha_mode = mode;
  d.vertex_count = uint64_t(positional_vertex_count(d.positional_base, d.positional_level));
  auto layout = UnitLayout::Create(d.directional_level, int64_t(d.vertex_count));
  EXPECT_TRUE(layout.ok());
  d.group_size = layout->default_group_size();
  const std::string path = dir.file(mode == AlphaMode::kStraight ? "straight.slf" : "premultiplied.slf");
  auto writer = FieldWriter::Create(path, d);
  EXPECT_TRUE(writer.ok()) << writer.status().to_string();
  std::vector<uint8_t> sphere(size_t(sphere_samples(d.directional_level)) * 4);
  for (size_t i = 0; i < sphere.size(); ++i) sphere[i] = rgba[i % 4];
  EncodeOptions enc;
  enc.channels = 4;
  enc.alpha = 1.0;
  enc.vq = false;
  for (int64_t u0 = 0; u0 < layout->unit_count(); u0 += d.group_size) {
    std::vector<UnitImage> units;
    for (int64_t u = u0; u < std::min(layout->unit_count(), u0 + d.group_size); ++u)
      units.push_back(*layout->gather_unit(u, 4, [&](int64_t) { return sphere.data(); }));
    auto group = encode_group(units, enc);
    EXPECT_TRUE(group.ok());
    EXPECT_TRUE((*writer)->add_group(*group).ok());
  }
  EXPECT_TRUE((*writer)->finish().ok());
  return path;
}

TEST(FieldSource, ReturnsStraightColourForEitherAlphaMode) {
  TempDir dir;
  // Colour 0.8 at alpha 0.5: stored as 204 straight, 102 premultiplied.
  for (auto [mode, stored] : {std::pair{AlphaMode::kStraight, uint8_t(204)}, std::pair{AlphaMode::kPremultiplied, uint8_t(102)}}) {
    auto field = Field::Open(uniform_field(dir, mode, {stored, stored, stored, 128}));
    ASSERT_TRUE(field.ok()) << field.status().to_string();
    FieldSource source(**field, Filter::kInterpolated);
    Ray r{glm::dvec3(3, 0.2, 0.1), glm::dvec3(-1, 0, 0)};
    RaySample s;
    source.sample(std::span<const Ray>(&r, 1), std::span<RaySample>(&s, 1));
    EXPECT_TRUE(s.covered);
    EXPECT_NEAR(s.r, 0.8, 3.0 / 255) << int(mode);
    EXPECT_NEAR(s.a, 128 / 255.0, 1.0 / 255);
  }
  // Alpha 0 everywhere: nothing covered.
  auto empty = Field::Open(uniform_field(dir, AlphaMode::kStraight, {0, 0, 0, 0}));
  ASSERT_TRUE(empty.ok());
  FieldSource source(**empty, Filter::kInterpolated);
  Ray r{glm::dvec3(3, 0.2, 0.1), glm::dvec3(-1, 0, 0)};
  RaySample s;
  source.sample(std::span<const Ray>(&r, 1), std::span<RaySample>(&s, 1));
  EXPECT_FALSE(s.covered);
}

TEST(BuildField, RejectsBadOptions) {
  TempDir dir;
  SkySource s;
  BuildOptions o = small_options();
  o.shard_index = 3;
  o.shard_count = 3;
  EXPECT_EQ(build_field(s, o, dir.file("a.slf")).status().code(), ErrorCode::kInvalidArgument);
  o = small_options();
  o.group_size = 9;
  EXPECT_FALSE(build_field(s, o, dir.file("a.slf")).ok());
  o = small_options();
  o.radius = -1;
  EXPECT_FALSE(build_field(s, o, dir.file("a.slf")).ok());
  o = small_options();
  o.directional_level = 9;
  EXPECT_FALSE(build_field(s, o, dir.file("a.slf")).ok());
  class NoBounds final : public RadianceSource {
    void sample(std::span<const Ray>, std::span<RaySample> out) const override {
      for (auto& x : out) x = RaySample{};
    }
  } none;
  auto r = build_field(none, small_options(), dir.file("a.slf"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("give the positional sphere"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.file("a.slf")));
}

}  // namespace
}  // namespace slf
