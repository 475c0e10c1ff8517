// Volume resampling: the emission-absorption fit's gradient against finite differences,
// hard rays, independence of the thread count, and the fit against depth resampling on an
// analytic translucent object (two overlapping glowing fog balls).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <glm/geometric.hpp>

#include "converters/depth/conversion.h"
#include "converters/depth/volume_fit.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

// Two balls of constant density and colour; where they overlap the densities add and the
// emission is their density-weighted mix. Composited exactly, interval by interval.
struct Fog {
  struct Ball {
    glm::dvec3 centre;
    double radius, density;
    glm::vec3 colour;
  };
  Ball balls[2] = {{{-0.22, 0.05, 0.0}, 0.42, 2.5, {0.9f, 0.3f, 0.15f}},
                   {{0.25, -0.08, 0.1}, 0.33, 4.0, {0.15f, 0.45f, 0.95f}}};
  // Emission times (1 + view_gain_x d.x) / (1 + view_gain_x): darker seen looking along -x (d:
  // the ray's direction), never brighter than without.
  double view_gain_x = 0;

  // Premultiplied colour, alpha = 1 - transmittance.
  glm::vec4 colour(const glm::dvec3& o, const glm::dvec3& d) const {
    double in[2], out[2];
    std::vector<double> cuts;
    for (int k = 0; k < 2; ++k) {
      const glm::dvec3 oc = o - balls[k].centre;
      const double b = glm::dot(oc, d), c = glm::dot(oc, oc) - balls[k].radius * balls[k].radius;
      const double disc = b * b - c;
      in[k] = out[k] = 0;
      if (disc <= 0) continue;
      in[k] = std::max(0.0, -b - std::sqrt(disc));
      out[k] = std::max(0.0, -b + std::sqrt(disc));
      cuts.push_back(in[k]);
      cuts.push_back(out[k]);
    }
    std::sort(cuts.begin(), cuts.end());
    glm::dvec3 c(0.0);
    double through = 1;
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
      const double a = cuts[i], b = cuts[i + 1], mid = 0.5 * (a + b);
      double sigma = 0;
      glm::dvec3 emit(0.0);
      for (int k = 0; k < 2; ++k)
        if (mid > in[k] && mid < out[k]) {
          sigma += balls[k].density;
          emit += balls[k].density * (1 + view_gain_x * d.x) / (1 + view_gain_x) * glm::dvec3(balls[k].colour);
        }
      if (sigma <= 0 || b <= a) continue;
      const double absorbed = 1 - std::exp(-sigma * (b - a));
      c += through * absorbed * emit / sigma;
      through *= 1 - absorbed;
    }
    return glm::vec4(glm::vec3(c), float(1 - through));
  }
  bool hit(const glm::dvec3& o, const glm::dvec3& d) const { return colour(o, d).a > 0.02f; }
};

std::shared_ptr<const SlabSource> fog_cube(const Fog& fog, int cameras, int pixels) {
  auto pack = testing::synthetic_cube(cameras, pixels, SlabFormat::kRgba,
                                      [&](const glm::dvec3& o, const glm::dvec3& dir) { return fog.colour(o, dir); });
  auto src = SlabSource::Create(pack);
  EXPECT_TRUE(src.ok()) << src.status().message();
  return std::shared_ptr<const SlabSource>(std::move(*src));
}

// PSNR (RGB and alpha) of each source against the fog over novel rays that see it.
std::vector<double> psnr_against_fog(const std::vector<const RadianceSource*>& sources, const Fog& fog) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, 1);
  std::vector<Ray> rays;
  while (rays.size() < 3000) {
    const glm::dvec3 p = glm::normalize(glm::dvec3(n(rng), n(rng), n(rng))) * 2.0;
    const glm::dvec3 aim = glm::dvec3(n(rng), n(rng), n(rng)) * 0.25;
    const Ray r{p, glm::normalize(aim - p)};
    if (fog.hit(r.origin, r.direction)) rays.push_back(r);
  }
  std::vector<double> psnr;
  for (const RadianceSource* s : sources) {
    std::vector<RaySample> out(rays.size());
    s->sample(rays, out);
    double se = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const glm::vec4 t = fog.colour(rays[i].origin, rays[i].direction);
      se += std::pow(out[i].r - t.r, 2) + std::pow(out[i].g - t.g, 2) + std::pow(out[i].b - t.b, 2) +
            std::pow(out[i].a - t.a, 2);
    }
    psnr.push_back(10 * std::log10(1.0 / (se / (4.0 * double(rays.size())))));
  }
  return psnr;
}

