// Random access from open (issue 15 item 2): the first frame of a turntable against the steady
// state, for the same field stored four ways, in one run:
//
//   zstd-1.0      UDAT as one zstd frame (format 1.0): the first lookup decodes all of it
//   zstd-framed   UDAT as one zstd frame per group, indexed by UFRM (format 1.1)
//   raw-1.0       UDAT uncompressed, mmapped; the chunk's CRC covers all of it
//   raw-framed    UDAT uncompressed and framed: each group's CRC checked when first touched
//   zstd-1.0-again  an identical copy of the first (the noise check)
//   raw-array     the field decoded once into a plain (vertex, direction) array, looked up by
//                 the same viewer code: the baseline of `first_x_raw` and `steady_x_raw`
//
// Each variant is rewritten from one source field (the same coded units: only the container
// differs), opened fresh, and driven by the viewer's own code (FieldRenderer::prepare over
// ReaderColourSource: culling, directions, lookups; no drawing): frame 0 is the first frame,
// frames 1..kFrames-1 (1 degree apart, as `slf view --turntable 360`) the steady state.
// Repeats are interleaved (variant after variant, then again) and reported as min and median;
// times are process CPU time (all lookup threads), which a loaded machine disturbs far less
// than wall time. The counter `first_over_steady` is the target (<= 3). Each coded row
// then replays frames 1..kFrames-1 interpolated (`interp_over_nearest`, target <= 2) and
// nearest without the incremental cursors (`scratch_over_incremental`: what they save);
// `nearest_decoding_frames` and `interp_decoding_frames` say in how many of those 23 frames the
// lookups decoded (recomputed path levels for most vertices), which decides where each median
// falls. A fifth row
// times a second, identical copy of the first: `identical_rows_noise` is how far the two differ
// (first frame or steady state, whichever more), and every label says TOO NOISY past 10 %.
//
// The source: SLF_BENCH_COLD_FIELD=path.slf (e.g. a level 7 / 5 conversion), else a field
// built here from the analytic inner sphere at octahedron level 6, directional level 5 (the
// reduced form: seconds). SLF_BENCH_COLD_KEEP=1 keeps the rewritten files in the temporary
// directory (slf_bench_cold_<row>.slf).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench/analytic_field.h"
#include "bench/rewrite_field.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"
#include "format/core/parallel.h"
#include "format/geometry/directional_sphere.h"
#include "format/rays/camera.h"
#include "slf/advanced.h"
#include "viewer/reader_colour_source.h"

