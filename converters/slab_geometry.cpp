#include "converters/slab_geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

namespace slf {
namespace {

using slab_detail::finite3;

// Unit vector along v, also for denormal or huge components; false for zero or non-finite.
bool unit_direction(const glm::dvec3& v, glm::dvec3* out) {
  if (!finite3(v)) return false;
  double m = std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
  if (!(m > 0)) return false;
  glm::dvec3 w = v / m;
  *out = w / glm::length(w);
  return finite3(*out);
}

// The matrix that maps the projective frame (e0, e1, e2, e0+e1+e2) onto p0..p3; false if
// three of the points are collinear (projectively), which leaves no unique map.
bool frame_matrix(std::array<glm::dvec3, 4> p, glm::dmat3* out) {
  // Projective points: their scale does not change the map (up to a global factor).
  for (auto& v : p) v = glm::normalize(v);
  glm::dmat3 m(p[0], p[1], p[2]);  // columns
  if (!(std::fabs(glm::determinant(m)) > 1e-10)) return false;
  glm::dvec3 c = glm::inverse(m) * p[3];
  for (int i = 0; i < 3; ++i)
    if (!(std::fabs(c[i]) > 1e-10) || !std::isfinite(c[i])) return false;
  *out = glm::dmat3(p[0] * c[0], p[1] * c[1], p[2] * c[2]);
  return true;
}

std::string corner_error(const std::string& field, const std::string& what) {
  return field + ": " + what;
}

}  // namespace

StatusOr<SlabPlaneMap> SlabPlaneMap::Create(const SlabQuad& quad, const std::string& field) {
  SlabPlaneMap map;
  int at_infinity = 0;
  for (int i = 0; i < 4; ++i) {
    const SlabCorner& c = quad[i];
    for (double v : {c.x, c.y, c.z, c.w, c.s, c.t})
      if (!std::isfinite(v))
        return InvalidArgument(corner_error(field, "corner " + std::to_string(i) + " has a non-finite number"));
    if (c.w == 0) ++at_infinity;
  }
  if (at_infinity != 0 && at_infinity != 4)
    return InvalidArgument(corner_error(field, "corners mix w = 0 and w != 0 (a quad is either finite or at infinity)"));
  map.at_infinity_ = at_infinity == 4;

  std::array<glm::dvec3, 4> plane_h{};  // homogeneous 2-D plane coordinates or directions
  if (map.at_infinity_) {
    glm::dvec3 sum(0.0);
    for (int i = 0; i < 4; ++i) {
      glm::dvec3 d(quad[i].x, quad[i].y, quad[i].z);
      double len = glm::length(d);
      if (!(len > 0) || !std::isfinite(len))
        return InvalidArgument(corner_error(field, "corner " + std::to_string(i) + " is (0, 0, 0, 0)"));
      map.corners_[i] = d / len;
      plane_h[i] = map.corners_[i];
      sum += map.corners_[i];
    }
    double len = glm::length(sum);
    if (!(len > 1e-9))
      return InvalidArgument(corner_error(field, "the directions at infinity span no cone (they cancel out)"));
    map.normal_ = sum / len;
    map.anchor_ = glm::dvec3(0.0);
  } else {
    for (int i = 0; i < 4; ++i) {
      map.corners_[i] = glm::dvec3(quad[i].x, quad[i].y, quad[i].z) / quad[i].w;
      if (!finite3(map.corners_[i]))
        return InvalidArgument(corner_error(field, "corner " + std::to_string(i) + " overflows after division by w"));
    }
    double extent = 0;
    glm::dvec3 centroid(0.0), normal(0.0);
    for (int i = 0; i < 4; ++i) {
      centroid += map.corners_[i] * 0.25;
      for (int j = i + 1; j < 4; ++j) extent = std::max(extent, glm::length(map.corners_[i] - map.corners_[j]));
      // The plane of the largest corner triangle: robust whatever the quad's shape.
      glm::dvec3 n = glm::cross(map.corners_[(i + 1) % 4] - map.corners_[i], map.corners_[(i + 2) % 4] - map.corners_[i]);
      if (glm::length(n) > glm::length(normal)) normal = n;
    }
    if (!(extent > 0) || !(glm::length(normal) > 1e-12 * extent * extent))
      return InvalidArgument(corner_error(field, "degenerate quad (zero area)"));
    map.extent_ = extent;
    map.normal_ = glm::normalize(normal);
    map.anchor_ = centroid;
    for (int i = 0; i < 4; ++i) {
      double off = std::fabs(glm::dot(map.corners_[i] - centroid, map.normal_));
      if (off > 1e-6 * extent) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "corners are not coplanar (corner %d is %.3g off the plane, quad size %.3g)",
                      i, off, extent);
        return InvalidArgument(corner_error(field, buf));
      }
    }
    glm::dvec3 a = map.corners_[1] - map.corners_[0];
    a -= map.normal_ * glm::dot(a, map.normal_);
    if (!(glm::length(a) > 1e-12 * extent))
      return InvalidArgument(corner_error(field, "degenerate quad (corners 0 and 1 coincide)"));
    map.axis_a_ = glm::normalize(a) / extent;  // plane coordinates scaled to about [-1, 1]
    map.axis_b_ = glm::cross(map.normal_, glm::normalize(a)) / extent;
    for (int i = 0; i < 4; ++i) {
      glm::dvec3 d = map.corners_[i] - centroid;
      plane_h[i] = glm::dvec3(glm::dot(d, map.axis_a_), glm::dot(d, map.axis_b_), 1.0);
    }
  }

  std::array<glm::dvec3, 4> tex{};
  for (int i = 0; i < 4; ++i) tex[i] = glm::dvec3(quad[i].s, quad[i].t, 1.0);
  glm::dmat3 from_tex_frame, from_plane_frame;
  if (!frame_matrix(tex, &from_tex_frame))
    return InvalidArgument(corner_error(field, "texture coordinates are degenerate (three corners on one line)"));
  if (!frame_matrix(plane_h, &from_plane_frame))
    return InvalidArgument(corner_error(field, map.at_infinity_
                                                   ? "degenerate quad at infinity (three directions on one great circle)"
                                                   : "degenerate quad (three corners on one line)"));
  glm::dmat3 h = from_plane_frame * glm::inverse(from_tex_frame);
  // Every corner must map with the same sign: otherwise the quad is not convex, or its
  // corners run in a different order than their texture coordinates.
  int positive = 0;
  for (int i = 0; i < 4; ++i) positive += glm::dot(h * tex[i], plane_h[i]) > 0;
  if (positive != 0 && positive != 4)
    return InvalidArgument(corner_error(field, "corners are not a convex quad in the order of their texture coordinates"));
  if (positive == 0) h = -h;
  map.tex_to_plane_ = h;
  map.plane_to_tex_ = glm::inverse(h);
  return map;
}