SilhouetteOptions quiet_silhouettes() {
  SilhouetteOptions o;
  o.progress = Progress::Mode::kQuiet;
  o.resolution = 48;
  o.proxy_resolution = 64;
  return o;
}

HullFit fog_hull(const SlabSource& slabs) {
  CameraRig rig(slabs);
  auto f = fit_visual_hull(rig, glm::dvec3(-2.0), glm::dvec3(2.0), quiet_silhouettes());
  EXPECT_TRUE(f.ok() && f->fitted);
  return f.ok() ? *f : HullFit{};
}

VolumeFitOptions quiet_fit(int threads = 0) {
  VolumeFitOptions o;
  o.progress = Progress::Mode::kQuiet;
  o.threads = threads;
  return o;
}

// A small volume with every voxel active and smooth random contents.
EmissionVolume random_volume(int n, uint64_t seed) {
  EmissionVolume v(glm::dvec3(-1.0), 2.0 / n, {n, n, n});
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> colour(0.2f, 0.8f), tau(0.1f, 0.6f), slope(-0.2f, 0.2f);
  for (size_t i = 0; i < v.active().size(); ++i) {
    v.active()[i] = 1;
    float* q = &v.values()[EmissionVolume::kValues * i];
    q[0] = colour(rng), q[1] = colour(rng), q[2] = colour(rng), q[EmissionVolume::kTau] = tau(rng);
    for (int k = EmissionVolume::kGain; k < EmissionVolume::kGain + 3; ++k) q[k] = slope(rng);
  }
  v.set_active_box();
  return v;
}

TEST(VolumeFit, GradientMatchesFiniteDifferences) {
  EmissionVolume v = random_volume(6, 3);
  const glm::dvec3 o(-2.0, -0.3, 0.45);
  const glm::dvec3 d = glm::normalize(glm::dvec3(1.0, 0.21, -0.13));
  double t0, t1;
  ASSERT_TRUE(v.chord(o, d, &t0, &t1));
  for (bool alpha : {false, true}) {
    VolumeBackground bg;
    bg.alpha = alpha;
    bg.colour = {0.1f, 0.7f, 0.3f};
    const float target[4] = {0.35f, 0.5f, 0.2f, 0.6f};
    std::vector<float> grad(v.values().size(), 0.0f), unused(v.values().size());
    std::vector<VolumeTap> scratch;
    v.add_gradient(o, d, t0, t1, target, bg, grad.data(), &scratch);
    int checked = 0;
    for (size_t p = 0; p < v.values().size(); ++p) {
      if (grad[p] == 0.0f) continue;  // voxels the ray's samples do not reach
      const float keep = v.values()[p];
      const float h = 1e-2f;
      v.values()[p] = keep + h;
      const double up = v.add_gradient(o, d, t0, t1, target, bg, unused.data(), &scratch);
      v.values()[p] = keep - h;
      const double down = v.add_gradient(o, d, t0, t1, target, bg, unused.data(), &scratch);
      v.values()[p] = keep;
      const double fd = (up - down) / (2.0 * h);
      EXPECT_NEAR(grad[p], fd, 2e-4 + 0.02 * std::fabs(fd)) << "parameter " << p << " (value " << p % EmissionVolume::kValues << ")";
      ++checked;
    }
    EXPECT_GT(checked, 40);
  }
}

