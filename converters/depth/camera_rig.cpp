#include "converters/depth/camera_rig.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "format/geometry/direction.h"

namespace slf {

CameraRig::CameraRig(const SlabSource& source) : source_(&source) {
  const LightPack& pack = source.pack();
  int64_t dense = 0;
  for (size_t k = 0; k < pack.slabs.size(); ++k) {
    const SlabDescription& d = pack.slabs[k].description();
    const SlabGeometry& g = source.geometry()[k];
    first_.push_back(dense);
    nv_.push_back(d.nv);
    dense += int64_t(d.nu) * d.nv;
    double su = g.st().at_infinity() ? 0.0 : glm::length(g.st().point(1, 0) - g.st().point(0, 0)) / d.ns;
    double sv = g.st().at_infinity() ? 0.0 : glm::length(g.st().point(0, 1) - g.st().point(0, 0)) / d.nt;
    pixel_size_.push_back(std::max(su, sv));
  }
  dense_.assign(size_t(dense), -1);
  for (size_t k = 0; k < pack.slabs.size(); ++k) {
    const SlabDescription& d = pack.slabs[k].description();
    const SlabGeometry& g = source.geometry()[k];
    for (int v = 0; v < d.nv; ++v)
      for (int u = 0; u < d.nu; ++u) {
        if (pack.is_held_out(u, v)) continue;
        SourceCamera c;
        c.slab = int(k);
        c.u = u;
        c.v = v;
        double a = g.uv_position(u, d.nu), b = g.uv_position(v, d.nv);
        Ray centre = g.ray(a, b, 0.5, 0.5);
        c.orthographic = g.uv().at_infinity();
        c.position = c.orthographic ? glm::dvec3(0.0) : g.uv().point(a, b);
        c.axis = centre.direction;
        dense_[size_t(first_[k] + int64_t(u) * d.nv + v)] = int64_t(cameras_.size());
        cameras_.push_back(c);
      }
  }
  for (const SourceCamera& c : cameras_) {
    views_.push_back(make_view(c));
    make_projective(c, &views_.back());
  }
}

CameraRig::View CameraRig::make_view(const SourceCamera& camera) const {
  const SlabGeometry& g = source_->geometry()[size_t(camera.slab)];
  const SlabDescription& d = source_->pack().slabs[size_t(camera.slab)].description();
  View v;
  v.st = &g.st();
  v.normal = g.st().normal();
  v.anchor = g.st().anchor();
  v.plane_offset = glm::dot(v.normal, v.anchor - camera.position);
  v.ortho_denom = glm::dot(v.normal, camera.axis);
  v.st_edges = g.conventions().st == StSampling::kEdges;
  v.ns = d.ns;
  v.nt = d.nt;
  return v;
}

namespace {
// The matrix taking the projective frame (e0, e1, e2, e0 + e1 + e2) to p0..p3, each up to
// scale; false where three of them are (nearly) on one line.
bool frame_to(const std::array<glm::dvec3, 4>& p, glm::dmat3* out) {
  glm::dmat3 m(p[0], p[1], p[2]);  // columns
  double scale = glm::length(p[0]) * glm::length(p[1]) * glm::length(p[2]);
  if (!(std::fabs(glm::determinant(m)) > 1e-9 * scale)) return false;
  glm::dvec3 c = glm::inverse(m) * p[3];
  *out = glm::dmat3(p[0] * c[0], p[1] * c[1], p[2] * c[2]);
  return true;
}

glm::dmat3 rows(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return glm::transpose(glm::dmat3(a, b, c));
}
}  // namespace

// project() is a chain of projective maps (onto the st plane through the camera, plane to
// texture coordinates, texture coordinates to sample indices), so one 3x3 matrix and an
// offset carry a point to homogeneous sample indices. The plane-to-texture part is rebuilt
// from four points of the quad; the result is checked against project() on a grid of points
// in front of the camera, and left unused if they disagree by more than 1e-8 samples.
void CameraRig::make_projective(const SourceCamera& camera, View* v) const {
  const SlabGeometry& g = source_->geometry()[size_t(camera.slab)];
  const SlabPlaneMap& st = g.st();
  const double corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::array<glm::dvec3, 4> tex, plane;
  glm::dvec3 e1(0.0), e2(0.0);
  const double extent = st.extent();
  if (!st.at_infinity()) {
    glm::dvec3 a = st.corners()[1] - st.corners()[0];
    a -= v->normal * glm::dot(a, v->normal);
    if (!(glm::length(a) > 0) || !(extent > 0)) return;
    e1 = glm::normalize(a);
    e2 = glm::cross(v->normal, e1);
  }
  for (int i = 0; i < 4; ++i) {
    tex[size_t(i)] = glm::dvec3(corner[i][0], corner[i][1], 1.0);
    glm::dvec3 x = st.point(corner[i][0], corner[i][1]);
    plane[size_t(i)] = st.at_infinity()
                           ? x
                           : glm::dvec3(glm::dot(e1, x - v->anchor) / extent, glm::dot(e2, x - v->anchor) / extent, 1.0);
  }
  glm::dmat3 from_tex, from_plane;
  if (!frame_to(tex, &from_tex) || !frame_to(plane, &from_plane)) return;
  const glm::dmat3 to_tex = glm::inverse(from_plane * glm::inverse(from_tex));
  glm::dmat3 to_index;
  if (v->st_edges)
    to_index = rows({v->ns <= 1 ? 0.0 : v->ns - 1.0, 0, 0}, {0, v->nt <= 1 ? 0.0 : v->nt - 1.0, 0}, {0, 0, 1});
  else
    to_index = rows({double(v->ns), 0, -0.5}, {0, double(v->nt), -0.5}, {0, 0, 1});
  // Space to homogeneous plane (or direction) coordinates, with W > 0 in front.
  glm::dmat3 to_plane;
  glm::dvec3 offset(0.0);
  if (camera.orthographic) {
    if (st.at_infinity() || !(std::fabs(v->ortho_denom) > 1e-12)) return;
    // The point moved along the axis onto the plane: (I - axis n^T / (n . axis)) (q - anchor).
    glm::dvec3 ra = (e1 - v->normal * (glm::dot(e1, camera.axis) / v->ortho_denom)) / extent;
    glm::dvec3 rb = (e2 - v->normal * (glm::dot(e2, camera.axis) / v->ortho_denom)) / extent;
    to_plane = rows(ra, rb, glm::dvec3(0.0));
    offset = glm::dvec3(0, 0, 1);
    v->origin = v->anchor;
  } else if (st.at_infinity()) {
    to_plane = glm::dmat3(1.0);
    v->origin = camera.position;
  } else {
    // The central projection q -> position + (q - position) k / (n . (q - position)), scaled
    // by the sign of k = n . (anchor - position) times n . (q - position).
    const double k = v->plane_offset, sign = k < 0 ? -1.0 : 1.0;
    const glm::dvec3 ca = camera.position - v->anchor;
    to_plane = rows((v->normal * glm::dot(e1, ca) + e1 * k) * (sign / extent),
                    (v->normal * glm::dot(e2, ca) + e2 * k) * (sign / extent), v->normal * sign);
    v->origin = camera.position;
  }
  v->m = to_index * to_tex * to_plane;
  v->offset = to_index * to_tex * offset;
  const glm::dvec3 centre = st.at_infinity() ? camera.position + st.point(0.5, 0.5) : st.point(0.5, 0.5);
  const glm::dvec3 w = v->m * (centre - v->origin) + v->offset;
  if (!(std::fabs(w.z) > 0) || !std::isfinite(w.z)) return;
  if (w.z < 0) {
    v->m = -v->m;
    v->offset = -v->offset;
  }
  v->projective = true;
  for (double a : {0.05, 0.5, 0.95})
    for (double b : {0.05, 0.5, 0.95})
      for (double depth : {0.5, 1.0, 1.5}) {
        glm::dvec3 x = st.point(a, b), q;
        if (camera.orthographic) q = x - camera.axis * (extent * (depth - 1.0));
        else if (st.at_infinity()) q = camera.position + x * depth;
        else q = camera.position + (x - camera.position) * depth;
        ImagePoint exact, fast;
        if (!project_with(*v, camera, q, &exact, 1e9)) continue;
        if (sees_with(*v, camera, q, &fast, 1e9) != Seen::kYes ||
            !(std::fabs(fast.s - exact.s) <= 1e-8 * (1 + std::fabs(exact.s))) ||
            !(std::fabs(fast.t - exact.t) <= 1e-8 * (1 + std::fabs(exact.t)))) {
          v->projective = false;
          return;
        }
      }
}

// The matrix's part of sees(): s, t and the verdict, the camera's tests before it passed.
inline CameraRig::Seen CameraRig::matrix_verdict(const View& v, const glm::dvec3& point, double margin, double* s,
                                                 double* t) const {
  if (!v.projective) return Seen::kUnsure;
  const glm::dvec3 q = point - v.origin;
  // W's rounding is about 1e-16 of the sum of its terms' sizes.
  const double w_scale = std::fabs(v.m[0][2] * q.x) + std::fabs(v.m[1][2] * q.y) + std::fabs(v.m[2][2] * q.z) +
                         std::fabs(v.offset.z);
  return image_verdict(v, v.m * q + v.offset, 1e-9 * w_scale, margin, s, t);
}

// (X, Y, W) to s, t and the verdict: W must be positive by more than `w_tolerance`, and the
// point inside the image (with `margin`) by more than kSeenGuard.
inline CameraRig::Seen CameraRig::image_verdict(const View& v, const glm::dvec3& h, double w_tolerance, double margin,
                                                double* s, double* t) const {
  if (!(h.z > w_tolerance)) return h.z < -w_tolerance ? Seen::kNo : Seen::kUnsure;
  const double inv_w = 1.0 / h.z;
  *s = h.x * inv_w;
  *t = h.y * inv_w;
  if (!std::isfinite(*s) || !std::isfinite(*t)) return Seen::kUnsure;
  const double lo = -0.5 - margin, s_hi = v.ns - 0.5 + margin, t_hi = v.nt - 0.5 + margin, g = kSeenGuard;
  if (*s < lo - g || *s > s_hi + g || *t < lo - g || *t > t_hi + g) return Seen::kNo;
  if (*s < lo + g || *s > s_hi - g || *t < lo + g || *t > t_hi - g) return Seen::kUnsure;
  return Seen::kYes;
}

CameraRig::Seen CameraRig::sees(size_t camera, const glm::dvec3& point, ImagePoint* out, double margin) const {
  return sees_with(views_[camera], cameras_[camera], point, out, margin);
}

// project()'s own tests up to the plane intersection (cheap and exact), then the matrix.
CameraRig::Seen CameraRig::sees_with(const View& v, const SourceCamera& camera, const glm::dvec3& point,
                                     ImagePoint* out, double margin) const {
  ImagePoint p;
  if (camera.orthographic) {
    p.direction = camera.axis;
    if (!(std::fabs(v.ortho_denom) > 1e-12)) return Seen::kNo;
    p.distance = -(glm::dot(v.normal, v.anchor - point) / v.ortho_denom);
  } else {
    glm::dvec3 to = point - camera.position;
    p.distance = glm::length(to);
    if (!(p.distance > 0) || !std::isfinite(p.distance)) return Seen::kNo;
    p.direction = to / p.distance;
    if (!v.st->at_infinity()) {
      double denom = glm::dot(v.normal, p.direction);
      if (!(std::fabs(denom) > 1e-12)) return Seen::kNo;
      double l = v.plane_offset / denom;
      if (!(l > 0) || !std::isfinite(l)) return Seen::kNo;
    }
  }
  *out = p;
  return matrix_verdict(v, point, margin, &out->s, &out->t);
}

// sees() without the direction and distance: the plane's side from a dot product, no division.
CameraRig::Seen CameraRig::sees_point(size_t camera, const glm::dvec3& point, double margin, double* s,
                                      double* t) const {
  const SourceCamera& c = cameras_[camera];
  const View& v = views_[camera];
  if (c.orthographic) {
    if (!(std::fabs(v.ortho_denom) > 1e-12)) return Seen::kNo;
  } else {
    const glm::dvec3 to = point - c.position;
    const double length2 = glm::dot(to, to);
    if (!(length2 > 0) || !std::isfinite(length2)) return Seen::kNo;
    if (!v.st->at_infinity()) {
      // The direction's cosine with the plane's normal well above 1e-12, of the sign that
      // puts the plane ahead; well below zero, the plane is behind.
      const double f = glm::dot(v.normal, to) * (v.plane_offset < 0 ? -1.0 : 1.0);
      if (!(v.plane_offset != 0 && f > 0 && f * f > 1e-18 * length2))
        return v.plane_offset != 0 && f < 0 && f * f > 1e-18 * length2 ? Seen::kNo : Seen::kUnsure;
    }
  }
  return matrix_verdict(v, point, margin, s, t);
}

// Along a line the matrix's numerators and the plane's side are linear in lambda: a few
// multiply-adds per point. Sizes that bound rounding are taken once for the whole segment
// (|terms| summed are convex in lambda, so the segment's ends bound them).
void CameraRig::sees_along(size_t camera, const glm::dvec3& origin, const glm::dvec3& direction,
                           const double* lambda, int count, double margin, Seen* seen, double* s, double* t) const {
  const SourceCamera& c = cameras_[camera];
  const View& v = views_[camera];
  if (count <= 0) return;
  if (!v.projective || (c.orthographic && !(std::fabs(v.ortho_denom) > 1e-12))) {
    std::fill(seen, seen + count, v.projective ? Seen::kNo : Seen::kUnsure);
    return;
  }
  double l_lo = lambda[0], l_hi = lambda[0];
  for (int i = 1; i < count; ++i) {
    l_lo = std::min(l_lo, lambda[i]);
    l_hi = std::max(l_hi, lambda[i]);
  }
  const glm::dvec3 q0 = origin - v.origin;
  const glm::dvec3 h0 = v.m * q0 + v.offset, hd = v.m * direction;
  auto w_scale = [&](double l) {
    const glm::dvec3 q = q0 + direction * l;
    return std::fabs(v.m[0][2] * q.x) + std::fabs(v.m[1][2] * q.y) + std::fabs(v.m[2][2] * q.z) + std::fabs(v.offset.z);
  };
  // Larger than the per-point tolerance: W's incremental form rounds a little differently.
  const double w_tolerance = 1e-9 * (std::max(w_scale(l_lo), w_scale(l_hi)) + std::fabs(h0.z) + std::fabs(hd.z) * std::max(std::fabs(l_lo), std::fabs(l_hi)));
  // project()'s tests before the plane, sure ones only: the point is not the camera and (onto
  // a finite plane) its direction's cosine with the plane's normal is well above 1e-12, of
  // the sign that puts the plane ahead.
  const bool perspective = !c.orthographic, finite_st = !v.st->at_infinity();
  const glm::dvec3 to0 = origin - c.position;
  const double sign = v.plane_offset < 0 ? -1.0 : 1.0, f0 = sign * glm::dot(v.normal, to0),
               fd = sign * glm::dot(v.normal, direction), r0 = glm::length(to0), rd = glm::length(direction);
  for (int i = 0; i < count; ++i) {
    const double l = lambda[i];
    if (perspective) {
      if (finite_st) {
        const double f = f0 + l * fd, r = r0 + std::fabs(l) * rd;  // r >= |point - position|
        if (!(v.plane_offset != 0 && f > 0 && f * f > 1e-18 * r * r)) {
          seen[i] = v.plane_offset != 0 && f < -1e-9 * r ? Seen::kNo : Seen::kUnsure;  // plane behind
          continue;
        }
      } else {
        const glm::dvec3 to = to0 + direction * l;
        const double length2 = glm::dot(to, to);
        if (!(length2 > 0) || !std::isfinite(length2)) {
          seen[i] = Seen::kNo;
          continue;
        }
      }
    }
    seen[i] = image_verdict(v, h0 + hd * l, w_tolerance, margin, &s[i], &t[i]);
  }
}

bool CameraRig::project(const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out, double margin) const {
  // One of ours (the usual case) has its view ready; a copy gets one made.
  const SourceCamera* first = cameras_.data();
  if (std::less_equal<const SourceCamera*>()(first, &camera) &&
      std::less<const SourceCamera*>()(&camera, first + cameras_.size()))
    return project_with(views_[size_t(&camera - first)], camera, point, out, margin);
  return project_with(make_view(camera), camera, point, out, margin);
}

// The arithmetic is SlabGeometry's (st_index) and the plane intersection's, operation for
// operation, with what depends on the camera alone computed once.
bool CameraRig::project_with(const View& v, const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out,
                             double margin) const {
  glm::dvec3 on_st;
  ImagePoint p;
  if (camera.orthographic) {
    p.direction = camera.axis;
    if (!(std::fabs(v.ortho_denom) > 1e-12)) return false;
    double l = glm::dot(v.normal, v.anchor - point) / v.ortho_denom;
    on_st = point + camera.axis * l;
    p.distance = -l;
  } else {
    glm::dvec3 to = point - camera.position;
    p.distance = glm::length(to);
    if (!(p.distance > 0) || !std::isfinite(p.distance)) return false;
    p.direction = to / p.distance;
    if (v.st->at_infinity()) {
      on_st = p.direction;
    } else {
      double denom = glm::dot(v.normal, p.direction);
      if (!(std::fabs(denom) > 1e-12)) return false;
      double l = v.plane_offset / denom;
      if (!(l > 0) || !std::isfinite(l)) return false;  // the image plane is behind the camera
      on_st = camera.position + p.direction * l;
    }
  }
  double a, b;
  if (!v.st->coordinates(on_st, &a, &b)) return false;
  if (v.st_edges) {
    p.s = v.ns <= 1 ? 0.0 : a * (v.ns - 1);
    p.t = v.nt <= 1 ? 0.0 : b * (v.nt - 1);
  } else {
    p.s = a * v.ns - 0.5;
    p.t = b * v.nt - 0.5;
  }
  if (!(p.s >= -0.5 - margin && p.s <= v.ns - 0.5 + margin && p.t >= -0.5 - margin && p.t <= v.nt - 0.5 + margin))
    return false;
  *out = p;
  return true;
}

void CameraRig::fetch(const SourceCamera& camera, double s, double t, float rgba[4]) const {
  const LightSlab& slab = source_->pack().slabs[size_t(camera.slab)];
  const SlabDescription& d = slab.description();
  s = std::clamp(s, 0.0, double(d.ns - 1));
  t = std::clamp(t, 0.0, double(d.nt - 1));
  int s0 = std::min(int(s), std::max(d.ns - 2, 0)), t0 = std::min(int(t), std::max(d.nt - 2, 0));
  int s1 = std::min(s0 + 1, d.ns - 1), t1 = std::min(t0 + 1, d.nt - 1);
  float fs = float(s - s0), ft = float(t - t0);
  const int channels = d.channels();
  for (int c = 0; c < channels; ++c) {
    float a = slab.sample(camera.u, camera.v, s0, t0, c), b = slab.sample(camera.u, camera.v, s1, t0, c);
    float e = slab.sample(camera.u, camera.v, s0, t1, c), f = slab.sample(camera.u, camera.v, s1, t1, c);
    rgba[c] = (a + (b - a) * fs) * (1 - ft) + (e + (f - e) * fs) * ft;
  }
  if (channels == 3) rgba[3] = 1.0f;
}

}  // namespace slf
