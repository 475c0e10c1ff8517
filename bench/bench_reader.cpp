// The reader against the codec's in-memory lookup, in the same run: open time (lazy and eager,
// mmap and pread) and per-lookup time for the hot path (all vertices at one direction, with
// cursors, along a turntable of directions). Counters: `vs_codec` = reader time per lookup over
// the codec's on the same coded units in memory; `vs_read_file` = open + first lookup over
// reading the whole file into memory.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "format/codec/unit_codec.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"
#include "format/core/crc32c.h"
#include "format/core/file_io.h"
#include "slf.h"
#include "slf/advanced.h"
#include "slf/field.h"

namespace {

using namespace slf;

constexpr int kFrames = 36;  // turntable: 10 degree steps

struct Fixture {
  std::string path;
  FieldDescription desc;
  std::vector<EncodedGroup> groups;
  std::unique_ptr<UnitLayout> layout;
  std::vector<std::vector<uint8_t>> offsets;  // per unit, little-endian, for make_view
  double codec_ns_per_lookup = 0;  // the lookup baseline, measured once
  double read_file_ns = 0;          // the open baseline: reading the whole file into memory
};

// Thread CPU time: the ratios stay meaningful on a loaded machine, where wall time is not.
double cpu_ns() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e9 + double(t.tv_nsec);
}

glm::dvec3 turntable(int frame) {
  const double a = 2 * M_PI * frame / kFrames;
  return {std::sin(a), -0.35, -std::cos(a)};  // viewing rays into the sphere
}

// The codec alone: the same lookups straight from the in-memory coded units.
double codec_frame(const Fixture& f, std::vector<PathCursor>& cursors, const DirectionalSphere& ds, int frame, uint64_t* sink) {
  const Cell cell = ds.locate_unchecked(turntable(frame));
  const double start = cpu_ns();
  for (uint64_t v = 0; v < f.desc.vertex_count; ++v) {
    const auto loc = f.layout->locate(int64_t(v), cell.row, cell.col);
    const EncodedGroup& g = f.groups[size_t(loc.unit / f.desc.group_size)];
    const size_t in_group = size_t(loc.unit % f.desc.group_size);
    const UnitView view = make_view(g.units[in_group], f.offsets[size_t(loc.unit)], g.table ? &*g.table : nullptr,
                                    f.desc.channels);
    uint8_t px[4];
    decode_pixel_incremental(view, loc.row, loc.col, cursors[v], px);
    *sink += px[0];
  }
  return cpu_ns() - start;
}

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.path = (std::filesystem::temp_directory_path() / ("slf-bench-reader-" + std::to_string(::getpid()) + ".slf")).string();
    x.desc.positional_level = 4;  // 1026 vertices, 129 units of level-4 spheres
    x.desc.directional_level = 4;
    x.desc.group_size = 8;
    x.desc.vertex_count = uint64_t(positional_vertex_count(x.desc.positional_base, x.desc.positional_level));
    x.layout = std::make_unique<UnitLayout>(*UnitLayout::Create(x.desc.directional_level, int64_t(x.desc.vertex_count)));
    const int w = x.layout->sphere_width(), h = x.layout->sphere_height();
    std::vector<uint8_t> sphere(size_t(w * h * 3));
    auto fill = [&](int64_t v) -> const uint8_t* {
      for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c)
          for (int k = 0; k < 3; ++k)
            sphere[size_t((r * w + c) * 3 + k)] =
                uint8_t(128 + 100 * std::sin(0.2 * r + 0.01 * double(v) + k) * std::cos(0.15 * c - 0.02 * double(v)));
      return sphere.data();
    };
    auto writer = FieldWriter::Create(x.path, x.desc, {});
    EncodeOptions eo;
    eo.kmeans_iterations = 4;
    for (int64_t u = 0; u < x.layout->unit_count(); u += x.desc.group_size) {
      std::vector<UnitImage> units;
      for (int64_t k = u; k < std::min<int64_t>(x.layout->unit_count(), u + x.desc.group_size); ++k)
        units.push_back(*x.layout->gather_unit(k, 3, fill));
      x.groups.push_back(*encode_group(units, eo));
      if (!(*writer)->add_group(x.groups.back()).ok()) std::abort();
    }
    if (!(*writer)->finish().ok()) std::abort();

    for (const auto& g : x.groups)
      for (const auto& u : g.units) x.offsets.push_back(serialise_offsets(u));
    std::vector<PathCursor> cursors(x.desc.vertex_count);
    const auto ds = *DirectionalSphere::Create(x.desc.directional_level, x.desc.directional_map);
    uint64_t sink = 0;
    for (int f = 0; f < kFrames; ++f) codec_frame(x, cursors, ds, f, &sink);  // warm
    double total = 0;
    constexpr int kReps = 10;
    for (int rep = 0; rep < kReps; ++rep)
      for (int f = 0; f < kFrames; ++f) total += codec_frame(x, cursors, ds, f, &sink);
    benchmark::DoNotOptimize(sink);
    x.codec_ns_per_lookup = total / (double(kReps) * kFrames * double(x.desc.vertex_count));
    double best = 1e300;
    for (int rep = 0; rep < 20; ++rep) {
      const double start = cpu_ns();
      auto bytes = read_file(x.path, uint64_t(1) << 30);
      benchmark::DoNotOptimize(bytes);
      best = std::min(best, cpu_ns() - start);
    }
    x.read_file_ns = best;
    return x;
  }();
  return f;
}

