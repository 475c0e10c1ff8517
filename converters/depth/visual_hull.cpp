#include "converters/depth/visual_hull.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "format/core/parallel.h"

namespace slf {

// ---- voxel grid ------------------------------------------------------------------------------

VoxelGrid::VoxelGrid(const glm::dvec3& lo, double voxel, std::array<int, 3> size)
    : lo_(lo), voxel_(voxel), n_(size), cells_(size_t(size[0]) * size[1] * size[2], 0) {}

uint64_t VoxelGrid::occupied_count() const {
  return uint64_t(std::count(cells_.begin(), cells_.end(), uint8_t(1)));
}

void VoxelGrid::prepare() {
  const size_t total = cells_.size();
  distance_.assign(total, 255);
  for (size_t i = 0; i < total; ++i)
    if (cells_[i]) distance_[i] = 0;
  std::array<int, 3> occ_lo{n_[0], n_[1], n_[2]}, occ_hi{-1, -1, -1};
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y) {
      const uint8_t* row = &cells_[offset(0, y, z)];
      int x0 = 0, x1 = n_[0] - 1;
      while (x0 <= x1 && !row[x0]) ++x0;
      if (x0 > x1) continue;
      while (!row[x1]) --x1;
      const int lo[3] = {x0, y, z}, hi[3] = {x1, y, z};
      for (int a = 0; a < 3; ++a) {
        occ_lo[size_t(a)] = std::min(occ_lo[size_t(a)], lo[a]);
        occ_hi[size_t(a)] = std::max(occ_hi[size_t(a)], hi[a]);
      }
    }
  has_box_ = true;
  if (occ_hi[0] < 0) {
    box_lo_ = box_hi_ = glm::dvec3(std::numeric_limits<double>::infinity());  // nothing to hit
    sphere_centre_ = glm::dvec3(0.0);
    sphere_radius_ = 0;
  } else {
    box_lo_ = lo_ + voxel_ * (glm::dvec3(occ_lo[0], occ_lo[1], occ_lo[2]) - 1.0);
    box_hi_ = lo_ + voxel_ * (glm::dvec3(occ_hi[0], occ_hi[1], occ_hi[2]) + 2.0);
    sphere_centre_ = (box_lo_ + box_hi_) * 0.5;
    double r2 = 0;
    for (int z = occ_lo[2]; z <= occ_hi[2]; ++z)
      for (int y = occ_lo[1]; y <= occ_hi[1]; ++y)
        for (int x = occ_lo[0]; x <= occ_hi[0]; ++x)
          if (at(x, y, z)) {
            glm::dvec3 q = centre(x, y, z) - sphere_centre_;
            r2 = std::max(r2, glm::dot(q, q));
          }
    // The farthest centre, its half diagonal and one voxel more.
    sphere_radius_ = std::sqrt(r2) + voxel_ * (std::sqrt(3.0) * 0.5 + 1.0);
  }
  // Chessboard distance: a forward and a backward pass over the 13 earlier (later) neighbours.
  for (int pass = 0; pass < 2; ++pass) {
    const int dir = pass == 0 ? 1 : -1;
    for (int zi = 0; zi < n_[2]; ++zi)
      for (int yi = 0; yi < n_[1]; ++yi)
        for (int xi = 0; xi < n_[0]; ++xi) {
          int x = pass == 0 ? xi : n_[0] - 1 - xi, y = pass == 0 ? yi : n_[1] - 1 - yi,
              z = pass == 0 ? zi : n_[2] - 1 - zi;
          uint8_t& d = distance_[offset(x, y, z)];
          if (d == 0) continue;
          int best = d;
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;  // not earlier in scan order
                int qx = x + dir * dx, qy = y + dir * dy, qz = z + dir * dz;
                if (qx < 0 || qy < 0 || qz < 0 || qx >= n_[0] || qy >= n_[1] || qz >= n_[2]) continue;
                best = std::min(best, distance_[offset(qx, qy, qz)] + 1);
              }
          d = uint8_t(std::min(best, 255));
        }
  }
}

void ray_inverse(const glm::dvec3& direction, double (&inv)[3]) {
  for (int a = 0; a < 3; ++a) {
    inv[a] = direction[a] != 0 ? 1.0 / direction[a] : 0.0;
    if (!std::isfinite(inv[a])) inv[a] = 0;
  }
}