// Bright voxels seen from their bright side: colour times gain passes 1 and is clamped there.
// The fit must price exactly what the field will show, and learn nothing through the clamp.
TEST(VolumeFit, TheFitsLossIsTheErrorOfWhatIsRenderedWhereTheGainSaturates) {
  EmissionVolume v = random_volume(6, 5);
  const glm::dvec3 o(-2.0, -0.3, 0.45);
  const glm::dvec3 d = glm::normalize(glm::dvec3(1.0, 0.21, -0.13));
  for (size_t i = 0; i < v.active().size(); ++i) {
    float* q = &v.values()[EmissionVolume::kValues * i];
    q[0] = 0.95f, q[1] = 0.5f, q[2] = 0.9f;
    for (int a = 0; a < 3; ++a) q[EmissionVolume::kGain + a] = 0.8f * float(d[a]);  // gain 1.8 along d
  }
  double t0, t1;
  ASSERT_TRUE(v.chord(o, d, &t0, &t1));
  float shown[4];
  v.composite(o, d, t0, t1, shown);
  VolumeBackground bg;
  bg.alpha = true;
  std::vector<float> grad(v.values().size(), 0.0f);
  std::vector<VolumeTap> scratch;
  EXPECT_LT(v.add_gradient(o, d, t0, t1, shown, bg, grad.data(), &scratch), 1e-10);
  // Against a dimmer target the clamped red and blue can only get darker through the optical
  // depth, not their colour: their colour gradient is 0, green's is not.
  const float dimmer[4] = {shown[0] * 0.9f, shown[1] * 0.9f, shown[2] * 0.9f, shown[3]};
  std::fill(grad.begin(), grad.end(), 0.0f);
  v.add_gradient(o, d, t0, t1, dimmer, bg, grad.data(), &scratch);
  double red = 0, green = 0, blue = 0;
  for (size_t i = 0; i < v.active().size(); ++i) {
    red += std::fabs(grad[EmissionVolume::kValues * i + 0]);
    green += std::fabs(grad[EmissionVolume::kValues * i + 1]);
    blue += std::fabs(grad[EmissionVolume::kValues * i + 2]);
  }
  EXPECT_EQ(red, 0.0);
  EXPECT_EQ(blue, 0.0);
  EXPECT_GT(green, 0.0);
}

TEST(VolumeFit, HardRaysNeverGiveNaN) {
  EmissionVolume v = random_volume(5, 8);
  struct Flat final : RadianceSource {
    void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
      for (size_t i = 0; i < rays.size(); ++i) out[i] = RaySample{0.25f, 0.25f, 0.25f, 1.0f, true, 0};
    }
  };
  VolumeSource src(std::move(v), VolumeBackground{}, std::make_shared<Flat>(), glm::dvec3(0.0));
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const double tiny = std::numeric_limits<double>::denorm_min();
  const std::vector<Ray> rays = {
      {{-3, 0, 0}, {1, 0, 0}},             // along an axis, through voxel centres
      {{-3, 1.0, 1.0}, {1, 0, 0}},         // along an edge of the box
      {{-3, 0.2, 0.2}, {5, 0, 0}},         // not unit length
      {{0.1, 0.1, 0.1}, {0, 0, 1}},        // starting inside
      {{0, 0, -3}, {tiny, 0, 1}},          // a denormal component
      {{0, 0, -3}, {tiny, tiny, tiny}},    // a denormal direction (its length underflows)
      {{0, 0, 0}, {0, 0, 0}},              // no direction
      {{0, 0, -3}, {nan, 0, 1}},           // not a number
      {{inf, 0, 0}, {-1, 0, 0}},           // from infinity
      {{-3, 3, 0}, {1, 0, 0}},             // parallel to the box, outside it
      {{0.2, nan, 0.1}, {1, 0, 0}},        // an origin not a number
      {{0.2, 0.1, -inf}, {0, 0, 1}},       // an origin at infinity, along the ray
  };
  std::vector<RaySample> out(rays.size());
  src.sample(rays, out);
  for (size_t i = 0; i < rays.size(); ++i) {
    for (float c : {out[i].r, out[i].g, out[i].b, out[i].a}) {
      EXPECT_TRUE(std::isfinite(c)) << "ray " << i;
      EXPECT_GE(c, 0.0f) << "ray " << i;
      EXPECT_LE(c, 1.0f) << "ray " << i;
    }
  }
  // Through the volume: answered by it; outside, by the fallback.
  EXPECT_EQ(out[0].source, 1);
  EXPECT_EQ(out[9].source, 0);
  EXPECT_EQ(out[6].source, 0);
  EXPECT_EQ(out[7].source, 0);
  EXPECT_EQ(out[10].source, 0);
  EXPECT_EQ(out[11].source, 0);
  // Length does not matter.
  const std::vector<Ray> unit = {{{-3, 0.2, 0.2}, {1, 0, 0}}};
  std::vector<RaySample> one(1);
  src.sample(unit, one);
  EXPECT_EQ(one[0].r, out[2].r);
  EXPECT_EQ(one[0].a, out[2].a);
}

