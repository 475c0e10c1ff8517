// Directional sphere: hard cases first (axis points, planes, lines, tiny and huge
// components), then exhaustive properties of every level.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>

#include <glm/geometric.hpp>

#include "format/geometry/directional_sphere.h"
#include "format/geometry/octahedral_map.h"

namespace slf {
namespace {

namespace gd = geometry_detail;
constexpr DirectionalMap kMaps[] = {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea};

DirectionalSphere sphere(int level, DirectionalMap map) {
  return *DirectionalSphere::Create(level, map);
}

// Closed-region membership of a leaf, for the octahedral map: inside the three great-circle
// planes through consecutive corners (corners are counter-clockwise seen from outside).
bool in_leaf_closed(const DirectionalSphere& s, Cell cell, const glm::dvec3& d, double tol) {
  const auto v = s.corners(cell);
  const glm::dvec3 u = glm::normalize(d);
  for (int e = 0; e < 3; ++e) {
    const glm::dvec3 n = glm::normalize(glm::cross(v[e], v[(e + 1) % 3]));
    if (glm::dot(n, u) < -tol) return false;
  }
  return glm::dot(u, v[0] + v[1] + v[2]) > 0;
}

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

TEST(DirectionalSphere, CreateRejectsBadLevels) {
  EXPECT_FALSE(DirectionalSphere::Create(-1, DirectionalMap::kOctahedral).ok());
  EXPECT_FALSE(DirectionalSphere::Create(9, DirectionalMap::kEqualArea).ok());
  EXPECT_FALSE(DirectionalSphere::Create(4, DirectionalMap(7)).ok());
  const auto s = sphere(4, DirectionalMap::kOctahedral);
  EXPECT_EQ(s.width(), 64);
  EXPECT_EQ(s.height(), 32);
  EXPECT_EQ(sphere(5, DirectionalMap::kOctahedral).width(), 128);
  EXPECT_EQ(sphere(5, DirectionalMap::kOctahedral).height(), 64);
  EXPECT_EQ(sphere(5, DirectionalMap::kOctahedral).cell_count(), 8192);
}

TEST(DirectionalSphere, LocateRejectsZeroNanInfinity) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto map : kMaps) {
    const auto s = sphere(4, map);
    for (glm::dvec3 d : {glm::dvec3(0, 0, 0), glm::dvec3(-0.0, 0, -0.0), glm::dvec3(nan, 1, 0),
                         glm::dvec3(1, inf, 0), glm::dvec3(0, 0, -inf)}) {
      const auto r = s.locate(d);
      ASSERT_FALSE(r.ok());
      EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
    }
  }
}

TEST(DirectionalSphere, AxisPointsGoToTheirCornerLeaf) {
  for (auto map : kMaps)
    for (int level = 0; level <= kMaxDirectionalLevel; ++level) {
      const auto s = sphere(level, map);
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {1.0, -1.0}) {
          glm::dvec3 d(0);
          d[axis] = sign;
          const Cell c = *s.locate(d);
          ASSERT_TRUE(s.contains(c));
          // The leaf has the axis point as a corner, and lies on the documented side of the
          // zero components (zero counts as positive).
          const auto v = s.corners(c);
          bool has = false;
          for (const auto& p : v) has |= glm::length(p - d) < 1e-12;
          EXPECT_TRUE(has) << "level " << level << " axis " << axis << " sign " << sign;
          const glm::dvec3 g = s.centre(c);
          for (int o = 0; o < 3; ++o)
            if (o != axis) {
              EXPECT_GT(g[o], 0) << "zero components belong to the positive side";
            }
          EXPECT_EQ(c, *s.locate(d * 1e-300));
          EXPECT_EQ(c, *s.locate(d * 1e300));
        }
    }
}

