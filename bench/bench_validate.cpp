// `slf validate` throughput (issue 15 item 5: >= 500 MB/s of file with every check made),
// against reading the file's bytes once, in the same run.
//
//   BM_ReadFile   read() of the whole file into memory, then one pass over it (a sum), so
//                 the bytes are really touched: the floor any check of every byte has
//   BM_Validate   validate_file(): mmap, every check of spec/validator.md
//
// Both report MB/s of file; BM_Validate's `x_read` is its time over BM_ReadFile's median (the
// ratio is what to compare across machines; the machine's load moves both). The field:
// SLF_BENCH_VALIDATE_FIELD=path.slf (e.g. a level 7 / 5 conversion), else an analytic level
// 6 / 5 field built here (the reduced form).
#include <benchmark/benchmark.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "bench/analytic_field.h"
#include "validator/validator.h"

namespace slf {
namespace {

struct Fixture {
  std::string path;
  uint64_t size = 0;
  double read_seconds = 0;  // median of the read baseline, measured first
  bool built = false;
  ~Fixture() {
    if (built) std::filesystem::remove(path);
  }
};

double read_once(const std::string& path, uint64_t size) {
  std::vector<uint8_t> buf(size);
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
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    if (const char* p = std::getenv("SLF_BENCH_VALIDATE_FIELD")) {
      x.path = p;
    } else {
      x.path = (std::filesystem::temp_directory_path() / "slf_bench_validate.slf").string();
      std::fprintf(stderr, "bench_validate: converting the analytic field (level 6 / 5) ...\n");
      if (Status st = bench::build_analytic_field(x.path); !st.ok()) {
        std::fprintf(stderr, "%s\n", st.to_string().c_str());
        std::abort();
      }
      x.built = true;
    }
    x.size = std::filesystem::file_size(x.path);
    std::vector<double> t;
    for (int i = 0; i < 5; ++i) t.push_back(read_once(x.path, x.size));
    std::sort(t.begin(), t.end());
    x.read_seconds = t[t.size() / 2];
    return x;
  }();
  return f;
}

void BM_ReadFile(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) state.SetIterationTime(read_once(f.path, f.size));
  state.SetBytesProcessed(int64_t(state.iterations() * f.size));
  state.counters["file_MB"] = double(f.size) / 1e6;
}

void BM_Validate(benchmark::State& state) {
  Fixture& f = fixture();
  double total = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = validator::validate_file(f.path);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!r.ok() || !r->valid()) {
      state.SkipWithError("the field does not validate");
      return;
    }
    state.SetIterationTime(s);
    total += s;
  }
  state.SetBytesProcessed(int64_t(state.iterations() * f.size));
  state.counters["file_MB"] = double(f.size) / 1e6;
  state.counters["x_read"] = total / double(state.iterations()) / f.read_seconds;
}

// Interleaved through repetitions; min and median are Google Benchmark's aggregates.
BENCHMARK(BM_ReadFile)->UseManualTime()->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
BENCHMARK(BM_Validate)->UseManualTime()->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ComputeStatistics("min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