// A field ray from a vertex inside the volume's box that looks into the sphere stands for the
// line a viewer outside sees: what lies behind its origin is in front of that viewer.
TEST(VolumeFit, ARayLookingIntoTheSphereSeesTheVolumeBehindItsOrigin) {
  struct Flat final : RadianceSource {
    void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
      for (size_t i = 0; i < rays.size(); ++i) out[i] = RaySample{0.0f, 0.0f, 0.0f, 1.0f, true, 0};
    }
  };
  // Red fog only in the slab x < -0.5 of the box [-1, 1]^3; the sphere's centre at 0.
  EmissionVolume v(glm::dvec3(-1.0), 0.25, {8, 8, 8});
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        v.active()[v.offset(x, y, z)] = 1;
        float* q = v.at(x, y, z);
        q[0] = 1.0f;
        q[3] = x < 2 ? 1.5f : 0.0f;
      }
  v.set_active_box();
  VolumeBackground bg;
  bg.colour = {0.0f, 0.0f, 1.0f};
  VolumeSource src(std::move(v), bg, std::make_shared<Flat>(), glm::dvec3(0.0));
  const glm::dvec3 vertex(-0.4, 0.1, 0.05);  // past the fog, inside the box
  const std::vector<Ray> rays = {{vertex, {1, 0, 0}},     // into the sphere: the fog behind is in front
                                 {vertex, {-1, 0, 0}},    // out of it, through the fog from the vertex on
                                 {{-2.9, 0.1, 0.05}, {1, 0, 0}}};  // the first's line, from outside (20 steps back)
  std::vector<RaySample> out(rays.size());
  src.sample(rays, out);
  EXPECT_GT(out[0].r, 0.7f);
  EXPECT_NEAR(out[0].r, out[2].r, 1e-5);
  EXPECT_NEAR(out[0].b, out[2].b, 1e-5);
  EXPECT_GT(out[1].r, 0.7f);  // looking out, the fog lies ahead: from the vertex on
  double t0, t1;
  ASSERT_TRUE(src.volume().chord(vertex, {1, 0, 0}, &t0, &t1, true));
  EXPECT_LE(t0, -0.6);  // back to the box's face x = -1 (at least), through the fog
  ASSERT_TRUE(src.volume().chord(vertex, {1, 0, 0}, &t0, &t1, false));
  EXPECT_EQ(t0, 0.0);
  // Looking out from past the fog: nothing ahead, the background.
  const std::vector<Ray> past = {{{0.3, 0.1, 0.05}, {1, 0, 0}}};
  std::vector<RaySample> one(1);
  src.sample(past, one);
  EXPECT_EQ(one[0].r, 0.0f);
  EXPECT_EQ(one[0].b, 1.0f);
}

TEST(VolumeFit, AnEmptyHullIsAnError) {
  auto slabs = fog_cube(Fog{}, 2, 8);
  CameraRig rig(*slabs);
  VoxelGrid empty(glm::dvec3(-1.0), 0.25, {8, 8, 8});
  empty.prepare();
  VolumeFitStats st;
  auto v = fit_emission_volume(rig, empty, VolumeBackground{}, quiet_fit(), &st);
  EXPECT_FALSE(v.ok());
}

TEST(VolumeFit, DoesNotDependOnTheThreadCount) {
  auto slabs = fog_cube(Fog{}, 3, 24);
  const HullFit hull = fog_hull(*slabs);
  CameraRig rig(*slabs);
  VolumeBackground bg;
  bg.alpha = true;
  std::vector<std::vector<float>> values;
  for (int threads : {1, 3}) {
    VolumeFitOptions o = quiet_fit(threads);
    o.epochs = 2;
    VolumeFitStats st;
    auto v = fit_emission_volume(rig, hull.proxy, bg, o, &st);
    ASSERT_TRUE(v.ok()) << v.status().message();
    values.push_back(v->values());
  }
  EXPECT_TRUE(values[0] == values[1]);
}

// The default grid follows the source's pixels (1.25 voxels per pixel across the hull) up to
// 48 voxels a side; a resolution asked for is kept, up to 128.
TEST(VolumeFit, TheDefaultGridFollowsThePixelsUpTo48Voxels) {
  auto grid_side = [](const SlabSource& slabs, const HullFit& hull, int resolution) {
    CameraRig rig(slabs);
    VolumeBackground bg;
    bg.alpha = true;
    VolumeFitOptions o = quiet_fit();
    o.resolution = resolution;
    o.epochs = 1;
    o.max_rays_per_epoch = 512;
    o.min_steps = 1;
    VolumeFitStats st;
    auto v = fit_emission_volume(rig, hull.proxy, bg, o, &st);
    EXPECT_TRUE(v.ok()) << v.status().message();
    return st.resolution;
  };
  auto coarse = fog_cube(Fog{}, 3, 16);
  const HullFit coarse_hull = fog_hull(*coarse);
  CameraRig coarse_rig(*coarse);
  const auto& hn = coarse_hull.proxy.size();
  const double side = coarse_hull.proxy.voxel() * std::max({hn[0], hn[1], hn[2]});
  const int expected = int(std::lround(1.25 * side / coarse_rig.pixel_size(0)));
  ASSERT_LT(expected, 48);
  EXPECT_EQ(grid_side(*coarse, coarse_hull, 0), std::max(8, expected));

  auto fine = fog_cube(Fog{}, 3, 128);
  const HullFit fine_hull = fog_hull(*fine);
  EXPECT_EQ(grid_side(*fine, fine_hull, 0), 48);
  EXPECT_EQ(grid_side(*fine, fine_hull, 64), 64);
}

