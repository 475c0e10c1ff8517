// Viewer frame rate, the paper's table: a 65,538-vertex field (octahedron level 7, directional
// level 4) at 512 x 512, colour lookup (CPU) and drawing (GL) timed apart. Baseline in the
// same run: the same positional mesh drawn with fixed vertex colours (no lookup), so
// `x_fixed_colour` is the cost of the light field itself.
//
// BM_FieldFrame/source:file reads a real .slf through the reader (viewer/reader_colour_source.h,
// incremental decoding with per-worker cursors): the analytic inner sphere converted once at
// start-up (build_field, 15 % of the coefficients, the paper's setting) into a temporary file.
// source:memory evaluates the same analytic field at the directional samples instead (no
// decoding): the difference between the two is the reader's decoding cost.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include <filesystem>

#include "converters/field_builder.h"
#include "scene/camera.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/loaded_field.h"
#include "viewer/reader_colour_source.h"

namespace slf {
namespace {

constexpr int kSide = 512;

struct Fixture {
  std::unique_ptr<RenderBackend> backend;
  LoadedField field;
  std::unique_ptr<FieldRenderer> renderer;
  LoadedField file_field;
  std::unique_ptr<FieldRenderer> file_renderer;
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;
  std::vector<uint8_t> fixed_rgba;
};

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    auto backend = make_osmesa_backend();
    if (!backend.ok()) {
      std::fprintf(stderr, "%s\n", backend.status().to_string().c_str());
      std::abort();
    }
    x.backend = std::move(backend).value();
    auto field = make_demo_field(PositionalBase::kOctahedron, 7, 4);
    if (!field.ok()) std::abort();
    x.field = std::move(field).value();
    auto renderer = FieldRenderer::Create(x.field.geometry, x.field.source.get());
    if (!renderer.ok()) std::abort();
    x.renderer = std::make_unique<FieldRenderer>(std::move(renderer).value());
    for (const auto& u : x.field.geometry.unit_vertices) {
      x.positions.push_back(glm::vec3(u));
      const auto c = test_pattern_colour(u, -u);
      x.fixed_rgba.insert(x.fixed_rgba.end(), c.begin(), c.end());
    }
    for (const auto& t : x.field.geometry.triangles) x.indices.insert(x.indices.end(), t.begin(), t.end());

    const std::string path =
        (std::filesystem::temp_directory_path() / "slf_bench_viewer_o7_d4.slf").string();
    BuildOptions build;
    build.positional_level = 7;
    build.directional_level = 4;
    build.centre = glm::dvec3(0.0);
    build.radius = 1.0;
    build.rgba = true;
    build.alpha = 0.15;
    build.progress = Progress::Mode::kQuiet;
    std::fprintf(stderr, "bench_viewer: converting the 65,538-vertex field to %s ...\n", path.c_str());
    auto built = build_field(InnerSphereSource{}, build, path);
    if (!built.ok()) {
      std::fprintf(stderr, "%s\n", built.status().to_string().c_str());
      std::abort();
    }
    auto file_field = open_field(path, {.threads = 0, .open = {}});
    if (!file_field.ok()) std::abort();
    x.file_field = std::move(file_field).value();
    std::filesystem::remove(path);  // the mapping stays valid while the field is open
    auto file_renderer = FieldRenderer::Create(x.file_field.geometry, x.file_field.source.get());
    if (!file_renderer.ok()) std::abort();
    x.file_renderer = std::make_unique<FieldRenderer>(std::move(file_renderer).value());
    return x;
  }();
  return f;
}

Camera bench_camera(Projection projection, int frame) {
  Camera c;
  c.projection = projection;
  c.width = kSide;
  c.height = kSide;
  c.distance = 3.0;
  c.ortho_height = 2.2;
  c.fov_y_deg = 45;
  c.elevation_deg = 15;
  c.azimuth_deg = frame % 360;  // one degree per frame, as the paper's timing
  return c;
}

