// Unit codec benchmarks (issue 3, item 9). Each benchmark measures its baseline in the same
// run and reports the ratio as a counter:
//   BM_Encode/vq:{0,1}             MB/s of raw unit data, one thread; x_vs_novq = VQ-off time /
//                                  this time
//   BM_VqCodebook/side:{0,1}       ms per colour-table half of one 8-unit group (0: the LL3
//                                  averages, 64 entries; 1: the details kept at alpha 0.1, 192
//                                  entries; 16 Lloyd steps, one thread) with the pruned
//                                  nearest-entry search; x_vs_exhaustive = the exhaustive
//                                  search's time / this time (the output is checked identical)
//   BM_RandomAccess/rank:{0,1}     ns per cold lookup of random pixels; x_vs_raw = this /
//                                  raw-array read, x_decode_unit = decode_unit / this lookup
//   BM_Turntable/rank/incremental  ns per lookup along a turntable walk (64 spheres, 1 degree
//                                  a frame); x_vs_cold = cold decode_pixel / this, hit_rate
// Times are thread CPU time. Run: build-*/bench/bench_codec.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstring>
#include <vector>

#include "format/codec/haar.h"
#include "format/codec/unit_codec.h"
#include "format/codec/unit_layout.h"
#include "format/codec/vq.h"