TEST(DirectionalSphere, NegativeZeroIsZero) {
  for (auto map : kMaps) {
    const auto s = sphere(5, map);
    EXPECT_EQ(*s.locate({-0.0, 0.3, 0.4}), *s.locate({0.0, 0.3, 0.4}));
    EXPECT_EQ(*s.locate({0.3, -0.0, -0.4}), *s.locate({0.3, 0.0, -0.4}));
    EXPECT_EQ(*s.locate({0.3, 0.2, -0.0}), *s.locate({0.3, 0.2, 0.0}));
  }
}

// Octahedral map: points with small integer coordinates whose sum is a power of two land
// exactly on lattice lines and vertices; the tie rule (a step along (+2, -1, -1) in
// (pole, x, y) barycentric coordinates) names the leaf, and the leaf contains the point.
TEST(DirectionalSphere, ExactLatticePointsFollowTheTieRule) {
  const auto tie_rule_leaf = [](const glm::dvec3& d, int level) {
    const gd::FacePoint p = gd::face_point(d, DirectionalMap::kOctahedral);
    const double eps = 1e-9;
    return gd::array_cell(p.base,
                          gd::lattice_cell(p.a + 2 * eps, p.b - eps, p.c - eps, level), level);
  };
  for (int level = 1; level <= 6; ++level) {
    const auto s = sphere(level, DirectionalMap::kOctahedral);
    const int n = 1 << level;
    int checked = 0;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const int k = n - i - j;
        for (int signs = 0; signs < 8; ++signs) {
          // Barycentric (pole, x, y) = (i, j, k) / n; skip the -0 duplicates.
          const double sx = (signs & 1) ? -1 : 1, sy = (signs & 2) ? -1 : 1,
                       sz = (signs & 4) ? -1 : 1;
          const glm::dvec3 d(sx * j, sy * k, sz * i);
          const Cell c = *s.locate(d);
          ASSERT_TRUE(s.contains(c));
          EXPECT_TRUE(in_leaf_closed(s, c, d, 1e-12)) << level << " " << i << " " << j << " " << k;
          // Off the octant planes the perturbation stays in the face: it predicts the leaf.
          if (i > 0 && j > 0 && k > 0) {
            EXPECT_EQ(c, tie_rule_leaf(d, level)) << level << " " << i << " " << j << " " << k;
          }
          // Midpoints of lattice edges: the mean of two adjacent lattice points.
          if (i + 1 <= n && j >= 1) {
            const glm::dvec3 m = d + glm::dvec3(-sx * 0.5, 0, sz * 0.5);
            const Cell cm = *s.locate(m);
            EXPECT_TRUE(in_leaf_closed(s, cm, m, 1e-12));
          }
          ++checked;
        }
      }
    EXPECT_GT(checked, 0);
  }
}

// Both maps: every lattice vertex and lattice-edge midpoint, carried to the sphere by the map,
// lands in a leaf whose face triangle contains it (to rounding): on the arcs themselves.
TEST(DirectionalSphere, LatticeVerticesAndMidpointsLandInAnAdjacentLeaf) {
  for (auto map : kMaps)
    for (int level = 0; level <= 6; ++level) {
      const auto s = sphere(level, map);
      const int n2 = 2 << level;  // half-lattice: vertices and edge midpoints
      for (int base = 0; base < 8; ++base)
        for (int i = 0; i <= n2; ++i)
          for (int j = 0; i + j <= n2; ++j) {
            const gd::FacePoint fp{base, double(i) / n2, double(j) / n2,
                                   double(n2 - i - j) / n2};
            const glm::dvec3 d = gd::direction_of(fp, map);
            ASSERT_TRUE(finite(d));
            const Cell c = *s.locate(d);
            int leaf_base = 0;
            const gd::LatticeCell lc = gd::lattice_of(c, level, &leaf_base);
            const double n = 1 << level;
            // Barycentric coordinates of the point in the leaf, in lattice units.
            const double pa = fp.a * n - lc.i, pb = fp.b * n - lc.j, pc = fp.c * n - lc.k;
            const double tol = 1e-9;
            bool inside;
            if (lc.upright) {
              inside = pa >= -tol && pb >= -tol && pc >= -tol;
            } else {
              inside = pa <= 1 + tol && pb <= 1 + tol && pc <= 1 + tol;
            }
            // A point on a face edge may be claimed by the neighbouring face (tie rule 1):
            // then it must be on that edge, and the mirrored coordinates must fit.
            if (leaf_base != base) {
              const gd::FacePoint q = gd::face_point(d, map);
              const double qa = q.a * n - lc.i, qb = q.b * n - lc.j, qc = q.c * n - lc.k;
              inside = lc.upright ? (qa >= -tol && qb >= -tol && qc >= -tol)
                                  : (qa <= 1 + tol && qb <= 1 + tol && qc <= 1 + tol);
            }
            EXPECT_TRUE(inside) << "map " << int(map) << " level " << level << " base " << base
                                << " point " << i << "," << j;
          }
    }
}

