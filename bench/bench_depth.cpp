// Depth-aware resampling against quadrilinear resampling, same cube, same rays, same run:
// an analytic textured ball in a lumigraph cube of 6 slabs (8-bit RGB on a uniform
// background, as a rendered cube loaded from PNG), carved at the conversion's default
// resolutions. Rays come as build_field casts them: every direction of the directional
// sphere from a few vertices of the fitted positional sphere.
//   BM_Carve       fit_visual_hull (both carves), one thread
//   BM_ShadowMaps  DepthSource::Create (the occlusion maps), one thread
//   BM_Sample      DepthSource::sample and SlabSource::sample; depth_over_quad is their ratio
// Arguments: cameras per slab side, pixels per image side.
#include <benchmark/benchmark.h>

#include <cmath>
#include <ctime>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "converters/depth/depth_source.h"
#include "converters/depth/visual_hull.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

// This thread's CPU time: the machine is shared, so wall time would count other jobs.
double cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
}

constexpr double kPi = 3.14159265358979323846;
const glm::dvec3 kCentre{0.1, -0.15, 0.05};
constexpr double kRadius = 0.5;

glm::vec4 ball_colour(const glm::dvec3& o, const glm::dvec3& d) {
  const glm::vec4 background(0.1f, 0.1f, 0.1f, 1.0f);
  glm::dvec3 oc = o - kCentre;
  double b = glm::dot(oc, d), c = glm::dot(oc, oc) - kRadius * kRadius, disc = b * b - c;
  if (disc < 0) return background;
  double t = -b - std::sqrt(disc);
  if (!(t > 0)) return background;
  glm::dvec3 p = (o + d * t - kCentre) / kRadius;
  double phi = std::atan2(p.y, p.x), theta = std::acos(std::clamp(p.z, -1.0, 1.0));
  int i = int(std::floor(phi / (2 * kPi) * 12 + 100)), j = int(std::floor(theta / kPi * 6 + 100));
  float v = ((i + j) & 1) ? 0.9f : 0.2f;
  return glm::vec4(v, 0.4f + 0.4f * float(p.z), 1.0f - v, 1.0f);
}

struct Cube {
  std::shared_ptr<const SlabSource> slabs;
  HullFit fit;
  std::unique_ptr<DepthSource> depth;
  std::vector<Ray> rays;
  size_t per_vertex = 0;  // directions per vertex: one sample() call each
};

