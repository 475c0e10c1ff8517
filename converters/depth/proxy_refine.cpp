#include "converters/depth/proxy_refine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>

#include "format/core/parallel.h"

namespace slf {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxCameras = 8;
constexpr int kMaxPatch = 7 * 7;

bool inside_hull(const VoxelGrid& hull, const glm::dvec3& p) {
  const glm::dvec3 f = (p - hull.lo()) / hull.voxel();
  int q[3];
  for (int a = 0; a < 3; ++a) {
    if (!(f[a] >= 0) || f[a] >= hull.size()[size_t(a)]) return false;
    q[a] = int(f[a]);
  }
  return hull.at(q[0], q[1], q[2]);
}

bool image_point(const CameraRig& rig, size_t camera, const glm::dvec3& x, double* s, double* t) {
  CameraRig::Seen seen = rig.sees_point(camera, x, 0.0, s, t);
  if (seen == CameraRig::Seen::kUnsure) {
    ImagePoint p;
    if (!rig.project(rig.cameras()[camera], x, &p)) return false;
    *s = p.s;
    *t = p.t;
    return true;
  }
  return seen == CameraRig::Seen::kYes;
}

// Outward unit normals per vertex: area-weighted face normals, then averaged over the
// one-ring twice (a voxel surface's own normals are axis-aligned steps).
std::vector<glm::dvec3> vertex_normals(const TriangleMesh& mesh, const std::vector<std::vector<uint32_t>>& ring) {
  std::vector<glm::dvec3> n(mesh.vertices.size(), glm::dvec3(0.0));
  for (const auto& t : mesh.triangles) {
    const glm::dvec3 f = glm::cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (uint32_t i : t) n[i] += f;
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<glm::dvec3> next(n.size());
    for (size_t v = 0; v < n.size(); ++v) {
      glm::dvec3 sum = n[v];
      for (uint32_t w : ring[v]) sum += n[w];
      next[v] = sum;
    }
    for (auto& x : next) {
      double len = glm::length(x);
      x = len > 0 ? x / len : glm::dvec3(0.0);
    }
    n = std::move(next);
  }
  return n;
}

struct VertexDepth {
  double depth = 0;       // inward move
  double max_depth = 0;   // how far inward the hull reaches (within the search)
  bool confident = false;
  uint8_t why = 0;        // 1 textureless, 2 unseen
};
}  // namespace

