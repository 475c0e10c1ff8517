// Conversion throughput (issue 15 item 1): build_field over a slab source, the sampler the
// converter uses against SlabSource::sample_reference (per slab SlabGeometry::intersect, per
// texel LightSlab::sample) in the same run, repeats interleaved, output files compared.
//   BM_Convert/vq:{0,1}   M rays per CPU second of the whole conversion (sampling, encoding,
//                         writing; every thread's CPU time, so the count does not depend on
//                         how loaded the machine is): fast_Mrays_cpu_s (median),
//                         reference_Mrays_cpu_s (median), x_vs_reference (the medians'
//                         ratio), min_* the best repeat, wall_Mrays_s (the fast median, wall
//                         clock: what two idle cores give, where they are idle)
//   BM_Sample             M rays per CPU second of the sampling alone (one thread, the same
//                         rays: one vertex's directional sphere after another), fast and
//                         reference interleaved, samples compared bit for bit
// Source: a lumigraph cube of 6 slabs (8 x 8 cameras, 64 x 64 pixels, 8-bit RGB) of an
// analytic scene, as `slf render-scene --cube` writes them, or SLF_BENCH_CONVERT_LID (a
// .lid, e.g. that cube). Geometry: SLF_BENCH_CONVERT_LEVELS="P D" (default "5 4"; the paper's
// scale is "7 4", 134 M rays), 2 threads, 3 repeats (SLF_BENCH_CONVERT_REPEATS).
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "converters/slab_source.h"
#include "format/geometry/directional_sphere.h"
#include "tests/converters/test_util.h"

namespace slf {
namespace {

// Process CPU time, all threads: the conversion runs on two.
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Stripes of colour over a sphere of radius 0.6 on a grey background: silhouettes, edges and
// smooth parts, like a rendered object.
glm::vec4 scene_colour(const glm::dvec3& o, const glm::dvec3& d) {
  double b = glm::dot(o, d), c = glm::dot(o, o) - 0.36, disc = b * b - c;
  if (disc < 0 || -b - std::sqrt(disc) <= 0) return {0.2f, 0.2f, 0.2f, 1.0f};
  glm::dvec3 p = (o + d * (-b - std::sqrt(disc))) / 0.6;
  float stripe = std::fmod(std::fabs(p.x * 3 + p.y * 2), 1.0) < 0.5 ? 0.85f : 0.15f;
  return {stripe, float(0.5 + 0.4 * p.z), 1.0f - stripe, 1.0f};
}

std::shared_ptr<const SlabSource> make_source() {
  LightPack pack;
  if (const char* lid = std::getenv("SLF_BENCH_CONVERT_LID")) {
    auto loaded = load_input(lid);
    if (!loaded.ok()) {
      std::fprintf(stderr, "SLF_BENCH_CONVERT_LID: %s\n", loaded.status().to_string().c_str());
      return nullptr;
    }
    pack = std::move(*loaded);
  } else {
    int id = 0;
    for (const char* face : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
      SlabDescription d = cube_face_slab(face, id, glm::dvec3(0.0), 1.0, 3.0, 3.0);
      d.basename = std::string("face").append(std::to_string(id++));
      d.nu = d.nv = 8;
      d.ns = d.nt = 64;
      d.format = SlabFormat::kRgb;
      pack.slabs.push_back(testing::synthetic_slab(d, pack.conventions, SampleStorage::kU8, scene_colour));
    }
  }
  auto src = SlabSource::Create(std::make_shared<const LightPack>(std::move(pack)));
  if (!src.ok()) return nullptr;
  return std::shared_ptr<const SlabSource>(std::move(*src));
}

const SlabSource* source() {
  static const std::shared_ptr<const SlabSource> s = make_source();
  return s.get();
}

// The baseline: the same slabs, each ray through sample_reference.
class ReferenceSampler final : public RadianceSource {
 public:
  explicit ReferenceSampler(const SlabSource& s) : s_(s) {}
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
    for (size_t i = 0; i < std::min(rays.size(), out.size()); ++i) out[i] = s_.sample_reference(rays[i]);
  }
  std::vector<std::string> part_names() const override { return s_.part_names(); }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override { return s_.bounds(lo, hi); }