TEST(DirectionalSphere, TinyDenormalAndHugeComponents) {
  const double denorm = std::numeric_limits<double>::denorm_min();
  for (auto map : kMaps)
    for (int level : {0, 3, 4, 5, 8}) {
      const auto s = sphere(level, map);
      const glm::dvec3 cases[] = {
          {1, 1e-30, 1e-30}, {1e-30, 1, -1e-30}, {-1e-30, -1e-30, 1},   {denorm, 0, 0},
          {0, -denorm, 0},   {0, 0, denorm},     {denorm, denorm, denorm}, {1, denorm, -denorm},
          {3 * denorm, -2 * denorm, 5 * denorm}, {1e-300, 2e-300, 3e-300},
          {1e308, 1e308, -1e308}, {1.7e308, -1.7e308, 1.7e308}, {0.3, 0.4, 0.5}};
      for (const auto& d : cases) {
        const auto c = s.locate(d);
        ASSERT_TRUE(c.ok()) << d.x << " " << d.y << " " << d.z;
        ASSERT_TRUE(s.contains(*c));
        for (double scale : {1e-20, 1e20, 1e-300, 1e300}) {
          const glm::dvec3 ds = d * scale;
          if (!finite(ds) || (ds.x == 0 && ds.y == 0 && ds.z == 0)) continue;
          const auto cs = s.locate(ds);
          ASSERT_TRUE(cs.ok());
          // Scaling by a power of ten is not exact, but far from boundaries it cannot move
          // the leaf; near them the result must still contain the direction.
          if (map == DirectionalMap::kOctahedral) {
            const double m = std::max({std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
            EXPECT_TRUE(in_leaf_closed(s, *cs, glm::normalize(d / m), 1e-12));
          }
        }
        // Scaling by a power of two is exact (where nothing underflows): the same leaf.
        if ((d * 0x1p-60) * 0x1p60 == d) {
          EXPECT_EQ(*c, *s.locate(d * 0x1p-60));
        }
        if (finite(d * 0x1p60)) {
          EXPECT_EQ(*c, *s.locate(d * 0x1p60));
        }
      }
    }
}

TEST(DirectionalSphere, UnnormalisedRandomDirections) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  for (auto map : kMaps) {
    const auto s = sphere(5, map);
    for (int t = 0; t < 20000; ++t) {
      const glm::dvec3 d(g(rng), g(rng), g(rng));
      const Cell c = *s.locate(d);
      EXPECT_EQ(c, *s.locate(d * 1e-20));
      EXPECT_EQ(c, *s.locate(d * 1e20));
      EXPECT_EQ(c, *s.locate(glm::normalize(d)));
    }
  }
}

TEST(DirectionalSphere, AntipodesAreMirrorCells) {
  // -d lies in the octant with every sign flipped; its leaf is the mirror image.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (auto map : kMaps)
    for (int level : {0, 2, 4, 8}) {
      const auto s = sphere(level, map);
      for (int t = 0; t < 2000; ++t) {
        const glm::dvec3 d(g(rng), g(rng), g(rng));
        const auto ca = s.code(*s.locate(d));
        const auto cb = s.code(*s.locate(-d));
        EXPECT_EQ(ca.base ^ 7, cb.base);
        EXPECT_EQ(ca.path, cb.path);
        EXPECT_LT(glm::dot(s.centre(*s.locate(d)), s.centre(*s.locate(-d))), 0);
      }
    }
}

TEST(DirectionalSphere, LocateCentreIsIdentityOnEveryLeafOfEveryLevel) {
  for (auto map : kMaps)
    for (int level = 0; level <= kMaxDirectionalLevel; ++level) {
      const auto s = sphere(level, map);
      int64_t bad = 0;
      for (int r = 0; r < s.height(); ++r)
        for (int c = 0; c < s.width(); ++c) {
          const glm::dvec3 g = s.centre({r, c});
          if (!finite(g) || std::fabs(glm::length(g) - 1) > 1e-12 ||
              !(s.locate_unchecked(g) == Cell{r, c}))
            ++bad;
        }
      EXPECT_EQ(bad, 0) << "level " << level << " map " << int(map);
    }
}

TEST(DirectionalSphere, CodeCellBijective) {
  for (int level = 0; level <= kMaxDirectionalLevel; ++level) {
    const auto s = sphere(level, DirectionalMap::kOctahedral);
    std::vector<uint8_t> seen(size_t(s.cell_count()), 0);
    for (int r = 0; r < s.height(); ++r)
      for (int c = 0; c < s.width(); ++c) {
        const auto code = s.code({r, c});
        ASSERT_GE(code.base, 0);
        ASSERT_LT(code.base, 8);
        ASSERT_LT(code.path, uint32_t(1) << (2 * level) | (level == 0 ? 1u : 0u));
        const size_t index = (size_t(code.base) << (2 * level)) + code.path;
        ASSERT_LT(index, seen.size());
        EXPECT_EQ(seen[index]++, 0);
        EXPECT_EQ(s.cell(code), (Cell{r, c}));
      }
  }
}

TEST(DirectionalSphere, SiblingsOccupyAligned2x2Blocks) {
  // The Haar transform works on aligned blocks: a block of 2^m x 2^m must be one subtree.
  for (int level = 1; level <= 5; ++level) {
    const auto s = sphere(level, DirectionalMap::kOctahedral);
    for (int m = 1; m <= level; ++m)
      for (int r = 0; r < s.height(); r += 1 << m)
        for (int c = 0; c < s.width(); c += 1 << m) {
          const auto first = s.code({r, c});
          for (int dr = 0; dr < (1 << m); ++dr)
            for (int dc = 0; dc < (1 << m); ++dc) {
              const auto x = s.code({r + dr, c + dc});
              EXPECT_EQ(x.base, first.base);
              EXPECT_EQ(x.path >> (2 * m), first.path >> (2 * m));
            }
        }
  }
}

TEST(DirectionalSphere, ChildrenTileTheirParent) {
  // Children's corners are the parent's corners and edge midpoints; the centre child is
  // label 3; the same code prefix means the same region at every level.
  for (auto map : kMaps)
    for (int level = 1; level <= 4; ++level) {
      const auto parent = sphere(level - 1, map);
      const auto child = sphere(level, map);
      for (int r = 0; r < child.height(); ++r)
        for (int c = 0; c < child.width(); ++c) {
          const auto code = child.code({r, c});
          const Cell p = parent.cell({code.base, code.path >> 2});
          EXPECT_EQ(parent.locate_unchecked(child.centre({r, c})), p);
        }
    }
}

TEST(DirectionalSphere, CornersAreCounterClockwiseFromOutside) {
  for (auto map : kMaps)
    for (int level = 0; level <= 5; ++level) {
      const auto s = sphere(level, map);
      for (int r = 0; r < s.height(); ++r)
        for (int c = 0; c < s.width(); ++c) {
          const auto v = s.corners({r, c});
          const double t = glm::dot(glm::cross(v[1] - v[0], v[2] - v[0]), s.centre({r, c}));
          EXPECT_GT(t, 0) << level << " " << r << " " << c;
        }
    }
}

// Across every base-triangle edge: the leaf just across the midpoint of a boundary leaf's
// edge shares that edge's two corners.
TEST(DirectionalSphere, NeighboursAcrossBaseEdges) {
  for (auto map : kMaps)
    for (int level = 0; level <= 6; ++level) {
      const auto s = sphere(level, map);
      int edges = 0;
      for (int r = 0; r < s.height(); ++r)
        for (int c = 0; c < s.width(); ++c) {
          const auto v = s.corners({r, c});
          for (int e = 0; e < 3; ++e) {
            const glm::dvec3 p = v[e], q = v[(e + 1) % 3];
            // An edge on an octant plane: both ends have the same zero coordinate.
            int plane = -1;
            for (int a = 0; a < 3; ++a)
              if (std::fabs(p[a]) < 1e-15 && std::fabs(q[a]) < 1e-15) plane = a;
            if (plane < 0) continue;
            ++edges;
            glm::dvec3 m = glm::normalize(p + q);
            const glm::dvec3 inside = s.centre({r, c});
            m[plane] = inside[plane] > 0 ? -1e-7 : 1e-7;  // step across the plane
            const Cell other = *s.locate(m);
            EXPECT_NE(other, (Cell{r, c}));
            const auto w = s.corners(other);
            int shared = 0;
            for (const auto& x : w)
              shared += (glm::length(x - p) < 1e-12) + (glm::length(x - q) < 1e-12);
            EXPECT_EQ(shared, 2) << "level " << level << " cell " << r << "," << c;
          }
        }
      // 12 octahedron edges, 2^L leaf edges each, seen from both sides.
      EXPECT_EQ(edges, 12 * (1 << level) * 2);
    }
}

// Twice the area enclosed by a loop on the sphere, measured from the pole
// (0, 0, pole): integral of (1 - pole z) d(phi) along the loop.
double loop_area(const std::vector<glm::dvec3>& pts, double pole) {
  double area = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const glm::dvec3& a = pts[i];
    const glm::dvec3& b = pts[(i + 1) % pts.size()];
    double dphi = std::atan2(b.y, b.x) - std::atan2(a.y, a.x);
    if (dphi > std::numbers::pi) dphi -= 2 * std::numbers::pi;
    if (dphi < -std::numbers::pi) dphi += 2 * std::numbers::pi;
    area += (1 - pole * 0.5 * (a.z + b.z)) * dphi;
  }
  return std::fabs(area);
}

