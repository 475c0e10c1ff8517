// Depth-aware resampling against quadrilinear resampling, same cube, same rays, same run:
// an analytic textured ball in a lumigraph cube of 6 slabs (8-bit RGB on a uniform
// background, as a rendered cube loaded from PNG), carved at the conversion's default
// resolutions. Rays come as build_field casts them: every direction of the directional
// sphere from a few vertices of the fitted positional sphere.
//   BM_Carve       fit_visual_hull (both carves), one thread, timed once
//   BM_ShadowMaps  DepthSource::Create (the occlusion maps), one thread, timed once
//   BM_FirstHit    VoxelGrid::first_hit (the proxy walk) on the same rays
//   BM_Sample      DepthSource::sample (with slf convert's options) and SlabSource::sample;
//                  depth_over_quad is their ratio, hit_ns / miss_ns the depth cost of rays that
//                  meet / miss the proxy
// Arguments: cameras per slab side, pixels per image side; 0, 0 is the source that
// SLF_BENCH_DEPTH_LID names (e.g. a cube from slf render-scene --cube), if set.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "converters/depth/conversion.h"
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
  glm::dvec3 box_lo{-1.0}, box_hi{1.0};  // the carve's search box
  HullFit fit;
  std::unique_ptr<DepthSource> depth;
  double carve_ns = 0, create_ns = 0;  // CPU time of fit_visual_hull, DepthSource::Create
  std::vector<Ray> rays;
  size_t per_vertex = 0;  // directions per vertex
};

