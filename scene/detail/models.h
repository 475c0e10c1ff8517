// Internal: the three scene models and the segment walk the pipeline composites.
// Each model offers
//   bool entry(const Ray&, double& t0, double& t1) const      ray against its bounds
//   template <bool kTransp, bool kNormals, class Visit>
//   void march(const Ray&, double t0, double t1, Visit&&) const
//       calls visit(const Segment&) front to back until it returns false
//   template <bool kTransp> double transmittance(origin, dir) const      for shadows
// Templates keep every effect's decision out of the inner loops (spec/scene.md, Effects).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/glm.hpp>

#include "format/image/image.h"
#include "format/rays/radiance_source.h"
#include "scene/phantom.h"
#include "scene/transfer_function.h"

namespace slf::scene_detail {

struct SurfaceMaterial {
  glm::vec3 colour{0.8f};
  float specular = 0.0f;
  float shininess = 32.0f;
  float opacity = 1.0f;
};

// One piece of the ray that adds light: alpha in [0, 1], unshaded colour, the normal
// facing the viewer (unit), the point lights are evaluated at.
struct Segment {
  double alpha = 0.0;
  glm::vec3 colour{0.0f};
  glm::dvec3 position{0.0};
  glm::dvec3 normal{0.0, 0.0, 1.0};
  glm::dvec3 shadow_origin{0.0};
  const SurfaceMaterial* material = nullptr;
};

// Slab test; NaN from 0 * inf (ray in a face plane) is dropped by the comparisons.
inline bool ray_box(const glm::dvec3& o, const glm::dvec3& inv_d, const glm::dvec3& lo,
                    const glm::dvec3& hi, double& t0, double& t1) {
  double a = 0.0, b = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    double tn = (lo[k] - o[k]) * inv_d[k], tf = (hi[k] - o[k]) * inv_d[k];
    if (tn > tf) std::swap(tn, tf);
    if (tn > a) a = tn;
    if (tf < b) b = tf;
  }
  t0 = a;
  t1 = b;
  return a < b;
}

inline glm::dvec3 safe_inverse(const glm::dvec3& d) {
  glm::dvec3 r;
  for (int k = 0; k < 3; ++k)
    r[k] = d[k] != 0.0 ? 1.0 / d[k] : std::copysign(std::numeric_limits<double>::infinity(), d[k]);
  return r;
}

inline glm::dvec3 facing(glm::dvec3 n, const glm::dvec3& dir) {
  const double len = glm::length(n);
  if (!(len > 1e-300) || !std::isfinite(len)) return -dir;
  n /= len;
  return glm::dot(n, dir) > 0.0 ? -n : n;
}

inline double segment_alpha(double sigma, double length) {
  if (!(sigma > 0.0) || !(length > 0.0)) return 0.0;
  if (std::isinf(sigma)) return 1.0;
  return -std::expm1(-sigma * length);
}

// ---------------------------------------------------------------- analytic ellipsoids
class EllipsoidModel {
 public:
  static constexpr int kMaxEllipsoids = 64;

  EllipsoidModel(const std::vector<Ellipsoid>& ellipsoids, TransferFunction tf);

  bool entry(const Ray& r, double& t0, double& t1) const {
    return ray_box(r.origin, safe_inverse(r.direction), lo_, hi_, t0, t1) && t1 > 0.0;
  }
  const glm::dvec3& lo() const { return lo_; }
  const glm::dvec3& hi() const { return hi_; }
  const TransferFunction& transfer_function() const { return tf_; }

  template <bool kTransp, bool kNormals, class Visit>
  void march(const Ray& r, double /*t0*/, double /*t1*/, Visit&& visit) const {
    Event ev[2 * kMaxEllipsoids];
    const int n = events(r.origin, r.direction, ev);
    uint64_t inside = 0;
    double prev_t = 0.0;
    int surface = -1;
    for (int i = 0; i < n; ++i) {
      const Event& e = ev[i];
      if (e.t > prev_t) {
        glm::vec3 colour;
        double sigma;
        tf_.classify(density(inside), colour, sigma);
        double alpha = segment_alpha(sigma, e.t - prev_t);
        if (alpha > 0.0) {
          if constexpr (!kTransp) alpha = 1.0;
          Segment s;
          s.alpha = alpha;
          s.colour = colour;
          s.position = r.origin + r.direction * prev_t;
          if constexpr (kNormals) {
            s.normal = surface >= 0 ? facing(gradient(surface, s.position), r.direction) : -r.direction;
            s.shadow_origin = s.position - r.direction * kShadowOffset;
          }
          if (!visit(s)) return;
        }
        prev_t = e.t;
      }
      inside ^= uint64_t(1) << e.index;
      surface = e.t > 0.0 ? e.index : -1;
    }
  }