// Independent re-statement of Clarberg's forward map (polar form), used only to walk the
// leaf boundaries: face (pole a, x b, y c) -> direction in the first octant.
glm::dvec3 clarberg_forward(double b, double c) {
  const double r = b + c;
  const double phi = r > 0 ? (std::numbers::pi / 2) * c / r : 0;
  const double z = 1 - r * r;
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  return {s * std::cos(phi), s * std::sin(phi), z};
}

TEST(DirectionalSphere, EqualAreaLeavesHaveEqualSolidAngleByIntegration) {
  // Each leaf's boundary (straight in the face) is walked with 400 steps per edge and its
  // area taken by the loop integral above; tolerance 2e-5 relative (the walk's error).
  for (int level = 0; level <= 3; ++level) {
    const auto s = sphere(level, DirectionalMap::kEqualArea);
    const int n = 1 << level;
    const double expected = 4 * std::numbers::pi / (8.0 * std::pow(4.0, level));
    double lo = 1e9, hi = 0;
    for (int r = 0; r < s.height(); ++r)
      for (int c = 0; c < s.width(); ++c) {
        if (s.code({r, c}).base != 1) continue;  // the (+, +, +) octant; the rest are mirrors
        const auto corners = s.corners({r, c});
        // Back to face coordinates (the library's inverse map, checked by LocateCentre).
        std::vector<std::array<double, 2>> face;
        for (const auto& v : corners) {
          const auto p = gd::face_point(v, DirectionalMap::kEqualArea);
          face.push_back({std::round(p.b * n) / n, std::round(p.c * n) / n});
        }
        std::vector<glm::dvec3> loop;
        constexpr int kSteps = 400;
        for (int e = 0; e < 3; ++e)
          for (int t = 0; t < kSteps; ++t) {
            const double u = double(t) / kSteps;
            const auto& p = face[e];
            const auto& q = face[(e + 1) % 3];
            loop.push_back(clarberg_forward(p[0] + u * (q[0] - p[0]), p[1] + u * (q[1] - p[1])));
          }
        // The pole corner contributes nothing: (1 - z) vanishes there.
        const double area = loop_area(loop, 1);
        lo = std::min(lo, area);
        hi = std::max(hi, area);
        EXPECT_NEAR(area / expected, 1.0, 2e-5) << "level " << level << " cell " << r << "," << c;
        EXPECT_NEAR(s.solid_angle({r, c}), expected, 1e-15);
      }
    EXPECT_LT(hi / lo, 1 + 4e-5);
  }
}