TriangleMesh refine_proxy(const CameraRig& rig, const VoxelGrid& hull, const TriangleMesh& mesh,
                          const ProxyRefineOptions& o, ProxyRefineStats* stats) {
  const size_t nv = mesh.vertices.size();
  std::vector<std::vector<uint32_t>> ring(nv);
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) {
      uint32_t a = t[size_t(e)], b = t[size_t((e + 1) % 3)];
      if (a >= nv || b >= nv) continue;
      ring[a].push_back(b);
      ring[b].push_back(a);
    }
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  const std::vector<glm::dvec3> normal = vertex_normals(mesh, ring);
  const double voxel = hull.voxel();
  const int k = std::clamp(o.cameras, 2, kMaxCameras);
  const int radius = std::clamp(o.patch_radius, 0, 3);
  const int side = 2 * radius + 1, samples = side * side;
  const int steps = std::clamp(o.steps, 1, 1024);
  const double step = std::max(o.search_voxels, 0.0) * voxel / steps;
  const double cos_max = std::cos(std::clamp(o.max_angle_deg, 1.0, 89.0) * kPi / 180.0);
  const auto& cams = rig.cameras();
  glm::dvec3 hull_hi = hull.lo() + voxel * glm::dvec3(hull.size()[0], hull.size()[1], hull.size()[2]);
  const double far = 4 * glm::length(hull_hi - hull.lo()) + 1;

  std::vector<VertexDepth> result(nv);
  Progress progress("refining the proxy", nv, "vertices", o.progress);
  parallel_for(0, int64_t(nv), [&](int64_t vi) {
    VertexDepth& r = result[size_t(vi)];
    const glm::dvec3 v = mesh.vertices[size_t(vi)], n = normal[size_t(vi)];
    if (vi % 4096 == 0) progress.advance(std::min<uint64_t>(4096, nv - uint64_t(vi)));
    r.why = 2;
    if (glm::dot(n, n) == 0) return;
    int last = 0;  // the deepest step still inside the hull
    while (last < steps && inside_hull(hull, v - n * (step * (last + 1)))) ++last;
    r.max_depth = step * last;
    if (last == 0) return;
    // The cameras facing the vertex, nearest in angle to its normal first (ties by index).
    struct Facing {
      double cosine;
      size_t camera;
    };
    std::vector<Facing> facing;
    for (size_t ci = 0; ci < cams.size(); ++ci) {
      ImagePoint p;
      CameraRig::Seen seen = rig.sees(ci, v, &p);
      if (seen == CameraRig::Seen::kNo) continue;
      if (seen == CameraRig::Seen::kUnsure && !rig.project(cams[ci], v, &p)) continue;
      const double c = -glm::dot(p.direction, n);
      if (c >= cos_max) facing.push_back({c, ci});
    }
    std::sort(facing.begin(), facing.end(), [](const Facing& a, const Facing& b) {
      return a.cosine > b.cosine || (a.cosine == b.cosine && a.camera < b.camera);
    });
    size_t chosen[kMaxCameras];
    int m = 0;
    for (const Facing& f : facing) {
      if (m == k) break;
      const SourceCamera& c = cams[f.camera];
      // Occluded if the hull is met well before the vertex (the camera behind another part).
      glm::dvec3 origin, dir;
      double dist;
      if (c.orthographic) {
        dir = c.axis;
        origin = v - dir * far;
        dist = far;
      } else {
        dir = v - c.position;
        dist = glm::length(dir);
        if (!(dist > 0)) continue;
        dir /= dist;
        origin = c.position;
      }
      double lambda;
      if (hull.first_hit(origin, dir, 0.0, dist, &lambda) && lambda < dist - 2 * voxel) continue;
      chosen[m++] = f.camera;
    }
    if (m < 2) return;
    r.why = 0;
    // Tangent frame, and one source pixel of the nearest camera as the patch spacing.
    const glm::dvec3 helper = std::fabs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 a = glm::normalize(glm::cross(n, helper)), b = glm::cross(n, a);
    double s0, t0, s1, t1, s2, t2;
    double h = voxel;
    if (image_point(rig, chosen[0], v, &s0, &t0) && image_point(rig, chosen[0], v + a * voxel, &s1, &t1) &&
        image_point(rig, chosen[0], v + b * voxel, &s2, &t2)) {
      const double px = std::max(std::hypot(s1 - s0, t1 - t0), std::hypot(s2 - s0, t2 - t0));
      if (px > 0) h = std::clamp(voxel / px, 0.1 * voxel, 2 * voxel);
    }
    double best_score = -2, best_texture = 0;
    int best = -1;
    std::vector<double> score(size_t(last) + 1, -2);
    float patch[kMaxCameras][kMaxPatch * 3];
    for (int j = 0; j <= last; ++j) {
      const glm::dvec3 x = v - n * (step * j);
      int valid = 0;
      double mean[kMaxCameras][3], var[kMaxCameras];
      for (int i = 0; i < m; ++i) {
        const SourceCamera& c = cams[chosen[i]];
        bool ok = true;
        double sum[3] = {0, 0, 0}, sq = 0;
        for (int q = 0; q < samples && ok; ++q) {
          const glm::dvec3 y = x + (a * double(q % side - radius) + b * double(q / side - radius)) * h;
          double s, t;
          if (!image_point(rig, chosen[i], y, &s, &t)) {
            ok = false;
            break;
          }
          float rgba[4];
          rig.fetch(c, s, t, rgba);
          // A patch that reaches past the object's outline (alpha sources) would correlate on
          // the outline's edge, texture or not.
          if (rgba[3] < 0.5f) {
            ok = false;
            break;
          }
          for (int ch = 0; ch < 3; ++ch) {
            patch[valid][q * 3 + ch] = rgba[ch];
            sum[ch] += rgba[ch];
            sq += double(rgba[ch]) * rgba[ch];
          }
        }
        if (!ok) continue;
        // Each channel about its own mean: a patch of one colour has no variance.
        double v = sq / (3.0 * samples);
        for (int ch = 0; ch < 3; ++ch) {
          mean[valid][ch] = sum[ch] / samples;
          v -= mean[valid][ch] * mean[valid][ch] / 3.0;
        }
        var[valid] = std::max(0.0, v);
        ++valid;
      }
      if (valid < 2) continue;
      // Mean pairwise zero-mean NCC; the variance floor keeps flat patches from scoring 1.
      const double floor = 0.25 * o.min_texture;
      double total = 0, texture = 0;
      int pairs = 0;
      for (int i = 0; i < valid; ++i) {
        texture += var[i] / valid;
        for (int l = i + 1; l < valid; ++l) {
          double cov = 0;
          for (int q = 0; q < 3 * samples; ++q) cov += (patch[i][q] - mean[i][q % 3]) * (patch[l][q] - mean[l][q % 3]);
          cov /= 3.0 * samples;
          total += cov / std::sqrt((var[i] + floor) * (var[l] + floor));
          ++pairs;
        }
      }
      score[size_t(j)] = total / pairs;
      if (score[size_t(j)] > best_score) {
        best_score = score[size_t(j)];
        best_texture = texture;
        best = j;
      }
    }
    if (best < 0) {
      r.why = 2;
      return;
    }
    if (best_texture < o.min_texture) {
      r.why = 1;
      return;
    }
    if (best_score < o.min_score) return;
    double d = step * best;
    if (best > 0 && best < last && score[size_t(best - 1)] > -2 && score[size_t(best + 1)] > -2) {
      // The parabola through the peak and its neighbours, for depth between the steps.
      const double l = score[size_t(best - 1)], c = score[size_t(best)], rr = score[size_t(best + 1)];
      const double denom = l - 2 * c + rr;
      if (denom < 0) d += step * std::clamp(0.5 * (l - rr) / denom, -0.5, 0.5);
    }
    r.depth = d;
    r.confident = true;
  }, o.threads);
  progress.finish();

  // Fuse: each vertex takes the median of the confident depths within fuse_rings edges;
  // with none there, the hull's own depth.
  std::vector<double> fused(nv, 0.0);
  parallel_for(0, int64_t(nv), [&](int64_t vi) {
    std::vector<uint32_t> front{uint32_t(vi)}, seen{uint32_t(vi)};
    for (int ringno = 0; ringno < o.fuse_rings; ++ringno) {
      std::vector<uint32_t> next;
      for (uint32_t u : front)
        for (uint32_t w : ring[u])
          if (std::find(seen.begin(), seen.end(), w) == seen.end()) {
            seen.push_back(w);
            next.push_back(w);
          }
      front = std::move(next);
    }
    std::vector<double> depths;
    for (uint32_t u : seen)
      if (result[u].confident) depths.push_back(result[u].depth);
    if (depths.empty()) return;
    std::sort(depths.begin(), depths.end());
    const size_t mid = depths.size() / 2;
    double d = depths.size() % 2 ? depths[mid] : 0.5 * (depths[mid - 1] + depths[mid]);
    fused[size_t(vi)] = std::clamp(d, 0.0, result[size_t(vi)].max_depth);
  }, o.threads);

  TriangleMesh out = mesh;
  ProxyRefineStats st;
  st.vertices = nv;
  double shift = 0;
  for (size_t v = 0; v < nv; ++v) {
    out.vertices[v] = mesh.vertices[v] - normal[v] * fused[v];
    st.confident += result[v].confident;
    st.textureless += result[v].why == 1;
    st.unseen += result[v].why == 2;
    st.moved += fused[v] > 0;
    shift += fused[v];
  }
  st.mean_shift = nv ? shift / double(nv) : 0.0;
  if (stats) *stats = st;
  return out;
}

}  // namespace slf
