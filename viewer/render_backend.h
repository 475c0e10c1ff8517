// The few things the viewer asks of a rasteriser: clear a frame, draw smooth-shaded triangles
// with per-vertex colours under a shared depth buffer, wait for the GPU, read the pixels.
// OSMesa (offscreen, llvmpipe) implements it; an EGL or windowed backend can be added
// without touching the field renderer. See spec/viewer.md.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "format/core/status.h"

namespace slf {

// Largest frame a backend accepts on either side (OSMesa's own limit is 16384 here).
constexpr int kMaxFrameSide = 16384;

struct FrameSetup {
  int width = 0;
  int height = 0;
  // OpenGL conventions: view maps world to eye space (camera looks down -z), projection maps
  // eye space to clip space. Window row 0 is the BOTTOM row; read_rgba flips it.
  glm::dmat4 view{1.0};
  glm::dmat4 projection{1.0};
  // Premultiplied RGBA in [0, 1] the frame is cleared to.
  std::array<float, 4> background{0.f, 0.f, 0.f, 1.f};
};

// How a mesh's fragments combine with what is already in the frame.
enum class Compositing {
  kOpaque,  // colour replaces, alpha ignored (written as 1)
  // Colours are premultiplied by alpha; "over" blending (ONE, ONE_MINUS_SRC_ALPHA), and
  // fragments with alpha 0 are discarded so they leave neither colour nor depth behind.
  kPremultipliedOver,
};

struct DrawOptions {
  bool cull_back_faces = false;  // counter-clockwise triangles (in window space) are the front
  Compositing compositing = Compositing::kOpaque;
};

// Triangles in world space with one RGBA8 colour per vertex, smooth-shaded.
struct ColouredMeshView {
  std::span<const glm::vec3> positions;
  std::span<const uint32_t> indices;  // 3 per triangle, each < positions.size()
  std::span<const uint8_t> rgba;      // 4 per vertex
  // Non-zero: a GL buffer object of the backend's context holding the 4 bytes per vertex
  // instead of `rgba` (GPU decoding writes it; viewer/gpu_decoder.h).
  uint32_t rgba_buffer = 0;
};

// An RGBA8 picture, row 0 at the top, premultiplied alpha (what the frame buffer holds).
struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4
};

class RenderBackend {
 public:
  virtual ~RenderBackend() = default;
  // Makes the backend's context current, (re)sizes the frame if needed, sets the matrices
  // and clears colour and depth.
  virtual Status begin_frame(const FrameSetup& setup) = 0;
  // Index and colour counts are checked; a mismatch is kInvalidArgument and nothing is drawn.
  virtual Status draw_coloured_mesh(const ColouredMeshView& mesh, const DrawOptions& options) = 0;
  // Blocks until every command issued since begin_frame has completed (glFinish).
  virtual Status finish() = 0;
  // The finished frame, top row first.
  virtual StatusOr<RgbaImage> read_rgba() = 0;
  // Makes the backend's GL context current (for code that issues GL calls of its own, such
  // as GPU decoding) without starting a frame.
  virtual Status make_current() = 0;
  // "OSMesa: <GL_RENDERER>, <GL_VERSION>".
  virtual std::string description() const = 0;
};

// Offscreen OpenGL compatibility context through OSMesa (24-bit depth, RGBA8 colour).
StatusOr<std::unique_ptr<RenderBackend>> make_osmesa_backend();

}  // namespace slf