TEST(DirectionalSphere, SolidAnglesSumTo4Pi) {
  for (auto map : kMaps)
    for (int level = 0; level <= kMaxDirectionalLevel; ++level) {
      const auto s = sphere(level, map);
      long double sum = 0;  // 524,288 terms: a double accumulator alone drifts by ~1e-11
      for (int r = 0; r < s.height(); ++r)
        for (int c = 0; c < s.width(); ++c) {
          const double a = s.solid_angle({r, c});
          ASSERT_TRUE(std::isfinite(a) && a > 0);
          sum += a;
        }
      EXPECT_NEAR(double(sum / (4 * std::numbers::pi)), 1.0, 1e-12) << "level " << level;
    }
}

TEST(DirectionalSphere, OctahedralSolidAngleMatchesIntegration) {
  // The spherical-triangle formula against a Monte Carlo-free count: a fine grid uniform in
  // (z, phi), each of whose cells has the exact area dz dphi, assigned by locate.
  const auto s = sphere(2, DirectionalMap::kOctahedral);
  std::vector<double> area(size_t(s.cell_count()), 0);
  constexpr int kZ = 1200, kPhi = 2400;
  const double cell_area = (2.0 / kZ) * (2 * std::numbers::pi / kPhi);
  for (int iz = 0; iz < kZ; ++iz)
    for (int ip = 0; ip < kPhi; ++ip) {
      const double z = -1 + (iz + 0.5) * 2.0 / kZ;
      const double phi = (ip + 0.5) * 2 * std::numbers::pi / kPhi;
      const double rho = std::sqrt(1 - z * z);
      const Cell c = s.locate_unchecked({rho * std::cos(phi), rho * std::sin(phi), z});
      area[size_t(c.row) * s.width() + c.col] += cell_area;
    }
  for (int r = 0; r < s.height(); ++r)
    for (int c = 0; c < s.width(); ++c)
      EXPECT_NEAR(area[size_t(r) * s.width() + c] / s.solid_angle({r, c}), 1.0, 0.01);
}