bool clip_to_box(const glm::dvec3& origin, const double (&inv)[3], const glm::dvec3& lo, const glm::dvec3& hi,
                 double* t0, double* t1) {
  for (int a = 0; a < 3; ++a) {
    if (inv[a] == 0) {
      if (origin[a] < lo[a] || origin[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - origin[a]) * inv[a], tb = (hi[a] - origin[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
  }
  return *t0 <= *t1;
}

bool VoxelGrid::first_hit(const glm::dvec3& origin, const glm::dvec3& direction, double lambda_min, double lambda_max,
                          double* lambda) const {
  if (empty()) return false;
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]) || !std::isfinite(direction[a])) return false;
  if (direction == glm::dvec3(0.0) || !(lambda_min <= lambda_max)) return false;
  double inv[3];
  ray_inverse(direction, inv);
  if (inv[0] == 0 && inv[1] == 0 && inv[2] == 0) return false;  // denormals alone: no direction
  const glm::dvec3 hi = lo_ + voxel_ * glm::dvec3(n_[0], n_[1], n_[2]);
  double t0 = lambda_min, t1 = lambda_max;
  if (!clip_to_box(origin, inv, lo_, hi, &t0, &t1)) return false;
  double start = t0;
  if (has_box_) {
    // Nothing can be hit outside the occupied voxels' bounding sphere and box (both a voxel
    // wider, far beyond rounding): the walk covers only where the ray is inside both.
    const glm::dvec3 oc = origin - sphere_centre_;
    const double a = glm::dot(direction, direction), oc2 = glm::dot(oc, oc);
    if (a > 1e-150 && a < 1e150 && oc2 < 1e12 * sphere_radius_ * sphere_radius_) {
      const double b = glm::dot(oc, direction), disc = b * b - a * (oc2 - sphere_radius_ * sphere_radius_);
      if (!(disc >= 0)) return false;
      const double root = std::sqrt(disc);
      start = std::max(start, (-b - root) / a);
      t1 = std::min(t1, (root - b) / a);
      if (!(start <= t1)) return false;
    }
    if (!clip_to_box(origin, inv, box_lo_, box_hi_, &start, &t1)) return false;
  }
  return first_hit_from(origin, direction, inv, start, t0, t1, lambda);
}

// A 3-D DDA from `start`. Where the distances say that every voxel within chessboard
// distance d - 1 of this one is free, the walk leaps to where the ray leaves that cube of
// voxels (from d = 3 on: a leap out of a 3^3 cube costs more than the steps it saves).
// The lambda of a hit is where the ray enters the voxel (at least t0),
// computed from the voxel itself: it does not depend on where the walk started or leapt.
bool VoxelGrid::first_hit_from(const glm::dvec3& origin, const glm::dvec3& direction, const double (&inv)[3],
                               double start, double t0, double t1, double* lambda) const {
  int step[3];
  double t_delta[3];
  for (int a = 0; a < 3; ++a) {
    step[a] = inv[a] > 0 ? 1 : inv[a] < 0 ? -1 : 0;
    t_delta[a] = step[a] ? voxel_ * std::fabs(inv[a]) : std::numeric_limits<double>::infinity();
  }
  const double inv_voxel = 1.0 / voxel_;
  auto plane = [&](int a, int index) { return (lo_[a] + index * voxel_ - origin[a]) * inv[a]; };
  const ptrdiff_t stride[3] = {step[0], ptrdiff_t(step[1]) * n_[0], ptrdiff_t(step[2]) * n_[0] * n_[1]};
  const uint8_t* cells = cells_.data();
  const uint8_t* dist = distance_.empty() ? nullptr : distance_.data();
  double t = start;
  int cell[3];
  for (bool hit = false; !hit;) {  // one pass per leap over free space
    const glm::dvec3 p = origin + direction * t;
    double t_max[3];
    for (int a = 0; a < 3; ++a) {
      cell[a] = std::clamp(int(std::floor((p[a] - lo_[a]) * inv_voxel)), 0, n_[a] - 1);
      t_max[a] = step[a] ? plane(a, step[a] > 0 ? cell[a] + 1 : cell[a]) : std::numeric_limits<double>::infinity();
    }
    ptrdiff_t at_cell = ptrdiff_t(offset(cell[0], cell[1], cell[2]));
    for (;;) {
      // Without distances (or where one went stale) every voxel is looked at.
      int d = dist ? dist[at_cell] : 1;
      if (cells[at_cell]) {
        hit = true;
        break;
      }
      if (d >= 3) {
        double exit = std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a)
          if (step[a]) exit = std::min(exit, plane(a, step[a] > 0 ? cell[a] + d : cell[a] - d + 1));
        if (!(exit <= t1)) return false;
        t = exit;
        break;
      }
      int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
      if (!(t_max[a] <= t1)) return false;
      cell[a] += step[a];
      if (cell[a] < 0 || cell[a] >= n_[a]) return false;
      at_cell += stride[a];
      t_max[a] += t_delta[a];
    }
  }
  double entry = t0;
  for (int a = 0; a < 3; ++a)
    if (step[a]) entry = std::max(entry, plane(a, step[a] > 0 ? cell[a] : cell[a] + 1));
  *lambda = entry;
  return true;
}

TriangleMesh VoxelGrid::surface() const {
  TriangleMesh mesh;
  std::unordered_map<uint64_t, uint32_t> ids;
  const uint64_t sx = uint64_t(n_[0]) + 1, sy = uint64_t(n_[1]) + 1;
  auto vertex = [&](int x, int y, int z) {
    uint64_t key = (uint64_t(z) * sy + uint64_t(y)) * sx + uint64_t(x);
    auto [it, fresh] = ids.try_emplace(key, uint32_t(mesh.vertices.size()));
    if (fresh) mesh.vertices.push_back(lo_ + voxel_ * glm::dvec3(x, y, z));
    return it->second;
  };
  auto occupied = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < n_[0] && y < n_[1] && z < n_[2] && at(x, y, z);
  };
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y)
      for (int x = 0; x < n_[0]; ++x) {
        if (!at(x, y, z)) continue;
        for (int axis = 0; axis < 3; ++axis)
          for (int side = 0; side < 2; ++side) {
            int q[3] = {x, y, z};
            q[axis] += side ? 1 : -1;
            if (occupied(q[0], q[1], q[2])) continue;
            // The face's corners, counter-clockwise seen from outside (along +axis for side 1).
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            int c[4][3];
            const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
            for (int k = 0; k < 4; ++k) {
              int kk = side ? k : 3 - k;
              c[k][0] = x;
              c[k][1] = y;
              c[k][2] = z;
              c[k][axis] += side;
              c[k][u] += du[kk];
              c[k][v] += dv[kk];
            }
            uint32_t id[4];
            for (int k = 0; k < 4; ++k) id[k] = vertex(c[k][0], c[k][1], c[k][2]);
            mesh.triangles.push_back({id[0], id[1], id[2]});
            mesh.triangles.push_back({id[0], id[2], id[3]});
          }
      }
  return mesh;
}

