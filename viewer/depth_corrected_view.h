// Depth-corrected rendering (spec/viewer.md section 8): per pixel on the CPU, the viewing ray
// meets the positional sphere at p and the depth proxy at x, and each vertex of p's triangle
// contributes the sample of its own line through x (Field::ray_through) instead of the
// pixel's direction, so the three blended samples see the same surface point. Same camera
// and image conventions as HybridView, so images compare with the ground truth pixel for pixel.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>

#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/rays/camera.h"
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
  // Unstructured Lumigraph ray selection: for every directional cell whose sample direction
  // lies within kSelectionRadius cell angles of the pixel's, the stored ray of that direction
  // through the vertex nearest its line through x; of those, the kSelectedRays that meet
  // the surface nearest x (in the plane through x normal to the proxy there), plus
  // angle_penalty times how far they stray from the pixel's ray, blended with ULR weights;
  // occluded ones skipped. Rays that miss the proxy blend the stored rays that pass nearest
  // their exit from the sphere and miss it too. What remains is the miss of the best few of
  // about a dozen rays, well below the vertex spacing.
  kNearestRays,
};
inline constexpr int kSelectedRays = 4;           // rays kNearestRays blends
// Candidate cells, in mean cell angles about the pixel's cell: for rays that meet the proxy,
// and for those that miss it (there the rays need only miss the proxy too). Of 1.5, 2, 2.5
// and 3 (and 0.7, 1, 1.5 for misses) the widest within 3x the plain frame time on the
// textured mesh (spec/viewer.md section 8).
inline constexpr double kSelectionRadius = 2.0;
inline constexpr double kMissSelectionRadius = 1.0;
// The angle penalty for a proxy that is not known to be exact (any but a file's own exact
// scene surface): a wrong proxy (x far from the surface) must not pull in rays that see
// other parts of the object, nor a volume's rays through x material other than the pixel's.
// 0.3: of 0.1 and 0.3 the one that keeps the wall-behind test within 6 dB of plain; on the
// converted textured mesh the two are within 0.05 dB.
inline constexpr double kAnglePenalty = 0.3;

struct DepthCorrectOptions {
  ColourFilter filter = ColourFilter::kNearest;
  DepthCorrectMode mode = DepthCorrectMode::kNearestRays;
  std::array<float, 4> background{0.f, 0.f, 0.f, 1.f};  // straight RGBA in [0, 1], as ViewOptions
  // Vertices whose segment to x the proxy blocks drop out (Field::ray_through's occluder).
  bool occlusion = true;
  // kNearestRays' angle penalty; unset: 0 for the file's own proxy when it is an exact
  // scene surface (prxy origin "scene surface" and metadata proxy_surface = exact, as
  // render-scene --slf writes for mesh scenes), else kAnglePenalty.
  std::optional<double> angle_penalty;
  // kNearestRays for pixels that miss the proxy: blend stored rays that miss it too. Unset:
  // only for an exact scene surface (elsewhere, e.g. a volume's translucent skin outside its
  // iso-surface or a hull that may cut the object, the plain lookup).
  std::optional<bool> select_misses;
  // A file's own proxy that slf convert tested and found not photo-consistent (proxy_rejected
  // below) is not used: every pixel gets the plain lookup. true: correct through it anyway.
  bool use_rejected_proxy = false;
  // kNearestRays' nearest-vertex walks each start where the previous candidate's ended and
  // end only after a pass over the last vertex's neighbours, as before the per-cell warm
  // starts and the settled-vertex test (the same picture, slower): the reference the tests
  // compare the fast paths with.
  bool reference = false;
};

struct DepthCorrectStats {
  int64_t sphere_pixels = 0;     // rays that enter the positional sphere
  int64_t corrected_pixels = 0;  // of those, met the proxy and kept at least one vertex
  int64_t missed_pixels = 0;     // missed the proxy: rays that miss it too (select_misses), else plain
  int64_t occluded_pixels = 0;   // every vertex occluded: the plain lookup
  int64_t occluded_vertices = 0; // vertices (kNearestRays: candidate rays) dropped as occluded
  double seconds = 0;            // the whole frame, wall clock
  bool proxy_skipped = false;    // the proxy was not used (proxy_rejected): every pixel plain
};