void BM_CodecInMemoryLookup(benchmark::State& state) {
  const Fixture& f = fixture();
  std::vector<PathCursor> cursors(f.desc.vertex_count);
  const auto ds = *DirectionalSphere::Create(f.desc.directional_level, f.desc.directional_map);
  uint64_t sink = 0;
  int frame = 0;
  for (auto _ : state) codec_frame(f, cursors, ds, frame++ % kFrames, &sink);
  benchmark::DoNotOptimize(sink);
  state.counters["ns_per_lookup"] = benchmark::Counter(double(state.iterations()) * double(f.desc.vertex_count),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CodecInMemoryLookup)->Unit(benchmark::kMicrosecond);

void BM_ReaderLookup(benchmark::State& state) {
  const Fixture& f = fixture();
  OpenOptions o;
  o.mode = state.range(0) == 0 ? OpenMode::kMmap : OpenMode::kPread;
  const Filter filter = state.range(1) == 0 ? Filter::kNearest : Filter::kInterpolated;
  auto field = Field::Open(f.path, o);
  if (!field.ok()) {
    state.SkipWithError(field.status().to_string().c_str());
    return;
  }
  LookupCursor cursor(**field);
  std::vector<Rgba> out(f.desc.vertex_count);
  for (int fr = 0; fr < kFrames; ++fr)  // warm: chunks loaded, units checked
    if (!(*field)->lookup_vertices(turntable(fr), 0, out, filter, &cursor).ok()) std::abort();
  int frame = 0;
  double ns = 0;
  for (auto _ : state) {
    const double start = cpu_ns();
    if (!(*field)->lookup_vertices(turntable(frame++ % kFrames), 0, out, filter, &cursor).ok()) std::abort();
    benchmark::DoNotOptimize(out.data());
    ns += cpu_ns() - start;
  }
  const double lookups = double(state.iterations()) * double(f.desc.vertex_count);
  state.counters["vs_codec"] = ns / lookups / f.codec_ns_per_lookup;
  state.counters["ns_per_lookup"] = benchmark::Counter(lookups, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["hit_rate"] = cursor.stats.hit_rate();
  state.SetLabel(std::string(o.mode == OpenMode::kMmap ? "mmap" : "pread") +
                 (filter == Filter::kNearest ? " nearest" : " interpolated"));
  state.counters["codec_ns_per_lookup"] = f.codec_ns_per_lookup;
}
BENCHMARK(BM_ReaderLookup)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMicrosecond);

void BM_Open(benchmark::State& state) {
  const Fixture& f = fixture();
  OpenOptions o;
  o.mode = state.range(0) == 0 ? OpenMode::kMmap : OpenMode::kPread;
  o.eager = state.range(1) != 0;
  double ns = 0;
  for (auto _ : state) {
    const double start = cpu_ns();
    auto field = Field::Open(f.path, o);
    if (!field.ok()) {
      state.SkipWithError(field.status().to_string().c_str());
      return;
    }
    Rgba c{};
    if (!(*field)->lookup_vertices({0, 0, -1}, 0, std::span<Rgba>(&c, 1)).ok()) std::abort();
    benchmark::DoNotOptimize(c);
    ns += cpu_ns() - start;
  }
  state.counters["vs_read_file"] = ns / double(state.iterations()) / f.read_file_ns;
  state.SetLabel(std::string(o.mode == OpenMode::kMmap ? "mmap" : "pread") + (o.eager ? " eager" : " lazy") +
                 " (open + first lookup)");
  state.counters["file_bytes"] = double(std::filesystem::file_size(f.path));
}
BENCHMARK(BM_Open)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMicrosecond);

