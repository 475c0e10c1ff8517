#include "converters/depth/camera_rig.h"

#include <algorithm>
#include <cmath>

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
}

int64_t CameraRig::index(int slab, int u, int v) const {
  const SlabDescription& d = source_->pack().slabs[size_t(slab)].description();
  return dense_[size_t(first_[size_t(slab)] + int64_t(u) * d.nv + v)];
}

bool CameraRig::project(const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out, double margin) const {
  const SlabGeometry& g = source_->geometry()[size_t(camera.slab)];
  const SlabDescription& d = source_->pack().slabs[size_t(camera.slab)].description();
  const SlabPlaneMap& st = g.st();
  glm::dvec3 on_st;
  ImagePoint p;
  if (camera.orthographic) {
    p.direction = camera.axis;
    double denom = glm::dot(st.normal(), camera.axis);
    if (!(std::fabs(denom) > 1e-12)) return false;
    double l = glm::dot(st.normal(), st.anchor() - point) / denom;
    on_st = point + camera.axis * l;
    p.distance = -l;
  } else {
    glm::dvec3 to = point - camera.position;
    p.distance = glm::length(to);
    if (!(p.distance > 0) || !std::isfinite(p.distance)) return false;
    p.direction = to / p.distance;
    if (st.at_infinity()) {
      on_st = p.direction;
    } else {
      double denom = glm::dot(st.normal(), p.direction);
      if (!(std::fabs(denom) > 1e-12)) return false;
      double l = glm::dot(st.normal(), st.anchor() - camera.position) / denom;
      if (!(l > 0) || !std::isfinite(l)) return false;  // the image plane is behind the camera
      on_st = camera.position + p.direction * l;
    }
  }
  double a, b;
  if (!st.coordinates(on_st, &a, &b)) return false;
  p.s = g.st_index(a, d.ns);
  p.t = g.st_index(b, d.nt);
  if (!(p.s >= -0.5 - margin && p.s <= d.ns - 0.5 + margin && p.t >= -0.5 - margin && p.t <= d.nt - 0.5 + margin))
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
