// Depth-corrected rendering's frame time against plain per-pixel rendering (spec/viewer.md
// section 8, issue 13's "at most 3x plain"), on the fidelity benchmark's exact-ray phantom
// field: the built-in phantom sampled from exact rays at positional level 5 or 6, directional
// level 4, 15 % of the coefficients, its first-hit iso-surface stored as the proxy (what
// `slf render-scene --builtin phantom --slf` writes), 128 x 128 views as --small's.
//
// Baseline in the same run: BM_DepthCorrectFrame/mode:0 is the plain per-pixel frame (no
// proxy) over the same views and thread count, so `x_plain` of mode:1 (rays, the default) and
// mode:2 (vertex directions) is the ratio the fidelity report checks. One thread by default
// (SLF_THREADS sets it), so instruction counts under callgrind or perf compare.
// BM_GpuDepthCorrectFrame: the same frames through the compute shader, against the CPU rows.
// SLF_BENCH_FIELD_DIR: keep the sampled fields there (phantom-L-4.slf) and reuse them, so
// a profiler run need not sample them again.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "converters/field_builder.h"
#include "format/rays/camera.h"
#include "scene/scene.h"
#include "slf/field.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/gpu_depth_corrected.h"
#include "viewer/render_backend.h"

namespace slf {
namespace {

constexpr int kSide = 128;
constexpr int kViews = 12;

struct Fixture {
  std::unique_ptr<Field> field;
  const MeshIntersector* proxy = nullptr;
};

Fixture& fixture(int positional_level) {
  static std::map<int, Fixture> fields;
  Fixture& f = fields[positional_level];
  if (f.field) return f;
  const char* keep = std::getenv("SLF_BENCH_FIELD_DIR");
  const std::string path =
      ((keep ? std::filesystem::path(keep) : std::filesystem::temp_directory_path()) /
       ((keep ? "phantom-" : "slf_bench_depth_correct_") + std::to_string(positional_level) + (keep ? "-4" : "") + ".slf"))
          .string();
  auto open = [&] {
    auto field = Field::Open(path);
    if (!field.ok()) std::abort();
    f.field = std::move(field).value();
    auto proxy = f.field->proxy_intersector();
    if (!proxy.ok() || !*proxy) std::abort();
    f.proxy = *proxy;
  };
  if (keep && std::filesystem::exists(path)) {
    open();
    return f;
  }
  std::unique_ptr<Scene> scene = make_phantom_scene();
  BuildOptions bo;
  bo.positional_level = positional_level;
  bo.directional_level = 4;
  bo.alpha = 0.15;
  bo.progress = Progress::Mode::kQuiet;
  auto surface = scene->surface(SurfaceOptions{});
  if (!surface.ok()) std::abort();
  bo.proxy = std::move(surface).value();
  bo.proxy_origin = ProxyOrigin::kSceneSurface;
  bo.metadata.push_back({kProxySurfaceKey, scene->is_surface() ? kProxySurfaceExact : "first-hit iso-surface"});
  std::fprintf(stderr, "bench_depth_correct: sampling the phantom at level %d/4 into %s ...\n", positional_level,
               path.c_str());
  auto built = build_field(*scene, bo, path);
  if (!built.ok()) {
    std::fprintf(stderr, "%s\n", built.status().to_string().c_str());
    std::abort();
  }
  open();
  if (!keep) std::filesystem::remove(path);  // the mapping stays valid while the field is open
  return f;
}

Camera view(int k) {
  Camera c;
  c.projection = Projection::kPerspective;
  c.elevation_deg = 20;
  c.distance = 4.0;
  c.fov_y_deg = 40;
  c.width = c.height = kSide;
  c.azimuth_deg = 360.0 * k / kViews;
  return c;
}

int threads() {
  const char* env = std::getenv("SLF_THREADS");
  return env ? std::atoi(env) : 1;
}

// Mean frame seconds of the CPU rows, by (level, mode): the GPU rows' baseline (they run after).
std::map<std::pair<int, int>, double>& cpu_seconds() {
  static std::map<std::pair<int, int>, double> seconds;
  return seconds;
}

DepthCorrectOptions options_for(int mode) {
  DepthCorrectOptions options;
  options.filter = ColourFilter::kInterpolated;
  options.mode = mode == 2 ? DepthCorrectMode::kVertexDirections : DepthCorrectMode::kNearestRays;
  return options;
}

const char* mode_label(int mode) { return mode == 0 ? "plain" : mode == 1 ? "rays" : "vertices"; }

void BM_DepthCorrectFrame(benchmark::State& state) {
  const int level = int(state.range(0));
  const int mode = int(state.range(1));
  Fixture& f = fixture(level);
  const DepthCorrectOptions options = options_for(mode);
  DepthCorrectedRenderer renderer(*f.field, mode == 0 ? nullptr : f.proxy, threads());
  int frame = 0;
  double seconds = 0;
  DepthCorrectStats stats;
  for (auto _ : state) {
    auto image = renderer.render(view(frame++ % kViews), options, &stats);
    if (!image.ok()) {
      state.SkipWithError(image.status().to_string().c_str());
      return;
    }
    seconds += stats.seconds;
  }
  const double mean = seconds / frame;
  cpu_seconds()[{level, mode}] = mean;
  const auto plain = cpu_seconds().find({level, 0});  // mode 0 runs first
  state.counters["frame_ms"] = benchmark::Counter(1e3 * mean);
  if (mode != 0 && plain != cpu_seconds().end()) state.counters["x_plain"] = benchmark::Counter(mean / plain->second);
  state.SetLabel(mode_label(mode));
}

// The same frames through the compute shader (viewer/gpu_depth_corrected.h) on whatever GL
// OSMesa gives: llvmpipe here, the same CPU cores (all of them: llvmpipe's own threads, not
// SLF_THREADS). x_cpu: over the CPU row of the same level and mode; x_plain: over the GPU's
// own plain row. The shader's compilation (Create) is not timed, the first frame is apart
// (first_ms).
void BM_GpuDepthCorrectFrame(benchmark::State& state) {
  const int level = int(state.range(0));
  const int mode = int(state.range(1));
  Fixture& f = fixture(level);
  static std::unique_ptr<RenderBackend> backend = [] {
    auto made = make_osmesa_backend();
    return made.ok() ? std::move(made).value() : nullptr;
  }();
  if (!backend) {
    state.SkipWithError("no OSMesa context");
    return;
  }
  auto renderer = GpuDepthCorrectedRenderer::Create(*backend, *f.field, mode == 0 ? nullptr : f.proxy);
  if (!renderer.ok()) {
    state.SkipWithError(renderer.status().to_string().c_str());
    return;
  }
  const DepthCorrectOptions options = options_for(mode);
  // The first dispatch may compile llvmpipe's variant of the shader (seconds on a cold shader
  // cache): apart, untimed.
  DepthCorrectStats stats;
  if (auto first = (*renderer)->render(view(0), options, &stats); !first.ok()) {
    state.SkipWithError(first.status().to_string().c_str());
    return;
  }
  const double first_seconds = stats.seconds;
  int frame = 0;
  double seconds = 0;
  for (auto _ : state) {
    auto image = (*renderer)->render(view(frame++ % kViews), options, &stats);
    if (!image.ok()) {
      state.SkipWithError(image.status().to_string().c_str());
      return;
    }
    seconds += stats.seconds;
  }
  static std::map<int, double> plain_seconds;
  const double mean = seconds / frame;
  if (mode == 0) plain_seconds[level] = mean;
  state.counters["frame_ms"] = benchmark::Counter(1e3 * mean);
  if (mode != 0 && plain_seconds.count(level)) state.counters["x_plain"] = benchmark::Counter(mean / plain_seconds[level]);
  if (const auto cpu = cpu_seconds().find({level, mode}); cpu != cpu_seconds().end())
    state.counters["x_cpu"] = benchmark::Counter(mean / cpu->second);
  state.counters["first_ms"] = benchmark::Counter(1e3 * first_seconds);
  state.SetLabel(std::string("GPU ") + mode_label(mode));
}

// SLF_BENCH_FRAMES=N: exactly N frames per row (instruction counts per frame under callgrind).
void fixed_frames(benchmark::internal::Benchmark* b) {
  if (const char* n = std::getenv("SLF_BENCH_FRAMES")) b->Iterations(std::max(1, std::atoi(n)));
}
BENCHMARK(BM_DepthCorrectFrame)
    ->ArgNames({"level", "mode"})
    ->ArgsProduct({{5, 6}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Apply(fixed_frames);
BENCHMARK(BM_GpuDepthCorrectFrame)
    ->ArgNames({"level", "mode"})
    ->ArgsProduct({{5, 6}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Apply(fixed_frames);

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