TEST(DirectionalSphere, OctahedralSpreadMatchesTheIssue) {
  const auto spread = [](int level) {
    const auto s = sphere(level, DirectionalMap::kOctahedral);
    double lo = 1e9, hi = 0;
    for (int r = 0; r < s.height(); ++r)
      for (int c = 0; c < s.width(); ++c) {
        lo = std::min(lo, s.solid_angle({r, c}));
        hi = std::max(hi, s.solid_angle({r, c}));
      }
    return hi / lo;
  };
  EXPECT_NEAR(spread(4), 4.6, 0.2);
  EXPECT_NEAR(spread(6), 5.0, 0.2);
}

// Stencil: weights >= 0, sum 1, valid cells, exact at sample positions, continuous.
TEST(DirectionalSphere, StencilIsAPartitionOfUnity) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g;
  for (auto map : kMaps)
    for (int level : {0, 1, 2, 4, 5, 8}) {
      const auto s = sphere(level, map);
      for (int t = 0; t < 5000; ++t) {
        glm::dvec3 d(g(rng), g(rng), g(rng));
        if (t % 5 == 0) d[t % 3] = 0;  // on octant planes
        if (t % 7 == 0) d = glm::dvec3(t % 2 ? 1 : -1, 1e-30, -1e-300);  // next to an axis
        const CellStencil st = s.stencil(d);
        ASSERT_GE(st.count, 1);
        ASSERT_LE(st.count, 4);
        float sum = 0;
        for (int m = 0; m < st.count; ++m) {
          EXPECT_TRUE(s.contains(st.cells[m]));
          EXPECT_GE(st.weights[m], 0.0f);
          EXPECT_GT(st.weights[m], 0.0f);
          sum += st.weights[m];
        }
        EXPECT_NEAR(sum, 1.0f, 1e-6f);
      }
      const CellStencil bad = s.stencil({0, 0, 0});
      EXPECT_EQ(bad.count >= 1, true);
    }
}

