// Positional sphere: the paper's counts, closed outward-oriented meshes, coherent order.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <vector>
#include <cmath>
#include <map>
#include <set>

#include <glm/geometric.hpp>

#include "format/geometry/positional_sphere.h"

namespace slf {
namespace {

constexpr PositionalBase kBases[] = {PositionalBase::kOctahedron, PositionalBase::kIcosahedron,
                                     PositionalBase::kBipyramid16};

TEST(PositionalSphere, PaperCounts) {
  struct Case {
    PositionalBase base;
    int level;
    int64_t vertices, triangles;
  };
  for (const Case& c : {Case{PositionalBase::kOctahedron, 7, 65538, 131072},
                        Case{PositionalBase::kIcosahedron, 6, 40962, 81920},
                        Case{PositionalBase::kBipyramid16, 6, 32770, 65536}}) {
    EXPECT_EQ(positional_vertex_count(c.base, c.level), c.vertices);
    EXPECT_EQ(positional_triangle_count(c.base, c.level), c.triangles);
    const auto start = std::chrono::steady_clock::now();
    const auto mesh = make_positional_sphere(c.base, c.level);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_TRUE(mesh.ok());
    EXPECT_EQ(int64_t(mesh->vertices.size()), c.vertices);
    EXPECT_EQ(int64_t(mesh->triangles.size()), c.triangles);
    EXPECT_LT(seconds, 30.0);  // ~0.1 s in Release: catches a quadratic algorithm, not noise
  }
}

TEST(PositionalSphere, RejectsBadArguments) {
  EXPECT_FALSE(make_positional_sphere(PositionalBase::kOctahedron, -1).ok());
  EXPECT_FALSE(make_positional_sphere(PositionalBase::kOctahedron, kMaxPositionalLevel + 1).ok());
  EXPECT_FALSE(make_positional_sphere(PositionalBase(9), 2).ok());
  EXPECT_EQ(positional_vertex_count(PositionalBase(9), 2), 0);
  EXPECT_STREQ(positional_base_name(PositionalBase::kBipyramid16), "bipyramid16");
}

TEST(PositionalSphere, ClosedOutwardUnitMeshes) {
  for (auto base : kBases)
    for (int level = 0; level <= 5; ++level) {
      const auto mesh = make_positional_sphere(base, level);
      ASSERT_TRUE(mesh.ok());
      const auto& v = mesh->vertices;
      const auto& t = mesh->triangles;
      for (const auto& p : v) {
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
        EXPECT_NEAR(glm::length(p), 1.0, 1e-14);
      }
      // Every directed edge once, its reverse once: closed, manifold, consistently oriented.
      std::map<std::pair<uint32_t, uint32_t>, int> directed;
      std::set<std::pair<uint32_t, uint32_t>> undirected;
      for (const auto& tri : t) {
        for (int e = 0; e < 3; ++e) {
          const uint32_t a = tri[e], b = tri[(e + 1) % 3];
          ASSERT_LT(a, v.size());
          ASSERT_NE(a, b);
          ++directed[{a, b}];
          undirected.insert({std::min(a, b), std::max(a, b)});
        }
        const glm::dvec3 n = glm::cross(v[tri[1]] - v[tri[0]], v[tri[2]] - v[tri[0]]);
        EXPECT_GT(glm::dot(n, v[tri[0]] + v[tri[1]] + v[tri[2]]), 0) << "inward triangle";
      }
      for (const auto& [edge, count] : directed) {
        EXPECT_EQ(count, 1);
        EXPECT_EQ(directed.count({edge.second, edge.first}), 1u);
      }
      const int64_t euler = int64_t(v.size()) - int64_t(undirected.size()) + int64_t(t.size());
      EXPECT_EQ(euler, 2) << positional_base_name(base) << " level " << level;
      EXPECT_EQ(int64_t(v.size()), positional_vertex_count(base, level));
      // No duplicate vertices.
      std::set<std::array<double, 3>> unique;
      for (const auto& p : v) unique.insert({p.x, p.y, p.z});
      EXPECT_EQ(unique.size(), v.size());
    }
}

TEST(PositionalSphere, Deterministic) {
  const auto a = make_positional_sphere(PositionalBase::kIcosahedron, 4);
  const auto b = make_positional_sphere(PositionalBase::kIcosahedron, 4);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->triangles, b->triangles);
  ASSERT_EQ(a->vertices.size(), b->vertices.size());
  for (size_t i = 0; i < a->vertices.size(); ++i) EXPECT_EQ(a->vertices[i], b->vertices[i]);
}

TEST(PositionalSphere, VertexOrderIsCoherent) {
  // The stored order's mean step between consecutive vertices is a small multiple of the
  // mean edge length and far below a random order's (about 90 degrees).
  for (auto base : kBases) {
    const auto mesh = make_positional_sphere(base, 6);
    ASSERT_TRUE(mesh.ok());
    double edge = 0;
    for (const auto& t : mesh->triangles)
      edge += std::acos(std::min(1.0, glm::dot(mesh->vertices[t[0]], mesh->vertices[t[1]])));
    edge /= double(mesh->triangles.size());
    const double ordered = mean_consecutive_angle(mesh->vertices);
    const double random = mean_random_order_angle(mesh->vertices);
    EXPECT_LT(ordered, 2.0 * edge) << positional_base_name(base);
    EXPECT_GT(random, 1.4);  // ~pi/2 for independent points
    EXPECT_LT(ordered / random, 0.04);
  }
}

// FNV-1a over the vertices' doubles and the triangles' indices, as stored in memory.
uint64_t mesh_hash(const std::vector<glm::dvec3>& v, const std::vector<std::array<uint32_t, 3>>& t) {
  uint64_t h = 1469598103934665603ull;
  const auto mix = [&](const void* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ static_cast<const unsigned char*>(p)[i]) * 1099511628211ull;
  };
  mix(v.data(), v.size() * sizeof(glm::dvec3));
  mix(t.data(), t.size() * sizeof(t[0]));
  return h;
}