 private:
  const SlabSource& s_;
};

int env_int(const char* name, int fallback, int index = 0) {
  const char* v = std::getenv(name);
  if (!v) return fallback;
  int values[2] = {fallback, fallback};
  int n = std::sscanf(v, "%d %d", &values[0], &values[1]);
  return n > index ? values[index] : fallback;
}

std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

void BM_Convert(benchmark::State& state) {
  const SlabSource* src = source();
  if (!src) {
    state.SkipWithError("no source");
    return;
  }
  const ReferenceSampler reference(*src);
  BuildOptions o;
  o.positional_level = env_int("SLF_BENCH_CONVERT_LEVELS", 5, 0);
  o.directional_level = env_int("SLF_BENCH_CONVERT_LEVELS", 4, 1);
  o.vq = state.range(0) != 0;
  o.threads = 2;
  o.progress = Progress::Mode::kQuiet;
  const int repeats = std::max(1, env_int("SLF_BENCH_CONVERT_REPEATS", 3));
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(state.range(0));
  const std::string fast_path = (dir / ("bench_convert_fast_" + tag + ".slf")).string();
  const std::string ref_path = (dir / ("bench_convert_ref_" + tag + ".slf")).string();
  std::vector<double> fast_cpu, ref_cpu, fast_wall;
  uint64_t rays = 0;
  for (auto _ : state) {
    for (int r = 0; r < repeats; ++r) {
      for (int which = 0; which < 2; ++which) {  // interleaved: fast, reference, fast, ...
        const double c0 = process_cpu_s();
        const auto w0 = std::chrono::steady_clock::now();
        auto report = which == 0 ? build_field(*src, o, fast_path) : build_field(reference, o, ref_path);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        const double cpu = process_cpu_s() - c0;
        if (!report.ok()) {
          state.SkipWithError(report.status().to_string().c_str());
          return;
        }
        rays = report->rays;
        (which == 0 ? fast_cpu : ref_cpu).push_back(cpu);
        if (which == 0) fast_wall.push_back(wall);
      }
    }
  }
  const bool same = file_bytes(fast_path) == file_bytes(ref_path);
  std::filesystem::remove(fast_path);
  std::filesystem::remove(ref_path);
  if (!same) {
    state.SkipWithError("fast and reference conversions wrote different files");
    return;
  }
  const double m = double(rays) * 1e-6;
  state.counters["Mrays"] = m;
  state.counters["fast_Mrays_cpu_s"] = m / median(fast_cpu);
  state.counters["reference_Mrays_cpu_s"] = m / median(ref_cpu);
  state.counters["min_fast_Mrays_cpu_s"] = m / *std::min_element(fast_cpu.begin(), fast_cpu.end());
  state.counters["min_reference_Mrays_cpu_s"] = m / *std::min_element(ref_cpu.begin(), ref_cpu.end());
  state.counters["x_vs_reference"] = median(ref_cpu) / median(fast_cpu);
  state.counters["wall_Mrays_s"] = m / median(fast_wall);
}
BENCHMARK(BM_Convert)->ArgName("vq")->Arg(1)->Arg(0)->Iterations(1)->Unit(benchmark::kSecond);

void BM_Sample(benchmark::State& state) {
  const SlabSource* src = source();
  if (!src) {
    state.SkipWithError("no source");
    return;
  }
  auto sphere = DirectionalSphere::Create(4, DirectionalMap::kOctahedral);
  if (!sphere.ok()) {
    state.SkipWithError("directional sphere");
    return;
  }
  std::vector<glm::dvec3> directions;  // in build_field's order
  for (int r = 0; r < sphere->height(); ++r)
    for (int c = 0; c < sphere->width(); ++c) directions.push_back(sphere->centre(Cell{r, c}));
  glm::dvec3 lo, hi;
  src->bounds(lo, hi);
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = 0.5 * glm::length(hi - lo);
  std::vector<Ray> rays;
  for (int v = 0; v < 64; ++v) {  // vertices on a spiral over the positional sphere
    double z = 1 - (v + 0.5) / 32.0, phi = v * 2.39996323;
    glm::dvec3 p = centre + radius * glm::dvec3(std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z);
    for (const glm::dvec3& d : directions) rays.push_back(Ray{p, d});
  }
  std::vector<RaySample> fast(rays.size()), ref(rays.size());
  std::vector<double> fast_s, ref_s;
  for (auto _ : state) {
    const double t0 = thread_cpu_s();
    src->sample(rays, fast);
    const double t1 = thread_cpu_s();
    for (size_t i = 0; i < rays.size(); ++i) ref[i] = src->sample_reference(rays[i]);
    const double t2 = thread_cpu_s();
    fast_s.push_back(t1 - t0);
    ref_s.push_back(t2 - t1);
  }
  for (size_t i = 0; i < rays.size(); ++i)
    if (std::memcmp(&fast[i].r, &ref[i].r, 4 * sizeof(float)) != 0 || fast[i].covered != ref[i].covered) {
      state.SkipWithError("fast and reference samples differ");
      return;
    }
  const double m = double(rays.size()) * 1e-6;
  state.counters["fast_Mrays_cpu_s"] = m / median(fast_s);
  state.counters["reference_Mrays_cpu_s"] = m / median(ref_s);
  state.counters["x_vs_reference"] = median(ref_s) / median(fast_s);
}
BENCHMARK(BM_Sample)->Iterations(9)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