// ---- smallest enclosing sphere ----------------------------------------------------------------

namespace {

struct Ball {
  glm::dvec3 c{0.0};
  double r = 0;
  bool holds(const glm::dvec3& p) const { return glm::length(p - c) <= r * (1 + 1e-12) + 1e-300; }
};

Ball ball2(const glm::dvec3& a, const glm::dvec3& b) { return {(a + b) * 0.5, glm::length(a - b) * 0.5}; }

// The smallest ball with a, b, c on its boundary: the circumcircle in their plane (or, for
// nearly collinear points, the ball of the farthest pair).
Ball ball3(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  glm::dvec3 ab = b - a, ac = c - a, n = glm::cross(ab, ac);
  double nn = glm::dot(n, n);
  if (!(nn > 1e-24 * glm::dot(ab, ab) * glm::dot(ac, ac))) {
    Ball best = ball2(a, b);
    for (const Ball& x : {ball2(a, c), ball2(b, c)})
      if (x.r > best.r) best = x;
    return best;
  }
  glm::dvec3 o = (glm::cross(n, ab) * glm::dot(ac, ac) + glm::cross(ac, n) * glm::dot(ab, ab)) / (2 * nn);
  return {a + o, glm::length(o)};
}

Ball ball4(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d) {
  glm::dmat3 m(b - a, c - a, d - a);  // columns; solve m^T x = rhs
  glm::dmat3 mt = glm::transpose(m);
  glm::dvec3 rhs(glm::dot(b - a, b - a), glm::dot(c - a, c - a), glm::dot(d - a, d - a));
  double det = glm::determinant(mt);
  double scale = glm::length(b - a) * glm::length(c - a) * glm::length(d - a);
  if (!(std::fabs(det) > 1e-12 * scale)) {
    // Coplanar: the largest of the faces' balls holds all four.
    Ball best = ball3(a, b, c);
    for (const Ball& x : {ball3(a, b, d), ball3(a, c, d), ball3(b, c, d)})
      if (x.r > best.r) best = x;
    return best;
  }
  glm::dvec3 o = glm::inverse(mt) * rhs * 0.5;
  return {a + o, glm::length(o)};
}

}  // namespace

void enclosing_sphere(std::vector<glm::dvec3> p, glm::dvec3* centre, double* radius) {
  if (p.empty()) {
    *centre = glm::dvec3(0.0);
    *radius = 0;
    return;
  }
  // A fixed pseudo-random order gives Welzl's expected linear time, reproducibly.
  uint64_t state = 0x9E3779B97F4A7C15ull;
  for (size_t i = p.size() - 1; i > 0; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    std::swap(p[i], p[size_t((state >> 33) % (i + 1))]);
  }
  Ball b{p[0], 0};
  for (size_t i = 1; i < p.size(); ++i) {
    if (b.holds(p[i])) continue;
    b = {p[i], 0};
    for (size_t j = 0; j < i; ++j) {
      if (b.holds(p[j])) continue;
      b = ball2(p[i], p[j]);
      for (size_t k = 0; k < j; ++k) {
        if (b.holds(p[k])) continue;
        b = ball3(p[i], p[j], p[k]);
        for (size_t l = 0; l < k; ++l)
          if (!b.holds(p[l])) b = ball4(p[i], p[j], p[k], p[l]);
      }
    }
  }
  // Rounding may leave a point a hair outside: the radius is the true farthest distance.
  double r = 0;
  for (const auto& q : p) r = std::max(r, glm::length(q - b.c));
  *centre = b.c;
  *radius = r;
}

// ---- silhouettes -------------------------------------------------------------------------------