// The exact bytes of the generated spheres (every file with a generated mesh depends on them),
// pinned at levels 4 and 7 from the construction before its subdivision and Hilbert keys were
// made faster; the vertices alone are the same vertices.
TEST(PositionalSphere, PinnedBytes) {
  struct Case {
    PositionalBase base;
    int level;
    uint64_t hash;
  };
  for (const Case& c : {Case{PositionalBase::kOctahedron, 4, 0x592458a58e345c27ull},
                        Case{PositionalBase::kOctahedron, 7, 0x50f6006b98d63233ull},
                        Case{PositionalBase::kIcosahedron, 4, 0x2c964e79b0bd0235ull},
                        Case{PositionalBase::kIcosahedron, 7, 0xf4e4b15a1609976bull},
                        Case{PositionalBase::kBipyramid16, 4, 0x5fc49209b11d7786ull},
                        Case{PositionalBase::kBipyramid16, 7, 0xde094cdc40559848ull}}) {
    const auto mesh = make_positional_sphere(c.base, c.level);
    ASSERT_TRUE(mesh.ok());
    EXPECT_EQ(mesh_hash(mesh->vertices, mesh->triangles), c.hash) << int(c.base) << " " << c.level;
    const auto vertices = positional_sphere_vertices(c.base, c.level);
    ASSERT_TRUE(vertices.ok());
    EXPECT_TRUE(*vertices == mesh->vertices);
  }
  EXPECT_FALSE(positional_sphere_vertices(PositionalBase(9), 2).ok());
  EXPECT_FALSE(positional_sphere_vertices(PositionalBase::kOctahedron, kMaxPositionalLevel + 1).ok());
}

// find_mesh_shape_fault against the plain definition (all directed edges as keys from * V + to,
// sorted, the first repeated one or one without its reverse), on damaged spheres.
MeshShapeFault reference_fault(const std::vector<glm::dvec3>& vs, const std::vector<std::array<uint32_t, 3>>& ts) {
  MeshShapeFault f;
  const uint64_t v = vs.size();
  std::vector<uint64_t> edges;
  for (const auto& t : ts)
    for (int k = 0; k < 3; ++k) edges.push_back(uint64_t(t[k]) * v + t[(k + 1) % 3]);
  std::sort(edges.begin(), edges.end());
  for (size_t i = 0; i < edges.size(); ++i) {
    const uint64_t a = edges[i] / v, b = edges[i] % v;
    const bool repeated = i + 1 < edges.size() && edges[i + 1] == edges[i];
    if (repeated || !std::binary_search(edges.begin(), edges.end(), b * v + a)) {
      f.kind = repeated ? MeshShapeFault::kRepeatedEdge : MeshShapeFault::kOpenEdge;
      f.from = uint32_t(a);
      f.to = uint32_t(b);
      return f;
    }
  }
  return find_mesh_shape_fault(vs, ts);  // closed: the orientation and star-shape part
}

TEST(PositionalSphere, ShapeFaultsAsDefined) {
  uint64_t state = 15;
  const auto next = [&](uint64_t n) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return (state >> 33) % n;
  };
  std::map<int, int> kinds;
  for (auto base : kBases)
    for (int level : {1, 3, 4}) {
      const auto mesh = make_positional_sphere(base, level);
      ASSERT_TRUE(mesh.ok());
      EXPECT_EQ(find_mesh_shape_fault(mesh->vertices, mesh->triangles).kind, MeshShapeFault::kNone);
      for (int trial = 0; trial < 60; ++trial) {
        auto v = mesh->vertices;
        auto t = mesh->triangles;
        const size_t i = next(t.size());
        switch (trial % 6) {
          case 0: t.erase(t.begin() + std::ptrdiff_t(i)); break;                 // open
          case 1: std::swap(t[i][1], t[i][2]); break;                            // repeated edges
          case 2: t.push_back(t[i]); break;                                      // repeated edges
          case 3: t[i][next(3)] = uint32_t(next(v.size())); break;               // anything
          case 4: v[next(v.size())] *= -1.0; break;                              // inward
          default: std::swap(t[i], t[next(t.size())]); v[next(v.size())] *= 1.5;  // still closed
        }
        bool distinct = true;
        for (const auto& tri : t) distinct = distinct && tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2];
        if (!distinct) continue;  // outside the function's domain
        const MeshShapeFault got = find_mesh_shape_fault(v, t), want = reference_fault(v, t);
        ASSERT_EQ(got.kind, want.kind);
        EXPECT_EQ(got.from, want.from);
        EXPECT_EQ(got.to, want.to);
        EXPECT_EQ(got.triangle, want.triangle);
        EXPECT_EQ(got.coverings, want.coverings);
        ++kinds[got.kind];
      }
    }
  for (auto k : {MeshShapeFault::kNone, MeshShapeFault::kRepeatedEdge, MeshShapeFault::kOpenEdge, MeshShapeFault::kInward})
    EXPECT_GT(kinds[k], 0) << k;
  // An index >= V (outside the domain) is an open edge, not a read out of bounds.
  auto mesh = make_positional_sphere(PositionalBase::kOctahedron, 1);
  mesh->triangles[3][1] = uint32_t(mesh->vertices.size());
  EXPECT_EQ(find_mesh_shape_fault(mesh->vertices, mesh->triangles).kind, MeshShapeFault::kOpenEdge);
}

}  // namespace
}  // namespace slf
