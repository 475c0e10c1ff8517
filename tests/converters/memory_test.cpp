// The streaming bound of the field builder, measured with a counting allocator: a field of
// 65,538 vertices (octahedron, level 7) is built while the heap's high-water mark is tracked.
// Stated bound (spec/converters.md): heap growth <= 512 bytes per vertex (the positional mesh
// in the builder, and in the writer with its Draco coding) + groups_in_flight * G * 256 KiB (unit images and
// their codes) + 8 MiB, far below the raw field (vertices x directions x 3 bytes).
#include <gtest/gtest.h>

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include <glm/geometric.hpp>

#include "converters/field_builder.h"
#include "tests/converters/test_util.h"

namespace {
std::atomic<int64_t> g_live{0};
std::atomic<int64_t> g_peak{0};

void note(int64_t delta) {
  int64_t now = g_live.fetch_add(delta) + delta;
  int64_t peak = g_peak.load();
  while (now > peak && !g_peak.compare_exchange_weak(peak, now)) {
  }
}
}  // namespace

void* operator new(size_t n) {
  void* p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  note(int64_t(malloc_usable_size(p)));
  return p;
}
void operator delete(void* p) noexcept {
  if (!p) return;
  note(-int64_t(malloc_usable_size(p)));
  std::free(p);
}
void operator delete(void* p, size_t) noexcept { operator delete(p); }
void* operator new[](size_t n) { return operator new(n); }
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete[](void* p, size_t) noexcept { operator delete(p); }

namespace slf {
namespace {

class Gradient final : public RadianceSource {
 public:
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override {
    for (size_t i = 0; i < rays.size(); ++i) {
      glm::dvec3 d = glm::normalize(rays[i].direction);
      out[i] = RaySample{float(0.5 + 0.4 * d.x), float(0.5 + 0.4 * d.y), float(0.5 + 0.3 * rays[i].origin.z), 1, true, 0};
    }
  }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override {
    lo = glm::dvec3(-1);
    hi = glm::dvec3(1);
    return true;
  }
};

int64_t peak_growth(int directional_level, BuildReport* report) {
  testing::TempDir dir;
  Gradient source;
  BuildOptions o;
  o.positional_level = 7;
  o.directional_level = directional_level;
  o.vq = false;
  o.zstd = false;
  o.threads = 2;
  o.groups_in_flight = 4;
  o.progress = Progress::Mode::kQuiet;
  const int64_t before = g_live.load();
  g_peak.store(before);
  auto r = build_field(source, o, dir.file("big.slf"));
  EXPECT_TRUE(r.ok()) << r.status().to_string();
  if (r.ok()) *report = *r;
  return g_peak.load() - before;
}

TEST(BuildMemory, StreamsWithABoundedHeap) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer's allocator hides the heap's real size";
#endif
  BuildReport small, large;
  const int64_t base = peak_growth(0, &small);  // 8 directions per vertex
  const int64_t growth = peak_growth(3, &large);  // 512 directions per vertex
  ASSERT_EQ(large.vertex_count, 65538u);
  const int64_t groups_bytes = int64_t(large.max_groups_in_flight) * 8 * (256 << 10);
  const int64_t bound = 512 * int64_t(large.vertex_count) + groups_bytes + (8 << 20);
  const int64_t raw = int64_t(large.vertex_count) * 512 * 3;
  std::printf("peak heap growth %.1f MiB (8 directions: %.1f MiB), bound %.1f MiB, raw field %.1f MiB\n",
              growth / 1048576.0, base / 1048576.0, bound / 1048576.0, raw / 1048576.0);
  EXPECT_LT(growth, bound);
  EXPECT_LT(growth, raw / 3);
  // 64 times the directions cost no more than the groups in flight.
  EXPECT_LT(growth - base, groups_bytes + (2 << 20));
}

}  // namespace
}  // namespace slf