  // Fraction of light that reaches `origin` from direction `dir` (unit) through the volume.
  template <bool kTransp>
  double transmittance(const glm::dvec3& origin, const glm::dvec3& dir) const {
    Event ev[2 * kMaxEllipsoids];
    const int n = events(origin, dir, ev);
    uint64_t inside = 0;
    double prev_t = 0.0, depth = 0.0;
    for (int i = 0; i < n; ++i) {
      const Event& e = ev[i];
      if (e.t > prev_t) {
        glm::vec3 colour;
        double sigma;
        tf_.classify(density(inside), colour, sigma);
        if (sigma > 0.0) {
          if (!kTransp || std::isinf(sigma)) return 0.0;
          depth += sigma * (e.t - prev_t);
        }
        prev_t = e.t;
      }
      inside ^= uint64_t(1) << e.index;
    }
    return std::exp(-depth);
  }

 private:
  static constexpr double kShadowOffset = 1e-7;
  struct Event {
    double t;
    int index;
  };
  struct Shape {
    glm::dvec3 centre;
    glm::dmat3 to_unit;  // world offset -> unit-sphere coordinates
    double value;
  };

  // Entry and exit of every ellipsoid the line crosses, sorted by t (then index: the
  // order is total, so the walk is deterministic). Events at t <= 0 only set `inside`.
  int events(const glm::dvec3& o, const glm::dvec3& d, Event* ev) const {
    int n = 0;
    for (int i = 0; i < int(shapes_.size()); ++i) {
      const Shape& s = shapes_[i];
      const glm::dvec3 uo = s.to_unit * (o - s.centre), ud = s.to_unit * d;
      const double a = glm::dot(ud, ud), b = 2.0 * glm::dot(uo, ud), c = glm::dot(uo, uo) - 1.0;
      const double disc = b * b - 4.0 * a * c;
      if (!(disc > 0.0) || !(a > 0.0)) continue;  // missed or tangent: no volume crossed
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      double ta = q / a, tb = q != 0.0 ? c / q : -ta;
      if (ta > tb) std::swap(ta, tb);
      if (!(tb > 0.0) || !std::isfinite(ta) || !std::isfinite(tb)) continue;
      ev[n++] = {ta, i};
      ev[n++] = {tb, i};
    }
    std::sort(ev, ev + n, [](const Event& x, const Event& y) {
      return x.t < y.t || (x.t == y.t && x.index < y.index);
    });
    return n;
  }

  double density(uint64_t inside) const {
    double d = 0.0;
    for (int i = 0; inside != 0; ++i, inside >>= 1)
      if (inside & 1) d += shapes_[i].value;
    return d;
  }

  glm::dvec3 gradient(int i, const glm::dvec3& p) const {
    const Shape& s = shapes_[i];
    return glm::transpose(s.to_unit) * (s.to_unit * (p - s.centre));
  }

  std::vector<Shape> shapes_;
  TransferFunction tf_;
  glm::dvec3 lo_{0.0}, hi_{0.0};
};

// ---------------------------------------------------------------- sampled volumes
struct VoxelGrid {
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> values;  // x fastest
  glm::dvec3 origin{0.0};     // world position of voxel (0, 0, 0)'s centre
  glm::dvec3 spacing{1.0};    // world distance between voxel centres
};