glm::dvec3 SlabPlaneMap::point(double a, double b) const {
  glm::dvec3 x = tex_to_plane_ * glm::dvec3(a, b, 1.0);
  if (at_infinity_) {
    double len = glm::length(x);
    return len > 0 ? x / len : normal_;
  }
  if (!(x.z != 0)) return anchor_;
  double qa = x.x / x.z, qb = x.y / x.z;
  // axis_a_/axis_b_ carry 1/extent: undo it.
  return anchor_ + (glm::normalize(axis_a_) * qa + glm::normalize(axis_b_) * qb) * extent_;
}

bool SlabPlaneMap::coordinates(const glm::dvec3& p, double* a, double* b) const {
  glm::dvec3 t = texture_h(p);
  if (!(t.z > 0) || !finite3(t)) return false;
  double ra = t.x / t.z, rb = t.y / t.z;
  if (!std::isfinite(ra) || !std::isfinite(rb)) return false;
  *a = ra;
  *b = rb;
  return true;
}

StatusOr<SlabGeometry> SlabGeometry::Create(const SlabDescription& slab, const SlabConventions& conventions) {
  SlabGeometry g;
  g.conventions_ = conventions;
  SLF_ASSIGN_OR_RETURN(g.uv_, SlabPlaneMap::Create(slab.uv, "SLAB_UV"));
  SLF_ASSIGN_OR_RETURN(g.st_, SlabPlaneMap::Create(slab.st, "SLAB_ST"));
  if (g.uv_.at_infinity() && g.st_.at_infinity())
    return InvalidArgument("SLAB_UV/SLAB_ST: both quads are at infinity (w = 0): such a slab has no rays");
  if (g.st_.at_infinity()) {
    g.axis_ = g.st_.normal();
  } else if (g.uv_.at_infinity()) {
    g.axis_ = conventions.infinite_uv == InfiniteUv::kCameraDirection ? -g.uv_.normal() : g.uv_.normal();
  } else {
    glm::dvec3 d = g.st_.point(0.5, 0.5) - g.uv_.point(0.5, 0.5);
    double len = glm::length(d);
    if (!(len > 1e-12 * std::max(g.uv_.extent(), g.st_.extent())))
      return InvalidArgument("SLAB_UV/SLAB_ST: the centres of the uv and st quads coincide");
    g.axis_ = d / len;
  }
  return g;
}

