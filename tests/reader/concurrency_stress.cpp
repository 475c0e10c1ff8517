// Concurrency stress (issue 17, item 8): many threads, each with its own cursor, on ONE open
// field -- through the C++ API and the C API -- must see exactly what one thread sees, while
// the lazily built parts (mesh, proxy, its intersector) are first touched from all threads at
// once. Run as `concurrency_stress FIELD.slf`; the suite runs it plainly and the TSan stage
// of scripts/test.sh under ThreadSanitizer, which reports any data race.
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "slf.h"
#include "slf/field.h"
#include "slf/lod.h"

namespace {

constexpr int kThreads = 8;
constexpr int kRounds = 3;

std::atomic<int> g_failures{0};

void fail(const std::string& what) {
  if (g_failures.fetch_add(1) < 20) std::fprintf(stderr, "FAIL: %s\n", what.c_str());
}

// Directions spread over the sphere, none on an axis plane (and a few on them: the octant
// planes are the hard cases of the directional map).
std::vector<glm::dvec3> directions() {
  std::vector<glm::dvec3> out = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {1, 1, 0}, {0, -1, 1}};
  for (int i = 0; i < 40; ++i) {
    const double z = 1.0 - (i + 0.5) / 20.0, r = std::sqrt(std::max(0.0, 1.0 - z * z)), a = 2.39996322972865332 * i;
    out.push_back({r * std::cos(a), r * std::sin(a), z});
  }
  return out;
}

struct Expected {
  std::vector<slf::Rgba> nearest, interpolated;  // [vertex * directions + d]
  std::vector<slf::Rgba> coarse;                 // level of detail 3 (LL3 averages), nearest
};

Expected single_threaded(const slf::Field& field, const std::vector<glm::dvec3>& dirs) {
  Expected e;
  for (uint64_t v = 0; v < field.vertex_count(); ++v)
    for (const glm::dvec3& d : dirs) {
      auto n = field.lookup(v, d, slf::Filter::kNearest);
      auto i = field.lookup(v, d, slf::Filter::kInterpolated);
      if (!n.ok() || !i.ok()) {
        fail("single-threaded lookup: " + (n.ok() ? i.status() : n.status()).to_string());
        return e;
      }
      e.nearest.push_back(*n);
      e.interpolated.push_back(*i);
    }
  auto lod = slf::FieldLevelOfDetail::Create(field, slf::kMaxLodCoarsening);
  if (!lod.ok()) return e;
  for (uint64_t v = 0; v < field.vertex_count(); ++v)
    for (const glm::dvec3& d : dirs) {
      auto c = lod->lookup(v, d, slf::Filter::kNearest);
      if (!c.ok()) {
        fail("single-threaded LL3 lookup: " + c.status().to_string());
        return e;
      }
      e.coarse.push_back(*c);
    }
  return e;
}

// The viewer's coarse frame beside full detail (spec/viewer.md section 12): on a fresh field,
// LL3 reads (the units' averages-only check) and full lookups (the whole check) of the same
// units race; half the threads start coarse, half full, then swap.
void mixed_worker(const slf::Field& field, const slf::FieldLevelOfDetail& lod, const std::vector<glm::dvec3>& dirs,
                  const Expected& e, int t) {
  slf::LookupCursor cursor(field);
  const uint64_t n = field.vertex_count(), nd = dirs.size();
  for (int pass = 0; pass < 2; ++pass) {
    const bool coarse = (t + pass) % 2 == 0;
    for (uint64_t k = 0; k < n; ++k) {
      const uint64_t v = (k + uint64_t(t) * 3) % n;
      for (uint64_t d = 0; d < nd; ++d) {
        auto got = coarse ? lod.lookup(v, dirs[d]) : field.lookup(v, dirs[d], slf::Filter::kNearest, &cursor);
        const slf::Rgba& want = (coarse ? e.coarse : e.nearest)[v * nd + d];
        if (!got.ok() || *got != want)
          fail(std::string(coarse ? "LL3" : "full") + " thread " + std::to_string(t) + ": vertex " + std::to_string(v) +
               " direction " + std::to_string(d) + (got.ok() ? " differs" : ": " + got.status().to_string()));
      }
    }
  }
}

// Thread t walks the vertices from its own offset, so the threads' cursors sit on different
// spheres at any moment; every fourth thread uses no cursor at all.
void cpp_worker(const slf::Field& field, const std::vector<glm::dvec3>& dirs, const Expected& e, int t) {
  slf::LookupCursor cursor(field);
  slf::LookupCursor* c = t % 4 == 3 ? nullptr : &cursor;
  const uint64_t n = field.vertex_count(), nd = dirs.size();
  if (t % 2 == 0) {
    auto mesh = field.mesh();
    auto proxy = field.proxy_intersector();
    if (!mesh.ok() || !proxy.ok()) fail("lazy mesh/proxy from thread " + std::to_string(t));
  }
  auto hit = field.intersect_proxy({0, 0, 5}, {0, 0, -1});
  if (!hit.ok() || !hit->has_value()) fail("intersect_proxy from thread " + std::to_string(t));
  for (int round = 0; round < kRounds; ++round)
    for (uint64_t k = 0; k < n; ++k) {
      const uint64_t v = (k + uint64_t(t) * 7) % n;
      for (uint64_t d = 0; d < nd; ++d) {
        const bool interp = (d + uint64_t(t)) % 2 == 1;
        auto got = field.lookup(v, dirs[d], interp ? slf::Filter::kInterpolated : slf::Filter::kNearest, c);
        const slf::Rgba& want = (interp ? e.interpolated : e.nearest)[v * nd + d];
        if (!got.ok() || *got != want)
          fail("C++ thread " + std::to_string(t) + ": vertex " + std::to_string(v) + " direction " +
               std::to_string(d) + (got.ok() ? " differs" : ": " + got.status().to_string()));
      }
    }
  // A batch at one direction, against the same expectations.
  std::vector<slf::Rgba> batch(n);
  const uint64_t d = uint64_t(t) % nd;
  if (!field.lookup_vertices(dirs[d], 0, batch, slf::Filter::kNearest, c).ok()) fail("lookup_vertices");
  for (uint64_t v = 0; v < n; ++v)
    if (batch[v] != e.nearest[v * nd + d]) fail("C++ lookup_vertices differs at vertex " + std::to_string(v));
}

