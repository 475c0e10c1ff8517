// GPU decoding (spec/viewer.md section 11): the field's coded units, index, colour tables and
// the positional sphere's field-space vertices live in GL shader storage buffers; per frame a
// compute shader reconstructs every listed (front-facing) vertex's colour for the frame's
// directions, nearest or interpolated, into a colour buffer the draw call reads directly. The
// CPU culls and lists vertices, as for the CPU path, but looks nothing up.
//
// Needs GL 4.3 compute shaders with double precision (llvmpipe has both) and the octahedral
// directional map (GLSL has no double-precision atan2 for the equal-area map).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "format/core/status.h"
#include "slf/field.h"
#include "viewer/field_renderer.h"
#include "viewer/render_backend.h"

namespace slf {

// Largest total the decoder uploads (units + tables + positions), a bound on GPU memory.
constexpr uint64_t kMaxGpuFieldBytes = uint64_t(1) << 30;

// Compiles gpu_shader::kVersion + kDecodeLibrary + main_part into a compute program in the
// current context; `what` starts the error message. Unsupported when the context has no
// compute shaders or double precision.
StatusOr<uint32_t> compile_decoding_program(const char* main_part, const std::string& what);
// Ok, or the GL error queue's first error (the queue drained) as kInternal, "OpenGL (who): what".
Status gl_error_status(const char* who, const char* what);

class GpuFieldDecoder {
 public:
  // Every unit is checked by the reader (check_unit) before its bytes are uploaded. The
  // backend's context is made current. field_positions: the field-space vertices
  // (FieldRenderer::field_positions()), one per vertex of `field`; empty: the units alone,
  // for another program's use_with_field (decode and read_colours are then kInvalidArgument).
  static StatusOr<std::unique_ptr<GpuFieldDecoder>> Create(RenderBackend& backend, const Field& field,
                                                           std::span<const glm::dvec3> field_positions);
  ~GpuFieldDecoder();
  GpuFieldDecoder(const GpuFieldDecoder&) = delete;
  GpuFieldDecoder& operator=(const GpuFieldDecoder&) = delete;

  // Decodes `vertices` (each < vertex_count) into colour_buffer(): premultiplied RGBA8 at
  // vertex v's 4 bytes, exactly what FieldRenderer::prepare computes on the CPU for nearest.
  // parallel: one direction `forward` (field space, unit length); else each vertex's
  // normalize(q - eye). Runs in the backend's current context.
  Status decode(std::span<const uint32_t> vertices, bool parallel, const glm::dvec3& eye,
                const glm::dvec3& forward, ColourFilter filter);
  // Level of detail m (slf/lod.h): 0..min(3, L); the same samples FieldLevelOfDetail reads.
  Status set_level_of_detail(int coarsening);
  int level_of_detail() const { return coarsening_; }
  // The GL buffer object (4 bytes per vertex) for ColouredMeshView::rgba_buffer.
  uint32_t colour_buffer() const { return buffers_[5]; }
  int64_t vertex_count() const { return vertex_count_; }
  bool has_alpha() const { return channels_ == 4; }
  uint64_t uploaded_bytes() const { return uploaded_bytes_; }
  // Binds the unit buffers (bindings 0-2), makes `program` current and sets the decoding
  // library's uniforms: for another program built on gpu_shader::kDecodeLibrary (depth-
  // corrected rendering). Runs in the backend's current context.
  void use_with_field(uint32_t program) const;
  // The colour buffer read back (tests).
  StatusOr<std::vector<uint8_t>> read_colours() const;

 private:
  GpuFieldDecoder() = default;
  RenderBackend* backend_ = nullptr;
  uint32_t program_ = 0;
  uint32_t buffers_[7] = {0, 0, 0, 0, 0, 0, 0};  // bindings 0..6 of the shader
  size_t list_capacity_ = 0;
  int64_t vertex_count_ = 0;
  bool units_only_ = false;
  int channels_ = 3;
  int level_ = 0;
  int coarsening_ = 0;
  int vq_ = 0;
  int alpha_mode_ = 0;
  uint64_t uploaded_bytes_ = 0;
};

}  // namespace slf
