// RenderBackend on OSMesa: a legacy compatibility context rendering into our own buffer.
// libOSMesa exports every gl* entry point itself; libGL must never be linked beside it
// (glGetString then returns NULL and nothing renders). See /work/shared/notes.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <cstring>
#include <string>

#include <glm/gtc/type_ptr.hpp>

#include "viewer/render_backend.h"

namespace slf {
namespace {

std::string gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "GL error " + std::to_string(e);
  }
}

Status check_gl(const char* what) {
  GLenum e = glGetError();
  if (e == GL_NO_ERROR) return Status::Ok();
  // Drain the queue so a later call does not report this error again.
  while (glGetError() != GL_NO_ERROR) {
  }
  return Internal(std::string("OpenGL: ") + what + ": " + gl_error_name(e));
}

class OsMesaBackend final : public RenderBackend {
 public:
  explicit OsMesaBackend(OSMesaContext context) : context_(context) {}
  ~OsMesaBackend() override { OSMesaDestroyContext(context_); }
  OsMesaBackend(const OsMesaBackend&) = delete;
  OsMesaBackend& operator=(const OsMesaBackend&) = delete;

  // The first MakeCurrent of a process pays for the LLVM JIT; doing it here keeps it out of
  // the first frame's timing.
  Status warm_up() {
    FrameSetup setup;
    setup.width = 1;
    setup.height = 1;
    SLF_RETURN_IF_ERROR(begin_frame(setup));
    // llvmpipe compiles a pipeline per state combination on first use: draw once with each
    // compositing mode so that cost is not charged to the first real frame.
    const glm::vec3 positions[3] = {{-1.f, -1.f, 0.f}, {1.f, -1.f, 0.f}, {0.f, 1.f, 0.f}};
    const uint32_t indices[3] = {0, 1, 2};
    const uint8_t rgba[12] = {255, 0, 0, 128, 0, 255, 0, 128, 0, 0, 255, 128};
    for (Compositing c : {Compositing::kOpaque, Compositing::kPremultipliedOver})
      for (bool cull : {false, true})
        SLF_RETURN_IF_ERROR(draw_coloured_mesh({positions, indices, rgba}, {cull, c}));
    SLF_RETURN_IF_ERROR(finish());
    const GLubyte* renderer = glGetString(GL_RENDERER);
    const GLubyte* version = glGetString(GL_VERSION);
    if (renderer == nullptr || version == nullptr)
      return Internal("OSMesa: glGetString returned NULL (is libGL linked beside libOSMesa?)");
    description_ = std::string("OSMesa: ") + reinterpret_cast<const char*>(renderer) + ", " +
                   reinterpret_cast<const char*>(version);
    return Status::Ok();
  }

