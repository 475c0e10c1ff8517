// Where a slab's samples sit in space, and which slab coordinates a viewing ray has.
// Each quad is a plane (4 finite corners) or a cone of directions (4 corners with w = 0);
// texture coordinates map onto it by the 2-D projective map fixed by the 4 corners.
// A slab ray runs from its uv point towards its st point: the colour of sample
// (u, v, s, t) is what a camera at the uv point sees looking towards the st point.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "converters/lightpack.h"
#include "format/core/status.h"
#include "format/rays/radiance_source.h"

namespace slf {

// One quad: texture coordinates (a, b) <-> points of a plane, or directions.
class SlabPlaneMap {
 public:
  // `field` names the quad in messages ("SLAB_UV" / "SLAB_ST"). Checks: finite numbers, all
  // corners finite or all at infinity, coplanar (relative tolerance 1e-6), no three
  // collinear, convex and consistently ordered against the texture coordinates.
  static StatusOr<SlabPlaneMap> Create(const SlabQuad& quad, const std::string& field);

  bool at_infinity() const { return at_infinity_; }
  // Finite: the point of texture coordinates (a, b). At infinity: the unit direction.
  glm::dvec3 point(double a, double b) const;
  // Texture coordinates of a point on the plane (finite) or of a direction (at infinity).
  // False where the point lies beyond the map's horizon or the result is not finite.
  bool coordinates(const glm::dvec3& point_or_direction, double* a, double* b) const;
  // coordinates() that also rejects where either one lies outside [-tolerance, 1 + tolerance]
  // (tolerance in [0, 0.5)) and clamps them to [0, 1], bit for bit as coordinates() and
  // those tests, but rejects most points outside before dividing.
  bool coordinates_within(const glm::dvec3& point_or_direction, double tolerance, double* a, double* b) const;
  // Finite: unit plane normal and a point on the plane. At infinity: the unit direction of
  // the quad's centre (normal) and the origin.
  const glm::dvec3& normal() const { return normal_; }
  const glm::dvec3& anchor() const { return anchor_; }
  // Largest distance between corners (finite) or 0 (at infinity).
  double extent() const { return extent_; }
  const std::array<glm::dvec3, 4>& corners() const { return corners_; }

 private:
  // Homogeneous texture coordinates of a point (finite) or a direction (at infinity).
  glm::dvec3 texture_h(const glm::dvec3& point_or_direction) const;

  bool at_infinity_ = false;
  glm::dvec3 normal_{0.0}, anchor_{0.0}, axis_a_{0.0}, axis_b_{0.0};
  glm::dmat3 tex_to_plane_{1.0}, plane_to_tex_{1.0};
  double extent_ = 0;
  std::array<glm::dvec3, 4> corners_{};
};

// The slab coordinates a ray has: texture coordinates in [0, 1] on each quad.
struct SlabHit {
  double u = 0, v = 0, s = 0, t = 0;
  double alignment = 0;  // cosine between the ray and the slab's viewing axis (st normal)
};

class SlabGeometry {
 public:
  // Both quads at infinity is an error, as are quads whose centres coincide.
  static StatusOr<SlabGeometry> Create(const SlabDescription& slab, const SlabConventions& conventions);

  const SlabPlaneMap& uv() const { return uv_; }
  const SlabPlaneMap& st() const { return st_; }
  // Unit direction of the slab's viewing axis: from the uv quad's centre towards the st
  // quad's centre.
  const glm::dvec3& axis() const { return axis_; }
  const SlabConventions& conventions() const { return conventions_; }

  // Texture coordinate of sample index i along an axis with n samples (the conventions).
  double uv_position(int i, int n) const;
  double st_position(int j, int n) const;
  // Continuous sample index of a texture coordinate (inverse of the above).
  double uv_index(double a, int n) const;
  double st_index(double a, int n) const;
  // Texture coordinate of a continuous st sample index (the inverse of st_index).
  double st_coordinate(double index, int n) const;

  // The viewing ray through texture coordinates (u, v) and (s, t). With the uv quad at
  // infinity (orthographic) the origin is put 1e4 * (1 + st extent) back along the ray.
  Ray ray(double u, double v, double s, double t) const;
  // The viewing ray of sample (iu, iv, is, it) (t index 0 = bottom of the st quad).
  Ray sample_ray(int iu, int iv, int is, int it, int nu, int nv, int ns, int nt) const;

  // The slab coordinates of a viewing ray if the slab sees it: the ray's line must cross the
  // uv quad and then the st quad in that order (a ray the other way round is the opposite
  // ray, not seen), and a finite st quad must lie ahead of the ray's origin (a viewer past
  // the object's plane does not see what the slab's cameras saw). `tolerance` widens
  // [0, 1] so that rays through corners count. Never produces NaN; rays parallel to a
  // plane are not seen.
  bool intersect(const Ray& ray, SlabHit* hit, double tolerance = 1e-9) const;

