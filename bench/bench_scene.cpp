// What each optional effect of the scene renderer costs. Every benchmark renders the same
// 96 x 96 camera rays through one pipeline and reports `cost_vs_baseline`: its CPU time per
// batch over that of the baseline pipeline (emissive, no shadows, no transparency, no
// background) on the same scene, the two alternating within the same iterations.
#include <benchmark/benchmark.h>

#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "format/mesh/mesh.h"
#include "format/rays/camera.h"
#include "scene/scene.h"

namespace {

using namespace slf;

struct Bench {
  std::unique_ptr<Scene> scene;
  std::vector<Ray> rays;
  std::vector<RaySample> out;
};

std::vector<Ray> camera_rays() {
  Camera c;
  c.width = c.height = 96;
  c.azimuth_deg = 30;
  c.elevation_deg = 20;
  c.distance = 3.5;
  std::vector<Ray> rays;
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      Ray r;
      c.ray(x + 0.5, y + 0.5, r.origin, r.direction);
      rays.push_back(r);
    }
  return rays;
}

// A sphere (8192 facets) over a floor, written through the mesh library.
std::string write_bench_meshes() {
  const auto dir = std::filesystem::temp_directory_path() / ("slf_bench_scene_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Mesh sphere;
  sphere.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  sphere.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < 5; ++level) {
    std::vector<std::array<uint32_t, 3>> next;
    auto mid = [&](uint32_t a, uint32_t b) {
      sphere.positions.push_back(glm::normalize(sphere.positions[a] + sphere.positions[b]));
      return uint32_t(sphere.positions.size() - 1);
    };
    for (auto t : sphere.triangles) {
      const uint32_t a = mid(t[0], t[1]), b = mid(t[1], t[2]), c = mid(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({a, t[1], b});
      next.push_back({c, b, t[2]});
      next.push_back({a, b, c});
    }
    sphere.triangles = next;
  }
  for (auto& p : sphere.positions) p = p * 0.6f + glm::vec3(0, 0, 0.2f);
  Mesh floor;
  floor.positions = {{-1, -1, -0.5f}, {1, -1, -0.5f}, {1, 1, -0.5f}, {-1, 1, -0.5f}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  if (!write_mesh((dir / "sphere.ply").string(), sphere).ok() || !write_mesh((dir / "floor.ply").string(), floor).ok())
    std::abort();
  return dir.string();
}

Bench& bench(bool volume) {
  static Bench benches[2];
  Bench& b = benches[volume ? 1 : 0];
  if (!b.scene) {
    if (volume) {
      b.scene = make_phantom_scene();
    } else {
      const std::string dir = write_bench_meshes();
      auto s = parse_scene(R"({"meshes": [{"path": "sphere.ply", "material": {"colour": [0.8, 0.4, 0.2],
            "specular": 0.4, "opacity": 0.6}}, {"path": "floor.ply"}]})",
                           dir, "bench meshes");
      if (!s.ok()) std::abort();
      b.scene = std::move(s).value();
      std::filesystem::remove_all(dir);
    }
    b.rays = camera_rays();
    b.out.resize(b.rays.size());
  }
  return b;
}

// Thread CPU time: the machine is shared, and wall time would charge other work to us.
double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double batch(Bench& b, const RenderPlan& plan) {
  const double t0 = cpu_seconds();
  b.scene->sample_with_plan(plan, b.rays, b.out);
  benchmark::DoNotOptimize(b.out.data());
  return cpu_seconds() - t0;
}

const RenderPlan kBaseline{ShadingModel::kEmissive, false, false, false};

// Each iteration renders the batch through the baseline and through `plan`, alternately,
// so both see the same machine state; the ratio is of the summed CPU times.
void run(benchmark::State& state, bool volume, RenderPlan plan) {
  Bench& b = bench(volume);
  double base = 0.0, spent = 0.0;
  int64_t batches = 0;
  for (auto _ : state) {
    base += batch(b, kBaseline);
    spent += batch(b, plan);
    ++batches;
  }
  state.counters["cost_vs_baseline"] = spent / base;
  state.counters["ms_per_batch"] = 1e3 * spent / double(batches);
  state.counters["baseline_ms_per_batch"] = 1e3 * base / double(batches);
  state.SetLabel(plan.to_string());
}

RenderPlan with(ShadingModel s, bool shadows = false, bool transparency = false, bool background = false) {
  return {s, shadows, transparency, background};
}

void register_all() {
  for (bool volume : {true, false}) {
    const std::string kind = volume ? "phantom/" : "meshes/";
    auto add = [&](const std::string& name, RenderPlan plan) {
      benchmark::RegisterBenchmark(("BM_SceneEffect/" + kind + name).c_str(),
                                   [volume, plan](benchmark::State& st) { run(st, volume, plan); })
          ->Unit(benchmark::kMillisecond);
    };
    add("baseline", kBaseline);
    add("lambert", with(ShadingModel::kLambert));
    add("phong", with(ShadingModel::kPhong));
    add("emissive+shadows", with(ShadingModel::kEmissive, true));  // no light: shadows unused
    add("lambert+shadows", with(ShadingModel::kLambert, true));
    add("transparency", with(ShadingModel::kEmissive, false, true));
    add("background", with(ShadingModel::kEmissive, false, false, true));
    add("everything", with(ShadingModel::kPhong, true, true, true));
  }
}

const bool registered = (register_all(), true);

}  // namespace

BENCHMARK_MAIN();