// Whole directional spheres (Field::decode_sphere and the C API's slf_decode_sphere) against
// decoding the units that hold them with Field::decode_unit, in the same run, at directional
// levels 4-8 (octahedron level 1: 18 spheres; 3 units at level 4, 576 at level 8). Counters:
// `samples_per_s` (sphere samples returned), `unit_samples_per_s` (the baseline: unit pixels
// decoded, padding slots included), `vs_decode_unit` = the first over the second.
struct SphereFixture {
  std::string path;
  std::unique_ptr<Field> field;
  double unit_ns_per_sample = 0;  // Field::decode_unit over every unit, per pixel
  ~SphereFixture() {
    std::error_code ignored;
    if (!path.empty()) std::filesystem::remove(path, ignored);
  }
};

const SphereFixture& sphere_fixture(int level) {
  static std::map<int, SphereFixture> made;
  auto it = made.find(level);
  if (it != made.end()) return it->second;
  SphereFixture& x = made[level];
  x.path = (std::filesystem::temp_directory_path() /
            ("slf-bench-sphere-" + std::to_string(::getpid()) + "-" + std::to_string(level) + ".slf")).string();
  FieldDescription d;
  d.positional_level = 1;
  d.directional_level = level;
  d.group_size = 4;
  d.vertex_count = uint64_t(positional_vertex_count(d.positional_base, d.positional_level));
  const auto layout = *UnitLayout::Create(level, int64_t(d.vertex_count));
  const int w = layout.sphere_width(), h = layout.sphere_height();
  std::vector<uint8_t> sphere(size_t(w) * size_t(h) * 3);
  auto fill = [&](int64_t v) -> const uint8_t* {
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        for (int k = 0; k < 3; ++k)
          sphere[(size_t(r) * size_t(w) + size_t(c)) * 3 + size_t(k)] = uint8_t(
              128 + 100 * std::sin(0.05 * r + 0.3 * double(v) + k) * std::cos(0.04 * c - 0.2 * double(v)));
    return sphere.data();
  };
  auto writer = FieldWriter::Create(x.path, d, {});
  if (!writer.ok()) std::abort();
  EncodeOptions eo;
  eo.kmeans_iterations = 2;
  for (int64_t u = 0; u < layout.unit_count(); u += d.group_size) {
    std::vector<UnitImage> units;
    for (int64_t k = u; k < std::min<int64_t>(layout.unit_count(), u + d.group_size); ++k)
      units.push_back(*layout.gather_unit(k, 3, fill));
    if (!(*writer)->add_group(*encode_group(units, eo)).ok()) std::abort();
  }
  if (!(*writer)->finish().ok()) std::abort();
  x.field = std::move(Field::Open(x.path)).value();
  if (!x.field->verify_all().ok()) std::abort();
  double best = 1e300;
  for (int rep = 0; rep < 3; ++rep) {
    const double start = cpu_ns();
    for (uint64_t u = 0; u < x.field->unit_count(); ++u) benchmark::DoNotOptimize(slf::advanced::decode_unit(*x.field, u)->pixels.data());
    best = std::min(best, cpu_ns() - start);
  }
  x.unit_ns_per_sample = best / (double(x.field->unit_count()) * kUnitPixels);
  return x;
}