void c_worker(const slf_field* field, const std::vector<glm::dvec3>& dirs, const Expected& e, uint64_t n, int t) {
  slf_cursor* cursor = nullptr;
  if (t % 4 != 3 && slf_cursor_create(field, &cursor) != SLF_OK) {
    fail(std::string("slf_cursor_create: ") + slf_last_error_message());
    return;
  }
  const uint64_t nd = dirs.size();
  slf_proxy_hit hit;
  std::memset(&hit, 0, sizeof hit);
  hit.struct_size = sizeof hit;
  const double origin[3] = {0, 0, 5}, down[3] = {0, 0, -1};
  if (slf_proxy_intersect(field, origin, down, &hit) != SLF_OK || !hit.hit)
    fail(std::string("slf_proxy_intersect: ") + slf_last_error_message());
  for (int round = 0; round < kRounds; ++round)
    for (uint64_t k = 0; k < n; ++k) {
      const uint64_t v = (k + uint64_t(t) * 5) % n;
      for (uint64_t d = 0; d < nd; ++d) {
        const bool interp = (d + uint64_t(t)) % 2 == 0;
        const double omega[3] = {dirs[d].x, dirs[d].y, dirs[d].z};
        uint8_t rgba[4] = {};
        const slf_error err =
            slf_lookup(field, cursor, v, omega, interp ? SLF_FILTER_INTERPOLATED : SLF_FILTER_NEAREST, rgba);
        const slf::Rgba& want = (interp ? e.interpolated : e.nearest)[v * nd + d];
        if (err != SLF_OK || std::memcmp(rgba, want.data(), 4) != 0)
          fail("C thread " + std::to_string(t) + ": vertex " + std::to_string(v) + " direction " + std::to_string(d) +
               (err == SLF_OK ? " differs" : std::string(": ") + slf_last_error_message()));
      }
    }
  // An error on this thread must not show in another's message (thread-local).
  uint8_t rgba[4];
  const double zero[3] = {0, 0, 0};
  if (slf_lookup(field, cursor, 0, zero, SLF_FILTER_NEAREST, rgba) == SLF_OK) fail("a zero direction was accepted");
  if (std::strlen(slf_last_error_message()) == 0) fail("no message for this thread's error");
  slf_cursor_destroy(cursor);
}

template <typename F>
void run_threads(F&& body) {
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) threads.emplace_back(body, t);
  for (auto& th : threads) th.join();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s FIELD.slf\n", argv[0]);
    return 2;
  }
  const std::vector<glm::dvec3> dirs = directions();
  Expected e;
  uint64_t n = 0;
  {
    auto reference = slf::Field::Open(argv[1]);
    if (!reference.ok()) {
      std::fprintf(stderr, "%s\n", reference.status().to_string().c_str());
      return 1;
    }
    e = single_threaded(**reference, dirs);
    n = (*reference)->vertex_count();
  }
  for (slf::OpenMode mode : {slf::OpenMode::kMmap, slf::OpenMode::kPread}) {
    slf::OpenOptions options;
    options.mode = mode;
    auto field = slf::Field::Open(argv[1], options);  // fresh: nothing decoded or built yet
    if (!field.ok()) {
      std::fprintf(stderr, "%s\n", field.status().to_string().c_str());
      return 1;
    }
    run_threads([&](int t) { cpp_worker(**field, dirs, e, t); });
  }
  if (!e.coarse.empty()) {
    auto field = slf::Field::Open(argv[1]);
    auto lod = field.ok() ? slf::FieldLevelOfDetail::Create(**field, slf::kMaxLodCoarsening)
                          : slf::StatusOr<slf::FieldLevelOfDetail>(field.status());
    if (!lod.ok()) {
      std::fprintf(stderr, "%s\n", lod.status().to_string().c_str());
      return 1;
    }
    run_threads([&](int t) { mixed_worker(**field, *lod, dirs, e, t); });
  }
  slf_field* field = nullptr;
  if (slf_open(argv[1], nullptr, &field) != SLF_OK) {
    std::fprintf(stderr, "slf_open: %s\n", slf_last_error_message());
    return 1;
  }
  run_threads([&](int t) { c_worker(field, dirs, e, n, t); });
  slf_close(field);
  const int failures = g_failures.load();
  std::printf("concurrency stress: %d threads x %d rounds x %llu vertices x %zu directions, C++ (mmap, pread), "
              "LL3 beside full lookups, and C: %s\n",
              kThreads, kRounds, (unsigned long long)n, dirs.size(), failures ? "FAILED" : "ok");
  return failures ? 1 : 0;
}
