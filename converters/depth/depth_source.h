// Depth-aware resampling of light slabs (the Lumigraph's depth correction with Unstructured
// Lumigraph Rendering's camera blending): a viewing ray meets the depth proxy at x; its
// colour blends, from the k source cameras whose rays to x are closest in angle to it, the
// pixels where those cameras see x. Quadrilinear interpolation in (u, v, s, t) instead
// assumes every surface lies on the st plane, which ghosts whatever does not.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "converters/depth/camera_rig.h"
#include "converters/depth/visual_hull.h"
#include "converters/slab_source.h"

namespace slf {

struct DepthResampleOptions {
  int cameras = 4;               // k: cameras blended per ray
  double max_angle_deg = 35;     // cameras farther from the ray in angle do not count
  bool occlusion = true;         // skip cameras whose view of x the proxy blocks
  // Photo-consistency: depths tried along the ray behind the proxy's surface (0: the
  // proxy's own depth). The depth whose cameras agree best on the colour wins.
  int refine_steps = 0;
  double refine_depth = 0;       // how far behind the surface to search (0: 4 proxy voxels)
  // The proxy only bounds the object (a carved visual hull): search the ray's whole chord
  // through it, from its first hit to its last exit, not just behind the surface. What a
  // translucent volume shows lies anywhere inside its hull, and an opaque object's surface
  // inside a concavity lies deeper than 4 voxels.
  bool search_chord = false;
  uint64_t max_shadow_texels = uint64_t(1) << 24;  // occlusion maps, over all cameras
  int threads = 0;
  Progress::Mode progress = Progress::Mode::kAuto;
};

class DepthSource final : public RadianceSource {
 public:
  // `slabs` answers the rays that miss the proxy (today's path); `proxy` is in the slabs'
  // frame. Builds one occlusion map per camera (ray casts of the proxy).
  static StatusOr<std::unique_ptr<DepthSource>> Create(std::shared_ptr<const SlabSource> slabs, VoxelGrid proxy,
                                                       const DepthResampleOptions& options = {});

  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  RaySample sample_one(const Ray& ray) const;
  std::vector<std::string> part_names() const override { return slabs_->part_names(); }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override { return slabs_->bounds(lo, hi); }

  const VoxelGrid& proxy() const { return proxy_; }

 private:
  DepthSource(std::shared_ptr<const SlabSource> slabs, VoxelGrid proxy, const DepthResampleOptions& options);
  struct Candidate {
    double angle;
    int32_t camera;
    int32_t order;  // among the cameras met, in the order of the search (breaks ties)
    double s, t;    // where it sees x (CameraRig::sees(), within rounding of project())
    double cosine;  // of the angle (the dot product atan2 takes)
  };
  // The k + 1 cameras nearest in angle that see x (sorted; ties by slab, u, v); returns how
  // many.
  int nearest_cameras(const glm::dvec3& x, const glm::dvec3& d, Candidate* out, int capacity) const;
  void shadow_position(int64_t camera, double s, double t, double* fi, double* fj) const;
  bool visible(int64_t camera, const ImagePoint& p) const;

  std::shared_ptr<const SlabSource> slabs_;
  CameraRig rig_;
  VoxelGrid proxy_;
  DepthResampleOptions options_;
  int shadow_size_ = 0;
  std::vector<float> shadow_;  // per camera shadow_size_^2 distances to the first proxy hit
  std::vector<std::array<int, 2>> image_size_;  // per camera ns, nt
  double max_angle_ = 0;
  double cos_max_angle_ = 1;
  double gate_key_ = -1;  // smallest signed square cosine a camera may have
};

// Marks every voxel a triangle of `mesh` passes through (a surface voxelisation: enough for
// first hits and occlusion) in a grid of `resolution` voxels along the mesh box's longest side.
StatusOr<VoxelGrid> voxelise_mesh(const TriangleMesh& mesh, int resolution);

}  // namespace slf