// The same mesh and frame, fixed colours, GL back-face culling: drawing only.
double fixed_colour_frame_seconds(Projection projection, int frame) {
  Fixture& f = fixture();
  const Camera cam = bench_camera(projection, frame);
  const auto t0 = std::chrono::steady_clock::now();
  FrameSetup setup;
  setup.width = cam.width;
  setup.height = cam.height;
  setup.view = cam.view_matrix();
  setup.projection = cam.projection_matrix(projection == Projection::kParallel ? 0.0 : 1.9, 4.1);
  DrawOptions options;
  options.cull_back_faces = true;
  if (!f.backend->begin_frame(setup).ok() ||
      !f.backend->draw_coloured_mesh({f.positions, f.indices, f.fixed_rgba}, options).ok() ||
      !f.backend->finish().ok())
    std::abort();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double fixed_colour_baseline(Projection projection) {
  double sum = 0;
  const int frames = 30;
  for (int k = 0; k < frames; ++k) sum += fixed_colour_frame_seconds(projection, k);
  return sum / frames;
}

void BM_FixedColourFrame(benchmark::State& state) {
  fixture();  // the one-time conversion stays out of the timing
  const Projection projection = state.range(0) ? Projection::kPerspective : Projection::kParallel;
  int frame = 0;
  double draw = 0;
  for (auto _ : state) draw += fixed_colour_frame_seconds(projection, frame++);
  state.counters["draw_ms"] = benchmark::Counter(1e3 * draw / double(frame));
  state.counters["fps"] = benchmark::Counter(double(frame) / draw);
  state.SetLabel(projection == Projection::kParallel ? "parallel" : "perspective");
}

void BM_FieldFrame(benchmark::State& state) {
  Fixture& f = fixture();
  const Projection projection = state.range(0) ? Projection::kPerspective : Projection::kParallel;
  const ColourFilter filter = state.range(1) ? ColourFilter::kLinear : ColourFilter::kNearest;
  const bool from_file = state.range(2) != 0;
  const double baseline = fixed_colour_baseline(projection);
  HybridView view(f.backend.get(), from_file ? f.file_renderer.get() : f.renderer.get(), {});
  ViewOptions options;
  options.filter = filter;
  int frame = 0;
  FrameTiming sum;
  for (auto _ : state) {
    auto t = view.render(bench_camera(projection, frame++), options);
    if (!t.ok()) {
      state.SkipWithError(t.status().to_string().c_str());
      return;
    }
    sum.cull_seconds += t->cull_seconds;
    sum.lookup_seconds += t->lookup_seconds;
    sum.draw_seconds += t->draw_seconds;
    sum.looked_up_vertices += t->looked_up_vertices;
  }
  const double n = double(frame);
  state.counters["cull_ms"] = benchmark::Counter(1e3 * sum.cull_seconds / n);
  state.counters["lookup_ms"] = benchmark::Counter(1e3 * sum.lookup_seconds / n);
  state.counters["draw_ms"] = benchmark::Counter(1e3 * sum.draw_seconds / n);
  state.counters["fps"] = benchmark::Counter(n / sum.total_seconds());
  state.counters["vertices"] = benchmark::Counter(double(sum.looked_up_vertices) / n);
  state.counters["fixed_draw_ms"] = benchmark::Counter(1e3 * baseline);
  state.counters["x_fixed_colour"] = benchmark::Counter(sum.total_seconds() / n / baseline);
  state.SetLabel(std::string(projection == Projection::kParallel ? "parallel" : "perspective") +
                 (filter == ColourFilter::kLinear ? ", linear" : ", nearest") +
                 (from_file ? ", file" : ", memory"));
}

BENCHMARK(BM_FixedColourFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FieldFrame)
    ->ArgNames({"perspective", "linear", "file"})
    ->Args({0, 0, 1})->Args({1, 0, 1})->Args({0, 1, 1})->Args({1, 1, 1})
    ->Args({0, 0, 0})->Args({1, 0, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
