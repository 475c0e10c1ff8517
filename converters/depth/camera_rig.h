// The source cameras behind a set of light slabs: one camera per (slab, u, v), each an
// image of the slab's st quad. Depth-aware resampling and silhouette carving both need to
// ask where a point of space falls in a camera's image; slab coordinates alone cannot say.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "converters/slab_source.h"

namespace slf {

struct SourceCamera {
  int slab = 0, u = 0, v = 0;
  // A uv quad at infinity makes an orthographic camera: all its rays run along `axis`.
  bool orthographic = false;
  glm::dvec3 position{0.0};  // perspective cameras: the uv point
  glm::dvec3 axis{0.0};      // unit viewing direction towards the st quad's centre
};

// Where a point falls in a camera's image: continuous sample indices (s across, t up; the
// slab's own indexing, so (0, 0) is the centre of sample (0, 0)), the unit viewing
// direction from the camera to the point, and the distance along it (orthographic: the
// signed distance along the axis from the st plane, only comparable within one camera).
struct ImagePoint {
  double s = 0, t = 0;
  glm::dvec3 direction{0.0};
  double distance = 0;
};

class CameraRig {
 public:
  // Every camera of every slab of `source`, except the pack's held-out cameras.
  explicit CameraRig(const SlabSource& source);

  const SlabSource& source() const { return *source_; }
  const std::vector<SourceCamera>& cameras() const { return cameras_; }
  // Index into cameras() of camera (u, v) of slab `slab`, or -1 if held out.
  int64_t index(int slab, int u, int v) const {
    return dense_[size_t(first_[size_t(slab)] + int64_t(u) * nv_[size_t(slab)] + v)];
  }

  // False if the point is behind the camera, on its horizon, or outside its image by more
  // than `margin` samples; never produces NaN.
  bool project(const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out, double margin = 0.0) const;
  // How sure sees() is of project()'s answer.
  enum class Seen : uint8_t { kNo, kYes, kUnsure };
  static constexpr double kSeenGuard = 1e-6;  // samples
  // project(cameras()[camera], point, out, margin) without its plane intersection: one
  // projective matrix per camera, composed at construction (and checked against project()).
  // kYes / kNo where project() would succeed / fail; `out` then has project()'s direction and
  // distance exactly and its s, t within about 1e-9 samples. kUnsure within kSeenGuard samples
  // of the image's edge, near a horizon, or for a camera without a matrix: ask project().
  Seen sees(size_t camera, const glm::dvec3& point, ImagePoint* out, double margin = 0.0) const;
  // sees() for image indices alone: s, t where it is kYes.
  Seen sees_point(size_t camera, const glm::dvec3& point, double margin, double* s, double* t) const;
  // sees() for the points origin + lambda[i] * direction, i < count, image indices alone:
  // seen[i], and s[i], t[i] where it is kYes.
  void sees_along(size_t camera, const glm::dvec3& origin, const glm::dvec3& direction, const double* lambda,
                  int count, double margin, Seen* seen, double* s, double* t) const;
  // The camera's image bilinearly at continuous indices (clamped to the edge samples);
  // rgba[3] = 1 for RGB slabs.
  void fetch(const SourceCamera& camera, double s, double t, float rgba[4]) const;
  // Sample size on the st quad of slab `slab` (the larger of the two axes), for footprints.
  double pixel_size(int slab) const { return pixel_size_[size_t(slab)]; }

 private:
  // What project() needs of a camera and its slab, gathered once (parallel to cameras_).
  struct View {
    const SlabPlaneMap* st = nullptr;
    glm::dvec3 normal{0.0}, anchor{0.0};
    double plane_offset = 0;  // dot(normal, anchor - position)
    double ortho_denom = 0;   // dot(normal, axis)
    bool st_edges = false;    // StSampling::kEdges
    int ns = 0, nt = 0;
    // sees(): (X, Y, W) = m * (point - origin) + offset; s = X / W, t = Y / W, W > 0 where
    // project() can succeed.
    bool projective = false;
    glm::dmat3 m{1.0};
    glm::dvec3 origin{0.0}, offset{0.0};
  };
  View make_view(const SourceCamera& camera) const;
  void make_projective(const SourceCamera& camera, View* view) const;
  Seen sees_with(const View& view, const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out,
                 double margin) const;
  inline Seen matrix_verdict(const View& view, const glm::dvec3& point, double margin, double* s, double* t) const;
  inline Seen image_verdict(const View& view, const glm::dvec3& h, double w_tolerance, double margin, double* s,
                            double* t) const;
  bool project_with(const View& view, const SourceCamera& camera, const glm::dvec3& point, ImagePoint* out,
                    double margin) const;

  const SlabSource* source_;
  std::vector<SourceCamera> cameras_;
  std::vector<View> views_;
  std::vector<int64_t> first_;  // per slab: index of its camera (0, 0) in a dense nu*nv table
  std::vector<int> nv_;         // per slab
  std::vector<int64_t> dense_;  // dense (slab, u, v) -> cameras_ index or -1
  std::vector<double> pixel_size_;
};

}  // namespace slf
