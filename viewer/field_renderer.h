// Object-space rendering of a spherical light field (paper section 2.3): the positional
// sphere's front-facing triangles are drawn smooth-shaded, each vertex coloured with the
// field's sample along its projection direction. See spec/viewer.md.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/rays/camera.h"
#include "viewer/render_backend.h"

namespace slf {

enum class ColourFilter : uint8_t {
  kNearest,       // the directional sample whose cell holds the direction
  kInterpolated,  // weighted over the neighbouring directional samples (DirectionalSphere::stencil)
  kLinear = kInterpolated,  // the old name (slf 1.0), kept for one release: the reader's Filter says kInterpolated
};

// The cells (and weights) `filter` reads for `direction`: one cell with weight 1 for
// kNearest, DirectionalSphere::stencil for kLinear. For in-memory colour sources.
CellStencil stencil_for(const DirectionalSphere& sphere, const glm::dvec3& direction, ColourFilter filter);

// Where vertex colours come from: the reader (viewer/reader_colour_source.h), or an
// in-memory source in tests. Directions are unit vectors in FIELD space (before the field's
// world transform): the direction a viewing ray travels through the vertex. Output is
// straight (not premultiplied) RGBA8, 4 bytes per entry of `vertices`, in that order.
// Calls come from one thread at a time; a source may keep per-vertex decoding state
// (incremental decoding cursors) between calls and parallelise inside a call.
class VertexColourSource {
 public:
  virtual ~VertexColourSource() = default;
  virtual int64_t vertex_count() const = 0;
  // True if alpha carries coverage (an RGBA field); otherwise alpha is always 255.
  virtual bool has_alpha() const = 0;
  // Parallel projection: one direction for every listed vertex.
  virtual Status colours_for_direction(const glm::dvec3& direction,
                                       std::span<const uint32_t> vertices, ColourFilter filter,
                                       std::span<uint8_t> rgba_out) = 0;
  // Perspective projection: directions[i] for vertices[i].
  virtual Status colours_for_directions(std::span<const glm::dvec3> directions,
                                        std::span<const uint32_t> vertices, ColourFilter filter,
                                        std::span<uint8_t> rgba_out) = 0;
};

// The positional sphere placed in the world: world = world_from_field * (centre + radius * u)
// for each unit vertex u.
struct FieldGeometry {
  std::vector<glm::dvec3> unit_vertices;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside
  glm::dvec3 centre{0.0};
  double radius = 1.0;
  glm::dmat4 world_from_field{1.0};  // affine
};

struct FieldFrameStats {
  double cull_seconds = 0;    // CPU: triangle facing, vertex selection, directions
  double lookup_seconds = 0;  // CPU: the colour source
  int64_t front_triangles = 0;
  int64_t looked_up_vertices = 0;
};

class GpuFieldDecoder;

class FieldRenderer {
 public:
  // `source` must outlive the renderer and have geometry.unit_vertices.size() vertices.
  static StatusOr<FieldRenderer> Create(FieldGeometry geometry, VertexColourSource* source);

  // CPU half of a frame: culls back-facing triangles, finds the projection direction of every
  // vertex of a front-facing triangle and fetches its colour. The camera's eye must lie
  // outside the bounding sphere (the field only describes rays entering it from outside).
  StatusOr<FieldFrameStats> prepare(const Camera& camera, ColourFilter filter);
  // GL half: draws the triangles prepared last (premultiplied "over" if the source has alpha).
  // With a GPU decoder the colours are decoded here, in the backend's context, first.
  Status draw(RenderBackend& backend) const;

  // GPU decoding (viewer/gpu_decoder.h; null: the CPU path). prepare() then culls and lists
  // the vertices but looks nothing up (lookup_seconds 0); draw() runs the decoder. The
  // decoder must outlive its use here and match the source's field; vertex_colours() is not
  // updated.
  void set_gpu_decoder(GpuFieldDecoder* decoder) { gpu_ = decoder; }
  std::span<const glm::dvec3> field_positions() const { return field_positions_; }

  // World-space bounding sphere of the positional sphere (for depth range).
  glm::dvec3 world_centre() const { return world_centre_; }
  double world_radius() const { return world_radius_; }
  // Colours of the last prepared frame (premultiplied RGBA8 per vertex); vertices outside the
  // last front set hold stale values.
  std::span<const uint8_t> vertex_colours() const { return colours_; }
  std::span<const uint32_t> front_indices() const { return front_indices_; }

 private:
  FieldRenderer() = default;
  FieldGeometry geometry_;
  VertexColourSource* source_ = nullptr;
  glm::dmat4 field_from_world_{1.0};
  std::vector<glm::vec3> world_positions_;
  std::vector<glm::dvec3> field_positions_;  // centre + radius * u
  glm::dvec3 world_centre_{0.0};
  double world_radius_ = 0;
  std::vector<uint8_t> colours_;        // 4 per vertex, premultiplied
  std::vector<uint32_t> front_indices_;  // 3 per front-facing triangle
  std::vector<uint32_t> selected_;       // vertices to look up this frame, ascending
  std::vector<uint32_t> stamp_;          // frame number that last selected each vertex
  std::vector<glm::dvec3> directions_;   // per selected vertex (perspective)
  std::vector<uint8_t> looked_up_;       // 4 per selected vertex
  uint32_t frame_ = 0;
  GpuFieldDecoder* gpu_ = nullptr;
  // What the GPU decoder needs of the last prepared frame.
  bool gpu_parallel_ = false;
  glm::dvec3 gpu_eye_{0.0}, gpu_forward_{0.0, 0.0, 1.0};
  ColourFilter gpu_filter_ = ColourFilter::kNearest;
};

}  // namespace slf