// What a translucent object shows comes from every depth along a ray: no single depth lets
// sparse cameras' pixels be blended right, a volume that reproduces their images does.
TEST(VolumeFit, BeatsDepthResamplingOnATranslucentObject) {
  const Fog fog;
  auto slabs = fog_cube(fog, 4, 32);
  const HullFit hull = fog_hull(*slabs);
  ASSERT_TRUE(hull.fitted);
  DepthResampleOptions d = conversion_depth_defaults();
  d.search_chord = true;
  d.progress = Progress::Mode::kQuiet;
  auto depth = DepthSource::Create(slabs, hull.proxy, d);
  ASSERT_TRUE(depth.ok());
  CameraRig rig(*slabs);
  VolumeBackground bg;
  bg.alpha = true;
  VolumeFitStats st;
  auto v = fit_emission_volume(rig, hull.proxy, bg, quiet_fit(), &st);
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_LT(st.rms_last, 0.5 * st.rms_first);
  std::shared_ptr<const RadianceSource> fallback(std::move(*depth));
  VolumeSource volume(std::move(*v), bg, fallback, hull.centre);
  const auto psnr = psnr_against_fog({slabs.get(), fallback.get(), &volume}, fog);
  // Measured: quadrilinear 8.0 dB, depth through the carved hull 27.7 dB, the volume 31.5 dB.
  EXPECT_GT(psnr[2], psnr[1] + 2.5) << "quadrilinear " << psnr[0] << " dB, depth " << psnr[1] << " dB, volume "
                                  << psnr[2] << " dB";
}

// A fog that glows brighter seen from one side (as a translucent shell lit from there): the
// fitted gain shows that to novel views, one colour per voxel cannot.
TEST(VolumeFit, FitsAColourThatDependsOnTheSideItIsSeenFrom) {
  Fog fog;
  fog.view_gain_x = 0.5;
  auto slabs = fog_cube(fog, 4, 32);
  const HullFit hull = fog_hull(*slabs);
  ASSERT_TRUE(hull.fitted);
  CameraRig rig(*slabs);
  VolumeBackground bg;
  bg.alpha = true;
  std::vector<double> psnr;
  for (double gain_rate : {0.0, VolumeFitOptions{}.gain_rate}) {
    VolumeFitOptions o = quiet_fit();
    o.gain_rate = gain_rate;
    VolumeFitStats st;
    auto v = fit_emission_volume(rig, hull.proxy, bg, o, &st);
    ASSERT_TRUE(v.ok()) << v.status().message();
    VolumeSource volume(std::move(*v), bg, slabs, hull.centre);
    psnr.push_back(psnr_against_fog({&volume}, fog)[0]);
  }
  // Measured: one colour 22.3 dB, with the gain 29.8 dB.
  EXPECT_GT(psnr[1], psnr[0] + 3.0) << "one colour " << psnr[0] << " dB, with the gain " << psnr[1] << " dB";
}

TEST(Conversion, ATranslucentObjectIsResampledThroughAVolume) {
  auto slabs = fog_cube(Fog{}, 3, 24);
  ConversionOptions co;
  co.silhouette = quiet_silhouettes();
  co.depth.progress = co.refine.progress = co.volume.progress = Progress::Mode::kQuiet;
  co.volume.epochs = 2;
  auto p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok()) << p.status().message();
  EXPECT_TRUE(p->translucent);
  EXPECT_EQ(p->resample, "volume");
  EXPECT_GT(p->volume.resolution, 0);
  bool noted = false;
  for (const auto& [k, v] : p->metadata) noted = noted || (k == "resample" && v.rfind("volume (", 0) == 0);
  EXPECT_TRUE(noted);
  // Depth when asked.
  co.resample = ResampleMode::kDepth;
  p = prepare_conversion(slabs, co);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->resample, "depth");
  EXPECT_EQ(p->volume.resolution, 0);
}

}  // namespace
}  // namespace slf
