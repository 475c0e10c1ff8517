// One frame of a view: an optional light field and any number of polygon meshes under one
// camera and one depth buffer, with the CPU (lookup) and GL (drawing) halves timed apart;
// and the paper's turntable timing (N frames, 360/N degrees apart).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "format/core/status.h"
#include "format/rays/camera.h"
#include "viewer/field_renderer.h"
#include "viewer/render_backend.h"
#include "viewer/shaded_mesh.h"

namespace slf {

struct ViewOptions {
  ColourFilter filter = ColourFilter::kNearest;
  std::array<float, 4> background{0.f, 0.f, 0.f, 1.f};  // straight RGBA in [0, 1]
};

struct FrameTiming {
  double cull_seconds = 0;    // CPU: facing, vertex selection, projection directions
  double lookup_seconds = 0;  // CPU: colour lookup in the field
  double draw_seconds = 0;    // GL: clear, draw every mesh and the field, glFinish
  int64_t front_triangles = 0;
  int64_t looked_up_vertices = 0;
  double cpu_seconds() const { return cull_seconds + lookup_seconds; }
  double total_seconds() const { return cull_seconds + lookup_seconds + draw_seconds; }
};

class HybridView {
 public:
  // `backend` and `field` (may be null: meshes only) must outlive the view.
  HybridView(RenderBackend* backend, FieldRenderer* field, std::vector<ShadedMesh> meshes)
      : backend_(backend), field_(field), meshes_(std::move(meshes)) {}

  // Renders one frame into the backend; fetch it with image(). Opaque meshes are drawn
  // first, the field last (it may be transparent where its rays are uncovered).
  StatusOr<FrameTiming> render(const Camera& camera, const ViewOptions& options);
  StatusOr<RgbaImage> image() { return backend_->read_rgba(); }

 private:
  RenderBackend* backend_;
  FieldRenderer* field_;
  std::vector<ShadedMesh> meshes_;
};

struct TimingSummary {
  double cull = 0, lookup = 0, draw = 0, total = 0;  // means, seconds
  double total_min = 0, total_max = 0;
  int frames = 0;
};

struct TurntableReport {
  std::vector<FrameTiming> frames;
  TimingSummary first;   // frame 0 alone (empty decoding state)
  TimingSummary steady;  // frames 1..N-1 (all frames if N == 1)
};

// Renders `frames` frames, frame k at azimuth camera.azimuth_deg + k * 360 / frames.
// on_frame (optional) gets each finished image.
StatusOr<TurntableReport> run_turntable(
    HybridView& view, const Camera& camera, int frames, const ViewOptions& options,
    const std::function<Status(int, const RgbaImage&)>& on_frame = nullptr);

TimingSummary summarise(std::span<const FrameTiming> frames);

}  // namespace slf
