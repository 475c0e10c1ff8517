#include "converters/depth/camera_rig.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <glm/geometric.hpp>

#include "format/geometry/direction.h"

namespace slf {

CameraRig::CameraRig(const SlabSource& source) : source_(&source) {
  const LightPack& pack = source.pack();
  int64_t dense = 0;
  for (size_t k = 0; k < pack.slabs.size(); ++k) {
    const SlabDescription& d = pack.slabs[k].description();
    const SlabGeometry& g = source.geometry()[k];
    first_.push_back(dense);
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
  for (const SourceCamera& c : cameras_) views_.push_back(make_view(c));
}

int64_t CameraRig::index(int slab, int u, int v) const {
  const SlabDescription& d = source_->pack().slabs[size_t(slab)].description();
  return dense_[size_t(first_[size_t(slab)] + int64_t(u) * d.nv + v)];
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
