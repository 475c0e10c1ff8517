// Rays against a triangle mesh (the depth proxy, spec/slf.md section 11): a bounding-volume
// hierarchy built once, then first hits and occlusion tests, safe to share between threads.
// Used for depth-corrected lookups (Field::ray_through) and rendering (spec/viewer.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec3.hpp>

#include "slf/export.h"
#include "slf/status.h"
#include "slf/types.h"  // TriangleMesh

namespace slf {

struct SurfaceHit {
  double t = 0;           // origin + t * direction is the point (direction as given, not normalised)
  glm::dvec3 point{0.0};  // on the triangle
  uint32_t triangle = 0;  // index into the mesh's triangles
  glm::dvec3 normal{0.0}; // the triangle's unit normal, bit for bit MeshIntersector::normal(triangle)
};

class SLF_API MeshIntersector {
 public:
  MeshIntersector() = default;
  // Copies the mesh. Non-finite vertices, out-of-range indices or no triangles are
  // kInvalidArgument. Degenerate (zero-area) triangles are kept but never hit. The tree
  // depends only on the mesh, so hits are the same on every run and thread count.
  static StatusOr<MeshIntersector> Build(const TriangleMesh& mesh);

  // The closest hit with t in (t_min, t_max), either side of a triangle (a proxy's winding
  // is not trusted for visibility). Ties in t go to the lower triangle index.
  std::optional<SurfaceHit> first_hit(const glm::dvec3& origin, const glm::dvec3& direction,
                                      double t_min, double t_max) const;
  // Whether any triangle is hit with t in (t_min, t_max); stops at the first found.
  bool occluded(const glm::dvec3& origin, const glm::dvec3& direction, double t_min, double t_max) const;

  // The hierarchy as flat arrays, for a traversal elsewhere (a GPU's: viewer/
  // gpu_depth_corrected.h) that visits the same nodes and triangles: per node lo.xyz, hi.xyz,
  // first, count (8 values; inner nodes: left child = this + 1, right = first; leaves: their
  // entries first .. first + count - 1); per leaf entry a.xyz, e1.xyz, e2.xyz and the
  // triangle index (10 values), as first_hit reads them.
  struct FlatHierarchy {
    std::vector<double> nodes;
    std::vector<double> leaves;
  };
  FlatHierarchy flatten() const;

  size_t triangle_count() const { return triangles_.size(); }
  // Triangle t's unit geometric normal (either orientation: winding is not trusted); zero
  // for a degenerate triangle. t must be below triangle_count().
  glm::dvec3 normal(uint32_t t) const;
  const glm::dvec3& lo() const { return lo_; }
  const glm::dvec3& hi() const { return hi_; }
  // The bounding box's diagonal: the scale occlusion tolerances are taken relative to.
  double scale() const { return scale_; }

 private:
  struct Node {
    glm::dvec3 lo, hi;
    uint32_t first = 0;  // leaf: first entry of order_; inner: right child (left = this + 1)
    uint32_t count = 0;  // > 0: leaf
  };
  template <bool kAny>
  bool traverse(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max, SurfaceHit* hit) const;
  uint32_t build(uint32_t begin, uint32_t end, const std::vector<glm::dvec3>& centroids, int depth);

  std::vector<glm::dvec3> vertices_;
  std::vector<std::array<uint32_t, 3>> triangles_;
  std::vector<uint32_t> order_;  // triangle indices, leaves' ranges
  // order_[i]'s first vertex and edges, in order_'s order: a leaf's triangles lie together.
  struct LeafTriangle {
    glm::dvec3 a, e1, e2;
  };
  std::vector<LeafTriangle> leaf_triangles_;
  std::vector<Node> nodes_;
  glm::dvec3 lo_{0.0}, hi_{0.0};
  double scale_ = 0;
};

}  // namespace slf