// How the voxels of a `raw` volume are stored and placed (spec/scene.md 1.1). The JSON
// loader and the built-in CT scene share it, so both go through one decode and one fit.
struct RawVoxelLayout {
  int dims[3] = {2, 2, 2};
  glm::dvec3 spacing{1.0};
  int bits = 8;  // 8 or 16
  bool big_endian = false;
  bool is_signed = false;
  double fit = 1.0;  // > 0: largest half extent; 0: the spacing's own units
};
// The grid's size, origin and spacing (centred on the origin, scaled by `fit`), no values.
VoxelGrid raw_grid_frame(const RawVoxelLayout& layout);
// The grid with its values read from `payload`, which holds dims[0] * dims[1] * dims[2]
// voxels of bits / 8 bytes (the caller has checked the size).
VoxelGrid decode_raw_voxels(const uint8_t* payload, const RawVoxelLayout& layout);

class VoxelModel {
 public:
  static constexpr int kBlock = 8;

  // step: sample distance as a fraction of the smallest spacing; skipping: use min-max blocks.
  VoxelModel(VoxelGrid grid, TransferFunction tf, double step, bool skipping);

  bool entry(const Ray& r, double& t0, double& t1) const {
    return ray_box(r.origin, safe_inverse(r.direction), lo_, hi_, t0, t1) && t1 > 0.0;
  }
  const glm::dvec3& lo() const { return lo_; }
  const glm::dvec3& hi() const { return hi_; }
  size_t empty_blocks() const;
  size_t block_count() const { return block_empty_.size(); }

  template <bool kTransp, bool kNormals, class Visit>
  void march(const Ray& r, double t0, double t1, Visit&& visit) const {
    t0 = std::max(t0, 0.0);
    const double len = t1 - t0;
    if (!(len > 0.0)) return;
    const int64_t n = std::max<int64_t>(1, int64_t(std::ceil(len / dt_)));
    const double dt = len / double(n);  // n equal pieces tile [t0, t1] exactly
    const glm::dvec3 vo = (r.origin - g_.origin) / g_.spacing, vd = r.direction / g_.spacing;
    for (int64_t k = 0; k < n; ++k) {
      const double t = t0 + (double(k) + 0.5) * dt;
      const glm::dvec3 v = vo + vd * t;
      if (skipping_) {
        double exit_t;
        if (in_empty_block(vo, vd, v, exit_t)) {
          const int64_t next = int64_t(std::ceil((exit_t - t0) / dt - 0.5));
          if (next > k) k = next - 1;
          continue;
        }
      }
      glm::vec3 colour;
      double sigma;
      tf_.classify(sample(v), colour, sigma);
      double alpha = segment_alpha(sigma, dt);
      if (!(alpha > 0.0)) continue;
      if constexpr (!kTransp) alpha = 1.0;
      Segment s;
      s.alpha = alpha;
      s.colour = colour;
      s.position = r.origin + r.direction * t;
      if constexpr (kNormals) {
        s.normal = facing(-gradient(v), r.direction);
        s.shadow_origin = s.position;
      }
      if (!visit(s)) return;
    }
  }

  template <bool kTransp>
  double transmittance(const glm::dvec3& origin, const glm::dvec3& dir) const {
    double t0, t1;
    if (!ray_box(origin, safe_inverse(dir), lo_, hi_, t0, t1)) return 1.0;
    t0 = std::max(t0, dt_);  // start one step away: the shaded sample does not shadow itself
    if (!(t1 > t0)) return 1.0;
    const double step = 2.0 * dt_;
    const glm::dvec3 vo = (origin - g_.origin) / g_.spacing, vd = dir / g_.spacing;
    double depth = 0.0;
    for (double t = t0 + 0.5 * step; t < t1; t += step) {
      const glm::dvec3 v = vo + vd * t;
      double exit_t;
      if (skipping_ && in_empty_block(vo, vd, v, exit_t)) {
        t = std::max(t, exit_t - 0.5 * step);
        continue;
      }
      glm::vec3 colour;
      double sigma;
      tf_.classify(sample(v), colour, sigma);
      if (sigma > 0.0) {
        if (!kTransp || std::isinf(sigma)) return 0.0;
        depth += sigma * step;
        if (depth > 9.0) return 0.0;  // below 1.3e-4: as good as opaque
      }
    }
    return std::exp(-depth);
  }

  double sample(const glm::dvec3& v) const;  // trilinear, clamped to the grid

