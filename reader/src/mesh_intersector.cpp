#include "slf/mesh_intersector.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <glm/common.hpp>

namespace slf {
namespace {

constexpr uint32_t kLeafSize = 4;
constexpr int kMaxDepth = 64;  // median splits halve the range: 2^64 triangles never occur

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Slab test; NaN from 0 * inf (a ray in a face plane) fails the comparisons, which only
// loses a ray grazing a box face exactly, where the triangles themselves decide anyway.
bool ray_box(const glm::dvec3& o, const glm::dvec3& inv_d, const glm::dvec3& lo, const glm::dvec3& hi,
             double t_min, double t_max, double* entry) {
  double a = t_min, b = t_max;
  for (int k = 0; k < 3; ++k) {
    double tn = (lo[k] - o[k]) * inv_d[k], tf = (hi[k] - o[k]) * inv_d[k];
    if (tn > tf) std::swap(tn, tf);
    if (tn > a) a = tn;
    if (tf < b) b = tf;
  }
  *entry = a;
  return a <= b;
}

// Moller-Trumbore, both sides. The small negative tolerance on the barycentrics closes the
// cracks between neighbouring triangles that rounding would otherwise open along edges.
bool ray_triangle(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
                  const glm::dvec3& c, double* t) {
  constexpr double kEdge = 1e-12;
  const glm::dvec3 e1 = b - a, e2 = c - a;
  const glm::dvec3 pv = glm::cross(d, e2);
  const double det = glm::dot(e1, pv);
  if (det == 0.0 || !std::isfinite(det)) return false;
  const double inv = 1.0 / det;
  const glm::dvec3 tv = o - a;
  const double u = glm::dot(tv, pv) * inv;
  if (u < -kEdge || u > 1.0 + kEdge) return false;
  const glm::dvec3 qv = glm::cross(tv, e1);
  const double v = glm::dot(d, qv) * inv;
  if (v < -kEdge || u + v > 1.0 + kEdge) return false;
  *t = glm::dot(e2, qv) * inv;
  return std::isfinite(*t);
}

}  // namespace

StatusOr<MeshIntersector> MeshIntersector::Build(const TriangleMesh& mesh) {
  if (mesh.triangles.empty()) return InvalidArgument("mesh intersector: the mesh has no triangles");
  if (mesh.triangles.size() >= uint64_t(std::numeric_limits<uint32_t>::max()) / 2)
    return InvalidArgument("mesh intersector: too many triangles");
  MeshIntersector m;
  m.vertices_ = mesh.vertices;
  m.triangles_ = mesh.triangles;
  for (size_t i = 0; i < m.vertices_.size(); ++i)
    if (!finite(m.vertices_[i]))
      return InvalidArgument("mesh intersector: vertex " + std::to_string(i) + " is not finite");
  std::vector<glm::dvec3> centroids(m.triangles_.size());
  m.lo_ = glm::dvec3(std::numeric_limits<double>::infinity());
  m.hi_ = -m.lo_;
  for (size_t t = 0; t < m.triangles_.size(); ++t) {
    glm::dvec3 sum(0.0);
    for (uint32_t v : m.triangles_[t]) {
      if (v >= m.vertices_.size())
        return InvalidArgument("mesh intersector: triangle " + std::to_string(t) + " has index " +
                               std::to_string(v) + " >= " + std::to_string(m.vertices_.size()));
      sum += m.vertices_[v];
      m.lo_ = glm::min(m.lo_, m.vertices_[v]);
      m.hi_ = glm::max(m.hi_, m.vertices_[v]);
    }
    centroids[t] = sum / 3.0;
  }
  m.scale_ = glm::length(m.hi_ - m.lo_);
  m.order_.resize(m.triangles_.size());
  for (uint32_t i = 0; i < m.order_.size(); ++i) m.order_[i] = i;
  m.nodes_.reserve(2 * m.triangles_.size() / kLeafSize + 2);
  m.build(0, uint32_t(m.order_.size()), centroids);
  return m;
}

uint32_t MeshIntersector::build(uint32_t begin, uint32_t end, const std::vector<glm::dvec3>& centroids) {
  const uint32_t index = uint32_t(nodes_.size());
  nodes_.push_back({});
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi = -lo;
  glm::dvec3 clo = lo, chi = hi;
  for (uint32_t i = begin; i < end; ++i) {
    for (uint32_t v : triangles_[order_[i]]) {
      lo = glm::min(lo, vertices_[v]);
      hi = glm::max(hi, vertices_[v]);
    }
    clo = glm::min(clo, centroids[order_[i]]);
    chi = glm::max(chi, centroids[order_[i]]);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (end - begin <= kLeafSize) {
    nodes_[index].first = begin;
    nodes_[index].count = end - begin;
    return index;
  }
  const glm::dvec3 extent = chi - clo;
  const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
  const uint32_t mid = begin + (end - begin) / 2;
  // The index breaks ties so that the tree (and with it every hit) is fixed by the mesh alone.
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) {
                     const double ca = centroids[a][axis], cb = centroids[b][axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  build(begin, mid, centroids);
  nodes_[index].first = build(mid, end, centroids);
  return index;
}

template <bool kAny>
bool MeshIntersector::traverse(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max,
                               SurfaceHit* hit) const {
  if (nodes_.empty() || !finite(o) || !finite(d) || d == glm::dvec3(0.0) || !(t_min < t_max)) return false;
  glm::dvec3 inv;
  for (int k = 0; k < 3; ++k)
    inv[k] = d[k] != 0.0 ? 1.0 / d[k] : std::copysign(std::numeric_limits<double>::infinity(), d[k]);
  double best = t_max;
  uint32_t best_tri = std::numeric_limits<uint32_t>::max();
  uint32_t stack[2 * kMaxDepth];
  int top = 0;
  double entry = 0;
  if (!ray_box(o, inv, nodes_[0].lo, nodes_[0].hi, t_min, best, &entry)) return false;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.count > 0) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        const uint32_t tri = order_[i];
        const auto& t = triangles_[tri];
        double th = 0;
        if (!ray_triangle(o, d, vertices_[t[0]], vertices_[t[1]], vertices_[t[2]], &th)) continue;
        if (!(th > t_min) || th > best) continue;
        if (th == best && tri > best_tri) continue;
        if constexpr (kAny) {
          if (th < t_max) return true;
          continue;
        }
        if (th == t_max) continue;
        best = th;
        best_tri = tri;
      }
      continue;
    }
    const uint32_t left = uint32_t(&n - nodes_.data()) + 1, right = n.first;
    double el = 0, er = 0;
    const bool hl = ray_box(o, inv, nodes_[left].lo, nodes_[left].hi, t_min, best, &el);
    const bool hr = ray_box(o, inv, nodes_[right].lo, nodes_[right].hi, t_min, best, &er);
    // Nearer child on top of the stack: it usually shrinks `best` before the other is opened.
    if (hl && hr) {
      stack[top++] = el <= er ? right : left;
      stack[top++] = el <= er ? left : right;
    } else if (hl) {
      stack[top++] = left;
    } else if (hr) {
      stack[top++] = right;
    }
  }
  if (best_tri == std::numeric_limits<uint32_t>::max()) return false;
  if (hit) {
    hit->t = best;
    hit->point = o + best * d;
    hit->triangle = best_tri;
  }
  return true;
}

std::optional<SurfaceHit> MeshIntersector::first_hit(const glm::dvec3& origin, const glm::dvec3& direction,
                                                     double t_min, double t_max) const {
  SurfaceHit h;
  if (!traverse<false>(origin, direction, t_min, t_max, &h)) return std::nullopt;
  return h;
}

bool MeshIntersector::occluded(const glm::dvec3& origin, const glm::dvec3& direction, double t_min,
                               double t_max) const {
  return traverse<true>(origin, direction, t_min, t_max, nullptr);
}

glm::dvec3 MeshIntersector::normal(uint32_t t) const {
  const auto& tri = triangles_[t];
  const glm::dvec3 n = glm::cross(vertices_[tri[1]] - vertices_[tri[0]], vertices_[tri[2]] - vertices_[tri[0]]);
  const double len = glm::length(n);
  return len > 0 ? n / len : glm::dvec3(0.0);
}

}  // namespace slf
