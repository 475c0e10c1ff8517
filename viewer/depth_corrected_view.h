// Depth-corrected rendering (spec/viewer.md section 8): per pixel on the CPU, the viewing ray
// meets the positional sphere at p and the depth proxy at x, and each vertex of p's triangle
// contributes the sample of its own line through x (Field::ray_through) instead of the
// pixel's direction, so the three blended samples see the same surface point. Same camera
// and image conventions as HybridView, so images compare with the ground truth pixel for pixel.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "format/core/status.h"
#include "scene/camera.h"
#include "slf/field.h"
#include "slf/mesh_intersector.h"
#include "viewer/field_renderer.h"
#include "viewer/render_backend.h"

namespace slf {

// How a pixel whose ray meets the proxy at x picks the stored rays it blends (spec/viewer.md
// section 8). Both make every blended sample a ray through (or nearest) x.
enum class DepthCorrectMode : uint8_t {
  // The Lumigraph's depth correction: each vertex of the pixel's triangle looks up its own
  // direction towards x (Field::ray_through). What remains is the directional cell times the
  // distance from the vertex to x.
  kVertexDirections,
  // Unstructured Lumigraph ray selection: of the stored rays whose direction is a cell near
  // the pixel's (its stencil and the stencils one cell angle around it) and whose vertex is
  // nearest the line of that direction through x (and that vertex's neighbours), the
  // kSelectedRays that pass closest to x (plus a small penalty for the angle from the pixel's
  // direction), blended with ULR weights; occluded ones skipped. What remains is the miss
  // distance of the best few of many rays, well below the vertex spacing.
  kNearestRays,
};
inline constexpr int kSelectedRays = 4;  // rays kNearestRays blends

struct DepthCorrectOptions {
  ColourFilter filter = ColourFilter::kNearest;
  DepthCorrectMode mode = DepthCorrectMode::kNearestRays;
  std::array<float, 4> background{0.f, 0.f, 0.f, 1.f};  // straight RGBA in [0, 1], as ViewOptions
  // Vertices whose segment to x the proxy blocks drop out (Field::ray_through's occluder).
  bool occlusion = true;
};

struct DepthCorrectStats {
  int64_t sphere_pixels = 0;     // rays that enter the positional sphere
  int64_t corrected_pixels = 0;  // of those, met the proxy and kept at least one vertex
  int64_t missed_pixels = 0;     // missed the proxy: the plain lookup
  int64_t occluded_pixels = 0;   // every vertex occluded: the plain lookup
  int64_t occluded_vertices = 0; // vertices (kNearestRays: candidate rays) dropped as occluded
  double seconds = 0;            // the whole frame, wall clock
};

class DepthCorrectedRenderer {
 public:
  // `field` and `proxy` must outlive the renderer. proxy null: every pixel gets the plain
  // per-pixel lookup (Field::ray along the pixel's direction), the reference the corrected
  // image is compared with. threads: resolve_thread_count; one LookupCursor per worker,
  // kept from frame to frame.
  DepthCorrectedRenderer(const Field& field, const MeshIntersector* proxy, int threads = 0);

  // The frame as the GL viewer's frame buffer holds it: premultiplied RGBA8 codes in the
  // field's colour space, row 0 at the top, the field composited over the background
  // (opaque fields replace it). The eye must lie outside the bounding sphere (in the model
  // frame). Worker w renders rows w, w + W, ...: the image does not depend on the thread count.
  StatusOr<RgbaImage> render(const Camera& camera, const DepthCorrectOptions& options,
                             DepthCorrectStats* stats = nullptr);

 private:
  const Field& field_;
  const MeshIntersector* proxy_;
  int workers_ = 1;
  std::vector<std::unique_ptr<LookupCursor>> cursors_;
  // kNearestRays: the unit vertices and their neighbours, built on the first such frame;
  // per worker, the vertex the last nearest-vertex walk ended at (where the next one starts).
  std::vector<glm::dvec3> unit_vertices_;
  std::vector<std::vector<uint32_t>> neighbours_;
  std::vector<uint32_t> walk_start_;
};

// One frame with fresh cursors (what the fidelity benchmark calls). proxy null: plain.
StatusOr<RgbaImage> render_depth_corrected(const Field& field, const MeshIntersector* proxy, const Camera& camera,
                                           const DepthCorrectOptions& options = {}, int threads = 0,
                                           DepthCorrectStats* stats = nullptr);

// A proxy from a mesh file (.ply, .obj, .drc: format/mesh), its vertices taken as model-frame
// points (the frame of the file's prxy chunk, spec/slf.md section 11).
StatusOr<MeshIntersector> load_proxy_mesh(const std::string& path);

}  // namespace slf
