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
#include "format/rays/camera.h"
#include "viewer/gpu_decoder.h"
#include "viewer/hybrid_view.h"
#include "viewer/inner_sphere_source.h"
#include "viewer/loaded_field.h"
#include "viewer/output_image.h"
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

// The benchmark loop: one frame per iteration, one degree apart, timings summed; the first
// frame's image kept when asked. False (and the state marked) if a frame fails.
bool timed_frames(benchmark::State& state, HybridView& view, Projection projection, const ViewOptions& options,
                  FrameTiming& sum, int& frames, RgbaImage* first_image = nullptr) {
  frames = 0;
  for (auto _ : state) {
    auto t = view.render(bench_camera(projection, frames), options);
    if (!t.ok()) {
      state.SkipWithError(t.status().to_string().c_str());
      return false;
    }
    if (frames == 0 && first_image) *first_image = *view.image();
    ++frames;
    sum.cull_seconds += t->cull_seconds;
    sum.lookup_seconds += t->lookup_seconds;
    sum.draw_seconds += t->draw_seconds;
    sum.looked_up_vertices += t->looked_up_vertices;
  }
  return true;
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
  const ColourFilter filter = state.range(1) ? ColourFilter::kInterpolated : ColourFilter::kNearest;
  const bool from_file = state.range(2) != 0;
  const double baseline = fixed_colour_baseline(projection);
  HybridView view(f.backend.get(), from_file ? f.file_renderer.get() : f.renderer.get(), {});
  ViewOptions options;
  options.filter = filter;
  int frame = 0;
  FrameTiming sum;
  if (!timed_frames(state, view, projection, options, sum, frame)) return;
  const double n = double(frame);
  state.counters["cull_ms"] = benchmark::Counter(1e3 * sum.cull_seconds / n);
  state.counters["lookup_ms"] = benchmark::Counter(1e3 * sum.lookup_seconds / n);
  state.counters["draw_ms"] = benchmark::Counter(1e3 * sum.draw_seconds / n);
  state.counters["fps"] = benchmark::Counter(n / sum.total_seconds());
  state.counters["vertices"] = benchmark::Counter(double(sum.looked_up_vertices) / n);
  state.counters["fixed_draw_ms"] = benchmark::Counter(1e3 * baseline);
  state.counters["x_fixed_colour"] = benchmark::Counter(sum.total_seconds() / n / baseline);
  state.SetLabel(std::string(projection == Projection::kParallel ? "parallel" : "perspective") +
                 (filter == ColourFilter::kInterpolated ? ", linear" : ", nearest") +
                 (from_file ? ", file" : ", memory"));
}

// Level-of-detail reads (spec/viewer.md section 10): the file's field served at directional
// level 4 - lod from the coarser Haar averages. Baseline in the same run: the full-detail
// lookup (lod 0, incremental cursors) over the same frames, so `x_lookup_vs_full` is the
// lookup-time ratio; `psnr_vs_full_db` compares frame 0 at this level with frame 0 at full
// detail (the picture the level gives up).
// Mean lookup and total seconds of `frames` frames of the file's field through the CPU-lookup
// path at its current level of detail: the baseline of the LOD and GPU rows. Frame 0's
// picture goes to first_image when asked.
struct MeanFrame {
  double lookup_seconds = 0, total_seconds = 0;
};
MeanFrame cpu_path_mean_frame(Projection projection, ColourFilter filter, int frames,
                              RgbaImage* first_image = nullptr) {
  Fixture& f = fixture();
  HybridView view(f.backend.get(), f.file_renderer.get(), {});
  ViewOptions options;
  options.filter = filter;
  MeanFrame mean;
  for (int k = 0; k < frames; ++k) {
    auto t = view.render(bench_camera(projection, k), options);
    if (!t.ok()) std::abort();
    mean.lookup_seconds += t->lookup_seconds;
    mean.total_seconds += t->total_seconds();
    if (k == 0 && first_image) *first_image = *view.image();
  }
  mean.lookup_seconds /= frames;
  mean.total_seconds /= frames;
  return mean;
}