  Status begin_frame(const FrameSetup& setup) override {
    if (setup.width < 1 || setup.height < 1 || setup.width > kMaxFrameSide ||
        setup.height > kMaxFrameSide)
      return InvalidArgument("frame size " + std::to_string(setup.width) + "x" +
                             std::to_string(setup.height) + " outside 1.." +
                             std::to_string(kMaxFrameSide));
    if (setup.width != width_ || setup.height != height_ || !current()) {
      buffer_.assign(size_t(setup.width) * size_t(setup.height) * 4, 0);
      if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, setup.width,
                             setup.height))
        return Internal("OSMesaMakeCurrent failed for " + std::to_string(setup.width) + "x" +
                        std::to_string(setup.height));
      width_ = setup.width;
      height_ = setup.height;
      set_fixed_state();
    }
    glViewport(0, 0, width_, height_);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(glm::value_ptr(setup.projection));
    glMatrixMode(GL_MODELVIEW);
    glLoadMatrixd(glm::value_ptr(setup.view));
    glClearColor(setup.background[0], setup.background[1], setup.background[2],
                 setup.background[3]);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    return check_gl("begin_frame");
  }

  Status draw_coloured_mesh(const ColouredMeshView& mesh, const DrawOptions& options) override {
    if (!current()) return Internal("draw_coloured_mesh before begin_frame");
    if (mesh.indices.size() % 3 != 0)
      return InvalidArgument("index count " + std::to_string(mesh.indices.size()) +
                             " is not a multiple of 3");
    if (mesh.rgba_buffer == 0 && mesh.rgba.size() != mesh.positions.size() * 4)
      return InvalidArgument("colour bytes " + std::to_string(mesh.rgba.size()) + " != 4 * " +
                             std::to_string(mesh.positions.size()) + " vertices");
    if (mesh.positions.size() > size_t(INT32_MAX))
      return LimitExceeded("more than 2^31-1 vertices in one draw");
    const size_t n = mesh.positions.size();
    for (size_t i = 0; i < mesh.indices.size(); ++i)
      if (mesh.indices[i] >= n)
        return InvalidArgument("index " + std::to_string(i) + " is " +
                               std::to_string(mesh.indices[i]) + ", past " +
                               std::to_string(n) + " vertices");
    if (mesh.indices.empty()) return Status::Ok();

    if (options.cull_back_faces) {
      glEnable(GL_CULL_FACE);
      glCullFace(GL_BACK);
    } else {
      glDisable(GL_CULL_FACE);
    }
    const bool blend = options.compositing == Compositing::kPremultipliedOver;
    if (blend) {
      glEnable(GL_BLEND);
      glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
      glEnable(GL_ALPHA_TEST);
      glAlphaFunc(GL_GREATER, 0.0f);
    } else {
      glDisable(GL_BLEND);
      glDisable(GL_ALPHA_TEST);
    }
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_COLOR_ARRAY);
    glVertexPointer(3, GL_FLOAT, sizeof(glm::vec3), mesh.positions.data());
    // Opaque meshes take three components so the frame's alpha becomes exactly 1.
    if (mesh.rgba_buffer != 0) {
      glBindBuffer(GL_ARRAY_BUFFER, mesh.rgba_buffer);
      glColorPointer(blend ? 4 : 3, GL_UNSIGNED_BYTE, 4, nullptr);
      glBindBuffer(GL_ARRAY_BUFFER, 0);
    } else {
      glColorPointer(blend ? 4 : 3, GL_UNSIGNED_BYTE, 4, mesh.rgba.data());
    }
    glDrawElements(GL_TRIANGLES, GLsizei(mesh.indices.size()), GL_UNSIGNED_INT,
                   mesh.indices.data());
    glDisableClientState(GL_COLOR_ARRAY);
    glDisableClientState(GL_VERTEX_ARRAY);
    return check_gl("draw_coloured_mesh");
  }

  Status make_current() override {
    if (current()) return Status::Ok();
    if (width_ == 0) {
      FrameSetup setup;
      setup.width = 1;
      setup.height = 1;
      return begin_frame(setup);
    }
    if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
      return Internal("OSMesaMakeCurrent failed");
    return Status::Ok();
  }

  Status finish() override {
    if (!current()) return Internal("finish before begin_frame");
    glFinish();
    return check_gl("glFinish");
  }

  StatusOr<RgbaImage> read_rgba() override {
    if (width_ == 0) return Internal("read_rgba before any frame");
    RgbaImage image;
    image.width = width_;
    image.height = height_;
    image.rgba.resize(buffer_.size());
    const size_t row = size_t(width_) * 4;
    // OSMesa's buffer holds the bottom row first.
    for (int y = 0; y < height_; ++y)
      std::memcpy(image.rgba.data() + size_t(y) * row,
                  buffer_.data() + size_t(height_ - 1 - y) * row, row);
    return image;
  }

  std::string description() const override { return description_; }

 private:
  bool current() const { return OSMesaGetCurrentContext() == context_ && width_ > 0; }

  void set_fixed_state() {
    glShadeModel(GL_SMOOTH);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_LIGHTING);
    glDisable(GL_DITHER);
    glFrontFace(GL_CCW);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
  }

  OSMesaContext context_;
  std::vector<uint8_t> buffer_;
  int width_ = 0;
  int height_ = 0;
  std::string description_;
};

}  // namespace

StatusOr<std::unique_ptr<RenderBackend>> make_osmesa_backend() {
  const int attributes[] = {OSMESA_FORMAT,      OSMESA_RGBA, OSMESA_DEPTH_BITS, 24,
                            OSMESA_STENCIL_BITS, 0,          OSMESA_ACCUM_BITS, 0,
                            OSMESA_PROFILE,     OSMESA_COMPAT_PROFILE,          0};
  OSMesaContext context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (context == nullptr) return Unsupported("OSMesa: cannot create a compatibility context");
  auto backend = std::make_unique<OsMesaBackend>(context);
  SLF_RETURN_IF_ERROR(backend->warm_up());
  return std::unique_ptr<RenderBackend>(std::move(backend));
}

}  // namespace slf
