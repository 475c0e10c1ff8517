// A photo-consistent depth proxy from the carved visual hull. The hull encloses the object
// but sits a voxel or more off its surface (and much more in concavities the silhouettes
// cannot see), which costs depth-corrected rendering about 1 dB. Each hull vertex is moved
// inwards along its normal, staying inside the hull, to the depth where a small patch on the
// tangent plane looks the same in the cameras that face it (windowed normalised
// cross-correlation; plane sweep, Collins 1996), the depths fused by a median over
// neighbouring vertices; where the patch has no texture or the cameras disagree the hull's
// own depth stays (spec/converters.md section 4, "Refined proxy").
#pragma once

#include <cstdint>

#include "converters/depth/camera_rig.h"
#include "converters/depth/visual_hull.h"

namespace slf {

struct ProxyRefineOptions {
  int cameras = 4;             // cameras compared per vertex, the nearest in angle to its normal
  double max_angle_deg = 60;   // cameras farther than this from the normal do not count
  double search_voxels = 6;    // how deep inside the hull to search, in hull voxels
  int steps = 48;              // depths tried over that range
  int patch_radius = 2;        // patch of (2 r + 1)^2 samples, one source pixel apart
  // Below this mean per-channel variance (colour units squared) a patch counts as textureless.
  double min_texture = 4e-4;
  double min_score = 0.6;      // mean pairwise NCC the best depth must reach
  int fuse_rings = 2;          // the median of the confident depths within this many edges
  int threads = 0;
  Progress::Mode progress = Progress::Mode::kAuto;
};

struct ProxyRefineStats {
  uint64_t vertices = 0;
  uint64_t confident = 0;    // vertices whose own search passed the tests
  uint64_t textureless = 0;  // patch variance below min_texture
  uint64_t unseen = 0;       // fewer than two cameras face it unoccluded
  uint64_t moved = 0;        // vertices whose fused depth is not the hull's
  double mean_shift = 0;     // mean inward move over all vertices, in world units
};

// `hull` is the carved grid (prepared) and `mesh` its surface(); returns the mesh with the
// same triangles and moved vertices. Deterministic, independent of the thread count.
TriangleMesh refine_proxy(const CameraRig& rig, const VoxelGrid& hull, const TriangleMesh& mesh,
                          const ProxyRefineOptions& options, ProxyRefineStats* stats = nullptr);

}  // namespace slf
