// The scene's own surface as a mesh: the depth proxy of fields sampled from exact rays
// (spec/scene.md, "The scene's surface").
#include <algorithm>
#include <cmath>
#include <limits>
#include <variant>

#include <glm/geometric.hpp>

#include "converters/depth/visual_hull.h"
#include "format/core/parallel.h"
#include "scene/detail/scene_data.h"
#include "scene/scene.h"

namespace slf {

double Scene::first_hit_depth(const Ray& ray, double opacity) const {
  using namespace scene_detail;
  const glm::dvec3 d = ray.direction;
  if (!std::isfinite(ray.origin.x + ray.origin.y + ray.origin.z) || !std::isfinite(d.x + d.y + d.z) ||
      !(glm::dot(d, d) > 0.0))
    return -1.0;
  const Ray r{ray.origin, glm::normalize(d)};
  const bool transparency = plan().transparency;
  double depth = -1.0;
  std::visit([&](const auto& model) {
    double t0, t1;
    if (!model.entry(r, t0, t1)) return;
    double acc = 0.0;
    const auto visit = [&](const Segment& seg) {
      acc += (1.0 - acc) * seg.alpha;
      if (acc < opacity) return true;
      depth = glm::dot(seg.position - r.origin, r.direction);
      return false;
    };
    if (transparency) model.template march<true, false>(r, t0, t1, visit);
    else model.template march<false, false>(r, t0, t1, visit);
  }, data_->model);
  return depth;
}

StatusOr<TriangleMesh> Scene::surface(const SurfaceOptions& options) const {
  using namespace scene_detail;
  if (const auto* mesh = std::get_if<MeshModel>(&data_->model)) {
    TriangleMesh out;
    for (const MeshPart& part : mesh->parts()) {
      const uint32_t base = uint32_t(out.vertices.size());
      out.vertices.insert(out.vertices.end(), part.positions.begin(), part.positions.end());
      for (const auto& t : part.triangles) out.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    }
    return out;
  }
  if (options.resolution < 4 || options.resolution > 1024)
    return InvalidArgument("scene surface: resolution must be 4..1024 voxels");
  if (options.view_level < 0 || options.view_level > 4)
    return InvalidArgument("scene surface: view level must be 0..4");
  if (!(options.opacity > 0.0 && options.opacity < 1.0))
    return InvalidArgument("scene surface: the opacity threshold must lie in (0, 1)");
  glm::dvec3 lo, hi;
  bounds(lo, hi);
  const glm::dvec3 extent = hi - lo;
  const double longest = std::max({extent.x, extent.y, extent.z});
  if (!(longest > 0.0) || !std::isfinite(longest)) return TriangleMesh{};
  const double voxel = longest / options.resolution;
  std::array<int, 3> n;
  for (int k = 0; k < 3; ++k) n[size_t(k)] = std::max(1, int(std::ceil(extent[k] / voxel - 1e-9)));
  slf::VoxelGrid grid(lo, voxel, n);

  // Orthographic depth maps over the box's bounding sphere, one per view direction. A pixel
  // is a little larger than a voxel; each map is then min-filtered over the pixels a voxel's
  // footprint can touch, so that a voxel is carved only if its whole footprint sees the
  // first hit behind it (the carving is conservative: it never cuts into the surface).
  SLF_ASSIGN_OR_RETURN(TriangleMesh views, make_positional_sphere(PositionalBase::kIcosahedron, options.view_level));
  const glm::dvec3 centre = 0.5 * (lo + hi);
  const double radius = 0.5 * glm::length(extent) + voxel;
  const int m = int(std::ceil(2.0 * radius / (1.25 * voxel)));
  const double pixel = 2.0 * radius / m;
  const double half_diagonal = 0.5 * std::sqrt(3.0) * voxel;
  const int window = int(std::ceil(half_diagonal / pixel));
  const size_t view_count = views.vertices.size();
  std::vector<glm::dvec3> e1(view_count), e2(view_count);
  std::vector<std::vector<float>> maps(view_count);
  parallel_for(0, int64_t(view_count), [&](int64_t vi) {
    const glm::dvec3 v = views.vertices[size_t(vi)];
    const glm::dvec3 a = std::abs(v.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u1 = glm::normalize(glm::cross(v, a)), u2 = glm::cross(v, u1);
    e1[size_t(vi)] = u1;
    e2[size_t(vi)] = u2;
    const glm::dvec3 plane = centre + 2.0 * radius * v;
    std::vector<float> depth(size_t(m) * size_t(m));
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        const Ray r{plane + u1 * (-radius + (i + 0.5) * pixel) + u2 * (-radius + (j + 0.5) * pixel), -v};
        const double t = first_hit_depth(r, options.opacity);
        depth[size_t(j) * size_t(m) + size_t(i)] = t < 0 ? std::numeric_limits<float>::infinity() : float(t);
      }
    std::vector<float>& out = maps[size_t(vi)];
    out.assign(depth.size(), std::numeric_limits<float>::infinity());
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        float lowest = std::numeric_limits<float>::infinity();
        for (int dj = -window; dj <= window; ++dj)
          for (int di = -window; di <= window; ++di) {
            const int x = i + di, y = j + dj;
            if (x >= 0 && y >= 0 && x < m && y < m) lowest = std::min(lowest, depth[size_t(y) * size_t(m) + size_t(x)]);
          }
        out[size_t(j) * size_t(m) + size_t(i)] = lowest;
      }
  }, options.threads);

  parallel_for(0, n[2], [&](int64_t z) {
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x) {
        const glm::dvec3 q = grid.centre(x, y, int(z));
        bool keep = true;
        for (size_t vi = 0; vi < view_count && keep; ++vi) {
          const glm::dvec3 v = views.vertices[vi];
          const int i = int(std::floor((glm::dot(q - centre, e1[vi]) + radius) / pixel));
          const int j = int(std::floor((glm::dot(q - centre, e2[vi]) + radius) / pixel));
          if (i < 0 || j < 0 || i >= m || j >= m) continue;
          const double t = glm::dot(centre + 2.0 * radius * v - q, v);
          if (t + half_diagonal < double(maps[vi][size_t(j) * size_t(m) + size_t(i)])) keep = false;
        }
        grid.set(x, y, int(z), keep);
      }
  }, options.threads);
  return grid.surface();
}

}  // namespace slf
