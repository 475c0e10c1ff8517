#include "viewer/field_renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "viewer/gpu_decoder.h"

namespace slf {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

// sqrt of the largest eigenvalue of L^T L, in closed form (Smith 1961, symmetric 3 x 3);
// never above the Frobenius norm, which bounds it.
double largest_singular_value(const glm::dmat3& l) {
  const glm::dmat3 a = glm::transpose(l) * l;
  double frob = 0;
  for (int c = 0; c < 3; ++c) frob += glm::dot(l[c], l[c]);
  const double p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
  const double q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
  const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q) + (a[2][2] - q) * (a[2][2] - q) +
                    2.0 * p1;
  double largest = q;
  if (p2 > 0) {
    const double p = std::sqrt(p2 / 6.0);
    const glm::dmat3 b = (a - q * glm::dmat3(1.0)) / p;
    const double phi = std::acos(std::clamp(glm::determinant(b) / 2.0, -1.0, 1.0)) / 3.0;
    largest = q + 2.0 * p * std::cos(phi);
  }
  // A relative margin for the rounding above: the value bounds the field's image.
  return std::min(std::sqrt(std::max(largest, 0.0)) * (1.0 + 1e-12), std::sqrt(frob));
}

uint8_t premultiply(uint8_t c, uint8_t a) { return uint8_t((unsigned(c) * a + 127u) / 255u); }

}  // namespace

CellStencil stencil_for(const DirectionalSphere& sphere, const glm::dvec3& direction, ColourFilter filter) {
  if (filter == ColourFilter::kInterpolated) return sphere.stencil(direction);
  CellStencil s;
  s.cells[0] = sphere.locate_unchecked(direction);
  s.weights[0] = 1.0f;
  s.count = 1;
  return s;
}

StatusOr<FieldRenderer> FieldRenderer::Create(FieldGeometry geometry, VertexColourSource* source) {
  if (source == nullptr) return InvalidArgument("no colour source");
  const size_t n = geometry.unit_vertices.size();
  if (n == 0 || n > size_t(UINT32_MAX) - 1)
    return InvalidArgument("positional sphere has " + std::to_string(n) + " vertices");
  if (source->vertex_count() != int64_t(n))
    return InvalidArgument("colour source has " + std::to_string(source->vertex_count()) +
                           " vertices, the positional sphere " + std::to_string(n));
  if (!(geometry.radius > 0.0) || !std::isfinite(geometry.radius) || !finite(geometry.centre))
    return InvalidArgument("field centre/radius not finite and positive");
  const glm::dmat4& m = geometry.world_from_field;
  if (!finite(m) || m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
    return InvalidArgument("field world transform is not a finite affine matrix");
  const glm::dmat3 linear(m);
  const double det = glm::determinant(linear);
  // Scale-invariant singularity test: compare with the product of the column lengths.
  const double scale = glm::length(linear[0]) * glm::length(linear[1]) * glm::length(linear[2]);
  if (!(std::abs(det) > 1e-12 * scale) || !std::isfinite(det))
    return InvalidArgument("field world transform is singular");
  for (size_t t = 0; t < geometry.triangles.size(); ++t)
    for (uint32_t v : geometry.triangles[t])
      if (v >= n)
        return InvalidArgument("positional triangle " + std::to_string(t) + " names vertex " +
                               std::to_string(v) + " of " + std::to_string(n));
  for (size_t i = 0; i < n; ++i)
    if (!finite(geometry.unit_vertices[i]))
      return InvalidArgument("positional vertex " + std::to_string(i) + " is not finite");

  FieldRenderer r;
  r.source_ = source;
  r.field_from_world_ = glm::inverse(m);
  r.field_positions_.resize(n);
  r.world_positions_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 q = geometry.centre + geometry.radius * geometry.unit_vertices[i];
    r.field_positions_[i] = q;
    r.world_positions_[i] = glm::vec3(glm::dvec3(m * glm::dvec4(q, 1.0)));
  }
  r.world_centre_ = glm::dvec3(m * glm::dvec4(geometry.centre, 1.0));
  // The sphere's image is an ellipsoid whose largest semi-axis is the largest singular value
  // of the linear part (the Frobenius norm, sqrt(3) too large for a rotation, would make the
  // default camera frame the field at 58 % of its size).
  r.world_radius_ = geometry.radius * largest_singular_value(linear);
  r.colours_.assign(n * 4, 0);
  r.stamp_.assign(n, 0);
  r.front_indices_.reserve(geometry.triangles.size() * 3);
  r.selected_.reserve(n);
  r.geometry_ = std::move(geometry);
  return r;
}

