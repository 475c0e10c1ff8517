// locate() against a brute-force search over every leaf, same directions, same run.
// Brute force: the octahedral map's leaves are tested on the sphere against the three
// great-circle planes through their corners; the equal-area map's leaves (whose sides are
// not great circles) against their three sides in the face the map carries the direction to.
// Every timed direction must get the same leaf from both (a direction on a shared side may
// get either neighbour); otherwise the benchmark stops with an error.
#include <benchmark/benchmark.h>

#include <ctime>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "format/geometry/directional_sphere.h"
#include "format/geometry/octahedral_map.h"

namespace slf {
namespace {

namespace gd = geometry_detail;

// This thread's CPU time: the machine is shared, so wall time would count other jobs.
double cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
}

struct LeafRegion {
  Cell cell;
  int base = 0;
  glm::dvec3 n[3];  // octahedral: plane normals; equal-area: (b, c, 1) lines in the face
};

std::vector<LeafRegion> regions(const DirectionalSphere& s) {
  std::vector<LeafRegion> out;
  const int level = s.level();
  const double n = 1 << level;
  for (int r = 0; r < s.height(); ++r)
    for (int c = 0; c < s.width(); ++c) {
      LeafRegion lr;
      lr.cell = {r, c};
      const auto v = s.corners({r, c});
      if (s.map() == DirectionalMap::kOctahedral) {
        for (int e = 0; e < 3; ++e) lr.n[e] = glm::cross(v[e], v[(e + 1) % 3]);
      } else {
        // Corners in face coordinates (exact lattice points), sides as lines b*x + c*y + w.
        glm::dvec2 f[3];
        for (int e = 0; e < 3; ++e) {
          const auto p = gd::face_point(v[e], DirectionalMap::kEqualArea);
          f[e] = {std::round(p.b * n) / n, std::round(p.c * n) / n};
        }
        lr.base = s.code({r, c}).base;
        const double orient = (f[1].x - f[0].x) * (f[2].y - f[0].y) -
                              (f[1].y - f[0].y) * (f[2].x - f[0].x);
        for (int e = 0; e < 3; ++e) {
          const glm::dvec2 a = f[e], b = f[(e + 1) % 3];
          glm::dvec3 line(-(b.y - a.y), b.x - a.x, 0);
          line.z = -(line.x * a.x + line.y * a.y);
          lr.n[e] = orient > 0 ? line : -line;
        }
      }
      out.push_back(lr);
    }
  return out;
}

bool inside(const LeafRegion& lr, DirectionalMap map, const glm::dvec3& d,
            const gd::FacePoint& fp) {
  if (map == DirectionalMap::kOctahedral)
    return glm::dot(lr.n[0], d) >= 0 && glm::dot(lr.n[1], d) >= 0 && glm::dot(lr.n[2], d) >= 0;
  if (lr.base != fp.base) return false;
  const glm::dvec3 p(fp.b, fp.c, 1);
  return glm::dot(lr.n[0], p) >= 0 && glm::dot(lr.n[1], p) >= 0 && glm::dot(lr.n[2], p) >= 0;
}

void BM_Locate(benchmark::State& state) {
  const int level = int(state.range(0));
  const auto map = DirectionalMap(state.range(1));
  const auto s = *DirectionalSphere::Create(level, map);
  const auto leaves = regions(s);
  // Fewer directions at level 8, where one brute-force search tests 524,288 leaves.
  const int count = level >= 8 ? 512 : 4096;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g;
  std::vector<glm::dvec3> dirs(count);
  for (auto& d : dirs) d = {g(rng), g(rng), g(rng)};

  std::vector<Cell> brute(count);
  const double t0 = cpu_ns();
  for (int i = 0; i < count; ++i) {
    const gd::FacePoint fp = gd::face_point(dirs[i], map);
    Cell found{-1, -1};
    for (const auto& lr : leaves)
      if (inside(lr, map, dirs[i], fp)) {
        found = lr.cell;
        break;
      }
    brute[i] = found;
  }
  const double brute_ns = (cpu_ns() - t0) / count;

  std::vector<Cell> fast(count);
  double locate_ns_total = 0;
  int64_t located = 0;
  for (auto _ : state) {
    const double t1 = cpu_ns();
    for (int i = 0; i < count; ++i) fast[i] = s.locate_unchecked(dirs[i]);
    benchmark::DoNotOptimize(fast.data());
    benchmark::ClobberMemory();
    locate_ns_total += cpu_ns() - t1;
    located += count;
  }
  for (int i = 0; i < count; ++i) {
    if (fast[i] == brute[i]) continue;
    const gd::FacePoint fp = gd::face_point(dirs[i], map);
    const bool tie = inside(leaves[size_t(fast[i].row) * s.width() + fast[i].col], map,
                            dirs[i], fp);
    if (!tie || brute[i].row < 0) {
      const std::string msg = "locate and brute force disagree on direction " +
                              std::to_string(i) + " (level " + std::to_string(level) + ")";
      std::fprintf(stderr, "%s\n", msg.c_str());
      state.SkipWithError(msg.c_str());
      return;
    }
  }
  const double locate_ns = locate_ns_total / double(located);
  state.SetItemsProcessed(located);
  state.counters["locate_ns"] = locate_ns;
  state.counters["brute_force_ns"] = brute_ns;
  state.counters["speedup"] = brute_ns / locate_ns;
  state.SetLabel(map == DirectionalMap::kOctahedral ? "octahedral" : "equal-area");
}

// Interpolated lookup against the nearest-leaf lookup it builds on.
void BM_Stencil(benchmark::State& state) {
  const int level = int(state.range(0));
  const auto map = DirectionalMap(state.range(1));
  const auto s = *DirectionalSphere::Create(level, map);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  std::vector<glm::dvec3> dirs(4096);
  for (auto& d : dirs) d = {g(rng), g(rng), g(rng)};
  double stencil_ns = 0, locate_ns = 0;
  int64_t n = 0;
  for (auto _ : state) {
    const double t0 = cpu_ns();
    for (const auto& d : dirs) benchmark::DoNotOptimize(s.stencil(d));
    const double t1 = cpu_ns();
    for (const auto& d : dirs) benchmark::DoNotOptimize(s.locate_unchecked(d));
    const double t2 = cpu_ns();
    stencil_ns += t1 - t0;
    locate_ns += t2 - t1;
    n += int64_t(dirs.size());
  }
  state.SetItemsProcessed(n);
  state.counters["stencil_ns"] = stencil_ns / double(n);
  state.counters["locate_ns"] = locate_ns / double(n);
  state.counters["stencil_over_locate"] = stencil_ns / locate_ns;
  state.SetLabel(map == DirectionalMap::kOctahedral ? "octahedral" : "equal-area");
}

BENCHMARK(BM_Locate)->ArgsProduct({{4, 5, 8}, {0, 1}})->ArgNames({"level", "map"});
BENCHMARK(BM_Stencil)->ArgsProduct({{4, 5}, {0, 1}})->ArgNames({"level", "map"});

}  // namespace
}  // namespace slf

BENCHMARK_MAIN();