namespace {

struct Silhouette {
  const SourceCamera* camera = nullptr;
  int ns = 0, nt = 0;
  bool closed = true;           // no foreground on the image border
  bool any_foreground = false;
  std::vector<uint16_t> distance;  // chessboard distance (samples) to the nearest foreground
  double footprint_scale = 0;   // samples per unit of length at unit distance (perspective) or flat
  // The least and largest distance in each kTile x kTile tile: bounds over a block's image
  // without visiting its samples.
  static constexpr int kTile = 4;
  int tiles_s = 0, tiles_t = 0;
  std::vector<uint16_t> tile_min, tile_max;
};

float channel_median(std::vector<float>& v) {
  if (v.empty()) return 0;
  auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The cameras that carve: all of them, or an even spread over each slab's grid (edges
// included: the most oblique views carve the most).
std::vector<const SourceCamera*> carving_cameras(const CameraRig& rig, int max_cameras) {
  std::vector<const SourceCamera*> all;
  for (const auto& c : rig.cameras()) all.push_back(&c);
  if (int64_t(all.size()) <= max_cameras) return all;
  const LightPack& pack = rig.source().pack();
  const int per_slab = std::max(1, max_cameras / int(pack.slabs.size()));
  std::vector<const SourceCamera*> chosen;
  for (size_t k = 0; k < pack.slabs.size(); ++k) {
    const SlabDescription& d = pack.slabs[k].description();
    int m = std::max(1, int(std::floor(std::sqrt(double(per_slab)))));
    int mu = std::min(m, d.nu), mv = std::min(m, d.nv);
    for (int i = 0; i < mu; ++i)
      for (int j = 0; j < mv; ++j) {
        int u = mu == 1 ? d.nu / 2 : int(std::lround(double(i) * (d.nu - 1) / (mu - 1)));
        int v = mv == 1 ? d.nv / 2 : int(std::lround(double(j) * (d.nv - 1) / (mv - 1)));
        // A held-out camera is skipped; its place in the spread stays empty.
        int64_t idx = rig.index(int(k), u, v);
        if (idx >= 0) chosen.push_back(&rig.cameras()[size_t(idx)]);
      }
  }
  return chosen;
}

struct BackgroundModel {
  BackgroundKey key = BackgroundKey::kAlpha;
  std::vector<std::array<float, 3>> colour;  // per carving camera (kColour)
  std::string description;
};

StatusOr<BackgroundModel> background_model(const CameraRig& rig, const std::vector<const SourceCamera*>& cams,
                                           const SilhouetteOptions& o, std::string* why_not) {
  BackgroundModel m;
  const LightPack& pack = rig.source().pack();
  bool all_rgba = true;
  for (const auto& s : pack.slabs) all_rgba = all_rgba && s.description().channels() == 4;
  m.key = o.key;
  if (m.key == BackgroundKey::kAuto) m.key = all_rgba ? BackgroundKey::kAlpha : BackgroundKey::kColour;
  if (m.key == BackgroundKey::kAlpha) {
    if (!all_rgba) return InvalidArgument("silhouette fit: background by alpha needs RGBA slabs");
    m.description = "alpha <= " + std::to_string(o.threshold);
    return m;
  }
  if (o.key_colour) {
    m.colour.assign(cams.size(), *o.key_colour);
    char buf[96];
    std::snprintf(buf, sizeof buf, "colour %.3g,%.3g,%.3g", (*o.key_colour)[0], (*o.key_colour)[1],
                  (*o.key_colour)[2]);
    m.description = buf;
    return m;
  }
  // Detected: each image's border median, where most of the border agrees with it (so
  // that exposure differences between cameras do not matter); other images take the
  // median of those.
  m.colour.resize(cams.size());
  std::vector<bool> uniform(cams.size(), false);
  std::vector<std::array<float, 3>> medians;
  for (size_t i = 0; i < cams.size(); ++i) {
    const SourceCamera& c = *cams[i];
    const LightSlab& slab = pack.slabs[size_t(c.slab)];
    const SlabDescription& d = slab.description();
    std::vector<float> ch[3];
    auto add = [&](int s, int t) {
      for (int k = 0; k < 3; ++k) ch[k].push_back(slab.sample(c.u, c.v, s, t, k));
    };
    for (int s = 0; s < d.ns; ++s) {
      add(s, 0);
      if (d.nt > 1) add(s, d.nt - 1);
    }
    for (int t = 1; t + 1 < d.nt; ++t) {
      add(0, t);
      if (d.ns > 1) add(d.ns - 1, t);
    }
    std::vector<float> copy[3] = {ch[0], ch[1], ch[2]};
    std::array<float, 3> med{channel_median(copy[0]), channel_median(copy[1]), channel_median(copy[2])};
    size_t agree = 0;
    for (size_t p = 0; p < ch[0].size(); ++p) {
      float diff = 0;
      for (int k = 0; k < 3; ++k) diff = std::max(diff, std::fabs(ch[k][p] - med[k]));
      if (diff <= o.threshold) ++agree;
    }
    m.colour[i] = med;
    if (agree >= 0.6 * double(ch[0].size())) {
      uniform[i] = true;
      medians.push_back(med);
    }
  }
  if (medians.size() < 0.8 * double(cams.size())) {
    *why_not = "no background colour found at the image borders (" + std::to_string(medians.size()) + " of " +
               std::to_string(cams.size()) +
               " images have a uniform border); give --key-colour or use an RGBA source";
    return m;
  }
  std::array<float, 3> global{};
  for (int k = 0; k < 3; ++k) {
    std::vector<float> v;
    for (const auto& c : medians) v.push_back(c[size_t(k)]);
    global[size_t(k)] = channel_median(v);
  }
  for (size_t i = 0; i < cams.size(); ++i)
    if (!uniform[i]) m.colour[i] = global;
  char buf[128];
  std::snprintf(buf, sizeof buf, "detected at the image borders, colour %.3g,%.3g,%.3g", global[0], global[1],
                global[2]);
  m.description = buf;
  return m;
}

Silhouette make_silhouette(const CameraRig& rig, const SourceCamera& c, const BackgroundModel& bg, size_t index,
                           double threshold) {
  const LightPack& pack = rig.source().pack();
  const LightSlab& slab = pack.slabs[size_t(c.slab)];
  const SlabDescription& d = slab.description();
  const SlabGeometry& g = rig.source().geometry()[size_t(c.slab)];
  Silhouette s;
  s.camera = &c;
  s.ns = d.ns;
  s.nt = d.nt;
  constexpr uint16_t kFar = 60000;
  s.distance.assign(size_t(d.ns) * d.nt, kFar);
  for (int t = 0; t < d.nt; ++t)
    for (int x = 0; x < d.ns; ++x) {
      bool fg;
      if (bg.key == BackgroundKey::kAlpha) {
        fg = slab.sample(c.u, c.v, x, t, 3) > threshold;
      } else {
        float diff = 0;
        for (int k = 0; k < 3; ++k) diff = std::max(diff, std::fabs(slab.sample(c.u, c.v, x, t, k) - bg.colour[index][size_t(k)]));
        fg = diff > threshold;
      }
      if (fg) {
        s.distance[size_t(t) * d.ns + x] = 0;
        s.any_foreground = true;
        if (x == 0 || t == 0 || x == d.ns - 1 || t == d.nt - 1) s.closed = false;
      }
    }
  // Chessboard distance transform, two passes. Each row takes the row before it (independent
  // along the row, so vectorised), then its own left (right) neighbour: the same minima as
  // taking all four neighbours sample by sample.
  auto row = [&](int t) { return &s.distance[size_t(t) * d.ns]; };
  auto from_row = [&](uint16_t* r, const uint16_t* prev) {
    for (int x = 0; x < d.ns; ++x) {
      uint16_t m = prev[x];
      if (x > 0) m = std::min(m, prev[x - 1]);
      if (x + 1 < d.ns) m = std::min(m, prev[x + 1]);
      r[x] = std::min<uint16_t>(r[x], uint16_t(m + 1));
    }
  };
  for (int t = 0; t < d.nt; ++t) {
    uint16_t* r = row(t);
    if (t > 0) from_row(r, row(t - 1));
    for (int x = 1; x < d.ns; ++x) r[x] = std::min<uint16_t>(r[x], uint16_t(r[x - 1] + 1));
  }
  for (int t = d.nt - 1; t >= 0; --t) {
    uint16_t* r = row(t);
    if (t + 1 < d.nt) from_row(r, row(t + 1));
    for (int x = d.ns - 2; x >= 0; --x) r[x] = std::min<uint16_t>(r[x], uint16_t(r[x + 1] + 1));
  }
  auto at = [&](int x, int t) { return row(t)[x]; };
  // Samples per unit length of a voxel seen from the camera: at distance r a length h covers
  // h * D / (r * pixel) samples on the st quad at distance D (orthographic: h / pixel).
  double pixel = rig.pixel_size(c.slab);
  if (pixel > 0) {
    double dst = c.orthographic ? 1.0 : glm::length(g.st().point(0.5, 0.5) - c.position);
    s.footprint_scale = dst / pixel;
  } else {
    // st at infinity: angular samples.
    double angle = std::acos(std::clamp(glm::dot(g.st().point(0, 0.5), g.st().point(1, 0.5)), -1.0, 1.0));
    s.footprint_scale = angle > 0 ? d.ns / angle : 0;
  }
  s.tiles_s = (d.ns + Silhouette::kTile - 1) / Silhouette::kTile;
  s.tiles_t = (d.nt + Silhouette::kTile - 1) / Silhouette::kTile;
  s.tile_min.assign(size_t(s.tiles_s) * s.tiles_t, kFar);
  s.tile_max.assign(size_t(s.tiles_s) * s.tiles_t, 0);
  for (int t = 0; t < d.nt; ++t)
    for (int x = 0; x < d.ns; ++x) {
      size_t k = size_t(t / Silhouette::kTile) * s.tiles_s + size_t(x / Silhouette::kTile);
      s.tile_min[k] = std::min(s.tile_min[k], at(x, t));
      s.tile_max[k] = std::max(s.tile_max[k], at(x, t));
    }
  return s;
}

struct CarveResult {
  VoxelGrid grid;
  bool touches_edge = false;
};

// Rule 1 of the carve (no camera that sees a voxel's centre finds only background in its
// footprint) is an AND over cameras, so it can be decided for a block of voxels at once where
// a camera provably rejects all of them or none. A camera's map from space to image indices is
// projective; where its denominators are positive at a box's 8 corners they are positive in
// all of it, and every point of the box lands in the convex hull of the corners' images. The
// distance map's tile bounds over that hull's bounding rectangle then bound the footprint test
// of every centre inside. Blocks split into eighths until each camera has decided; the voxels
// left (near some silhouette's edge) take the per-voxel test, which is the original one, so the
// hull is the same voxel for voxel whatever the order in which cameras are tried.
class Carver {
 public:
  struct Camera {
    const Silhouette* sil = nullptr;
    size_t index = 0;          // in the rig's cameras()
    bool front_check = false;  // perspective onto a finite st plane: the plane must lie ahead
    double front_sign = 1;     // sign of the st plane's normal seen from the camera
    glm::dvec3 normal{0.0};
  };
  Carver(const CameraRig& rig, const std::vector<Camera>& cams, VoxelGrid& grid, double half_diag, int levels)
      : rig_(rig), cams_(cams), grid_(grid), half_diag_(half_diag), levels_(levels),
        scratch_(size_t(levels + 1) * cams.size()) {}

  // Carves the voxels lo..hi (inclusive); every camera is still to decide.
  void run(const std::array<int, 3>& lo, const std::array<int, 3>& hi) {
    uint32_t* all = scratch_.data();
    for (size_t i = 0; i < cams_.size(); ++i) all[i] = uint32_t(i);
    box(lo, hi, all, int(cams_.size()), 0);
  }

 private:
  enum class Verdict { kKeepsAll, kRejectsAll, kMixed };

  // Whether camera c sees q (project() with no margin), through the rig's projective
  // shortcut where that is sure, and where; `exact_indices` asks for s and t whose rounding
  // to whole samples is project()'s too.
  bool sees(const Camera& c, const glm::dvec3& q, double* s, double* t, bool exact_indices) const {
    switch (rig_.sees_point(c.index, q, 0.0, s, t)) {
      case CameraRig::Seen::kNo: return false;
      case CameraRig::Seen::kYes:
        if (!exact_indices || !(near_half(*s) || near_half(*t))) return true;
        [[fallthrough]];
      case CameraRig::Seen::kUnsure: break;
    }
    ImagePoint p;
    if (!rig_.project(*c.sil->camera, q, &p, 0.0)) return false;
    *s = p.s;
    *t = p.t;
    return true;
  }
  static bool near_half(double x) { return std::fabs(x - std::floor(x) - 0.5) < CameraRig::kSeenGuard; }

  // The per-voxel test of rule 1: true if camera c sees q and finds only background.
  bool rejects(const Camera& c, const glm::dvec3& q) const {
    const Silhouette& s = *c.sil;
    double ps, pt;
    if (!sees(c, q, &ps, &pt, true)) return false;
    // project()'s distance, computed as it does.
    double r = s.camera->orthographic
                   ? half_diag_ * s.footprint_scale
                   : half_diag_ * s.footprint_scale / std::max(glm::length(q - s.camera->position), 1e-300);
    // Oblique views stretch the footprint; 1.5 and one sample more keep the carve
    // conservative at anti-aliased edges.
    r = 1.5 * r + 1.0;
    int is = std::clamp(int(std::lround(ps)), 0, s.ns - 1), it = std::clamp(int(std::lround(pt)), 0, s.nt - 1);
    return double(s.distance[size_t(it) * s.ns + is]) > r;
  }

  // Rules 2 and 3 for a voxel no camera rejects.
  bool vouched(const glm::dvec3& q) const {
    bool seen_closed = false, triangulated = false;
    glm::dvec3 first_axis(0.0);
    for (const Camera& c : cams_) {
      double ps, pt;
      if (!sees(c, q, &ps, &pt, false)) continue;
      if (c.sil->closed) seen_closed = true;
      // Cameras that all look one way bound no depth, nor do two facing slabs: behind the
      // object their cones meet in spikes along the axis that no other slab sees. A voxel
      // must be seen by slabs whose viewing axes are at least 30 degrees from parallel.
      const glm::dvec3& axis = rig_.source().geometry()[size_t(c.sil->camera->slab)].axis();
      if (first_axis == glm::dvec3(0.0)) first_axis = axis;
      else if (std::fabs(glm::dot(axis, first_axis)) < 0.866) triangulated = true;
      if (seen_closed && triangulated) return true;
    }
    return false;
  }

  Verdict classify(const Camera& c, const glm::dvec3 (&corner)[8], const glm::dvec3& mid, double rho) const {
    const Silhouette& s = *c.sil;
    const SourceCamera& cam = *s.camera;
    double s0 = kHuge, s1 = -kHuge, t0 = kHuge, t1 = -kHuge, front = kHuge;
    for (const glm::dvec3& q : corner) {
      ImagePoint p;
      if (rig_.sees(c.index, q, &p, kHuge) != CameraRig::Seen::kYes) return Verdict::kMixed;
      s0 = std::min(s0, p.s);
      s1 = std::max(s1, p.s);
      t0 = std::min(t0, p.t);
      t1 = std::max(t1, p.t);
      if (c.front_check) front = std::min(front, c.front_sign * glm::dot(c.normal, p.direction));
    }
    // Corners near a horizon project far out, where rounding is no longer negligible.
    if (!(s0 >= -kFarOut && s1 <= kFarOut && t0 >= -kFarOut && t1 <= kFarOut)) return Verdict::kMixed;
    // lround is monotonic, so the centres' samples lie in this rectangle (kEps covers the
    // rounding of their projections).
    const int i0 = std::clamp(int(std::lround(s0 - kEps)), 0, s.ns - 1) / Silhouette::kTile;
    const int i1 = std::clamp(int(std::lround(s1 + kEps)), 0, s.ns - 1) / Silhouette::kTile;
    const int j0 = std::clamp(int(std::lround(t0 - kEps)), 0, s.nt - 1) / Silhouette::kTile;
    const int j1 = std::clamp(int(std::lround(t1 + kEps)), 0, s.nt - 1) / Silhouette::kTile;
    uint16_t dmin = UINT16_MAX, dmax = 0;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        size_t k = size_t(j) * s.tiles_s + i;
        dmin = std::min(dmin, s.tile_min[k]);
        dmax = std::max(dmax, s.tile_max[k]);
      }
    // The footprint radius over the box, from the nearest and farthest distance.
    double r_small, r_large;
    if (cam.orthographic) {
      double r = 1.5 * (half_diag_ * s.footprint_scale) + 1.0;
      r_small = r * (1 - 1e-9);
      r_large = r * (1 + 1e-9);
    } else {
      double dc = glm::length(mid - cam.position);
      double near = (dc - rho) - 1e-9 * (dc + rho), far = (dc + rho) * (1 + 1e-9);
      r_small = (1.5 * (half_diag_ * s.footprint_scale / far) + 1.0) * (1 - 1e-9);
      r_large = near > 0 ? (1.5 * (half_diag_ * s.footprint_scale / near) + 1.0) * (1 + 1e-9) : kHuge;
      // Rejecting needs every centre to project: the st plane well ahead of all of them.
      if (c.front_check && !(near > 0 && front * near / far > 1e-6)) r_large = kHuge;
    }
    if (double(dmax) <= r_small) return Verdict::kKeepsAll;  // a centre outside the image is kept too
    if (double(dmin) > r_large && s0 - kEps >= -0.5 && s1 + kEps <= s.ns - 0.5 && t0 - kEps >= -0.5 &&
        t1 + kEps <= s.nt - 0.5)
      return Verdict::kRejectsAll;
    return Verdict::kMixed;
  }

  // Voxels lo..hi (inclusive) against the cameras list[0..n) that have not yet decided them.
  void box(const std::array<int, 3>& lo, const std::array<int, 3>& hi, const uint32_t* list, int n, int depth) {
    const bool leaf = depth >= levels_ || (hi[0] - lo[0] <= 1 && hi[1] - lo[1] <= 1 && hi[2] - lo[2] <= 1);
    if (leaf) {
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const glm::dvec3 q = grid_.centre(x, y, z);
            // The camera that rejected the last voxel is likely to reject this one too.
            bool keep = !(hint_ >= 0 && rejects(cams_[size_t(hint_)], q));
            for (int i = 0; i < n && keep; ++i)
              if (rejects(cams_[list[i]], q)) {
                keep = false;
                hint_ = int(list[i]);
              }
            if (keep && vouched(q)) grid_.set(x, y, z, true);
          }
      return;
    }
    glm::dvec3 corner[8];
    for (int k = 0; k < 8; ++k) corner[k] = grid_.centre(k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]);
    const glm::dvec3 mid = (corner[0] + corner[7]) * 0.5;
    const double rho = 0.5 * glm::length(corner[7] - corner[0]);
    uint32_t* next = scratch_.data() + size_t(depth + 1) * cams_.size();
    int m = 0;
    Verdict hinted = Verdict::kMixed;
    if (hint_ >= 0) {
      hinted = classify(cams_[size_t(hint_)], corner, mid, rho);
      if (hinted == Verdict::kRejectsAll) return;
    }
    for (int i = 0; i < n; ++i) {
      Verdict v = int(list[i]) == hint_ ? hinted : classify(cams_[list[i]], corner, mid, rho);
      if (v == Verdict::kRejectsAll) {
        hint_ = int(list[i]);
        return;
      }
      if (v == Verdict::kMixed) next[m++] = list[i];
    }
    if (m == 0) {
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x)
            if (vouched(grid_.centre(x, y, z))) grid_.set(x, y, z, true);
      return;
    }
    int split[3];
    for (int a = 0; a < 3; ++a) split[a] = lo[a] + (hi[a] - lo[a] + 1) / 2;
    for (int k = 0; k < 8; ++k) {
      std::array<int, 3> clo, chi;
      bool empty = false;
      for (int a = 0; a < 3; ++a) {
        bool upper = (k >> a) & 1;
        clo[size_t(a)] = upper ? split[a] : lo[a];
        chi[size_t(a)] = upper ? hi[a] : split[a] - 1;
        empty = empty || clo[size_t(a)] > chi[size_t(a)];
      }
      if (!empty) box(clo, chi, next, m, depth + 1);
    }
  }

  static constexpr double kHuge = 1e300, kFarOut = 1e4, kEps = 1e-6;
  const CameraRig& rig_;
  const std::vector<Camera>& cams_;
  VoxelGrid& grid_;
  double half_diag_;
  int levels_;
  std::vector<uint32_t> scratch_;  // per depth, the cameras still undecided
  int hint_ = -1;
};