StatusOr<FieldFrameStats> FieldRenderer::prepare(const Camera& camera, ColourFilter filter) {
  if (std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  FieldFrameStats stats;
  const auto t0 = Clock::now();
  const Camera::Frame frame = camera.frame();
  const bool parallel = camera.projection == Projection::kParallel;
  const glm::dvec3 eye = glm::dvec3(field_from_world_ * glm::dvec4(frame.eye, 1.0));
  const glm::dvec3 centre = geometry_.centre;
  if (glm::length(eye - centre) <= geometry_.radius)
    return InvalidArgument("the camera is inside the field's bounding sphere; a spherical light "
                           "field describes only views from outside it");
  const glm::dvec3 forward = glm::normalize(glm::dvec3(field_from_world_ * glm::dvec4(frame.forward, 0.0)));
  if (!finite(forward)) return InvalidArgument("view direction degenerates in field space");

  // Facing in field space, where the sphere is a sphere and its triangles wind
  // counter-clockwise seen from outside. An affine map preserves which side of a triangle's
  // plane the eye is on, so this is the visible half in the world too; a mirroring transform
  // only reverses the window-space winding, which is why GL culling is not used for the field.
  ++frame_;
  if (frame_ == 0) {  // stamps wrapped: start again from a clean slate
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    frame_ = 1;
  }
  front_indices_.clear();
  selected_.clear();
  for (const auto& tri : geometry_.triangles) {
    const glm::dvec3& a = field_positions_[tri[0]];
    const glm::dvec3 normal = glm::cross(field_positions_[tri[1]] - a, field_positions_[tri[2]] - a);
    const double facing = parallel ? glm::dot(normal, forward) : glm::dot(normal, a - eye);
    if (!(facing < 0.0)) continue;
    for (uint32_t v : tri) {
      front_indices_.push_back(v);
      stamp_[v] = frame_;
    }
  }
  // Ascending vertex order keeps the source's accesses in the file's coherent order.
  for (uint32_t v = 0; v < uint32_t(stamp_.size()); ++v)
    if (stamp_[v] == frame_) selected_.push_back(v);
  if (gpu_) {
    gpu_parallel_ = parallel;
    gpu_eye_ = eye;
    gpu_forward_ = forward;
    gpu_filter_ = filter;
    stats.cull_seconds = seconds_since(t0);
    stats.front_triangles = int64_t(front_indices_.size() / 3);
    stats.looked_up_vertices = int64_t(selected_.size());
    return stats;
  }
  looked_up_.resize(selected_.size() * 4);
  if (!parallel) {
    directions_.resize(selected_.size());
    for (size_t i = 0; i < selected_.size(); ++i)
      directions_[i] = glm::normalize(field_positions_[selected_[i]] - eye);
  }
  stats.cull_seconds = seconds_since(t0);

  const auto t1 = Clock::now();
  if (!selected_.empty()) {
    if (parallel)
      SLF_RETURN_IF_ERROR(source_->colours_for_direction(forward, selected_, filter, looked_up_));
    else
      SLF_RETURN_IF_ERROR(source_->colours_for_directions(directions_, selected_, filter, looked_up_));
  }
  const bool alpha = source_->has_alpha();
  for (size_t i = 0; i < selected_.size(); ++i) {
    const uint8_t* in = &looked_up_[i * 4];
    uint8_t* out = &colours_[size_t(selected_[i]) * 4];
    if (alpha) {
      out[0] = premultiply(in[0], in[3]);
      out[1] = premultiply(in[1], in[3]);
      out[2] = premultiply(in[2], in[3]);
      out[3] = in[3];
    } else {
      out[0] = in[0];
      out[1] = in[1];
      out[2] = in[2];
      out[3] = 255;
    }
  }
  stats.lookup_seconds = seconds_since(t1);
  stats.front_triangles = int64_t(front_indices_.size() / 3);
  stats.looked_up_vertices = int64_t(selected_.size());
  return stats;
}

Status FieldRenderer::draw(RenderBackend& backend) const {
  DrawOptions options;
  options.cull_back_faces = false;  // prepare() already kept only the front-facing triangles
  options.compositing = source_->has_alpha() ? Compositing::kPremultipliedOver : Compositing::kOpaque;
  if (gpu_) {
    SLF_RETURN_IF_ERROR(gpu_->decode(selected_, gpu_parallel_, gpu_eye_, gpu_forward_, gpu_filter_));
    return backend.draw_coloured_mesh({world_positions_, front_indices_, {}, gpu_->colour_buffer()}, options);
  }
  return backend.draw_coloured_mesh({world_positions_, front_indices_, colours_}, options);
}

}  // namespace slf
