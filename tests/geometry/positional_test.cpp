// Positional sphere: the paper's counts, closed outward-oriented meshes, coherent order.
#include <gtest/gtest.h>

#include <chrono>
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

}  // namespace
}  // namespace slf