CarveResult carve(const CameraRig& rig, const std::vector<Silhouette>& sil, const glm::dvec3& lo,
                  const glm::dvec3& hi, int resolution, const SilhouetteOptions& o, const char* label) {
  glm::dvec3 ext = hi - lo;
  double side = std::max({ext.x, ext.y, ext.z});
  double voxel = side / resolution;
  std::array<int, 3> n;
  for (int a = 0; a < 3; ++a) n[size_t(a)] = std::clamp(int(std::ceil(ext[a] / voxel - 1e-9)), 1, resolution);
  CarveResult out;
  out.grid = VoxelGrid(lo, voxel, n);
  const double half_diag = voxel * std::sqrt(3.0) * 0.5;
  std::vector<Carver::Camera> cams(sil.size());
  for (size_t i = 0; i < sil.size(); ++i) {
    const SourceCamera& c = *sil[i].camera;
    const SlabPlaneMap& st = rig.source().geometry()[size_t(c.slab)].st();
    cams[i].sil = &sil[i];
    cams[i].index = size_t(sil[i].camera - rig.cameras().data());
    cams[i].front_check = !c.orthographic && !st.at_infinity();
    cams[i].normal = st.normal();
    cams[i].front_sign = glm::dot(st.normal(), st.anchor() - c.position) < 0 ? -1.0 : 1.0;
  }
  // Blocks of 16^3 voxels, split down to 2^3: large enough that most of the search box's free
  // space goes in one test per block, small enough to share among threads.
  constexpr int kBlock = 16, kLevels = 3;
  const int bx = (n[0] + kBlock - 1) / kBlock, by = (n[1] + kBlock - 1) / kBlock, bz = (n[2] + kBlock - 1) / kBlock;
  Progress progress(label, uint64_t(bx) * by * bz, "blocks", o.progress);
  parallel_for(0, int64_t(bx) * by * bz, [&](int64_t b) {
    const int x = int(b % bx), y = int(b / bx % by), z = int(b / (int64_t(bx) * by));
    std::array<int, 3> blo{x * kBlock, y * kBlock, z * kBlock}, bhi;
    for (int a = 0; a < 3; ++a) bhi[size_t(a)] = std::min(blo[size_t(a)] + kBlock, n[size_t(a)]) - 1;
    // Distinct blocks set distinct voxels.
    Carver(rig, cams, out.grid, half_diag, kLevels).run(blo, bhi);
    progress.advance();
  }, o.threads);
  progress.finish();
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y) {
      const bool face = z == 0 || y == 0 || z == n[2] - 1 || y == n[1] - 1;
      for (int x = 0; x < n[0]; x += face || x == n[0] - 1 ? 1 : std::max(1, n[0] - 1 - x))
        out.touches_edge = out.touches_edge || out.grid.at(x, y, z);
    }
  out.grid.prepare();
  return out;
}

