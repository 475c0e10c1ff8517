// `slf validate` throughput (issue 15 item 5: >= 500 MB/s of file with every check made),
// against reading the file's bytes once, in the same run.
//
//   BM_ReadFile/v          read() of the whole file into memory (a fresh std::vector), then
//                          one pass over it (a sum), so the bytes are really touched
//   BM_Validate/v/threads  validate_file(): the file read into memory (2 MiB pages where the
//                          system gives them), every check of spec/validator.md, on 1 or 2
//                          threads (the report is the same)
//
// Two storages of the same coded units (framed:0 = UDAT as one zstd frame, format 1.0, the
// default; framed:1 = a zstd frame per group, 1.1, `--unit-frames 1`). Both are rewritten here
// from the source field with `slf convert`'s default writer options (every chunk but FDSC
// through zstd level 3, Draco mesh), so only the framing differs (the rewrite keeps units,
// tables and mesh; not metadata or the depth proxy).
//
// Each row reports MB/s of file (wall time), `cpu_ms` (the process's CPU time per run, all
// threads: on a loaded machine the steadier figure) and, for BM_Validate, `x_read`: its
// median wall time over BM_ReadFile's median for the same file, and `cpu_x_read` the same
// for CPU time. 5 repetitions, rows interleaved at random (Google Benchmark's
// --benchmark_enable_random_interleaving, on by default here), min and median.
// The field: SLF_BENCH_VALIDATE_FIELD=path.slf (e.g. a level 7 / 5 conversion), else an
// analytic level 6 / 5 field built here (the reduced form).
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "bench/analytic_field.h"
#include "bench/rewrite_field.h"
#include "slf/field.h"
#include "validator/validator.h"

namespace slf {
namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

void die(const Status& s) {
  std::fprintf(stderr, "bench_validate: %s\n", s.to_string().c_str());
  std::abort();
}

struct Variant {
  std::string path;
  uint64_t size = 0;
  double read_wall = 0, read_cpu = 0;  // medians of the read baseline, measured first
};

struct Fixture {
  std::string source;
  bool built = false;
  Variant v[2];
  ~Fixture() {
    if (built) std::filesystem::remove(source);
    for (const Variant& x : v) std::filesystem::remove(x.path);
  }
};

// Wall and process CPU seconds of one read of the file.
std::pair<double, double> read_once(const std::string& path, uint64_t size) {
  std::vector<uint8_t> buf(size);
  const double c0 = process_cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) std::abort();
  size_t got = 0;
  while (got < buf.size()) {
    const ssize_t n = ::read(fd, buf.data() + got, buf.size() - got);
    if (n <= 0) std::abort();
    got += size_t(n);
  }
  ::close(fd);
  uint64_t sum = std::accumulate(buf.begin(), buf.end(), uint64_t(0));
  benchmark::DoNotOptimize(sum);
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), process_cpu_seconds() - c0};
}

double median(std::vector<double> t) {
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    const auto tmp = std::filesystem::temp_directory_path();
    if (const char* p = std::getenv("SLF_BENCH_VALIDATE_FIELD")) {
      x.source = p;
    } else {
      x.source = (tmp / "slf_bench_validate.slf").string();
      std::fprintf(stderr, "bench_validate: converting the analytic field (level 6 / 5) ...\n");
      if (Status st = bench::build_analytic_field(x.source); !st.ok()) die(st);
      x.built = true;
    }
    for (int k = 0; k < 2; ++k) {
      Variant& v = x.v[k];
      v.path = (tmp / ("slf_bench_validate_" + std::to_string(getpid()) + "_" + std::to_string(k) + ".slf")).string();
      WriterOptions o = WriterOptions::all_zstd(3);  // as `slf convert` writes by default
      if (k == 1) {                                 // `--unit-frames 1`: one group per frame
        auto field = Field::Open(x.source);
        if (!field.ok()) die(field.status());
        o.unit_frame_units = uint32_t((*field)->description().group_size);
      }
      if (Status s = bench::rewrite_field(x.source, v.path, o); !s.ok()) die(s);
      v.size = std::filesystem::file_size(v.path);
      std::vector<double> wall, cpu;
      for (int i = 0; i < 5; ++i) {
        auto [w, c] = read_once(v.path, v.size);
        wall.push_back(w);
        cpu.push_back(c);
      }
      v.read_wall = median(wall);
      v.read_cpu = median(cpu);
    }
    return x;
  }();
  return f;
}

void BM_ReadFile(benchmark::State& state) {
  const Variant& v = fixture().v[state.range(0)];
  double cpu = 0;
  for (auto _ : state) {
    auto [w, c] = read_once(v.path, v.size);
    state.SetIterationTime(w);
    cpu += c;
  }
  state.SetBytesProcessed(int64_t(state.iterations() * v.size));
  state.counters["file_MB"] = double(v.size) / 1e6;
  state.counters["cpu_ms"] = 1e3 * cpu / double(state.iterations());
}

void BM_Validate(benchmark::State& state) {
  const Variant& v = fixture().v[state.range(0)];
  validator::Limits limits;
  limits.threads = int(state.range(1));
  double wall = 0, cpu = 0;
  for (auto _ : state) {
    const double c0 = process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    auto r = validator::validate_file(v.path, limits);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    cpu += process_cpu_seconds() - c0;
    if (!r.ok() || !r->valid()) {
      state.SkipWithError("the field does not validate");
      return;
    }
    state.SetIterationTime(s);
    wall += s;
  }
  const double n = double(state.iterations());
  state.SetBytesProcessed(int64_t(state.iterations() * v.size));
  state.counters["file_MB"] = double(v.size) / 1e6;
  state.counters["cpu_ms"] = 1e3 * cpu / n;
  state.counters["x_read"] = wall / n / v.read_wall;
  state.counters["cpu_x_read"] = cpu / n / v.read_cpu;
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_ReadFile)->ArgName("framed")->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMillisecond)
    ->Repetitions(5)->ComputeStatistics("min", min_of);
BENCHMARK(BM_Validate)->ArgNames({"framed", "threads"})->ArgsProduct({{0, 1}, {1, 2}})->UseManualTime()
    ->Unit(benchmark::kMillisecond)->Repetitions(5)->ComputeStatistics("min", min_of);

}  // namespace
}  // namespace slf

int main(int argc, char** argv) {
  // Rows interleaved unless the command line says otherwise.
  std::vector<char*> args(argv, argv + argc);
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  args.insert(args.begin() + 1, interleave.data());
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