SilhouetteOptions silhouette_options() {
  SilhouetteOptions o;
  o.threads = 1;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

// What slf convert samples with.
DepthResampleOptions depth_options() {
  DepthResampleOptions o = ConversionOptions{}.depth;
  o.threads = 1;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

// The search box of a conversion (prepare_conversion): the cube around the box-rule sphere.
void search_box(const SlabSource& slabs, glm::dvec3* lo, glm::dvec3* hi) {
  glm::dvec3 centre(0.0);
  double radius = 1;
  if (!derive_sphere(slabs, BuildOptions{}, &centre, &radius).ok()) return;
  *lo = centre - glm::dvec3(radius);
  *hi = centre + glm::dvec3(radius);
}

std::shared_ptr<const SlabSource> synthetic_cube(int cameras, int pixels) {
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
  return std::shared_ptr<const SlabSource>(std::move(*src));
}

// SLF_BENCH_DEPTH_LID names a source of one's own (a rendered cube's cube.lid, say): the
// benchmarks with arguments 0, 0 run on it.
std::shared_ptr<const SlabSource> lid_source() {
  const char* path = std::getenv("SLF_BENCH_DEPTH_LID");
  if (!path) return nullptr;
  auto pack = load_input(path);
  if (!pack.ok()) return nullptr;
  auto src = SlabSource::Create(std::make_shared<const LightPack>(std::move(*pack)));
  if (!src.ok()) return nullptr;
  return std::shared_ptr<const SlabSource>(std::move(*src));
}

// Built once per (cameras, pixels) and kept: the benchmarks time their own stage only.
Cube* cube(int cameras, int pixels) {
  static std::map<std::pair<int, int>, std::unique_ptr<Cube>> cache;
  auto& slot = cache[{cameras, pixels}];
  if (slot) return slot.get();
  auto c = std::make_unique<Cube>();
  c->slabs = cameras > 0 ? synthetic_cube(cameras, pixels) : lid_source();
  if (!c->slabs) return nullptr;
  search_box(*c->slabs, &c->box_lo, &c->box_hi);
  // The carve and the occlusion maps are timed here, once: they take long, and the other
  // benchmarks need their results anyway.
  CameraRig rig(*c->slabs);
  const double t0 = cpu_ns();
  auto fit = fit_visual_hull(rig, c->box_lo, c->box_hi, silhouette_options());
  const double t1 = cpu_ns();
  if (!fit.ok() || !fit->fitted) return nullptr;
  c->fit = std::move(*fit);
  auto depth = DepthSource::Create(c->slabs, c->fit.proxy, depth_options());
  const double t2 = cpu_ns();
  if (!depth.ok()) return nullptr;
  c->depth = std::move(*depth);
  c->carve_ns = t1 - t0;
  c->create_ns = t2 - t1;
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
  if (!c) state.SkipWithError("the cube did not load or fit");
  return c;
}

void BM_Carve(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  for (auto _ : state) benchmark::DoNotOptimize(c->fit.proxy.voxel_count());
  state.counters["carve_ms"] = c->carve_ns * 1e-6;
  state.counters["proxy_voxels"] = double(c->fit.proxy.occupied_count());
}

void BM_ShadowMaps(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  for (auto _ : state) benchmark::DoNotOptimize(c->depth.get());
  state.counters["create_ms"] = c->create_ns * 1e-6;
}

// The proxy walk alone (VoxelGrid::first_hit) on the same rays.
void BM_FirstHit(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  const VoxelGrid& proxy = c->depth->proxy();
  double ns = 0;
  int64_t n = 0, hits = 0;
  for (auto _ : state) {
    const double t0 = cpu_ns();
    for (const Ray& r : c->rays) {
      double lambda;
      hits += proxy.first_hit(r.origin, r.direction, 0.0, std::numeric_limits<double>::infinity(), &lambda);
      benchmark::DoNotOptimize(lambda);
    }
    ns += cpu_ns() - t0;
    n += int64_t(c->rays.size());
  }
  state.SetItemsProcessed(n);
  state.counters["walk_ns_per_ray"] = ns / double(n);
  state.counters["hit_share"] = double(hits) / double(n);
}

void BM_Sample(benchmark::State& state) {
  Cube* c = cube_or_skip(state);
  if (!c) return;
  // The rays that meet the proxy and the rest, apart: their costs differ tenfold.
  std::vector<Ray> hit, miss;
  for (const Ray& r : c->rays) {
    double lambda;
    (c->depth->proxy().first_hit(r.origin, r.direction, 0.0, std::numeric_limits<double>::infinity(), &lambda)
         ? hit
         : miss)
        .push_back(r);
  }
  std::vector<RaySample> out(c->rays.size());
  double hit_ns = 0, miss_ns = 0, quad_ns = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const double t0 = cpu_ns();
    c->depth->sample(hit, std::span<RaySample>(out).first(hit.size()));
    const double t1 = cpu_ns();
    c->depth->sample(miss, std::span<RaySample>(out).first(miss.size()));
    const double t2 = cpu_ns();
    c->slabs->sample(c->rays, out);
    benchmark::DoNotOptimize(out.data());
    const double t3 = cpu_ns();
    hit_ns += t1 - t0;
    miss_ns += t2 - t1;
    quad_ns += t3 - t2;
    n += int64_t(c->rays.size());
  }
  const double iterations = double(n) / double(c->rays.size());
  state.SetItemsProcessed(n);
  state.counters["depth_ns_per_ray"] = (hit_ns + miss_ns) / double(n);
  state.counters["quad_ns_per_ray"] = quad_ns / double(n);
  state.counters["depth_over_quad"] = (hit_ns + miss_ns) / quad_ns;
  state.counters["hit_share"] = double(hit.size()) / double(c->rays.size());
  state.counters["hit_ns"] = hit.empty() ? 0.0 : hit_ns / iterations / double(hit.size());
  state.counters["miss_ns"] = miss.empty() ? 0.0 : miss_ns / iterations / double(miss.size());
}

// The larger cube is the fidelity benchmark's (8 x 8 cameras of 128 px); the smaller one
// keeps a reduced run short.
void register_all() {
  std::vector<std::pair<int, int>> cubes = {{4, 64}, {8, 128}};
  if (std::getenv("SLF_BENCH_DEPTH_LID")) cubes.push_back({0, 0});
  for (auto [cameras, pixels] : cubes) {
    const std::vector<int64_t> args = {cameras, pixels};
    const std::vector<std::string> names = {"cameras", "pixels"};
    benchmark::RegisterBenchmark("BM_Carve", BM_Carve)->Args(args)->ArgNames(names)->Unit(benchmark::kMillisecond)->Iterations(1);
    benchmark::RegisterBenchmark("BM_ShadowMaps", BM_ShadowMaps)->Args(args)->ArgNames(names)->Unit(benchmark::kMillisecond)->Iterations(1);
    benchmark::RegisterBenchmark("BM_FirstHit", BM_FirstHit)->Args(args)->ArgNames(names)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("BM_Sample", BM_Sample)->Args(args)->ArgNames(names)->Unit(benchmark::kMillisecond);
  }
}
const bool kRegistered = (register_all(), true);

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