// Centres of occupied voxels with a free face neighbour: the sphere around them holds all.
std::vector<glm::dvec3> boundary_centres(const VoxelGrid& g) {
  std::vector<glm::dvec3> pts;
  const auto& n = g.size();
  auto occ = [&](int x, int y, int z) {
    return x >= 0 && y >= 0 && z >= 0 && x < n[0] && y < n[1] && z < n[2] && g.at(x, y, z);
  };
  for (int z = 0; z < n[2]; ++z)
    for (int y = 0; y < n[1]; ++y)
      for (int x = 0; x < n[0]; ++x)
        if (g.at(x, y, z) && !(occ(x - 1, y, z) && occ(x + 1, y, z) && occ(x, y - 1, z) && occ(x, y + 1, z) &&
                               occ(x, y, z - 1) && occ(x, y, z + 1)))
          pts.push_back(g.centre(x, y, z));
  return pts;
}

}  // namespace

StatusOr<HullFit> fit_visual_hull(const CameraRig& rig, const glm::dvec3& box_lo, const glm::dvec3& box_hi,
                                  const SilhouetteOptions& o) {
  if (!(o.threshold >= 0 && o.threshold < 1)) return InvalidArgument("silhouette threshold must be in [0, 1)");
  if (o.resolution < 4 || o.resolution > 1024 || o.proxy_resolution < 4 || o.proxy_resolution > 1024)
    return InvalidArgument("silhouette fit: resolutions must be in 4..1024");
  for (int a = 0; a < 3; ++a)
    if (!(box_hi[a] > box_lo[a]) || !std::isfinite(box_lo[a]) || !std::isfinite(box_hi[a]))
      return InvalidArgument("silhouette fit: the search box is empty or not finite");
  HullFit fit;
  std::vector<const SourceCamera*> cams = carving_cameras(rig, std::max(1, o.max_cameras));
  if (cams.empty()) return InvalidArgument("silhouette fit: no cameras (all held out?)");
  std::string why_not;
  SLF_ASSIGN_OR_RETURN(BackgroundModel bg, background_model(rig, cams, o, &why_not));
  if (!why_not.empty()) {
    fit.reason = why_not;
    return fit;
  }
  fit.background = bg.description;
  fit.background_alpha = bg.key == BackgroundKey::kAlpha;
  if (!fit.background_alpha) {
    for (int k = 0; k < 3; ++k) {
      std::vector<float> v;
      for (const auto& c : bg.colour) v.push_back(c[size_t(k)]);
      fit.background_colour[size_t(k)] = channel_median(v);
    }
  }
  std::vector<Silhouette> sil(cams.size());
  parallel_for(0, int64_t(cams.size()), [&](int64_t i) {
    sil[size_t(i)] = make_silhouette(rig, *cams[size_t(i)], bg, size_t(i), o.threshold);
  }, o.threads);
  bool any = false;
  for (const auto& s : sil) {
    any = any || s.any_foreground;
    fit.cameras_closed += s.closed && s.any_foreground ? 1 : 0;
  }
  if (!any)
    return InvalidArgument("silhouette fit: every image is background (" + bg.description +
                           "): there is no object to fit; check the source or the threshold");
  // A camera that sees only background still carves; one whose silhouette touches the
  // border cannot vouch for what lies beyond it.
  for (auto& s : sil) s.closed = s.closed && s.any_foreground;
  fit.cameras_used = int(sil.size());
  if (fit.cameras_closed == 0) {
    fit.reason = "the object is cut by the image border in every camera, so no silhouette bounds it";
    return fit;
  }
  CarveResult coarse = carve(rig, sil, box_lo, box_hi, o.resolution, o, "fitting sphere");

  fit.voxels_total = coarse.grid.voxel_count();
  fit.voxels_kept = coarse.grid.occupied_count();
  if (fit.voxels_kept == 0) {
    fit.reason = "no voxel is seen by slabs looking along two axes 30 degrees apart with foreground in every "
                 "view: the cameras do not surround the object, or disagree on it (try a larger --key-threshold)";
    return fit;
  }
  if (coarse.touches_edge) {
    fit.reason = "the carved hull reaches the edge of the search box: the silhouettes do not bound the object "
                 "(e.g. every camera on one side)";
    return fit;
  }
  enclosing_sphere(boundary_centres(coarse.grid), &fit.centre, &fit.radius);
  // Each kept centre stands for a voxel: add its half diagonal, and one voxel of margin.
  fit.radius += coarse.grid.voxel() * (std::sqrt(3.0) * 0.5 + 1.0);
  fit.fitted = true;

  CarveResult fine = carve(rig, sil, fit.centre - glm::dvec3(fit.radius), fit.centre + glm::dvec3(fit.radius),
                           o.proxy_resolution, o, "carving proxy");

  // The finer carve tightens the sphere (the coarse voxels of the search box are large).
  if (!fine.touches_edge && fine.grid.occupied_count() > 0) {
    enclosing_sphere(boundary_centres(fine.grid), &fit.centre, &fit.radius);
    fit.radius += fine.grid.voxel() * (std::sqrt(3.0) * 0.5 + 1.0);
  }
  fit.proxy = std::move(fine.grid);
  return fit;
}

}  // namespace slf
