// Depth-corrected rendering on the GPU (spec/viewer.md section 8.3): DepthCorrectedRenderer's
// per-pixel work in a compute shader, one invocation per pixel, reading the field through GPU
// decoding's buffers (viewer/gpu_decoder.h) and the proxy, the positional mesh and the ray
// selection's candidate cells from buffers uploaded once. The picture is the CPU renderer's
// within a stated tolerance (GLSL has no double acos and fuses where it likes; the tests
// measure it), not bit for bit.
#pragma once

#include <cstdint>
#include <memory>

#include "format/core/status.h"
#include "format/rays/camera.h"
#include "slf/field.h"
#include "slf/mesh_intersector.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/gpu_decoder.h"
#include "viewer/render_backend.h"

namespace slf {

class GpuDepthCorrectedRenderer {
 public:
  // `field` and `proxy` must outlive the renderer. proxy null: every pixel the plain per-pixel
  // lookup. Uploads the field (GpuFieldDecoder::Create: every unit checked first), the
  // positional mesh's locator tables and neighbours, the proxy's hierarchy and, for the ray
  // selection, every directional cell's candidate cells. Unsupported where the context has no
  // compute shaders or double precision, or the directional map is not octahedral.
  static StatusOr<std::unique_ptr<GpuDepthCorrectedRenderer>> Create(RenderBackend& backend, const Field& field,
                                                                      const MeshIntersector* proxy);
  ~GpuDepthCorrectedRenderer();
  GpuDepthCorrectedRenderer(const GpuDepthCorrectedRenderer&) = delete;
  GpuDepthCorrectedRenderer& operator=(const GpuDepthCorrectedRenderer&) = delete;

  // As DepthCorrectedRenderer::render (same options; `reference` changes nothing here: the
  // walks always run to the end), the frame read back from the GPU.
  StatusOr<RgbaImage> render(const Camera& camera, const DepthCorrectOptions& options,
                             DepthCorrectStats* stats = nullptr);
  uint64_t uploaded_bytes() const { return uploaded_bytes_; }

 private:
  GpuDepthCorrectedRenderer() = default;
  RenderBackend* backend_ = nullptr;
  const Field* field_ = nullptr;
  const MeshIntersector* proxy_ = nullptr;
  std::unique_ptr<GpuFieldDecoder> decoder_;
  ProxyTrust trust_;
  uint32_t program_ = 0;
  // Params, unit vertices, locator, nodes, leaves, ring, candidates, centres, pixels,
  // counters: bindings 3..12.
  uint32_t buffers_[10] = {};
  size_t pixel_capacity_ = 0;
  uint32_t triangles_ = 0;
  int grid_level_ = 0;
  uint32_t max_steps_ = 0;
  uint64_t uploaded_bytes_ = 0;
  uint64_t max_block_ = 0;  // GL_MAX_SHADER_STORAGE_BLOCK_SIZE
};

}  // namespace slf