namespace slf {
namespace {

constexpr int kFrames = 24;
constexpr int kRepeats = 5;

double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void die(const Status& s) {
  std::fprintf(stderr, "bench_cold_start: %s\n", s.to_string().c_str());
  std::abort();
}

// The raw-array baseline (issue 15 item 3): the same field decoded once into a plain
// (vertex, direction) array of RGBA8 and looked up by the same viewer code (nearest cell, the
// reader's split of vertices over the same number of workers). No decoding, no checks: what a
// frame costs when the field is not coded at all.
class RawArrayColourSource final : public VertexColourSource {
 public:
  static StatusOr<std::unique_ptr<RawArrayColourSource>> Create(const std::string& path) {
    SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> field, Field::Open(path));
    const FieldDescription& d = field->description();
    SLF_ASSIGN_OR_RETURN(DirectionalSphere ds, DirectionalSphere::Create(d.directional_level, d.directional_map));
    SLF_ASSIGN_OR_RETURN(UnitLayout layout, UnitLayout::Create(d.directional_level, int64_t(d.vertex_count)));
    auto out = std::unique_ptr<RawArrayColourSource>(new RawArrayColourSource(ds));
    out->vertices_ = int64_t(d.vertex_count);
    out->cells_ = ds.cell_count();
    out->rgba_.assign(size_t(out->vertices_ * out->cells_ * 4), 255);
    std::map<uint64_t, UnitImage> cache;
    for (int64_t v = 0; v < out->vertices_; ++v)
      for (int row = 0; row < ds.height(); ++row)
        for (int col = 0; col < ds.width(); ++col) {
          const UnitLayout::Location loc = layout.locate(v, row, col);
          auto it = cache.find(uint64_t(loc.unit));
          if (it == cache.end()) {
            if (cache.size() >= 64) cache.clear();
            SLF_ASSIGN_OR_RETURN(UnitImage img, slf::advanced::decode_unit(*field, uint64_t(loc.unit)));
            it = cache.emplace(uint64_t(loc.unit), std::move(img)).first;
          }
          const UnitImage& img = it->second;
          const uint8_t* px = &img.pixels[size_t(loc.row * kUnitSize + loc.col) * size_t(img.channels)];
          uint8_t* dst = &out->rgba_[size_t((v * out->cells_ + int64_t(row) * ds.width() + col) * 4)];
          std::copy(px, px + img.channels, dst);
        }
    return out;
  }
  int64_t vertex_count() const override { return vertices_; }
  bool has_alpha() const override { return false; }
  Status colours_for_direction(const glm::dvec3& direction, std::span<const uint32_t> vertices, ColourFilter filter,
                               std::span<uint8_t> rgba_out) override {
    if (filter != ColourFilter::kNearest) return Unsupported("raw array: nearest only");
    const Cell c = sphere_.locate_unchecked(direction);
    const int64_t cell = int64_t(c.row) * sphere_.width() + c.col;
    split(vertices.size(), [&](size_t i) {
      std::copy_n(&rgba_[size_t((int64_t(vertices[i]) * cells_ + cell) * 4)], 4, &rgba_out[i * 4]);
    });
    return Status::Ok();
  }
  Status colours_for_directions(std::span<const glm::dvec3> directions, std::span<const uint32_t> vertices,
                                ColourFilter filter, std::span<uint8_t> rgba_out) override {
    if (filter != ColourFilter::kNearest) return Unsupported("raw array: nearest only");
    split(vertices.size(), [&](size_t i) {
      const Cell c = sphere_.locate_unchecked(directions[i]);
      const int64_t cell = int64_t(c.row) * sphere_.width() + c.col;
      std::copy_n(&rgba_[size_t((int64_t(vertices[i]) * cells_ + cell) * 4)], 4, &rgba_out[i * 4]);
    });
    return Status::Ok();
  }