  // intersect() split for many rays (the converter casts a whole directional sphere from
  // each vertex): the ray parameters' numerators depend on the origin only, and the
  // direction is normalised once for all slabs. intersect_from(o, origin_terms(o), d) with
  // unit_ray_direction(ray.direction, &d) true and o finite is intersect(ray) bit for bit.
  struct OriginTerms {
    double uv = 0, st = 0;  // dot(normal, anchor - origin) of each finite quad
  };
  OriginTerms origin_terms(const glm::dvec3& origin) const;
  // false where intersect() rejects the direction (zero or not finite).
  static bool unit_ray_direction(const glm::dvec3& direction, glm::dvec3* unit);
  bool intersect_from(const glm::dvec3& origin, const OriginTerms& terms, const glm::dvec3& unit_direction,
                      SlabHit* hit, double tolerance = 1e-9) const;
  // The terms of a unit direction alone (the same for every origin): the denominators
  // dot(normal, d) of each finite quad and the alignment dot(d, axis).
  struct DirectionTerms {
    double uv = 0, st = 0, alignment = 0;
  };
  DirectionTerms direction_terms(const glm::dvec3& unit_direction) const;
  // intersect_from() with direction_terms(unit_direction) given: the same hit bit for bit.
  bool intersect_from(const glm::dvec3& origin, const OriginTerms& terms, const glm::dvec3& unit_direction,
                      const DirectionTerms& dterms, SlabHit* hit, double tolerance = 1e-9) const;

 private:
  SlabPlaneMap uv_, st_;
  SlabConventions conventions_;
  glm::dvec3 axis_{0.0, 0.0, 1.0};
};


// The per-ray path, inline: SlabSource casts ~10^8 rays through it.
namespace slab_detail {
// True where a / b (b > 0, both finite) surely lies outside [-tol, 1 + tol], tested without
// dividing. The margin, 1e-6 of b, exceeds the rounding of the quotient and of the bounds
// (a few units of 2^-53 of numbers below 2), so whatever this rejects, the quotient would
// have put outside too; points within the margin go on to the division.
inline bool surely_outside(double a, double b, double tol) {
  return a < -(tol + 1e-6) * b || a > (1.0 + tol + 1e-6) * b;
}

inline bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

inline bool within(double* x, double tol) {
  if (!(*x >= -tol && *x <= 1.0 + tol)) return false;
  *x = std::clamp(*x, 0.0, 1.0);
  return true;
}
}  // namespace slab_detail

inline glm::dvec3 SlabPlaneMap::texture_h(const glm::dvec3& p) const {
  if (at_infinity_) return plane_to_tex_ * p;
  glm::dvec3 d = p - anchor_;
  return plane_to_tex_ * glm::dvec3(glm::dot(d, axis_a_), glm::dot(d, axis_b_), 1.0);
}

inline bool SlabPlaneMap::coordinates_within(const glm::dvec3& p, double tol, double* a, double* b) const {
  glm::dvec3 t = texture_h(p);
  if (!(t.z > 0) || !slab_detail::finite3(t)) return false;
  // The margin's bound holds for the tolerances SlabSourceOptions allows.
  if (tol >= 0 && tol < 0.5 && (slab_detail::surely_outside(t.x, t.z, tol) || slab_detail::surely_outside(t.y, t.z, tol))) return false;
  double ra = t.x / t.z, rb = t.y / t.z;
  if (!std::isfinite(ra) || !std::isfinite(rb) || !slab_detail::within(&ra, tol) || !slab_detail::within(&rb, tol)) return false;
  *a = ra;
  *b = rb;
  return true;
}

namespace slab_detail {
// The ray parameter where it meets a finite plane, from its numerator
// dot(normal, anchor - origin) and denominator dot(normal, d); false if (nearly) parallel.
inline bool plane_parameter(double numerator, double denom, double* lambda) {
  if (!(std::fabs(denom) > 1e-12)) return false;
  double l = numerator / denom;
  if (!std::isfinite(l)) return false;
  *lambda = l;
  return true;
}
}  // namespace slab_detail

inline bool SlabGeometry::intersect_from(const glm::dvec3& o, const OriginTerms& terms, const glm::dvec3& d,
                                  const DirectionTerms& dterms, SlabHit* hit, double tolerance) const {
  // Every test below only rejects, so their order does not change a hit: the st side goes
  // first, as most rays of a sphere miss most slabs there.
  double lu = 0, ls = 0;
  glm::dvec3 pu, ps;
  if (st_.at_infinity()) {
    ps = d;
  } else {
    // The st quad must lie ahead of the origin: a viewer past the st plane (the object's
    // plane) no longer sees what the slab's cameras saw.
    // Opposite signs give ls < 0 without the division (or -0.0 where the quotient
    // underflows: the bound on the numerator leaves it none, as |denominator| <= ~1).
    const double num = terms.st, denom = dterms.st;
    if (num != 0 && (num < 0) != (denom < 0) && std::fabs(num) > 1e-290 && std::fabs(denom) > 1e-12) return false;
    if (!slab_detail::plane_parameter(num, denom, &ls) || ls < 0) return false;
    ps = o + d * ls;
  }
  SlabHit h;
  if (!st_.coordinates_within(ps, tolerance, &h.s, &h.t)) return false;
  if (uv_.at_infinity()) {
    pu = conventions_.infinite_uv == InfiniteUv::kCameraDirection ? -d : d;
  } else {
    if (!slab_detail::plane_parameter(terms.uv, dterms.uv, &lu)) return false;
    pu = o + d * lu;
  }
  if (!uv_.at_infinity() && !st_.at_infinity() && !(ls > lu)) return false;
  if (!uv_.coordinates_within(pu, tolerance, &h.u, &h.v)) return false;
  h.alignment = dterms.alignment;
  *hit = h;
  return true;
}

}  // namespace slf
