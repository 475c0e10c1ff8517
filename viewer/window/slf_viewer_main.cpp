// slf-viewer: an interactive window onto a field (spec/viewer.md section 12).
//
// Frames are rendered by the offscreen viewer itself (OSMesa, viewer/hybrid_view.h) and shown
// in a GLFW window created WITHOUT a GL context (GLFW_NO_API), through X11's XPutImage. So no
// libGL is ever loaded beside libOSMesa (see /work/shared/notes/dependencies.md: the two in
// one process render nothing), and the window shows exactly the offscreen viewer's pixels. It
// is a separate executable so that `slf` itself never links GLFW or X11.
//
// Input: left drag orbits (0.4 degrees per pixel), the wheel zooms (x 1.1 per notch), keys:
// N nearest/interpolated, P parallel/perspective, M meshes on/off, L / K level of detail up/down,
// G GPU decoding on/off, S screenshot, R reset, Q or Esc quit. A status line under the picture
// (and the window title) gives the frame time split into lookup and drawing. --script FILE
// replays the same events from a command file (the test hook).
//
// Coarse frame first (spec/viewer.md section 12): while the field is not all loaded, each new
// view is drawn at once from the LL3 averages (level of detail 3, whose reads check only the
// LL3 part of each unit); a background thread then completes the checks of the units that
// frame touched, and the window swaps to the full frame of the level asked for. Between views
// the thread loads and checks the rest of the field, after which every view is drawn at full
// detail straight away. The status line says which frame it shows.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "format/mesh/mesh.h"
#include "format/rays/camera.h"
#include "slf/advanced.h"
#include "viewer/gpu_decoder.h"
#include "viewer/hybrid_view.h"
#include "viewer/loaded_field.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"
#include "viewer/view_camera.h"

// After slf's headers: Xlib #defines Status (and other common words).
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#define GLFW_EXPOSE_NATIVE_X11
#include <GLFW/glfw3native.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>
#undef Status

