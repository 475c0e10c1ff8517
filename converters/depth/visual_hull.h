// Fitting the positional sphere to the object: silhouettes from the source images carve a
// voxel grid (Laurentini's visual hull), and the smallest sphere around the kept voxels is
// the one whose directional cells blur least (spec/converters.md, "Sphere fitting"). The
// carved grid is also the coarse depth proxy for depth-aware resampling.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "converters/depth/camera_rig.h"
#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"

namespace slf {

// An occupancy grid over an axis-aligned box of cubic voxels.
class VoxelGrid {
 public:
  VoxelGrid() = default;
  VoxelGrid(const glm::dvec3& lo, double voxel, std::array<int, 3> size);

  const glm::dvec3& lo() const { return lo_; }
  double voxel() const { return voxel_; }
  const std::array<int, 3>& size() const { return n_; }
  uint64_t voxel_count() const { return uint64_t(n_[0]) * n_[1] * n_[2]; }
  uint64_t occupied_count() const;
  bool empty() const { return n_[0] == 0; }

  bool at(int x, int y, int z) const { return cells_[offset(x, y, z)] != 0; }
  // Distinct voxels may be set concurrently. Call prepare() again after the last change.
  void set(int x, int y, int z, bool occupied) { cells_[offset(x, y, z)] = occupied ? 1 : 0; }
  // Precomputes the empty-space distances that let first_hit() leap over free space (until
  // then it walks voxel by voxel).
  void prepare();
  glm::dvec3 centre(int x, int y, int z) const {
    return lo_ + voxel_ * glm::dvec3(x + 0.5, y + 0.5, z + 0.5);
  }

  // The first occupied voxel along origin + lambda * direction, lambda in [lambda_min,
  // lambda_max]: the parameter where the ray enters it (lambda_min if the ray starts
  // inside). False if there is none, or for zero or non-finite rays (a walk of 3-D DDA,
  // Amanatides and Woo 1987; rays parallel to an axis never divide by zero).
  bool first_hit(const glm::dvec3& origin, const glm::dvec3& direction, double lambda_min, double lambda_max,
                 double* lambda) const;

  // A sphere around the occupied voxels, a voxel wider (after prepare(); false before or when
  // none is occupied).
  bool bounding_sphere(glm::dvec3* centre, double* radius) const {
    *centre = sphere_centre_;
    *radius = sphere_radius_;
    return has_box_;
  }

  // The surface of the occupied voxels (faces between occupied and free cells), as a closed
  // triangle mesh, counter-clockwise seen from outside, vertices welded.
  TriangleMesh surface() const;

 private:
  // The walk from lambda `start` (inside the grid's box) to t1; hits enter at t0 or later.
  // `inv`: the direction's inverses, 0 where the ray never leaves a slab.
  bool first_hit_from(const glm::dvec3& origin, const glm::dvec3& direction, const double (&inv)[3], double start,
                      double t0, double t1, double* lambda) const;
  size_t offset(int x, int y, int z) const { return (size_t(z) * n_[1] + y) * n_[0] + x; }
  glm::dvec3 lo_{0.0};
  double voxel_ = 1;
  std::array<int, 3> n_{0, 0, 0};
  std::vector<uint8_t> cells_;
  std::vector<uint8_t> distance_;  // chessboard distance to the nearest occupied voxel, capped
  // The occupied voxels' box in world coordinates, one voxel wider on every side (prepare()):
  // a ray that never meets it cannot hit, and one that has left it no longer can.
  bool has_box_ = false;
  glm::dvec3 box_lo_{0.0}, box_hi_{0.0};
  glm::dvec3 sphere_centre_{0.0};  // and a sphere around them, one voxel wider
  double sphere_radius_ = 0;
};

// A ray's direction inverses for clip_to_box(): 0 where a component is 0 or so small that its
// inverse overflows (the ray never leaves that slab).
void ray_inverse(const glm::dvec3& direction, double (&inv)[3]);
// Narrows [t0, t1] to where origin + t * direction lies in the box [lo, hi], `inv` from
// ray_inverse(); false if that leaves nothing.
bool clip_to_box(const glm::dvec3& origin, const double (&inv)[3], const glm::dvec3& lo, const glm::dvec3& hi,
                 double* t0, double* t1);

// How the background (what silhouettes are cut from) is known.
enum class BackgroundKey : uint8_t {
  kAuto,    // alpha in RGBA slabs; else a colour given; else one detected at the image borders
  kAlpha,   // background where alpha <= threshold
  kColour,  // background within threshold of `key_colour`
};

struct SilhouetteOptions {
  BackgroundKey key = BackgroundKey::kAuto;
  std::optional<std::array<float, 3>> key_colour;  // kColour, or kAuto with a colour given
  // Largest per-channel difference from the background (or alpha) that is still background.
  // Noise and exposure differences between cameras must stay below it.
  double threshold = 0.06;
  int resolution = 64;        // voxels along the search box's side (the sphere's fit)
  int proxy_resolution = 96;  // voxels along the fitted sphere's box (the depth proxy)
  int max_cameras = 384;      // carving uses at most this many cameras, spread over the grid
  int threads = 0;
  Progress::Mode progress = Progress::Mode::kAuto;
};

struct HullFit {
  bool fitted = false;       // false: the caller keeps the box rule; `reason` says why
  std::string reason;
  std::string background;    // how the background was known ("alpha", "colour 0,0,0", ...)
  bool background_alpha = false;                // known by alpha
  std::array<float, 3> background_colour{};     // else its colour (the cameras' median)
  glm::dvec3 centre{0.0};
  double radius = 0;
  int cameras_used = 0;      // cameras whose silhouettes carved
  int cameras_closed = 0;    // of those, cameras whose silhouette does not touch the border
  uint64_t voxels_kept = 0, voxels_total = 0;
  VoxelGrid proxy;           // the hull at proxy_resolution around the sphere (empty if not fitted)
};

// Carves the hull of `rig`'s cameras in the box [box_lo, box_hi]. A voxel stays if no
// camera that sees it sees only background in its footprint, and some camera whose
// silhouette is closed sees it. Returns an error only for an all-background source; every
// other failure to fit is reported in HullFit::reason (the object cut by the image border
// in every camera, a hull that reaches the search box's edge, no background known).
StatusOr<HullFit> fit_visual_hull(const CameraRig& rig, const glm::dvec3& box_lo, const glm::dvec3& box_hi,
                                  const SilhouetteOptions& options);

// The smallest sphere holding every point (Welzl 1991; deterministic move-to-front order).
void enclosing_sphere(std::vector<glm::dvec3> points, glm::dvec3* centre, double* radius);

}  // namespace slf
