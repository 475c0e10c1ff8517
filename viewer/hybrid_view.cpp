#include "viewer/hybrid_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

namespace slf {
namespace {

using Clock = std::chrono::steady_clock;

struct Bound {
  glm::dvec3 centre;
  double radius;
};

// A depth range enclosing every bounding sphere: tight so 24-bit depth resolves the scene.
void depth_range(const Camera& camera, std::span<const Bound> bounds, double& near_plane,
                 double& far_plane) {
  const Camera::Frame f = camera.frame();
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Bound& b : bounds) {
    const double d = glm::dot(b.centre - f.eye, f.forward);
    lo = std::min(lo, d - b.radius);
    hi = std::max(hi, d + b.radius);
  }
  if (!(hi > lo)) {  // nothing to draw, or all of it degenerate
    lo = 0.0;
    hi = 1.0;
  }
  const double margin = 0.01 * (hi - lo) + 1e-9;
  far_plane = std::max(hi + margin, 1e-6);
  if (camera.projection == Projection::kParallel) {
    // Parallel rays start on the plane through the eye: nothing behind it is seen.
    near_plane = std::max(0.0, lo - margin);
  } else {
    near_plane = std::max(lo - margin, far_plane * 1e-5);
  }
  if (!(far_plane > near_plane)) far_plane = near_plane + 1.0;
}

}  // namespace

StatusOr<FrameTiming> HybridView::render(const Camera& camera, const ViewOptions& options) {
  if (std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  for (float v : options.background)
    if (!(v >= 0.f && v <= 1.f)) return InvalidArgument("background components must be in [0, 1]");
  FrameTiming timing;
  std::vector<Bound> bounds;
  if (field_ != nullptr) {
    SLF_ASSIGN_OR_RETURN(FieldFrameStats stats, field_->prepare(camera, options.filter));
    timing.cull_seconds = stats.cull_seconds;
    timing.lookup_seconds = stats.lookup_seconds;
    timing.front_triangles = stats.front_triangles;
    timing.looked_up_vertices = stats.looked_up_vertices;
    bounds.push_back({field_->world_centre(), field_->world_radius()});
  }
  for (const ShadedMesh& m : meshes_) bounds.push_back({m.bound_centre, m.bound_radius});

  const auto t0 = Clock::now();
  FrameSetup setup;
  setup.width = camera.width;
  setup.height = camera.height;
  setup.view = camera.view_matrix();
  double near_plane = 0, far_plane = 1;
  depth_range(camera, bounds, near_plane, far_plane);
  setup.projection = camera.projection_matrix(near_plane, far_plane);
  const float a = options.background[3];
  setup.background = {options.background[0] * a, options.background[1] * a,
                      options.background[2] * a, a};
  SLF_RETURN_IF_ERROR(backend_->begin_frame(setup));
  for (const ShadedMesh& m : meshes_)
    SLF_RETURN_IF_ERROR(backend_->draw_coloured_mesh({m.positions, m.indices, m.rgba}, {}));
  if (field_ != nullptr) SLF_RETURN_IF_ERROR(field_->draw(*backend_));
  SLF_RETURN_IF_ERROR(backend_->finish());
  timing.draw_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return timing;
}

TimingSummary summarise(std::span<const FrameTiming> frames) {
  TimingSummary s;
  s.frames = int(frames.size());
  if (frames.empty()) return s;
  s.total_min = std::numeric_limits<double>::infinity();
  for (const FrameTiming& f : frames) {
    s.cull += f.cull_seconds;
    s.lookup += f.lookup_seconds;
    s.draw += f.draw_seconds;
    s.total += f.total_seconds();
    s.total_min = std::min(s.total_min, f.total_seconds());
    s.total_max = std::max(s.total_max, f.total_seconds());
  }
  const double n = double(frames.size());
  s.cull /= n;
  s.lookup /= n;
  s.draw /= n;
  s.total /= n;
  return s;
}

StatusOr<TurntableReport> run_turntable(
    HybridView& view, const Camera& camera, int frames, const ViewOptions& options,
    const std::function<Status(int, const RgbaImage&)>& on_frame) {
  if (frames < 1 || frames > 1000000)
    return InvalidArgument("turntable frame count must be 1..1000000, got " + std::to_string(frames));
  TurntableReport report;
  report.frames.reserve(size_t(frames));
  Camera c = camera;
  for (int k = 0; k < frames; ++k) {
    // Multiply rather than accumulate, so frame k's angle carries no summed rounding.
    c.azimuth_deg = camera.azimuth_deg + 360.0 * double(k) / double(frames);
    SLF_ASSIGN_OR_RETURN(FrameTiming t, view.render(c, options));
    report.frames.push_back(t);
    if (on_frame) {
      SLF_ASSIGN_OR_RETURN(RgbaImage image, view.image());
      SLF_RETURN_IF_ERROR(on_frame(k, image));
    }
  }
  const std::span<const FrameTiming> all(report.frames);
  report.first = summarise(all.first(1));
  report.steady = summarise(frames == 1 ? all : all.subspan(1));
  return report;
}

}  // namespace slf