SilhouetteOptions silhouette_options() {
  SilhouetteOptions o;
  o.threads = 1;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

DepthResampleOptions depth_options() {
  DepthResampleOptions o;
  o.threads = 1;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

// Built once per (cameras, pixels) and kept: the benchmarks time their own stage only.
Cube* cube(int cameras, int pixels) {
  static std::map<std::pair<int, int>, std::unique_ptr<Cube>> cache;
  auto& slot = cache[{cameras, pixels}];
  if (slot) return slot.get();
  auto c = std::make_unique<Cube>();
  auto pack = std::make_shared<LightPack>();
  int id = 0;
  for (const char* face : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    SlabDescription d = cube_face_slab(face, id, glm::dvec3(0.0), 1.0, 3.0, 3.0);
    d.basename = "face" + std::to_string(id++);
    d.nu = d.nv = cameras;
    d.ns = d.nt = pixels;
    d.format = SlabFormat::kRgb;
    pack->slabs.push_back(testing::synthetic_slab(d, pack->conventions, SampleStorage::kU8, ball_colour));
  }
  auto src = SlabSource::Create(pack);
  if (!src.ok()) return nullptr;
  c->slabs = std::shared_ptr<const SlabSource>(std::move(*src));
  CameraRig rig(*c->slabs);
  auto fit = fit_visual_hull(rig, glm::dvec3(-1.8), glm::dvec3(1.8), silhouette_options());
  if (!fit.ok() || !fit->fitted) return nullptr;
  c->fit = std::move(*fit);
  auto depth = DepthSource::Create(c->slabs, c->fit.proxy, depth_options());
  if (!depth.ok()) return nullptr;
  c->depth = std::move(*depth);
  // Four vertices of the fitted sphere, every direction of the default directional sphere.
  BuildOptions bo;
  auto dir = DirectionalSphere::Create(bo.directional_level, bo.directional_map);
  auto mesh = make_positional_sphere(bo.positional_base, 1);
  if (!dir.ok() || !mesh.ok()) return nullptr;
  c->per_vertex = size_t(dir->width()) * size_t(dir->height());
  for (size_t v = 0; v < mesh->vertices.size() && c->rays.size() < 4 * c->per_vertex; v += 5) {
    glm::dvec3 p = c->fit.centre + c->fit.radius * mesh->vertices[v];
    for (int r = 0; r < dir->height(); ++r)
      for (int col = 0; col < dir->width(); ++col) c->rays.push_back(Ray{p, dir->centre(Cell{r, col})});
  }
  slot = std::move(c);
  return slot.get();
}

Cube* cube_or_skip(benchmark::State& state) {
  Cube* c = cube(int(state.range(0)), int(state.range(1)));
  if (!c) state.SkipWithError("the synthetic cube did not fit");
  return c;
}

void BM_Carve(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  CameraRig rig(*c->slabs);
  double ns = 0;
  int64_t n = 0;
  uint64_t kept = 0;
  for (auto _ : state) {
    const double t0 = cpu_ns();
    auto fit = fit_visual_hull(rig, glm::dvec3(-1.8), glm::dvec3(1.8), silhouette_options());
    ns += cpu_ns() - t0;
    ++n;
    if (!fit.ok() || fit->proxy.occupied_count() != c->fit.proxy.occupied_count()) {
      state.SkipWithError("the carve changed between runs");
      return;
    }
    kept = fit->proxy.occupied_count();
  }
  state.counters["carve_ms"] = ns / double(n) * 1e-6;
  state.counters["proxy_voxels"] = double(kept);
}

void BM_ShadowMaps(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  double ns = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const double t0 = cpu_ns();
    auto depth = DepthSource::Create(c->slabs, c->fit.proxy, depth_options());
    ns += cpu_ns() - t0;
    ++n;
    if (!depth.ok()) {
      state.SkipWithError("DepthSource::Create failed");
      return;
    }
  }
  state.counters["create_ms"] = ns / double(n) * 1e-6;
}

void BM_Sample(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  // One call per vertex, as build_field makes them.
  const size_t per = c->per_vertex;
  std::vector<RaySample> out(c->rays.size());
  double depth_ns = 0, quad_ns = 0;
  int64_t n = 0;
  const uint64_t hits0 = c->depth->proxy_hits();
  for (auto _ : state) {
    const double t0 = cpu_ns();
    for (size_t b = 0; b < c->rays.size(); b += per)
      c->depth->sample(std::span<const Ray>(c->rays).subspan(b, per), std::span<RaySample>(out).subspan(b, per));
    benchmark::DoNotOptimize(out.data());
    const double t1 = cpu_ns();
    for (size_t b = 0; b < c->rays.size(); b += per)
      c->slabs->sample(std::span<const Ray>(c->rays).subspan(b, per), std::span<RaySample>(out).subspan(b, per));
    benchmark::DoNotOptimize(out.data());
    const double t2 = cpu_ns();
    depth_ns += t1 - t0;
    quad_ns += t2 - t1;
    n += int64_t(c->rays.size());
  }
  state.SetItemsProcessed(n);
  state.counters["depth_ns_per_ray"] = depth_ns / double(n);
  state.counters["quad_ns_per_ray"] = quad_ns / double(n);
  state.counters["depth_over_quad"] = depth_ns / quad_ns;
  state.counters["proxy_hit_share"] = double(c->depth->proxy_hits() - hits0) / double(n);
}

// The larger cube is the fidelity benchmark's (8 x 8 cameras of 128 px); the smaller one
// keeps a reduced run short.
BENCHMARK(BM_Carve)->Args({4, 64})->Args({8, 128})->ArgNames({"cameras", "pixels"})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ShadowMaps)->Args({4, 64})->Args({8, 128})->ArgNames({"cameras", "pixels"})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Sample)->Args({4, 64})->Args({8, 128})->ArgNames({"cameras", "pixels"})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