TEST(DirectionalSphere, StencilIsExactAtSamplePositions) {
  for (auto map : kMaps)
    for (int level : {0, 1, 3, 5}) {
      const auto s = sphere(level, map);
      for (int r = 0; r < s.height(); ++r)
        for (int c = 0; c < s.width(); ++c) {
          const CellStencil st = s.stencil(s.centre({r, c}));
          float w = 0;
          for (int m = 0; m < st.count; ++m)
            if (st.cells[m] == Cell{r, c}) w = st.weights[m];
          EXPECT_NEAR(w, 1.0f, 1e-5f) << level << " " << r << " " << c;
        }
    }
}

TEST(DirectionalSphere, StencilIsContinuous) {
  // A random field interpolated at d and at a nearby d + e differs by at most a Lipschitz
  // bound; jumps (a wrong neighbour across an edge or a seam) would show up as O(1).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g;
  for (auto map : kMaps)
    for (int level : {0, 1, 2, 3, 5}) {
      const auto s = sphere(level, map);
      std::vector<double> field(size_t(s.cell_count()));
      for (auto& f : field) f = u01(rng);
      const auto value = [&](const glm::dvec3& d) {
        const CellStencil st = s.stencil(d);
        double v = 0;
        for (int m = 0; m < st.count; ++m)
          v += st.weights[m] * field[size_t(st.cells[m].row) * s.width() + st.cells[m].col];
        return v;
      };
      const double step = 1e-6;
      double worst = 0;
      for (int t = 0; t < 40000; ++t) {
        glm::dvec3 d = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        if (t % 3 == 0) d[(t / 3) % 3] = 0;  // straddle octant planes
        if (t % 11 == 0) d = glm::normalize(glm::dvec3(1e-3 * g(rng), 1e-3 * g(rng), t % 2 ? 1 : -1));
        if (glm::length(d) == 0 || !finite(d)) continue;
        d = glm::normalize(d);
        const glm::dvec3 e = glm::normalize(d + step * glm::dvec3(g(rng), g(rng), g(rng)));
        worst = std::max(worst, std::fabs(value(d) - value(e)));
      }
      // Gradient bound: weights change by O(n) per radian (a few times n with the maps).
      EXPECT_LT(worst, 500.0 * (1 << level) * step) << "level " << level << " map " << int(map);
    }
}

}  // namespace
}  // namespace slf