 private:
  explicit RawArrayColourSource(DirectionalSphere s) : sphere_(s) {}
  template <typename Fn>
  void split(size_t n, const Fn& fn) const {
    const int workers = resolve_thread_count(0);
    const size_t block = (n + size_t(workers) - 1) / size_t(workers);
    parallel_for(0, workers, [&](int64_t w) {
      for (size_t i = size_t(w) * block; i < std::min(n, size_t(w + 1) * block); ++i) fn(i);
    }, workers);
  }
  DirectionalSphere sphere_;
  int64_t vertices_ = 0, cells_ = 0;
  std::vector<uint8_t> rgba_;
};

struct Variant {
  std::string name;
  std::string path;
  uint64_t udat_stored = 0;
  std::vector<double> open_s, first_s, steady_s;  // one per repeat; steady: median of its frames
  // Coded rows, after the nearest turntable, the same frames 1..kFrames-1 again: interpolated
  // (incremental cursors), and nearest decoded from scratch (no cursors). Medians per repeat.
  std::vector<double> interpolated_s, scratch_s;
  // Of those frames, how many decoded (for most vertices) per repeat: every vertex looks up the
  // same direction, so a frame decodes for nearly all of them or for hardly any, and the
  // median frame is one that decodes when more than half do.
  std::vector<double> nearest_decoding, interpolated_decoding;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double minimum(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

Camera turntable_camera(int frame) {
  Camera c;
  c.projection = Projection::kParallel;
  c.width = c.height = 512;
  c.distance = 3.0;
  c.ortho_height = 2.2;
  c.elevation_deg = 15;
  c.azimuth_deg = frame;  // one degree per frame
  return c;
}

// The raw array, built once (decoding it is not part of any frame); its geometry is the field's.
struct RawBaseline {
  LoadedField geometry_source;  // only its geometry is used
  std::unique_ptr<RawArrayColourSource> source;
};
RawBaseline* raw_baseline = nullptr;

void measure(Variant& v) {
  const double t0 = cpu_seconds();
  const bool raw = v.name == "raw-array";
  StatusOr<LoadedField> loaded = raw ? StatusOr<LoadedField>(InvalidArgument("")) : open_field(v.path, {.threads = 0, .open = {}});
  if (!raw && !loaded.ok()) die(loaded.status());
  auto renderer = raw ? FieldRenderer::Create(raw_baseline->geometry_source.geometry, raw_baseline->source.get())
                      : FieldRenderer::Create(loaded->geometry, loaded->source.get());
  if (!renderer.ok()) die(renderer.status());
  const double t1 = cpu_seconds();
  std::vector<double> frames;
  auto* reader = raw ? nullptr : dynamic_cast<ReaderColourSource*>(loaded->source.get());
  auto misses = [&] { return reader ? reader->decode_stats().level_misses : 0; };
  // More path levels recomputed than half the vertices looked up: the rim's vertices, new to
  // the front each frame, recompute a few hundred in any frame.
  auto decoded = [&](uint64_t before, const FieldFrameStats& s) {
    return 2 * (misses() - before) > uint64_t(s.looked_up_vertices);
  };
  int decoding = 0;
  for (int k = 0; k < kFrames; ++k) {
    const uint64_t m = misses();
    const double a = cpu_seconds();
    auto stats = renderer->prepare(turntable_camera(k), ColourFilter::kNearest);
    if (!stats.ok()) die(stats.status());
    frames.push_back(cpu_seconds() - a);
    if (k > 0 && decoded(m, *stats)) ++decoding;
  }
  v.open_s.push_back(t1 - t0);
  v.first_s.push_back(frames[0]);
  v.steady_s.push_back(median(std::vector<double>(frames.begin() + 1, frames.end())));
  if (raw) return;
  v.nearest_decoding.push_back(decoding);
  auto steady = [&](ColourFilter filter) {
    std::vector<double> t;
    decoding = 0;
    for (int k = 0; k < kFrames; ++k) {
      const uint64_t m = misses();
      const double a = cpu_seconds();
      auto stats = renderer->prepare(turntable_camera(k), filter);
      if (!stats.ok()) die(stats.status());
      if (k > 0) t.push_back(cpu_seconds() - a);  // frame 0 follows a jump back of 23 degrees
      if (k > 0 && decoded(m, *stats)) ++decoding;
    }
    return median(t);
  };
  v.interpolated_s.push_back(steady(ColourFilter::kInterpolated));
  v.interpolated_decoding.push_back(decoding);
  reader->set_incremental(false);
  v.scratch_s.push_back(steady(ColourFilter::kNearest));
  reader->set_incremental(true);
}

std::vector<Variant>& variants() {
  static std::vector<Variant> all = [] {
    const auto dir = std::filesystem::temp_directory_path();
    std::string source;
    if (const char* p = std::getenv("SLF_BENCH_COLD_FIELD")) {
      source = p;
    } else {
      source = (dir / "slf_bench_cold_source.slf").string();
      std::fprintf(stderr, "bench_cold_start: converting the analytic field (level 6 / 5) ...\n");
      if (Status s = bench::build_analytic_field(source); !s.ok()) die(s);
    }
    std::vector<Variant> out;
    WriterOptions zstd = WriterOptions::all_zstd(3), raw;
    raw.index = raw.tables = raw.mesh = raw.metadata = {true, 3};
    const auto field = Field::Open(source);
    if (!field.ok()) die(field.status());
    const uint32_t g = uint32_t((*field)->description().group_size);
    // "zstd-1.0 again" is an identical file: the noise check (issue 15 item 4).
    for (auto [name, opts, frame] : {std::tuple{"zstd-1.0", zstd, 0u}, {"zstd-framed", zstd, g},
                                     {"raw-1.0", raw, 0u}, {"raw-framed", raw, g},
                                     {"zstd-1.0-again", zstd, 0u}}) {
      Variant v;
      v.name = name;
      v.path = (dir / ("slf_bench_cold_" + v.name + ".slf")).string();
      opts.unit_frame_units = frame;
      std::fprintf(stderr, "bench_cold_start: writing %s ...\n", v.path.c_str());
      if (Status s = slf::bench::rewrite_field(source, v.path, opts); !s.ok()) die(s);
      auto f = Field::Open(v.path);
      if (!f.ok()) die(f.status());
      for (const auto& c : (*f)->file_header().chunks)
        if (c.type == "UDAT") v.udat_stored = c.stored_length;
      out.push_back(std::move(v));
    }
    {
      static RawBaseline baseline;
      std::fprintf(stderr, "bench_cold_start: decoding the field into a raw array ...\n");
      auto loaded = open_field(out[0].path, {.threads = 0, .open = {}});
      if (!loaded.ok()) die(loaded.status());
      auto raw_source = RawArrayColourSource::Create(out[0].path);
      if (!raw_source.ok()) die(raw_source.status());
      baseline.geometry_source = std::move(*loaded);
      baseline.source = std::move(*raw_source);
      raw_baseline = &baseline;
      Variant v;
      v.name = "raw-array";
      v.udat_stored = 0;
      out.push_back(std::move(v));
    }
    // Interleaved: every variant once, then every variant again, so slow phases of a shared
    // machine fall on all of them alike.
    for (int r = 0; r < kRepeats; ++r)
      for (Variant& v : out) measure(v);
    // SLF_BENCH_COLD_KEEP=1 keeps the rewritten files (e.g. to time slf-viewer on them).
    if (!std::getenv("SLF_BENCH_COLD_KEEP"))
      for (Variant& v : out)
        if (!v.path.empty()) std::filesystem::remove(v.path);
    if (!std::getenv("SLF_BENCH_COLD_FIELD")) std::filesystem::remove(source);
    return out;
  }();
  return all;
}

void BM_ColdStart(benchmark::State& state) {
  Variant& v = variants()[size_t(state.range(0))];
  for (auto _ : state) benchmark::DoNotOptimize(v.first_s.size());
  state.counters["open_ms_min"] = 1e3 * minimum(v.open_s);
  state.counters["first_ms_min"] = 1e3 * minimum(v.first_s);
  state.counters["first_ms_med"] = 1e3 * median(v.first_s);
  state.counters["steady_ms_min"] = 1e3 * minimum(v.steady_s);
  state.counters["steady_ms_med"] = 1e3 * median(v.steady_s);
  state.counters["first_over_steady"] = median(v.first_s) / median(v.steady_s);
  state.counters["udat_MB"] = double(v.udat_stored) / 1e6;
  // Noise: the spread of the repeated first frames (max / min - 1).
  state.counters["first_spread"] = *std::max_element(v.first_s.begin(), v.first_s.end()) / minimum(v.first_s) - 1;
  // Two identical files must time within 10 %, or the machine was too noisy for the rows.
  const std::vector<Variant>& all = variants();
  const double noise = std::max(std::abs(median(all[4].first_s) / median(all[0].first_s) - 1),
                                std::abs(median(all[4].steady_s) / median(all[0].steady_s) - 1));
  state.counters["identical_rows_noise"] = noise;
  // Against the raw array (row 5), cold (first frame) and steady state apart.
  state.counters["first_x_raw"] = median(v.first_s) / median(all[5].first_s);
  state.counters["steady_x_raw"] = median(v.steady_s) / median(all[5].steady_s);
  // Issue 15 item 3: interpolated against nearest, and decoding from scratch against the
  // incremental cursors, both steady state, same field and frames (coded rows only).
  if (!v.interpolated_s.empty()) {
    state.counters["interp_ms_med"] = 1e3 * median(v.interpolated_s);
    state.counters["interp_over_nearest"] = median(v.interpolated_s) / median(v.steady_s);
    state.counters["scratch_ms_med"] = 1e3 * median(v.scratch_s);
    state.counters["scratch_over_incremental"] = median(v.scratch_s) / median(v.steady_s);
    state.counters["nearest_decoding_frames"] = median(v.nearest_decoding);
    state.counters["interp_decoding_frames"] = median(v.interpolated_decoding);
  }
  state.SetLabel(v.name + (noise > 0.10 ? " (TOO NOISY: identical files differ by more than 10 %)" : ""));
}

BENCHMARK(BM_ColdStart)->DenseRange(0, 5)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