double SlabGeometry::uv_position(int i, int n) const {
  if (conventions_.uv == UvSampling::kEdges) return n <= 1 ? 0.5 : double(i) / (n - 1);
  return (i + 0.5) / n;
}
double SlabGeometry::st_position(int j, int n) const {
  if (conventions_.st == StSampling::kEdges) return n <= 1 ? 0.5 : double(j) / (n - 1);
  return (j + 0.5) / n;
}
double SlabGeometry::uv_index(double a, int n) const {
  if (conventions_.uv == UvSampling::kEdges) return n <= 1 ? 0.0 : a * (n - 1);
  return a * n - 0.5;
}
double SlabGeometry::st_index(double a, int n) const {
  if (conventions_.st == StSampling::kEdges) return n <= 1 ? 0.0 : a * (n - 1);
  return a * n - 0.5;
}

double SlabGeometry::st_coordinate(double index, int n) const {
  if (conventions_.st == StSampling::kEdges) return n <= 1 ? 0.5 : index / (n - 1);
  return (index + 0.5) / n;
}

Ray SlabGeometry::ray(double u, double v, double s, double t) const {
  Ray r;
  if (st_.at_infinity()) {
    r.origin = uv_.point(u, v);
    r.direction = st_.point(s, t);
    return r;
  }
  glm::dvec3 sp = st_.point(s, t);
  if (uv_.at_infinity()) {
    glm::dvec3 d = uv_.point(u, v);
    r.direction = conventions_.infinite_uv == InfiniteUv::kCameraDirection ? -d : d;
    r.origin = sp - r.direction * (1e4 * (1.0 + st_.extent()));
    return r;
  }
  glm::dvec3 up = uv_.point(u, v);
  glm::dvec3 d = sp - up;
  double len = glm::length(d);
  r.origin = up;
  r.direction = len > 0 ? d / len : axis_;
  return r;
}

Ray SlabGeometry::sample_ray(int iu, int iv, int is, int it, int nu, int nv, int ns, int nt) const {
  return ray(uv_position(iu, nu), uv_position(iv, nv), st_position(is, ns), st_position(it, nt));
}

SlabGeometry::OriginTerms SlabGeometry::origin_terms(const glm::dvec3& o) const {
  OriginTerms t;
  if (!uv_.at_infinity()) t.uv = glm::dot(uv_.normal(), uv_.anchor() - o);
  if (!st_.at_infinity()) t.st = glm::dot(st_.normal(), st_.anchor() - o);
  return t;
}

bool SlabGeometry::unit_ray_direction(const glm::dvec3& direction, glm::dvec3* unit) {
  return unit_direction(direction, unit);
}

bool SlabGeometry::intersect(const Ray& ray, SlabHit* hit, double tolerance) const {
  glm::dvec3 d;
  if (!finite3(ray.origin) || !unit_direction(ray.direction, &d)) return false;
  return intersect_from(ray.origin, origin_terms(ray.origin), d, hit, tolerance);
}

SlabGeometry::DirectionTerms SlabGeometry::direction_terms(const glm::dvec3& d) const {
  DirectionTerms t;
  if (!uv_.at_infinity()) t.uv = glm::dot(uv_.normal(), d);
  if (!st_.at_infinity()) t.st = glm::dot(st_.normal(), d);
  t.alignment = glm::dot(d, axis_);
  return t;
}

bool SlabGeometry::intersect_from(const glm::dvec3& o, const OriginTerms& terms, const glm::dvec3& d,
                                  SlabHit* hit, double tolerance) const {
  return intersect_from(o, terms, d, direction_terms(d), hit, tolerance);
}


}  // namespace slf