namespace slf {
namespace {

constexpr int kStatusHeight = 18;  // pixels under the picture for the status line
constexpr double kDegreesPerPixel = 0.4;
constexpr double kZoomPerNotch = 1.1;

struct Args {
  std::string input;
  bool demo = false;
  std::string size = "512x512";
  double azimuth = 30, elevation = 20, fov = 40, distance = 0;
  bool parallel = false;
  std::string filter = "nearest";
  std::vector<std::string> meshes;
  int lod = 0;
  bool gpu = false;
  std::string script;
  std::string screenshot_prefix = "slf-viewer-shot";
  int threads = 0;
  bool coarse_first = true;
};

double ms_since(std::chrono::steady_clock::time_point t) {
  return 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

class Viewer {
 public:
  Status open(const Args& a) {
    opened_ = std::chrono::steady_clock::now();
    args_ = a;
    int w = 0, h = 0;
    char x = 0;
    if (std::sscanf(a.size.c_str(), "%d%c%d", &w, &x, &h) != 3 || w < 16 || h < 16 || w > 4096 || h > 4096)
      return InvalidArgument("--size: expected WxH with 16 <= W, H <= 4096");
    if (a.demo == !a.input.empty()) return InvalidArgument("give a FILE.slf or --demo (one of them)");
    // "linear" is the old spelling (slf 1.0) of interpolated, as in `slf view --filter`.
    if (a.filter != "nearest" && a.filter != "interpolated" && a.filter != "linear")
      return InvalidArgument("--filter: nearest or interpolated");
    if (a.demo) {
      SLF_ASSIGN_OR_RETURN(LoadedField f, make_demo_field(PositionalBase::kOctahedron, 5, 4, a.threads));
      field_ = std::make_unique<LoadedField>(std::move(f));
    } else {
      SLF_ASSIGN_OR_RETURN(LoadedField f, open_field(a.input, {.threads = a.threads, .open = {}}));
      field_ = std::make_unique<LoadedField>(std::move(f));
    }
    reader_ = dynamic_cast<ReaderColourSource*>(field_->source.get());
    SLF_ASSIGN_OR_RETURN(FieldRenderer r, FieldRenderer::Create(field_->geometry, field_->source.get()));
    renderer_ = std::make_unique<FieldRenderer>(std::move(r));
    for (const std::string& path : a.meshes) {
      SLF_ASSIGN_OR_RETURN(Mesh mesh, read_mesh(path));
      SLF_ASSIGN_OR_RETURN(ShadedMesh shaded, shade_mesh(mesh, glm::dmat4(1.0), MeshShading{}));
      meshes_.push_back(std::move(shaded));
    }
    const double field_ms = ms_since(opened_);
    SLF_ASSIGN_OR_RETURN(backend_, make_osmesa_backend());
    filter_ = a.filter == "nearest" ? ColourFilter::kNearest : ColourFilter::kInterpolated;
    camera_.width = w;
    camera_.height = h;
    reset_camera(a.parallel);
    if (a.lod) SLF_RETURN_IF_ERROR(set_lod(a.lod));
    if (a.gpu) SLF_RETURN_IF_ERROR(set_gpu(true));
    // Coarse first: only for a file, and only where the level asked for is finer.
    progressive_ = a.coarse_first && reader_ && lod_ < reader_->max_level_of_detail();
    rebuild_view();
    SLF_RETURN_IF_ERROR(open_window());
    const double window_ms = ms_since(opened_);
    SLF_RETURN_IF_ERROR(render());
    std::printf("first frame (%s, LOD %d) shown %.1f ms after opening (field and meshes read %.1f ms, "
                "window %.1f ms, frame: lookup %.1f ms + drawing %.1f ms)\n",
                coarse_ ? "coarse" : "full", reader_ ? reader_->level_of_detail() : 0, ms_since(opened_), field_ms,
                window_ms - field_ms, 1e3 * last_.cpu_seconds(), 1e3 * last_.draw_seconds);
    std::fflush(stdout);
    if (progressive_) start_warming();
    return Status::Ok();
  }

  // The background thread. First, on each request (a coarse frame just shown), it completes
  // the whole check of the units that frame touched (advanced::complete_coarse_checks: only their
  // LL3 parts were checked), which is all the full frame of the same view needs: the LL3 cell
  // and the full-detail cell of a direction lie in the same unit. Between requests it loads
  // and checks the rest of the field, unit by unit in index order, so that once it is through,
  // every view is drawn at full detail straight away. Lookups go on beside it (the reader is
  // thread-safe); it never touches the renderer.
  void start_warming() {
    const Field* field = &reader_->field();
    warm_ = std::thread([this, field] {
      const uint64_t n = field->unit_count();
      uint64_t handled = 0, next = 0;
      for (;;) {
        uint64_t gen = 0;
        {
          std::unique_lock lock(warm_mutex_);
          warm_wake_.wait(lock, [&] { return warm_stop_ || requested_ > handled || next < n; });
          if (warm_stop_) return;
          gen = requested_;
        }
        if (gen > handled) {
          auto done = advanced::complete_coarse_checks(*field);
          std::lock_guard lock(warm_mutex_);
          if (!done.ok() && warm_status_.ok()) warm_status_ = done.status();
          completed_ = handled = gen;
          warm_done_.notify_all();
          continue;
        }
        for (const uint64_t end = std::min(n, next + 64); next < end; ++next)
          if (auto v = advanced::unit_view(*field, next); !v.ok()) {
            std::lock_guard lock(warm_mutex_);
            if (warm_status_.ok()) warm_status_ = v.status();
            next = n;
            break;
          }
        warmed_.store(next, std::memory_order_relaxed);
        if (next == n) all_warm_.store(true, std::memory_order_release);
      }
    });
  }

  // A frame of the current view: coarse first (and a request to the background thread) while
  // the field is not all loaded, else at the level asked for.
  Status render() {
    const bool coarse = progressive_ && !gpu_ && !all_warm_.load(std::memory_order_acquire);
    SLF_RETURN_IF_ERROR(reader_ ? reader_->set_level_of_detail(coarse ? reader_->max_level_of_detail() : lod_)
                                : Status::Ok());
    coarse_ = coarse;
    SLF_RETURN_IF_ERROR(render_and_show());
    if (coarse && warm_.joinable()) {
      {
        std::lock_guard lock(warm_mutex_);
        view_request_ = ++requested_;
      }
      warm_wake_.notify_one();
    } else if (coarse) {
      view_request_ = requested_ = 1;  // the first frame: the thread starts with this request
    }
    return Status::Ok();
  }

  // Swaps the coarse frame for the full one once the background thread has done what the
  // view needs (wait: until then).
  Status poll_full(bool wait) {
    if (!coarse_) return Status::Ok();
    Status failed;
    {
      std::unique_lock lock(warm_mutex_);
      if (wait) warm_done_.wait(lock, [&] { return completed_ >= view_request_; });
      else if (completed_ < view_request_) return Status::Ok();
      failed = warm_status_;
    }
    coarse_ = false;
    if (!failed.ok()) {
      // Full detail cannot be had: stay at the coarse level from now on and say why.
      progressive_ = false;
      lod_ = reader_->level_of_detail();
      message_ = "full detail failed: " + failed.message();
      std::printf("full detail failed %.1f ms after opening: %s\n", ms_since(opened_), failed.to_string().c_str());
      std::fflush(stdout);
      dirty_ = true;
      return Status::Ok();
    }
    SLF_RETURN_IF_ERROR(reader_->set_level_of_detail(lod_));
    SLF_RETURN_IF_ERROR(render_and_show());
    std::printf("full frame (LOD %d) shown %.1f ms after opening (frame: lookup %.1f ms + drawing %.1f ms)\n", lod_,
                ms_since(opened_), 1e3 * last_.cpu_seconds(), 1e3 * last_.draw_seconds);
    std::fflush(stdout);
    return Status::Ok();
  }

  // The same default camera as `slf view` (fit_view), then the given angles.
  void reset_camera(bool parallel) {
    camera_.projection = parallel ? Projection::kParallel : Projection::kPerspective;
    camera_.azimuth_deg = args_.azimuth;
    camera_.elevation_deg = args_.elevation;
    camera_.fov_y_deg = args_.fov;
    fit_view(camera_, BoundingSphere{renderer_->world_centre(), renderer_->world_radius()});
    if (args_.distance > 0) camera_.distance = args_.distance;
  }

  // The level asked for (render() sets the reader's: the coarse one first while loading).
  Status set_lod(int lod) {
    if (!reader_) return InvalidArgument("level of detail needs a FILE.slf");
    lod = std::clamp(lod, 0, reader_->max_level_of_detail());
    if (decoder_) SLF_RETURN_IF_ERROR(decoder_->set_level_of_detail(lod));
    lod_ = lod;
    return Status::Ok();
  }

  Status set_gpu(bool on) {
    if (on && !reader_) return InvalidArgument("GPU decoding needs a FILE.slf");
    if (on && !decoder_) {
      SLF_ASSIGN_OR_RETURN(decoder_, GpuFieldDecoder::Create(*backend_, reader_->field(), renderer_->field_positions()));
      SLF_RETURN_IF_ERROR(decoder_->set_level_of_detail(lod_));
    }
    gpu_ = on;
    renderer_->set_gpu_decoder(on ? decoder_.get() : nullptr);
    return Status::Ok();
  }

  void rebuild_view() {
    view_ = std::make_unique<HybridView>(backend_.get(), renderer_.get(),
                                         meshes_on_ ? meshes_ : std::vector<ShadedMesh>{});
  }

  Status open_window() {
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);  // no GL context: OSMesa renders
    glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
    window_ = glfwCreateWindow(camera_.width, camera_.height + kStatusHeight, "slf-viewer", nullptr, nullptr);
    if (!window_) return Unsupported("glfwCreateWindow failed (is there an X display?)");
    display_ = glfwGetX11Display();
    xwindow_ = glfwGetX11Window(window_);
    XWindowAttributes attributes;
    XGetWindowAttributes(display_, xwindow_, &attributes);
    visual_ = attributes.visual;
    depth_ = attributes.depth;
    if (visual_->c_class != TrueColor || depth_ < 24)
      return Unsupported("the X display needs a 24-bit TrueColor visual, got depth " + std::to_string(depth_));
    gc_ = XCreateGC(display_, xwindow_, 0, nullptr);
    font_ = XLoadQueryFont(display_, "fixed");  // absent on a bare Xvfb: the title still has the line
    if (font_) XSetFont(display_, gc_, font_->fid);
    glfwSetWindowUserPointer(window_, this);
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int) {
      if (action == GLFW_PRESS) static_cast<Viewer*>(glfwGetWindowUserPointer(w))->key(key);
    });
    glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int) {
      auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
      if (button == GLFW_MOUSE_BUTTON_LEFT) {
        v->dragging_ = action == GLFW_PRESS;
        glfwGetCursorPos(w, &v->last_x_, &v->last_y_);
      }
    });
    glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
      auto* v = static_cast<Viewer*>(glfwGetWindowUserPointer(w));
      if (!v->dragging_) return;
      v->drag(x - v->last_x_, y - v->last_y_);
      v->last_x_ = x;
      v->last_y_ = y;
    });
    glfwSetScrollCallback(window_, [](GLFWwindow* w, double, double dy) {
      static_cast<Viewer*>(glfwGetWindowUserPointer(w))->zoom(dy);
    });
    // Exposed: the frame shown is put back (not re-rendered: the window never changes what it
    // shows on its own).
    glfwSetWindowRefreshCallback(window_, [](GLFWwindow* w) { static_cast<Viewer*>(glfwGetWindowUserPointer(w))->repaint_ = true; });
    return Status::Ok();
  }

  // The camera model of the offscreen viewer: orbit angles and distance (or ortho height).
  void drag(double dx, double dy) {
    camera_.azimuth_deg -= kDegreesPerPixel * dx;
    camera_.elevation_deg = std::clamp(camera_.elevation_deg + kDegreesPerPixel * dy, -89.0, 89.0);
    dirty_ = true;
  }
  void zoom(double notches) {
    const double f = std::pow(kZoomPerNotch, -notches);
    const double keep_outside = 1.001 * renderer_->world_radius();
    if (camera_.projection == Projection::kParallel) camera_.ortho_height *= f;
    else camera_.distance = std::max(keep_outside + 1e-9, camera_.distance * f);
    dirty_ = true;
  }

  void key(int k) {
    Status s;
    switch (k) {
      case GLFW_KEY_N: filter_ = filter_ == ColourFilter::kInterpolated ? ColourFilter::kNearest : ColourFilter::kInterpolated; break;
      case GLFW_KEY_P: {
        const bool parallel = camera_.projection != Projection::kParallel;
        const double az = camera_.azimuth_deg, el = camera_.elevation_deg;
        reset_camera(parallel);
        camera_.azimuth_deg = az;
        camera_.elevation_deg = el;
        break;
      }
      case GLFW_KEY_M: meshes_on_ = !meshes_on_; rebuild_view(); break;
      case GLFW_KEY_L: s = set_lod(lod_ + 1); break;
      case GLFW_KEY_K: s = set_lod(lod_ - 1); break;
      case GLFW_KEY_G: s = set_gpu(!gpu_); break;
      case GLFW_KEY_S: s = screenshot(""); break;
      case GLFW_KEY_R: reset_camera(args_.parallel); break;
      case GLFW_KEY_Q:
      case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window_, GLFW_TRUE); break;
      default: return;
    }
    if (!s.ok()) message_ = s.message();
    dirty_ = true;
  }

  Status render_and_show() {
    ViewOptions options;
    options.filter = filter_;
    SLF_ASSIGN_OR_RETURN(FrameTiming t, view_->render(camera_, options));
    SLF_ASSIGN_OR_RETURN(RgbaImage image, view_->image());
    last_ = t;
    frame_ = std::move(image);
    shown_coarse_ = coarse_;
    char line[256];
    std::snprintf(line, sizeof line, "lookup %.1f ms + drawing %.1f ms = %.1f ms | %s %s | LOD %d%s%s | az %.1f el %.1f",
                  1e3 * t.cpu_seconds(), 1e3 * t.draw_seconds, 1e3 * t.total_seconds(),
                  camera_.projection == Projection::kParallel ? "parallel" : "perspective",
                  filter_ == ColourFilter::kInterpolated ? "interpolated" : "nearest", reader_ ? reader_->level_of_detail() : 0,
                  gpu_ ? " | GPU decode" : "", meshes_.empty() ? "" : (meshes_on_ ? " | meshes" : " | meshes off"),
                  camera_.azimuth_deg, camera_.elevation_deg);
    frame_line_ = message_.empty() ? line : std::string(line) + " | " + message_;
    message_.clear();
    show();
    dirty_ = false;
    return Status::Ok();
  }

  // The frame (straight RGB over the viewer's opaque background) into a 32-bit XImage.
  void show() {
    // Which frame this is: a file's coarse frame (and how far full detail has come) or its full one.
    status_ = frame_line_;
    const uint64_t loaded = reader_ ? 100 * warmed_.load(std::memory_order_relaxed) /
                                          std::max<uint64_t>(1, reader_->field().unit_count()) : 100;
    const std::string field_loaded = progressive_ && loaded < 100 ? " (field " + std::to_string(loaded) + " % loaded)" : "";
    if (shown_coarse_) status_ += " | coarse frame, full detail loading" + field_loaded;
    else if (reader_) status_ += " | full frame" + field_loaded;
    loading_shown_ = !field_loaded.empty();
    repaint_ = false;
    const int w = frame_.width, h = frame_.height;
    pixels_.resize(size_t(w) * h * 4);
    for (size_t p = 0; p < size_t(w) * h; ++p) {
      const uint8_t* in = &frame_.rgba[p * 4];
      uint8_t* out = &pixels_[p * 4];
      out[0] = in[2], out[1] = in[1], out[2] = in[0], out[3] = 255;  // BGRX, the TrueColor order
    }
    XImage* ximage = XCreateImage(display_, visual_, unsigned(depth_), ZPixmap, 0,
                                  reinterpret_cast<char*>(pixels_.data()), unsigned(w), unsigned(h), 32, 0);
    XPutImage(display_, xwindow_, gc_, ximage, 0, 0, 0, 0, unsigned(w), unsigned(h));
    ximage->data = nullptr;  // ours
    XDestroyImage(ximage);
    XSetForeground(display_, gc_, BlackPixel(display_, DefaultScreen(display_)));
    XFillRectangle(display_, xwindow_, gc_, 0, h, unsigned(w), kStatusHeight);
    if (font_) {
      XSetForeground(display_, gc_, WhitePixel(display_, DefaultScreen(display_)));
      XDrawString(display_, xwindow_, gc_, 4, h + kStatusHeight - 5, status_.c_str(), int(status_.size()));
    }
    glfwSetWindowTitle(window_, ("slf-viewer: " + status_).c_str());
    XSync(display_, False);
  }

  // What the window shows, read back from the X server (XGetImage), picture area only.
  Status screenshot(std::string path) {
    if (path.empty()) path = args_.screenshot_prefix + "_" + std::to_string(shots_++) + ".png";
    const int w = frame_.width, h = frame_.height;
    XImage* ximage = XGetImage(display_, xwindow_, 0, 0, unsigned(w), unsigned(h), AllPlanes, ZPixmap);
    if (!ximage) return IoError("XGetImage failed");
    RgbaImage shot{w, h, std::vector<uint8_t>(size_t(w) * h * 4)};
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const unsigned long p = XGetPixel(ximage, x, y);
        uint8_t* out = &shot.rgba[(size_t(y) * w + x) * 4];
        out[0] = uint8_t((p & visual_->red_mask) >> __builtin_ctzl(visual_->red_mask));
        out[1] = uint8_t((p & visual_->green_mask) >> __builtin_ctzl(visual_->green_mask));
        out[2] = uint8_t((p & visual_->blue_mask) >> __builtin_ctzl(visual_->blue_mask));
        out[3] = 255;
      }
    XDestroyImage(ximage);
    SLF_RETURN_IF_ERROR(write_rgba_image(path, shot, {.field_srgb = field_->srgb}));
    std::printf("screenshot %s: azimuth %.6g elevation %.6g distance %.6g ortho-height %.6g %s %s lod %d%s%s\n",
                path.c_str(), camera_.azimuth_deg, camera_.elevation_deg, camera_.distance, camera_.ortho_height,
                camera_.projection == Projection::kParallel ? "parallel" : "perspective",
                filter_ == ColourFilter::kInterpolated ? "interpolated" : "nearest", reader_ ? reader_->level_of_detail() : 0,
                gpu_ ? " gpu" : "", shown_coarse_ ? " coarse" : (reader_ ? " full" : ""));
    std::printf("status: %s\n", status_.c_str());
    std::fflush(stdout);
    return Status::Ok();
  }

  // Command file: one event per line, '#' comments. drag DX DY | scroll N | key LETTER |
  // frame | wait | screenshot PATH | quit. Each event goes through the same handler as the real
  // input; between events the window swaps to the full frame once it is ready, as in the event
  // loop, so the first command sees the first frame shown (coarse for a file). wait: until the
  // full frame is shown.
  Status run_script(const std::string& path) {
    std::ifstream in(path);
    if (!in) return IoError("--script '" + path + "': cannot open");
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      std::istringstream words(line);
      std::string verb;
      if (!(words >> verb) || verb[0] == '#') continue;
      const std::string at = "--script '" + path + "' line " + std::to_string(number) + ": ";
      if (verb == "drag") {
        double dx = 0, dy = 0;
        if (!(words >> dx >> dy)) return InvalidArgument(at + "drag DX DY");
        drag(dx, dy);
      } else if (verb == "scroll") {
        double n = 0;
        if (!(words >> n)) return InvalidArgument(at + "scroll N");
        zoom(n);
      } else if (verb == "key") {
        std::string k;
        if (!(words >> k) || k.size() != 1 || !std::isalpha(static_cast<unsigned char>(k[0])))
          return InvalidArgument(at + "key LETTER");
        key(GLFW_KEY_A + (std::toupper(static_cast<unsigned char>(k[0])) - 'A'));
        if (!message_.empty()) return InvalidArgument(at + message_);
      } else if (verb == "frame") {
        SLF_RETURN_IF_ERROR(render());
      } else if (verb == "wait") {
        SLF_RETURN_IF_ERROR(poll_full(true));
      } else if (verb == "screenshot") {
        std::string out;
        if (!(words >> out)) return InvalidArgument(at + "screenshot PATH");
        if (dirty_) SLF_RETURN_IF_ERROR(render());
        SLF_RETURN_IF_ERROR(screenshot(out));
      } else if (verb == "quit") {
        return Status::Ok();
      } else {
        return InvalidArgument(at + "unknown command '" + verb + "'");
      }
      glfwPollEvents();
      SLF_RETURN_IF_ERROR(poll_full(false));
    }
    return Status::Ok();
  }

  Status loop() {
    while (!glfwWindowShouldClose(window_)) {
      SLF_RETURN_IF_ERROR(poll_full(false));
      if (dirty_) SLF_RETURN_IF_ERROR(render());
      else if (repaint_ || coarse_ || loading_shown_) show();  // the loading figure moves on
      glfwWaitEventsTimeout(coarse_ ? 0.02 : 0.1);
    }
    return Status::Ok();
  }

  ~Viewer() {
    {
      std::lock_guard lock(warm_mutex_);
      warm_stop_ = true;
    }
    warm_wake_.notify_one();
    if (warm_.joinable()) warm_.join();
    decoder_.reset();
    if (font_) XFreeFont(display_, font_);
    if (gc_) XFreeGC(display_, gc_);
    if (window_) glfwDestroyWindow(window_);
  }

 private:
  Args args_;
  std::unique_ptr<LoadedField> field_;
  ReaderColourSource* reader_ = nullptr;
  std::unique_ptr<FieldRenderer> renderer_;
  std::vector<ShadedMesh> meshes_;
  bool meshes_on_ = true;
  std::unique_ptr<RenderBackend> backend_;
  std::unique_ptr<GpuFieldDecoder> decoder_;
  bool gpu_ = false;
  std::unique_ptr<HybridView> view_;
  Camera camera_;
  ColourFilter filter_ = ColourFilter::kNearest;
  FrameTiming last_;
  RgbaImage frame_;
  std::string status_, frame_line_, message_;
  int lod_ = 0;                 // the level of detail asked for
  bool progressive_ = false;    // coarse frames first while the field loads
  bool coarse_ = false;         // the current view is shown coarse, its full frame pending
  bool shown_coarse_ = false;   // the frame on screen was rendered coarse
  bool loading_shown_ = false;  // the status line on screen gives the field's loading figure
  std::chrono::steady_clock::time_point opened_;
  // The background thread (start_warming) and what it shares, under warm_mutex_: requests
  // (one per coarse frame, numbered), the last one done, the first error, the stop flag.
  std::thread warm_;
  std::mutex warm_mutex_;
  std::condition_variable warm_wake_, warm_done_;
  uint64_t requested_ = 0, completed_ = 0;
  uint64_t view_request_ = 0;  // the request of the coarse frame on screen (main thread only)
  bool warm_stop_ = false;
  Status warm_status_;
  std::atomic<uint64_t> warmed_{0};   // units loaded in index order
  std::atomic<bool> all_warm_{false};
  std::vector<uint8_t> pixels_;
  GLFWwindow* window_ = nullptr;
  Display* display_ = nullptr;
  Window xwindow_ = 0;
  Visual* visual_ = nullptr;
  int depth_ = 0;
  GC gc_ = nullptr;
  XFontStruct* font_ = nullptr;
  bool dirty_ = true, repaint_ = false, dragging_ = false;
  double last_x_ = 0, last_y_ = 0;
  int shots_ = 0;
};

}  // namespace
}  // namespace slf