void BM_LodFrame(benchmark::State& state) {
  Fixture& f = fixture();
  auto& source = static_cast<ReaderColourSource&>(*f.file_field.source);
  const int lod = int(state.range(0));
  const Projection projection = state.range(1) ? Projection::kPerspective : Projection::kParallel;
  const ColourFilter filter = state.range(2) ? ColourFilter::kInterpolated : ColourFilter::kNearest;
  RgbaImage full, coarse;
  if (!source.set_level_of_detail(0).ok()) std::abort();
  const double full_lookup = cpu_path_mean_frame(projection, filter, 10, &full).lookup_seconds;
  if (!source.set_level_of_detail(lod).ok()) std::abort();
  HybridView view(f.backend.get(), f.file_renderer.get(), {});
  ViewOptions options;
  options.filter = filter;
  int frame = 0;
  FrameTiming sum;
  const bool ran = timed_frames(state, view, projection, options, sum, frame, &coarse);
  if (!source.set_level_of_detail(0).ok()) std::abort();
  if (!ran) return;  // the fixture's field, as the others expect
  const double n = double(std::max(1, frame));
  state.counters["lookup_ms"] = benchmark::Counter(1e3 * sum.lookup_seconds / n);
  state.counters["draw_ms"] = benchmark::Counter(1e3 * sum.draw_seconds / n);
  state.counters["full_lookup_ms"] = benchmark::Counter(1e3 * full_lookup);
  state.counters["x_lookup_vs_full"] = benchmark::Counter(sum.lookup_seconds / n / full_lookup);
  state.counters["psnr_vs_full_db"] = benchmark::Counter(lod == 0 ? 99.0 : psnr_rgb(coarse, full));
  state.SetLabel("directional level " + std::to_string(4 - lod) +
                 (projection == Projection::kParallel ? ", parallel" : ", perspective") +
                 (filter == ColourFilter::kInterpolated ? ", linear" : ", nearest"));
}

// GPU decoding (spec/viewer.md section 11) against the CPU-lookup path on the same file, the
// same frames, in the same run: `x_vs_cpu` = GPU frame time / CPU frame time. On OSMesa the
// "GPU" is llvmpipe, i.e. the shader runs on the CPU cores too.
void BM_GpuDecodeFrame(benchmark::State& state) {
  Fixture& f = fixture();
  const Projection projection = state.range(0) ? Projection::kPerspective : Projection::kParallel;
  const ColourFilter filter = state.range(1) ? ColourFilter::kInterpolated : ColourFilter::kNearest;
  auto renderer = FieldRenderer::Create(f.file_field.geometry, f.file_field.source.get());
  if (!renderer.ok()) std::abort();
  const Field& field = static_cast<ReaderColourSource&>(*f.file_field.source).field();
  auto decoder = GpuFieldDecoder::Create(*f.backend, field, renderer->field_positions());
  if (!decoder.ok()) {
    state.SkipWithError(decoder.status().to_string().c_str());
    return;
  }
  renderer->set_gpu_decoder(decoder->get());
  HybridView view(f.backend.get(), &*renderer, {});
  ViewOptions options;
  options.filter = filter;
  if (!view.render(bench_camera(projection, 0), options).ok()) std::abort();  // shader JIT on first use
  const double cpu = cpu_path_mean_frame(projection, filter, 10).total_seconds;
  int frame = 0;
  FrameTiming sum;
  if (!timed_frames(state, view, projection, options, sum, frame)) return;
  const double n = double(std::max(1, frame));
  state.counters["cull_ms"] = benchmark::Counter(1e3 * sum.cull_seconds / n);
  state.counters["decode_draw_ms"] = benchmark::Counter(1e3 * sum.draw_seconds / n);
  state.counters["cpu_path_ms"] = benchmark::Counter(1e3 * cpu);
  state.counters["x_vs_cpu"] = benchmark::Counter((sum.cull_seconds + sum.draw_seconds) / n / cpu);
  state.counters["vertices"] = benchmark::Counter(double(sum.looked_up_vertices) / n);
  state.counters["uploaded_mb"] = benchmark::Counter(double((*decoder)->uploaded_bytes()) / 1e6);
  state.SetLabel(std::string(projection == Projection::kParallel ? "parallel" : "perspective") +
                 (filter == ColourFilter::kInterpolated ? ", linear, " : ", nearest, ") + f.backend->description());
}

BENCHMARK(BM_FixedColourFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FieldFrame)
    ->ArgNames({"perspective", "linear", "file"})
    ->Args({0, 0, 1})->Args({1, 0, 1})->Args({0, 1, 1})->Args({1, 1, 1})
    ->Args({0, 0, 0})->Args({1, 0, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GpuDecodeFrame)
    ->ArgNames({"perspective", "linear"})
    ->Args({0, 0})->Args({1, 0})->Args({1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LodFrame)
    ->ArgNames({"lod", "perspective", "linear"})
    ->Args({1, 1, 0})->Args({2, 1, 0})->Args({3, 1, 0})->Args({1, 1, 1})->Args({2, 1, 1})->Args({3, 1, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