namespace slf {
namespace {

uint64_t lcg(uint64_t& s) {
  s = s * 6364136223846793005ull + 1442695040888963407ull;
  return s >> 33;
}

// Eight level-4 units of smooth "directional sphere" images with mild noise.
std::vector<UnitImage> sample_units() {
  std::vector<UnitImage> units(8);
  uint64_t s = 7;
  for (size_t u = 0; u < units.size(); ++u) {
    units[u].channels = 3;
    units[u].pixels.resize(size_t(kUnitPixels) * 3);
    for (int r = 0; r < kUnitSize; ++r)
      for (int c = 0; c < kUnitSize; ++c)
        for (int ch = 0; ch < 3; ++ch) {
          const double x = std::sin(0.05 * (c % 64) * (ch + 1) + 0.3 * double(u)) * std::cos(0.09 * (r % 32));
          units[u].pixels[(size_t(r) * kUnitSize + c) * 3 + ch] = uint8_t(std::lround(127 + 100 * x) + int(lcg(s) % 7) - 3);
        }
  }
  return units;
}

// CPU seconds of this thread per call: the baselines are single-threaded, and thread time
// keeps the ratios meaningful on a shared, loaded machine.
double thread_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

template <typename F>
double seconds_of(F&& f, int reps) {
  const double t0 = thread_seconds();
  for (int i = 0; i < reps; ++i) f();
  return (thread_seconds() - t0) / reps;
}

struct Coded {
  std::vector<UnitImage> raw = sample_units();
  EncodedGroup group;
  std::vector<std::vector<uint8_t>> offsets;
  std::vector<UnitView> views;
  Coded() {
    EncodeOptions o;
    o.alpha = 0.10;
    group = std::move(encode_group(raw, o)).value();
    for (const EncodedUnit& u : group.units) offsets.push_back(serialise_offsets(u));
    for (size_t i = 0; i < group.units.size(); ++i)
      views.push_back(make_view(group.units[i], offsets[i], &*group.table, 3));
  }
};

const Coded& coded() {
  static const Coded c;
  return c;
}

void BM_Encode(benchmark::State& state) {
  const std::vector<UnitImage> units = sample_units();
  EncodeOptions o;
  o.alpha = 0.10;
  o.vq = state.range(0) != 0;
  o.threads = 1;  // MB/s per core
  for (auto _ : state) benchmark::DoNotOptimize(encode_group(units, o));
  const double raw_bytes = double(units.size()) * kUnitPixels * 3;
  state.SetBytesProcessed(int64_t(state.iterations() * raw_bytes));
  EncodeOptions off = o;
  off.vq = false;
  const double t_off = seconds_of([&] { benchmark::DoNotOptimize(encode_group(units, off)); }, 5);
  const double t_this = seconds_of([&] { benchmark::DoNotOptimize(encode_group(units, o)); }, 5);
  state.counters["MB_per_s"] = raw_bytes / t_this / 1e6;
  state.counters["x_vs_novq"] = t_off / t_this;
}
BENCHMARK(BM_Encode)->ArgName("vq")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The coefficient vectors the encoder quantises for the sample group, as it weights them:
// side 0 every LL3 average, side 1 the largest details (alpha 0.1 of each unit).
std::vector<codec::WeightedVector> group_vectors(int side) {
  std::vector<codec::WeightedVector> out;
  std::vector<int16_t> coeffs(size_t(kUnitPixels) * 3);
  for (const UnitImage& u : sample_units()) {
    codec::forward_haar(u.pixels.data(), 3, coeffs.data());
    std::vector<std::pair<int64_t, codec::WeightedVector>> details;
    for (int pos = 0; pos < kUnitPixels; ++pos) {
      const int level = codec::coefficient_level(pos / kUnitSize, pos % kUnitSize);
      codec::WeightedVector v;
      int64_t n2 = 0;
      for (int c = 0; c < 3; ++c) {
        v.v[c] = coeffs[size_t(pos) * 3 + c];
        n2 += int64_t(v.v[c]) * v.v[c];
      }
      v.weight = codec::coefficient_weight(level);
      if (level == 0 && side == 0) out.push_back(v);
      if (level > 0 && side == 1 && n2 > 0) details.push_back({n2, v});
    }
    const size_t keep = std::min(details.size(), size_t(kUnitPixels / 10 - 256));
    std::stable_sort(details.begin(), details.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t i = 0; i < keep; ++i) out.push_back(details[i].second);
  }
  return out;
}

void BM_VqCodebook(benchmark::State& state) {
  const int side = int(state.range(0));
  const std::vector<codec::WeightedVector> v = group_vectors(side);
  const int k = side == 0 ? 64 : 192, lo = side == 0 ? 0 : -127, hi = side == 0 ? 255 : 127;
  auto build = [&](codec::NearestSearch search) {
    return codec::build_codebook(v, 3, k, lo, hi, 0x5EED5EEDull, 16, 1, search);
  };
  for (auto _ : state) benchmark::DoNotOptimize(build(codec::NearestSearch::kPruned));
  const codec::Codebook a = build(codec::NearestSearch::kExhaustive);
  const codec::Codebook b = build(codec::NearestSearch::kPruned);
  if (a.entries != b.entries || a.index != b.index) {
    state.SkipWithError("pruned and exhaustive codebooks differ");
    return;
  }
  // Interleaved, so load on the machine hits both alike.
  double t_exhaustive = 0, t_pruned = 0;
  for (int r = 0; r < 3; ++r) {
    t_exhaustive += seconds_of([&] { benchmark::DoNotOptimize(build(codec::NearestSearch::kExhaustive)); }, 1);
    t_pruned += seconds_of([&] { benchmark::DoNotOptimize(build(codec::NearestSearch::kPruned)); }, 1);
  }
  state.counters["vectors"] = double(v.size());
  state.counters["ms_pruned"] = 1e3 * t_pruned / 3;
  state.counters["ms_exhaustive"] = 1e3 * t_exhaustive / 3;
  state.counters["x_vs_exhaustive"] = t_exhaustive / t_pruned;
}
BENCHMARK(BM_VqCodebook)->ArgName("side")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

struct Probe {
  uint8_t unit, row, col;
};

std::vector<Probe> random_probes(size_t n) {
  std::vector<Probe> p(n);
  uint64_t s = 3;
  for (Probe& q : p) q = {uint8_t(lcg(s) % 8), uint8_t(lcg(s) % 128), uint8_t(lcg(s) % 128)};
  return p;
}

// Seconds per lookup when the same texels are read from the raw, uncompressed units.
double raw_read_seconds(const Coded& c, const std::vector<Probe>& probes, int reps) {
  unsigned sink = 0;
  uint8_t px[4];
  const double t = seconds_of([&] {
    for (const Probe& q : probes) {
      std::memcpy(px, &c.raw[q.unit].pixels[(size_t(q.row) * kUnitSize + q.col) * 3], 3);
      sink += px[0];
      benchmark::ClobberMemory();
    }
  }, reps);
  benchmark::DoNotOptimize(sink);
  return t / double(probes.size());
}

void BM_RandomAccess(benchmark::State& state) {
  const Coded& c = coded();
  const RankMethod rank = state.range(0) ? RankMethod::kTable16 : RankMethod::kPopcount;
  const std::vector<Probe> probes = random_probes(1 << 14);
  uint8_t px[4];
  unsigned sink = 0;
  auto lookups = [&] {
    for (const Probe& q : probes) {
      decode_pixel(c.views[q.unit], q.row, q.col, px, rank);
      sink += px[0];
    }
  };
  for (auto _ : state) {
    lookups();
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(int64_t(state.iterations() * probes.size()));
  const double t_this = seconds_of(lookups, 20) / double(probes.size());
  const double t_raw = raw_read_seconds(c, probes, 20);
  std::vector<uint8_t> whole(size_t(kUnitPixels) * 3);
  const double t_unit = seconds_of([&] { decode_unit(c.views[sink % 8], whole.data()); benchmark::ClobberMemory(); }, 50);
  benchmark::DoNotOptimize(sink);
  state.counters["ns_per_lookup"] = t_this * 1e9;
  state.counters["ns_raw_read"] = t_raw * 1e9;
  state.counters["x_vs_raw"] = t_this / t_raw;
  state.counters["x_decode_unit"] = t_unit / t_this;
}
BENCHMARK(BM_RandomAccess)->ArgName("rank")->Arg(0)->Arg(1);

// 64 level-4 spheres (8 per unit, 2 across x 4 down); each frame the object turns by one
// degree, so every sphere's texel column advances by 64/360 of a texel on a fixed row (a
// latitude-longitude stand-in for the directional map).
std::vector<Probe> turntable_probes(int frames) {
  auto layout = UnitLayout::Create(4, 64).value();
  std::vector<Probe> p;
  uint64_t s = 11;
  std::vector<int> rows(64), phase(64);
  for (int v = 0; v < 64; ++v) { rows[size_t(v)] = int(lcg(s) % 32); phase[size_t(v)] = int(lcg(s) % 360); }
  for (int f = 0; f < frames; ++f)
    for (int v = 0; v < 64; ++v) {
      const int col = ((f + phase[size_t(v)]) % 360) * 64 / 360;
      const auto at = layout.locate(v, rows[size_t(v)], col);
      p.push_back({uint8_t(at.unit), uint8_t(at.row), uint8_t(at.col)});
    }
  return p;
}

void BM_Turntable(benchmark::State& state) {
  const Coded& c = coded();
  const RankMethod rank = state.range(0) ? RankMethod::kTable16 : RankMethod::kPopcount;
  const bool incremental = state.range(1) != 0;
  const std::vector<Probe> probes = turntable_probes(360);
  std::vector<PathCursor> cursors(64);
  DecodeStats stats;
  uint8_t px[4];
  unsigned sink = 0;
  auto walk = [&](bool inc, DecodeStats* st) {
    for (size_t i = 0; i < probes.size(); ++i) {
      const Probe& q = probes[i];
      if (inc) decode_pixel_incremental(c.views[q.unit], q.row, q.col, cursors[i % 64], px, rank, st);
      else decode_pixel(c.views[q.unit], q.row, q.col, px, rank);
      sink += px[0];
    }
  };
  for (auto _ : state) {
    walk(incremental, &stats);
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(int64_t(state.iterations() * probes.size()));
  const double t_this = seconds_of([&] { walk(incremental, nullptr); }, 10) / double(probes.size());
  const double t_cold = seconds_of([&] { walk(false, nullptr); }, 10) / double(probes.size());
  const double t_raw = raw_read_seconds(c, probes, 10);
  benchmark::DoNotOptimize(sink);
  state.counters["ns_per_lookup"] = t_this * 1e9;
  state.counters["x_vs_cold"] = t_cold / t_this;
  state.counters["x_vs_raw"] = t_this / t_raw;
  if (incremental) state.counters["hit_rate"] = stats.hit_rate();
}
BENCHMARK(BM_Turntable)->ArgNames({"rank", "incremental"})->ArgsProduct({{0, 1}, {0, 1}});

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
