#include "reader/src/triangle_locator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "format/geometry/direction.h"

namespace slf::detail {

namespace {
constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
// Edge sides of a unit direction within this of zero count as on the edge.
constexpr double kTieTolerance = 1e-12;

double det(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return glm::dot(glm::cross(a, b), c);
}

int grid_level(size_t triangles) {
  int level = 0;
  while (level < 7 && (uint64_t(8) << (2 * (level + 1))) <= triangles) ++level;
  return level;
}
}  // namespace

TriangleLocator::TriangleLocator(const TriangleMesh& mesh)
    : mesh_(mesh),
      grid_(*DirectionalSphere::Create(grid_level(mesh.triangles.size()), DirectionalMap::kOctahedral)) {
  const size_t nt = mesh.triangles.size();
  neighbours_.assign(nt, {kNone, kNone, kNone});
  orientation_.resize(nt);
  struct Edge {
    uint32_t lo, hi, tri;
    uint8_t side;
  };
  std::vector<Edge> edges;
  edges.reserve(3 * nt);
  for (uint32_t t = 0; t < nt; ++t) {
    const auto& v = mesh.triangles[t];
    orientation_[t] = det(mesh.vertices[v[0]], mesh.vertices[v[1]], mesh.vertices[v[2]]) >= 0 ? 1 : -1;
    for (uint8_t e = 0; e < 3; ++e) {
      const uint32_t a = v[e], b = v[(e + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), t, e});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.tri < y.tri;
  });
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    const Edge& a = edges[i];
    const Edge& b = edges[i + 1];
    if (a.lo == b.lo && a.hi == b.hi && (i + 2 >= edges.size() || edges[i + 2].lo != a.lo || edges[i + 2].hi != a.hi)) {
      neighbours_[a.tri][a.side] = b.tri;
      neighbours_[b.tri][b.side] = a.tri;
      ++i;
    }
  }
  max_steps_ = uint32_t(std::min<uint64_t>(nt, 64 + 8 * uint64_t(std::sqrt(double(nt)))));
  // Start triangles: walk from cell to cell in row order, each walk starting from the last find.
  start_.assign(size_t(grid_.cell_count()), 0);
  uint32_t previous = 0;
  for (int r = 0; r < grid_.height(); ++r) {
    for (int c = 0; c < grid_.width(); ++c) {
      const glm::dvec3 d = unit_direction(grid_.centre({r, c}));
      uint32_t found = 0;
      if (!walk(previous, d, &found)) found = hit(kNone, d).triangle;
      start_[size_t(r) * size_t(grid_.width()) + size_t(c)] = found;
      previous = found;
    }
  }
}

std::array<double, 3> TriangleLocator::edge_sides(uint32_t t, const glm::dvec3& d) const {
  const auto& v = mesh_.triangles[t];
  const glm::dvec3& a = mesh_.vertices[v[0]];
  const glm::dvec3& b = mesh_.vertices[v[1]];
  const glm::dvec3& c = mesh_.vertices[v[2]];
  const double s = orientation_[t];
  return {s * det(a, b, d), s * det(b, c, d), s * det(c, a, d)};
}

bool TriangleLocator::walk(uint32_t t, const glm::dvec3& d, uint32_t* found) const {
  uint32_t came_from = kNone;
  for (uint32_t step = 0; step <= max_steps_; ++step) {
    const auto s = edge_sides(t, d);
    int worst = -1;
    double worst_value = 0.0;
    for (int e = 0; e < 3; ++e) {
      if (s[e] < worst_value && neighbours_[t][e] != came_from) {
        worst_value = s[e];
        worst = e;
      }
    }
    if (worst < 0) {
      // Inside, or outside only (by rounding) towards the triangle we came from.
      if (std::min({s[0], s[1], s[2]}) >= -kTieTolerance) {
        *found = t;
        return true;
      }
      return false;
    }
    const uint32_t next = neighbours_[t][worst];
    if (next == kNone) return false;
    came_from = t;
    t = next;
  }
  return false;
}

TriangleHit TriangleLocator::hit(uint32_t t, const glm::dvec3& d) const {
  if (t == kNone) {
    // Exhaustive: the triangle whose smallest edge side is largest, among those facing d.
    double best = -std::numeric_limits<double>::infinity();
    t = 0;
    for (uint32_t i = 0; i < mesh_.triangles.size(); ++i) {
      const auto& v = mesh_.triangles[i];
      const glm::dvec3 centroid = mesh_.vertices[v[0]] + mesh_.vertices[v[1]] + mesh_.vertices[v[2]];
      if (glm::dot(centroid, d) <= 0) continue;
      const auto s = edge_sides(i, d);
      const double m = std::min({s[0], s[1], s[2]});
      if (m > best) {
        best = m;
        t = i;
      }
    }
  }
  TriangleHit h;
  h.triangle = t;
  h.vertices = mesh_.triangles[t];
  const auto s = edge_sides(t, d);
  // Barycentric weight of a vertex = the side of the opposite edge.
  double w[3] = {std::max(0.0, s[1]), std::max(0.0, s[2]), std::max(0.0, s[0])};
  const double sum = w[0] + w[1] + w[2];
  if (!(sum > 0) || !std::isfinite(sum)) {
    // Degenerate (d along an edge of a sliver): the nearest corner carries everything.
    int best = 0;
    double best_cos = -2;
    const glm::dvec3 u = unit_direction(d);
    for (int i = 0; i < 3; ++i) {
      const double cosine = glm::dot(unit_direction(mesh_.vertices[h.vertices[i]]), u);
      if (cosine > best_cos) { best_cos = cosine; best = i; }
    }
    h.weights = {0, 0, 0};
    h.weights[best] = 1;
    return h;
  }
  h.weights = {w[0] / sum, w[1] / sum, w[2] / sum};
  return h;
}

TriangleHit TriangleLocator::locate(const glm::dvec3& direction) const {
  const glm::dvec3 d = unit_direction(direction);
  const Cell cell = grid_.locate_unchecked(d);
  uint32_t found = 0;
  if (walk(start_[size_t(cell.row) * size_t(grid_.width()) + size_t(cell.col)], d, &found))
    return hit(found, d);
  return hit(kNone, d);
}

}  // namespace slf::detail