 private:
  glm::dvec3 gradient(const glm::dvec3& v) const;  // world units
  bool in_empty_block(const glm::dvec3& vo, const glm::dvec3& vd, const glm::dvec3& v,
                      double& exit_t) const;

  VoxelGrid g_;
  TransferFunction tf_;
  double dt_ = 0.0;
  bool skipping_ = true;
  int bx_ = 0, by_ = 0, bz_ = 0;
  std::vector<uint8_t> block_empty_;
  glm::dvec3 lo_{0.0}, hi_{0.0};
};

// ---------------------------------------------------------------- triangle meshes
struct MeshPart {
  std::vector<glm::dvec3> positions;  // world
  std::vector<std::array<uint32_t, 3>> triangles;
  std::vector<glm::dvec3> normals;  // empty or per vertex
  std::vector<glm::vec4> colours;   // empty or per vertex, RGBA in [0, 1]
  std::vector<glm::dvec2> texcoords;
  Image texture;  // width 0: none
  SurfaceMaterial material;
};

class MeshModel {
 public:
  static constexpr int kMaxLayers = 64;

  explicit MeshModel(std::vector<MeshPart> parts);

  bool entry(const Ray& r, double& t0, double& t1) const {
    return !nodes_.empty() &&
           ray_box(r.origin, safe_inverse(r.direction), lo_, hi_, t0, t1) && t1 > 0.0;
  }
  const glm::dvec3& lo() const { return lo_; }
  const glm::dvec3& hi() const { return hi_; }
  size_t triangle_count() const { return tris_.size(); }
  const std::vector<MeshPart>& parts() const { return parts_; }

  struct Hit {
    double t = 0.0, u = 0.0, v = 0.0;
    uint32_t tri = 0;
  };
  // Closest hit with t in (t_min, t_max) other than triangle `skip` (UINT32_MAX: none).
  bool closest(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max,
               uint32_t skip, Hit& hit) const;

  template <bool kTransp, bool kNormals, class Visit>
  void march(const Ray& r, double /*t0*/, double /*t1*/, Visit&& visit) const {
    double t_min = 0.0;
    uint32_t skip = UINT32_MAX;
    for (int layer = 0; layer < (kTransp ? kMaxLayers : 1); ++layer) {
      Hit h;
      if (!closest(r.origin, r.direction, t_min, std::numeric_limits<double>::infinity(), skip, h))
        return;
      Segment s;
      float opacity;
      surface(h, r, s, opacity);
      s.alpha = kTransp ? double(opacity) : 1.0;
      if (s.alpha > 0.0 && !visit(s)) return;
      t_min = h.t;
      skip = h.tri;
    }
  }

  template <bool kTransp>
  double transmittance(const glm::dvec3& origin, const glm::dvec3& dir) const {
    double t_min = 0.0, through = 1.0;
    uint32_t skip = UINT32_MAX;
    for (int layer = 0; layer < kMaxLayers; ++layer) {
      Hit h;
      if (!closest(origin, dir, t_min, std::numeric_limits<double>::infinity(), skip, h))
        return through;
      if constexpr (!kTransp) {
        return 0.0;
      } else {
        Segment s;
        float opacity;
        surface(h, Ray{origin, dir}, s, opacity);
        through *= 1.0 - double(opacity);
        if (through <= 0.0) return 0.0;
      }
      t_min = h.t;
      skip = h.tri;
    }
    return through;
  }

 private:
  struct Tri {
    uint32_t part, index;  // which part, which triangle of it
  };
  struct Node {
    glm::dvec3 lo, hi;
    uint32_t first = 0;  // leaf: first triangle in order_; inner: right child (left = this + 1)
    uint32_t count = 0;  // > 0: leaf
  };
  void surface(const Hit& h, const Ray& r, Segment& s, float& opacity) const;
  uint32_t build(uint32_t begin, uint32_t end, std::vector<glm::dvec3>& centroids);

  std::vector<MeshPart> parts_;
  std::vector<Tri> tris_;
  std::vector<Node> nodes_;
  glm::dvec3 lo_{0.0}, hi_{0.0};
  double offset_ = 1e-9;  // shadow-ray offset, scaled to the scene
};

}  // namespace slf::scene_detail