void BM_DecodeSphere(benchmark::State& state) {
  const int level = int(state.range(0));
  const bool c_api = state.range(1) != 0;
  const SphereFixture& f = sphere_fixture(level);
  const Field& field = *f.field;
  slf_field* handle = nullptr;
  if (c_api && slf_open(f.path.c_str(), nullptr, &handle) != SLF_OK) {
    state.SkipWithError(slf_last_error_message());
    return;
  }
  const size_t bytes = size_t(sphere_samples(level)) * 3;
  std::vector<uint8_t> out(bytes);
  double ns = 0;
  uint64_t vertex = 0;
  for (auto _ : state) {
    const double start = cpu_ns();
    if (c_api) {
      if (slf_decode_sphere(handle, vertex, out.data(), out.size()) != SLF_OK) std::abort();
      benchmark::DoNotOptimize(out.data());
    } else {
      benchmark::DoNotOptimize(field.decode_sphere(vertex)->data());
    }
    ns += cpu_ns() - start;
    vertex = (vertex + 1) % field.vertex_count();
  }
  if (handle) slf_close(handle);
  const double samples = double(state.iterations()) * double(sphere_samples(level));
  state.counters["samples_per_s"] = samples / (ns * 1e-9);
  state.counters["unit_samples_per_s"] = 1e9 / f.unit_ns_per_sample;
  state.counters["vs_decode_unit"] = (samples / ns) * f.unit_ns_per_sample;
  state.SetLabel(std::string(c_api ? "slf_decode_sphere" : "Field::decode_sphere") + ", level " + std::to_string(level));
}
BENCHMARK(BM_DecodeSphere)->ArgsProduct({{4, 5, 6, 7, 8}, {0, 1}})->Unit(benchmark::kMicrosecond);

// The checksum that dominates opening a big file (every chunk's CRC-32C is verified): the
// SSE4.2 instruction against slicing-by-8 on the same 4 MiB, ratio to software in this run.
void BM_Crc32c(benchmark::State& state) {
  static const std::vector<uint8_t> data = [] {
    std::vector<uint8_t> d(4 << 20);
    uint32_t x = 1;
    for (auto& b : d) b = uint8_t((x = x * 1664525u + 1013904223u) >> 24);
    return d;
  }();
  static const double software_ns = [] {
    double best = 1e300;
    for (int k = 0; k < 5; ++k) {
      const double start = cpu_ns();
      benchmark::DoNotOptimize(crc32c_software(data.data(), data.size()));
      best = std::min(best, cpu_ns() - start);
    }
    return best;
  }();
  const bool hardware = state.range(0) != 0;
  if (hardware && !crc32c_hardware_available()) {
    state.SkipWithError("no SSE4.2 on this CPU");
    return;
  }
  double ns = 0;
  for (auto _ : state) {
    const double start = cpu_ns();
    benchmark::DoNotOptimize(hardware ? crc32c_hardware(data.data(), data.size())
                                      : crc32c_software(data.data(), data.size()));
    ns += cpu_ns() - start;
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(data.size()));
  state.counters["vs_software"] = ns / double(state.iterations()) / software_ns;
  state.SetLabel(hardware ? "SSE4.2 crc32 instruction" : "slicing-by-8 (baseline)");
}
BENCHMARK(BM_Crc32c)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