int main(int argc, char** argv) {
  CLI::App app{"slf-viewer: turn a spherical light field in a window (spec/viewer.md section 12). Drag: orbit; "
               "wheel: zoom; N nearest/interpolated, P parallel/perspective, M meshes, L/K level of detail up/down, "
               "G GPU decoding, S screenshot, R reset, Q quit. While a file loads, each new view is shown coarse at once "
               "(the LL3 averages, level of detail 3) and swapped for the full frame when a background thread has "
               "loaded its detail; the status line says which is shown"};
  slf::Args a;
  app.add_option("FILE", a.input, "The .slf field");
  app.add_flag("--demo", a.demo, "The synthetic field of `slf view --demo` instead of a file");
  app.add_option("--size", a.size, "Picture size WxH (the window adds a status line)")->capture_default_str();
  app.add_option("--azimuth", a.azimuth, "Start azimuth, degrees")->capture_default_str();
  app.add_option("--elevation", a.elevation, "Start elevation, degrees")->capture_default_str();
  app.add_option("--distance", a.distance, "Start distance (default: the fit of `slf view`)");
  app.add_option("--fov", a.fov, "Perspective vertical field of view, degrees")->capture_default_str();
  app.add_flag("--parallel", a.parallel, "Start in parallel projection");
  app.add_option("--filter", a.filter, "nearest or interpolated (linear: the old spelling, until slf 1.1)")->capture_default_str();
  app.add_option("--mesh", a.meshes, "Polygon mesh drawn with the field, in world coordinates (M toggles)");
  app.add_option("--lod", a.lod, "Start level of detail (0..3)")->check(CLI::Range(0, 3));
  app.add_flag("--gpu-decode", a.gpu, "Start with GPU decoding (G toggles)");
  bool no_coarse_first = false;
  app.add_flag("--no-coarse-first", no_coarse_first,
               "Wait for full detail before the first frame instead of showing a coarse frame (LOD 3) at once");
  app.add_option("--script", a.script,
                 "Replay a command file instead of waiting for input, then exit: drag DX DY, scroll N, "
                 "key LETTER, frame, wait (for the full frame), screenshot PATH, quit");
  app.add_option("--screenshot-prefix", a.screenshot_prefix, "File name start for the S key's PNGs")->capture_default_str();
  app.add_option("--threads", a.threads, "Lookup threads (0: all cores)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  a.coarse_first = !no_coarse_first;
  if (!glfwInit()) {
    std::fprintf(stderr, "slf-viewer: glfwInit failed (no display? run under xvfb-run for a headless one)\n");
    return 2;
  }
  int rc = 0;
  {
    slf::Viewer viewer;
    slf::Status s = viewer.open(a);
    if (s.ok()) s = a.script.empty() ? viewer.loop() : viewer.run_script(a.script);
    if (!s.ok()) {
      std::fprintf(stderr, "slf-viewer: %s\n", s.to_string().c_str());
      rc = 1;
    }
  }
  glfwTerminate();
  return rc;
}