class DepthCorrectedRenderer {
 public:
  // `field` and `proxy` must outlive the renderer. proxy null: every pixel gets the plain
  // per-pixel lookup (Field::ray along the pixel's direction), the reference the corrected
  // image is compared with. threads: resolve_thread_count; one LookupCursor per worker,
  // kept from frame to frame.
  DepthCorrectedRenderer(const Field& field, const MeshIntersector* proxy, int threads = 0);
  ~DepthCorrectedRenderer();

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
  // kNearestRays: the unit vertices and their neighbours (ring_), built on the first such
  // frame; whether the proxy is the file's own scene surface; per worker, scratch space.
  std::vector<glm::dvec3> unit_vertices_;

 public:
  // The positional mesh's neighbours, flattened: vertex v's are vertex[first[v] ..
  // first[v + 1]), in the order the triangles name them, their unit positions beside them.
  struct Ring {
    std::vector<uint32_t> first, vertex;
    std::vector<glm::dvec3> unit;
    // Per vertex: a direction u with dot(u, vertex) above this lies nearer the vertex than
    // any of its neighbours by a margin (within half the smallest angle to one, less 10^-6
    // of it), so a walk that reaches the vertex ends there without looking at them.
    std::vector<double> settled_cos;
    static Ring Build(const TriangleMesh& mesh);
  };

 private:
  Ring ring_;
  bool exact_proxy_ = false;
  bool trust_known_ = false;  // exact_proxy_ and rejected_ are set (on the first frame)
  bool rejected_ = false;

 public:
  struct Scratch;

 private:
  std::vector<std::unique_ptr<Scratch>> scratch_;
};

// Whether a proxy is the file's own exact surface (no angle penalty, misses select rays too;
// see DepthCorrectOptions) or its rejected hull (not used); both false for any other proxy.
struct ProxyTrust {
  bool exact = false;
  bool rejected = false;
};
StatusOr<ProxyTrust> proxy_trust(const Field& field, const MeshIntersector* proxy);

// kNearestRays' candidate cells about c0: those whose sample directions lie within
// radius_cells cell angles of c0's (found by locating a grid of directions finer than the
// cells over the disc), in the order of a greedy tour from c0, their sample directions beside.
struct CandidateCells {
  std::vector<Cell> cells;
  std::vector<glm::dvec3> centres;
};
CandidateCells candidate_cells(const DirectionalSphere& sphere, Cell c0, double cell_angle, double radius_cells);
// sqrt(4 pi / cells): the mean cell angle the selection radii are measured in.
double mean_cell_angle(const DirectionalSphere& sphere);

// Where both depth-corrected renderers start a frame: M^-1, the model frame from the world
// (the field's world transform inverted), after checking the camera, the background and that
// the eye lies outside the bounding sphere (kInvalidArgument, saying which).
StatusOr<glm::dmat4> depth_correct_model_from_world(const FieldDescription& d, const Camera& camera,
                                                    const DepthCorrectOptions& options);

// One frame with fresh cursors (what the fidelity benchmark calls). proxy null: plain.
StatusOr<RgbaImage> render_depth_corrected(const Field& field, const MeshIntersector* proxy, const Camera& camera,
                                           const DepthCorrectOptions& options = {}, int threads = 0,
                                           DepthCorrectStats* stats = nullptr);

// Whether the field's own proxy is a bare visual hull that slf convert found not
// photo-consistent (origin "visual hull", metadata proxy_refine ending in
// kProxyRefineRejected; spec/converters.md section 4.1): a translucent volume's hull, where
// the colour does not come from the surface the proxy describes. Through it depth
// correction made the fidelity bench's volume views 0.6-0.9 dB worse than plain
// (spec/viewer.md section 8.1).
StatusOr<bool> proxy_rejected(const Field& field);

// A proxy from a mesh file (.ply, .obj, .drc: format/mesh), its vertices taken as model-frame
// points (the frame of the file's prxy chunk, spec/slf.md section 11).
StatusOr<MeshIntersector> load_proxy_mesh(const std::string& path);

}  // namespace slf
