#include "slf/mesh_intersector.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <glm/geometric.hpp>
#include <glm/common.hpp>

namespace slf {
namespace {

constexpr uint32_t kLeafSize = 4;
constexpr int kMaxDepth = 64;  // median splits halve the range: 2^32 triangles never occur below kMaxDepth / 2
constexpr int kBins = 16;      // surface-area heuristic: candidate planes per axis

// The centroid bin of coordinate c on an axis of the node's centroid range [lo, lo + extent].
int bin_of(double c, double lo, double extent) {
  return std::clamp(int(double(kBins) * ((c - lo) / extent)), 0, kBins - 1);
}

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Slab test; NaN from 0 * inf (a ray in a face plane) fails the comparisons, which only
// loses a ray grazing a box face exactly, where the triangles themselves decide anyway.
// Inlined into the traversal: called twice per inner node, it was a sixth of a
// depth-corrected frame as a call.
[[gnu::always_inline]] inline bool ray_box(const glm::dvec3& o, const glm::dvec3& inv_d, const glm::dvec3& lo,
                                           const glm::dvec3& hi, double t_min, double t_max, double* entry) {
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

// ray_box for two boxes at once, the same operations in the same order in the two lanes of
// SSE2 registers: minpd / maxpd pick as the comparisons above do (x < y ? x : y and
// x > y ? x : y, NaN included), so both answers are bit for bit ray_box's.
[[gnu::always_inline]] inline void ray_boxes(const glm::dvec3& o, const glm::dvec3& inv_d, const glm::dvec3& lo0,
                                             const glm::dvec3& hi0, const glm::dvec3& lo1, const glm::dvec3& hi1,
                                             double t_min, double t_max, bool* hit0, double* entry0, bool* hit1,
                                             double* entry1) {
#if defined(__SSE2__)
  __m128d a = _mm_set1_pd(t_min), b = _mm_set1_pd(t_max);
  for (int k = 0; k < 3; ++k) {
    const __m128d ok = _mm_set1_pd(o[k]), ik = _mm_set1_pd(inv_d[k]);
    const __m128d tn = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(lo1[k], lo0[k]), ok), ik);
    const __m128d tf = _mm_mul_pd(_mm_sub_pd(_mm_set_pd(hi1[k], hi0[k]), ok), ik);
    // if (tn > tf) swap: near = tf < tn ? tf : tn, far = tn > tf ? tn : tf.
    const __m128d near = _mm_min_pd(tf, tn), far = _mm_max_pd(tn, tf);
    a = _mm_max_pd(near, a);  // if (tn > a) a = tn
    b = _mm_min_pd(far, b);   // if (tf < b) b = tf
  }
  const int le = _mm_movemask_pd(_mm_cmple_pd(a, b));
  _mm_storel_pd(entry0, a);
  _mm_storeh_pd(entry1, a);
  *hit0 = (le & 1) != 0;
  *hit1 = (le & 2) != 0;
#else
  *hit0 = ray_box(o, inv_d, lo0, hi0, t_min, t_max, entry0);
  *hit1 = ray_box(o, inv_d, lo1, hi1, t_min, t_max, entry1);
#endif
}

// Moller-Trumbore, both sides, from the triangle's first vertex a and its edges e1 = b - a,
// e2 = c - a (stored with the leaves, computed as here). The small negative tolerance on
// the barycentrics closes the cracks between neighbouring triangles that rounding would
// otherwise open along edges.
[[gnu::always_inline]] inline bool ray_triangle(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a,
                                                const glm::dvec3& e1, const glm::dvec3& e2, double* t) {
  constexpr double kEdge = 1e-12;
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
  m.build(0, uint32_t(m.order_.size()), centroids, 0);
  m.leaf_triangles_.reserve(m.order_.size());
  for (uint32_t tri : m.order_) {
    const auto& t = m.triangles_[tri];
    const glm::dvec3& a = m.vertices_[t[0]];
    m.leaf_triangles_.push_back({a, m.vertices_[t[1]] - a, m.vertices_[t[2]] - a});
  }
  return m;
}

uint32_t MeshIntersector::build(uint32_t begin, uint32_t end, const std::vector<glm::dvec3>& centroids, int depth) {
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
  // Binned surface-area heuristic: of the planes between kBins centroid bins on each axis,
  // the one that minimises the children's area times triangle count (ties: the lower axis,
  // then the lower plane). On the phantom's voxel-staircase proxy it took 27 % off the
  // occlusion tests' instructions and 20 % off the first hits' against median splits. Deep
  // in the tree (or with every centroid in one bin) median splits take over, so the depth
  // stays within kMaxDepth.
  int axis = -1, plane = 0;
  if (depth < kMaxDepth / 2) {
    double best_cost = std::numeric_limits<double>::infinity();
    auto area = [](const glm::dvec3& a, const glm::dvec3& b) {
      const glm::dvec3 e = b - a;
      return e.x * e.y + e.y * e.z + e.z * e.x;
    };
    for (int k = 0; k < 3; ++k) {
      if (!(extent[k] > 0)) continue;
      std::array<uint32_t, kBins> count{};
      std::array<glm::dvec3, kBins> blo, bhi;
      blo.fill(glm::dvec3(std::numeric_limits<double>::infinity()));
      bhi.fill(glm::dvec3(-std::numeric_limits<double>::infinity()));
      for (uint32_t i = begin; i < end; ++i) {
        const int b = bin_of(centroids[order_[i]][k], clo[k], extent[k]);
        ++count[size_t(b)];
        for (uint32_t v : triangles_[order_[i]]) {
          blo[size_t(b)] = glm::min(blo[size_t(b)], vertices_[v]);
          bhi[size_t(b)] = glm::max(bhi[size_t(b)], vertices_[v]);
        }
      }
      std::array<double, kBins> right_cost{};
      glm::dvec3 rlo = blo[kBins - 1], rhi = bhi[kBins - 1];
      uint32_t rn = count[kBins - 1];
      for (int b = kBins - 1; b > 0; --b) {
        rlo = glm::min(rlo, blo[size_t(b)]);
        rhi = glm::max(rhi, bhi[size_t(b)]);
        if (b < kBins - 1) rn += count[size_t(b)];
        right_cost[size_t(b)] = rn > 0 ? area(rlo, rhi) * double(rn) : 0.0;
      }
      glm::dvec3 llo = blo[0], lhi = bhi[0];
      uint32_t ln = 0;
      for (int b = 0; b < kBins - 1; ++b) {
        llo = glm::min(llo, blo[size_t(b)]);
        lhi = glm::max(lhi, bhi[size_t(b)]);
        ln += count[size_t(b)];
        if (ln == 0 || ln == end - begin) continue;
        const double cost = area(llo, lhi) * double(ln) + right_cost[size_t(b + 1)];
        if (cost < best_cost) {
          best_cost = cost;
          axis = k;
          plane = b;
        }
      }
    }
  }
  uint32_t mid;
  if (axis >= 0) {
    // Stable, so the order within each side (and with it the tree) is fixed by the mesh.
    const auto first = std::stable_partition(order_.begin() + begin, order_.begin() + end, [&](uint32_t t) {
      return bin_of(centroids[t][axis], clo[axis], extent[axis]) <= plane;
    });
    mid = uint32_t(first - order_.begin());
  } else {
    axis = extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
    mid = begin + (end - begin) / 2;
    // The index breaks ties so that the tree (and with it every hit) is fixed by the mesh alone.
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](uint32_t a, uint32_t b) {
                       const double ca = centroids[a][axis], cb = centroids[b][axis];
                       return ca < cb || (ca == cb && a < b);
                     });
  }
  build(begin, mid, centroids, depth + 1);
  nodes_[index].first = build(mid, end, centroids, depth + 1);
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
  uint32_t best_tri = std::numeric_limits<uint32_t>::max(), best_leaf = 0;
  uint32_t stack[2 * kMaxDepth];
  int top = 0;
  double entry = 0;
  if (!ray_box(o, inv, nodes_[0].lo, nodes_[0].hi, t_min, best, &entry)) return false;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (n.count > 0) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        const LeafTriangle& lt = leaf_triangles_[i];
        double th = 0;
        if (!ray_triangle(o, d, lt.a, lt.e1, lt.e2, &th)) continue;
        const uint32_t tri = order_[i];
        if (!(th > t_min) || th > best) continue;
        if (th == best && tri > best_tri) continue;
        if constexpr (kAny) {
          if (th < t_max) return true;
          continue;
        }
        if (th == t_max) continue;
        best = th;
        best_tri = tri;
        best_leaf = i;
      }
      continue;
    }
    const uint32_t left = uint32_t(&n - nodes_.data()) + 1, right = n.first;
    double el = 0, er = 0;
    bool hl, hr;
    ray_boxes(o, inv, nodes_[left].lo, nodes_[left].hi, nodes_[right].lo, nodes_[right].hi, t_min, best, &hl, &el,
              &hr, &er);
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
    // As normal(best_tri) computes it (the leaf's edges are the same differences), from the
    // leaf just read rather than from three scattered vertices: the depth-corrected frame
    // spent 8 % of its time on that cache miss, once per pixel.
    const LeafTriangle& lt = leaf_triangles_[best_leaf];
    const glm::dvec3 nv = glm::cross(lt.e1, lt.e2);
    const double len = glm::length(nv);
    hit->normal = len > 0 ? nv / len : glm::dvec3(0.0);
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

MeshIntersector::FlatHierarchy MeshIntersector::flatten() const {
  FlatHierarchy f;
  f.nodes.reserve(nodes_.size() * 8);
  for (const Node& n : nodes_)
    f.nodes.insert(f.nodes.end(), {n.lo.x, n.lo.y, n.lo.z, n.hi.x, n.hi.y, n.hi.z, double(n.first), double(n.count)});
  f.leaves.reserve(leaf_triangles_.size() * 10);
  for (size_t i = 0; i < leaf_triangles_.size(); ++i) {
    const LeafTriangle& t = leaf_triangles_[i];
    f.leaves.insert(f.leaves.end(), {t.a.x, t.a.y, t.a.z, t.e1.x, t.e1.y, t.e1.z, t.e2.x, t.e2.y, t.e2.z,
                                     double(order_[i])});
  }
  return f;
}

glm::dvec3 MeshIntersector::normal(uint32_t t) const {
  const auto& tri = triangles_[t];
  const glm::dvec3 n = glm::cross(vertices_[tri[1]] - vertices_[tri[0]], vertices_[tri[2]] - vertices_[tri[0]]);
  const double len = glm::length(n);
  return len > 0 ? n / len : glm::dvec3(0.0);
}

}  // namespace slf
