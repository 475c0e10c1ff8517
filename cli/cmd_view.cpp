// slf view: object-space rendering of a field (paper section 2.3), optionally with polygon
// meshes in the same frame (figure 13), and the paper's turntable timing.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.h"
#include "cli/options.h"
#include "format/core/checked.h"
#include "format/core/memory.h"
#include "format/image/image.h"
#include "format/mesh/mesh.h"
#include "format/rays/camera.h"
#include "viewer/animated_png.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/gpu_decoder.h"
#include "viewer/gpu_depth_corrected.h"
#include "viewer/hybrid_view.h"
#include "viewer/loaded_field.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"
#include "viewer/view_camera.h"

namespace slf::cli {
namespace {

// "a,b,c" -> exactly `count_min`..`count_max` finite numbers.
StatusOr<std::vector<double>> parse_numbers(const std::string& option, const std::string& text,
                                            size_t count_min, size_t count_max) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (...) {
      used = 0;
    }
    if (used == 0 || used != item.size() || !std::isfinite(v))
      return InvalidArgument(option + ": \"" + item + "\" is not a finite number");
    values.push_back(v);
  }
  if (values.size() < count_min || values.size() > count_max)
    return InvalidArgument(option + ": expected " + std::to_string(count_min) +
                           (count_max > count_min ? "-" + std::to_string(count_max) : "") +
                           " comma-separated numbers, got \"" + text + "\"");
  return values;
}

struct Options {
  std::string input;
  bool demo = false;
  std::string output;
  double azimuth = CameraDefaults::kAzimuth, elevation = CameraDefaults::kElevation;
  double distance = 0;  // 0: fit the field (or meshes) into the view
  std::string target;
  double fov = CameraDefaults::kFov;
  bool parallel = false;
  bool perspective = false;
  double ortho_height = 0;  // 0: fit
  std::string up = "z";
  std::string size = CameraDefaults::kSize;
  std::string filter = "nearest";
  std::string background = "0,0,0,1";
  int turntable = 0;
  std::string frames_dir;
  std::string animation;
  int fps = 25;
  int lod = 0;
  bool gpu_decode = false;
  std::vector<std::string> meshes;
  std::vector<std::string> mesh_transforms;
  std::string mesh_colour = "0.8,0.8,0.8";
  std::string light = "0.4,0.3,0.87";
  int threads = 0;
  bool depth_correct = false;
  std::string proxy;
  bool no_occlusion = false;
  std::string compare;  // ground truth to print the PSNR against
  std::string correct_by = "rays";
};

// Where turntable frames go: --frames-dir (one PNG each) and/or --animation (one APNG).
class TurntableSink {
 public:
  static StatusOr<TurntableSink> Create(const Options& o, const Camera& camera, const OutputEncoding& encoding,
                                        float background_alpha) {
    TurntableSink sink;
    sink.dir_ = o.frames_dir;
    sink.encoding_ = encoding;
    if (!sink.dir_.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(sink.dir_, ec);
      if (ec) return IoError("--frames-dir '" + sink.dir_ + "': " + ec.message());
    }
    if (!o.animation.empty()) {
      // An opaque background makes every frame opaque: RGB is a quarter smaller.
      AnimationOptions a;
      a.channels = background_alpha == 1.f ? 3 : 4;
      a.delay_den = uint16_t(o.fps);
      SLF_ASSIGN_OR_RETURN(sink.animation_, AnimatedPngWriter::Create(o.animation, camera.width, camera.height,
                                                                      uint32_t(o.turntable), encoding, a));
    }
    return sink;
  }
  bool wanted() const { return !dir_.empty() || animation_ != nullptr; }
  Status add(int k, const RgbaImage& image) {
    if (!dir_.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d.png", k);
      SLF_RETURN_IF_ERROR(write_rgba_image((std::filesystem::path(dir_) / name).string(), image, encoding_));
    }
    return animation_ ? animation_->add_frame(image) : Status::Ok();
  }
  Status finish(const Options& o) {
    if (!animation_) return Status::Ok();
    SLF_RETURN_IF_ERROR(animation_->finish());
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(o.animation, ec);
    std::printf("animation: %s (APNG, %d frames at %d frames/s, %llu bytes)\n", o.animation.c_str(), o.turntable,
                o.fps, ec ? 0ull : (unsigned long long)bytes);
    return Status::Ok();
  }

 private:
  std::string dir_;
  OutputEncoding encoding_;
  std::unique_ptr<AnimatedPngWriter> animation_;
};

// The memory a frame takes: the GL colour and depth buffers, the read-back frame, its file
// encoding (float samples, 8-bit samples, the compressed bytes) and a --compare truth.
Status check_frame_memory(int width, int height, bool compare) {
  const uint64_t per_pixel = 4 + 4 + 4 + 16 + 4 + 4 + (compare ? 16 + 4 : 0);
  return check_memory("a " + std::to_string(width) + "x" + std::to_string(height) + " frame",
                      checked_mul3(uint64_t(width), uint64_t(height), per_pixel).value_or(UINT64_MAX));
}

// PSNR of the frame's RGB against the truth image (render-scene's: the colour over black).
Status print_compare(const std::string& truth_path, const RgbaImage& frame) {
  SLF_ASSIGN_OR_RETURN(Image truth, read_image(truth_path));
  if (truth.width != frame.width || truth.height != frame.height)
    return InvalidArgument("--compare: '" + truth_path + "' is " + std::to_string(truth.width) + "x" +
                           std::to_string(truth.height) + ", the view " + std::to_string(frame.width) + "x" +
                           std::to_string(frame.height));
  std::printf("PSNR against '%s': %.2f dB\n", truth_path.c_str(), psnr_rgb(frame, image_to_frame(truth)));
  return Status::Ok();
}

StatusOr<int> run_depth_corrected(const Options& o, const LoadedField& loaded, const Camera& camera,
                                  const ViewOptions& view_options) {
  const auto* source = dynamic_cast<const ReaderColourSource*>(loaded.source.get());
  if (!source) return Internal("--depth-correct: the field is not read from a file");
  const Field& field = source->field();
  std::optional<MeshIntersector> given;
  const MeshIntersector* proxy = nullptr;
  std::string proxy_from;
  if (!o.proxy.empty()) {
    SLF_ASSIGN_OR_RETURN(MeshIntersector m, load_proxy_mesh(o.proxy));
    given = std::move(m);
    proxy = &*given;
    proxy_from = "'" + o.proxy + "'";
  } else {
    SLF_ASSIGN_OR_RETURN(const ProxyMesh* stored, field.proxy());
    if (!stored)
      return InvalidArgument("--depth-correct: '" + o.input + "' has no depth proxy (prxy chunk); give --proxy MESH");
    SLF_ASSIGN_OR_RETURN(proxy, field.proxy_intersector());
    proxy_from = std::string("the file's proxy (") + proxy_origin_name(stored->origin) + ")";
  }
  DepthCorrectOptions dc;
  dc.filter = view_options.filter;
  dc.background = view_options.background;
  dc.occlusion = !o.no_occlusion;
  dc.mode = o.correct_by == "vertices" ? DepthCorrectMode::kVertexDirections : DepthCorrectMode::kNearestRays;
  // --gpu-decode: the same per-pixel work in a compute shader (viewer/gpu_depth_corrected.h).
  std::unique_ptr<RenderBackend> backend;
  std::unique_ptr<GpuDepthCorrectedRenderer> gpu;
  std::optional<DepthCorrectedRenderer> cpu;
  if (o.gpu_decode) {
    SLF_ASSIGN_OR_RETURN(backend, make_osmesa_backend());
    SLF_ASSIGN_OR_RETURN(gpu, GpuDepthCorrectedRenderer::Create(*backend, field, proxy));
  } else {
    cpu.emplace(field, proxy, o.threads);
  }
  auto render = [&](const Camera& c, DepthCorrectStats* s) {
    return gpu ? gpu->render(c, dc, s) : cpu->render(c, dc, s);
  };
  const OutputEncoding encoding{.field_srgb = loaded.srgb};
  std::printf("%s\ndepth-corrected (%s, per pixel) through %s: %zu triangles%s\n", loaded.summary.c_str(),
              gpu ? ("GPU: " + backend->description()).c_str() : "CPU", proxy_from.c_str(), proxy->triangle_count(),
              dc.occlusion ? ", occlusion tested" : "");
  if (o.proxy.empty()) {
    SLF_ASSIGN_OR_RETURN(bool rejected, proxy_rejected(field));
    if (rejected)
      std::printf("note: slf convert found this visual hull not photo-consistent (a translucent volume?); "
                  "correcting through it makes views worse than plain, so every pixel gets the plain lookup "
                  "(--proxy MESH corrects through a mesh)\n");
  }
  auto print = [](const char* label, const DepthCorrectStats& s) {
    std::printf("%-13s %8.3f ms  %lld sphere pixels: %lld corrected, %lld missed the proxy, %lld all "
                "vertices occluded (plain lookup); %lld vertices or rays occluded\n",
                label, 1e3 * s.seconds, (long long)s.sphere_pixels, (long long)s.corrected_pixels,
                (long long)s.missed_pixels, (long long)s.occluded_pixels, (long long)s.occluded_vertices);
  };
  if (o.turntable > 0) {
    double first = 0, steady = 0, lo = 1e300, hi = 0;
    DepthCorrectStats s;
    SLF_ASSIGN_OR_RETURN(TurntableSink sink, TurntableSink::Create(o, camera, encoding, dc.background[3]));
    for (int k = 0; k < o.turntable; ++k) {
      Camera c = camera;
      c.azimuth_deg = camera.azimuth_deg + 360.0 * k / o.turntable;
      SLF_ASSIGN_OR_RETURN(RgbaImage image, render(c, &s));
      SLF_RETURN_IF_ERROR(sink.add(k, image));
      if (k == 0) first = s.seconds;
      if (k > 0 || o.turntable == 1) {
        steady += s.seconds;
        lo = std::min(lo, s.seconds);
        hi = std::max(hi, s.seconds);
      }
    }
    const int n = o.turntable > 1 ? o.turntable - 1 : 1;
    std::printf("turntable: %d frames, %dx%d, %s, %s filter\n", o.turntable, camera.width, camera.height,
                camera.projection == Projection::kParallel ? "parallel" : "perspective", o.filter.c_str());
    std::printf("first frame:  %8.3f ms\nsteady state: %8.3f ms (min %.3f, max %.3f)  %.1f frames/s  [%d frames]\n",
                1e3 * first, 1e3 * steady / n, 1e3 * lo, 1e3 * hi, steady > 0 ? n / steady : 0.0, n);
    print("last frame:", s);
    SLF_RETURN_IF_ERROR(sink.finish(o));
  }
  if (!o.output.empty()) {
    DepthCorrectStats s;
    SLF_ASSIGN_OR_RETURN(RgbaImage image, render(camera, &s));
    SLF_RETURN_IF_ERROR(write_rgba_image(o.output, image, encoding));
    print("frame:", s);
    if (!o.compare.empty()) SLF_RETURN_IF_ERROR(print_compare(o.compare, image));
  }
  return kExitOk;
}

StatusOr<int> run_view(const Options& o) {
  if (o.parallel && o.perspective) return InvalidArgument("give --parallel or --perspective, not both");
  if (o.input.empty() == !o.demo) return InvalidArgument("give a FILE.slf or --demo (one of them)");
  if (o.output.empty() && o.turntable == 0)
    return InvalidArgument("nothing to do: give -o/--output and/or --turntable N");
  if (!o.animation.empty() && o.turntable == 0) return InvalidArgument("--animation goes with --turntable N");
  if (!o.animation.empty() && image_type_from_path(o.animation) != ImageFileType::kPng)
    return InvalidArgument("--animation '" + o.animation + "': an animated PNG must be named .png");
  if (o.mesh_transforms.size() > o.meshes.size())
    return InvalidArgument("more --mesh-transform than --mesh options");
  if ((!o.proxy.empty() || o.no_occlusion || o.correct_by != "rays") && !o.depth_correct)
    return InvalidArgument("--proxy, --no-occlusion and --correct-by go with --depth-correct");
  if (o.depth_correct && o.demo) return InvalidArgument("--depth-correct needs a FILE.slf (the demo field has no proxy)");
  if (o.depth_correct && o.lod != 0) return InvalidArgument("--lod goes with the GL path, not --depth-correct");
  if (o.depth_correct && !o.meshes.empty())
    return InvalidArgument("--depth-correct renders the field alone (no --mesh): it is a per-pixel CPU path");
  ColourFilter filter;
  if (o.filter == "nearest") filter = ColourFilter::kNearest;
  else if (o.filter == "interpolated") filter = ColourFilter::kInterpolated;
  else return InvalidArgument("--filter: expected nearest or interpolated, got \"" + o.filter + "\"");
  if (!o.compare.empty() && o.output.empty()) return InvalidArgument("--compare goes with -o/--output");
  SLF_ASSIGN_OR_RETURN(auto wh, parse_image_size(o.size));
  SLF_RETURN_IF_ERROR(check_frame_memory(wh.first, wh.second, !o.compare.empty()));
  SLF_ASSIGN_OR_RETURN(auto bg, parse_numbers("--background", o.background, 3, 4));
  ViewOptions view_options;
  view_options.filter = filter;
  for (size_t i = 0; i < 4; ++i) {
    const double v = i < bg.size() ? bg[i] : 1.0;
    if (v < 0 || v > 1) return InvalidArgument("--background: components must be in [0, 1]");
    view_options.background[i] = float(v);
  }

  std::unique_ptr<LoadedField> field;
  if (o.demo) {
    SLF_ASSIGN_OR_RETURN(LoadedField demo, make_demo_field(PositionalBase::kOctahedron, 5, 4, o.threads));
    field = std::make_unique<LoadedField>(std::move(demo));
  } else {
    SLF_ASSIGN_OR_RETURN(LoadedField loaded, open_field(o.input, {.threads = o.threads, .open = {}}));
    field = std::make_unique<LoadedField>(std::move(loaded));
  }
  if (o.lod != 0) {
    auto* reader = dynamic_cast<ReaderColourSource*>(field->source.get());
    if (!reader) return InvalidArgument("--lod needs a FILE.slf (the demo field is not wavelet-coded)");
    SLF_RETURN_IF_ERROR(reader->set_level_of_detail(o.lod));
    field->summary += ", served at directional level " +
                      std::to_string(reader->field().description().directional_level - o.lod) + " (--lod " +
                      std::to_string(o.lod) + ")";
  }
  SLF_ASSIGN_OR_RETURN(FieldRenderer renderer, FieldRenderer::Create(field->geometry, field->source.get()));

  MeshShading shading;
  SLF_ASSIGN_OR_RETURN(auto mc, parse_numbers("--mesh-colour", o.mesh_colour, 3, 3));
  for (int c = 0; c < 3; ++c) {
    if (mc[c] < 0 || mc[c] > 1) return InvalidArgument("--mesh-colour: components must be in [0, 1]");
    shading.base_colour[c] = to_u8(float(mc[c]));
  }
  SLF_ASSIGN_OR_RETURN(auto light, parse_numbers("--light", o.light, 3, 3));
  shading.light_towards = {light[0], light[1], light[2]};
  std::vector<ShadedMesh> meshes;
  for (size_t i = 0; i < o.meshes.size(); ++i) {
    SLF_ASSIGN_OR_RETURN(Mesh mesh, read_mesh(o.meshes[i]));
    glm::dmat4 transform(1.0);
    if (i < o.mesh_transforms.size()) {
      SLF_ASSIGN_OR_RETURN(auto t, parse_numbers("--mesh-transform", o.mesh_transforms[i], 4, 4));
      if (!(t[0] > 0)) return InvalidArgument("--mesh-transform: the scale must be positive");
      transform = glm::dmat4(t[0]);
      transform[3] = glm::dvec4(t[1], t[2], t[3], 1.0);
    }
    auto shaded = shade_mesh(mesh, transform, shading);
    if (!shaded.ok()) return shaded.status().with_context("'" + o.meshes[i] + "'");
    meshes.push_back(std::move(shaded).value());
  }

  Camera camera;
  camera.projection = o.parallel ? Projection::kParallel : Projection::kPerspective;
  if (o.up == "z") camera.up_axis = UpAxis::kZ;
  else if (o.up == "y") camera.up_axis = UpAxis::kY;
  else return InvalidArgument("--up: expected z or y, got \"" + o.up + "\"");
  camera.width = wh.first;
  camera.height = wh.second;
  camera.azimuth_deg = o.azimuth;
  camera.elevation_deg = o.elevation;
  camera.fov_y_deg = o.fov;
  CameraPlacement placement{.target = std::nullopt, .distance = o.distance, .ortho_height = o.ortho_height};
  if (!o.target.empty()) {
    SLF_ASSIGN_OR_RETURN(auto t, parse_numbers("--target", o.target, 3, 3));
    placement.target = glm::dvec3(t[0], t[1], t[2]);
  }
  SLF_RETURN_IF_ERROR(place_camera(camera, placement, [&]() -> StatusOr<BoundingSphere> {
    return BoundingSphere{renderer.world_centre(), renderer.world_radius()};
  }));

  if (o.depth_correct) return run_depth_corrected(o, *field, camera, view_options);

  SLF_ASSIGN_OR_RETURN(std::unique_ptr<RenderBackend> backend, make_osmesa_backend());
  std::unique_ptr<GpuFieldDecoder> gpu;
  if (o.gpu_decode) {
    auto* reader = dynamic_cast<ReaderColourSource*>(field->source.get());
    if (!reader) return InvalidArgument("--gpu-decode needs a FILE.slf (the demo field is not wavelet-coded)");
    SLF_ASSIGN_OR_RETURN(gpu, GpuFieldDecoder::Create(*backend, reader->field(), renderer.field_positions()));
    SLF_RETURN_IF_ERROR(gpu->set_level_of_detail(o.lod));
    renderer.set_gpu_decoder(gpu.get());
    field->summary += ", decoded on the GPU (" + std::to_string(gpu->uploaded_bytes()) + " bytes in buffers)";
  }
  HybridView view(backend.get(), &renderer, std::move(meshes));
  const OutputEncoding encoding{.field_srgb = field->srgb};

  if (o.turntable > 0) {
    SLF_ASSIGN_OR_RETURN(TurntableSink sink, TurntableSink::Create(o, camera, encoding, view_options.background[3]));
    std::function<Status(int, const RgbaImage&)> save;
    if (sink.wanted()) save = [&](int k, const RgbaImage& image) { return sink.add(k, image); };
    SLF_ASSIGN_OR_RETURN(TurntableReport report, run_turntable(view, camera, o.turntable, view_options, save));
    std::printf("%s\n%s\n", field->summary.c_str(), backend->description().c_str());
    std::printf("turntable: %d frames, %.4g degrees apart, %dx%d, %s, %s filter\n", o.turntable,
                360.0 / o.turntable, camera.width, camera.height,
                o.parallel ? "parallel" : "perspective", o.filter.c_str());
    auto line = [](const char* label, const TimingSummary& s) {
      std::printf("%-13s lookup %8.3f ms (cull %.3f + colours %.3f)  drawing %8.3f ms  "
                  "total %8.3f ms (min %.3f, max %.3f)  %.1f frames/s  [%d frames]\n",
                  label, 1e3 * (s.cull + s.lookup), 1e3 * s.cull, 1e3 * s.lookup, 1e3 * s.draw,
                  1e3 * s.total, 1e3 * s.total_min, 1e3 * s.total_max,
                  s.total > 0 ? 1.0 / s.total : 0.0, s.frames);
    };
    line("first frame:", report.first);
    line("steady state:", report.steady);
    const FrameTiming& last = report.frames.back();
    std::printf("last frame: %lld front triangles, %lld vertices looked up\n",
                (long long)last.front_triangles, (long long)last.looked_up_vertices);
    SLF_RETURN_IF_ERROR(sink.finish(o));
  }
  if (!o.output.empty()) {
    SLF_ASSIGN_OR_RETURN(FrameTiming t, view.render(camera, view_options));
    (void)t;
    SLF_ASSIGN_OR_RETURN(RgbaImage image, view.image());
    SLF_RETURN_IF_ERROR(write_rgba_image(o.output, image, encoding));
    if (!o.compare.empty()) SLF_RETURN_IF_ERROR(print_compare(o.compare, image));
  }
  return kExitOk;
}

std::function<int()> setup_view(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("FILE", o->input, "The .slf field to view");
  sub.add_flag("--demo", o->demo,
               "View a synthetic field instead of a file (an analytic lit sphere inside an "
               "octahedron-level-5 positional sphere, directional level 4, RGBA)");
  sub.add_option("-o,--output", o->output,
                 "Image to write (.png: 8-bit, straight alpha, sRGB; .exr: half float, "
                 "premultiplied, linear); the camera's frame, after any turntable");
  sub.add_option("--azimuth", o->azimuth, "Orbit azimuth in degrees (format/rays/camera.h)")->capture_default_str()
      ->check(finite_camera_number(false));
  sub.add_option("--elevation", o->elevation, "Orbit elevation in degrees")->capture_default_str()
      ->check(finite_camera_number(false));
  sub.add_option("--distance", o->distance,
                 "Eye distance from the target (default: the field's bounding sphere fills 90 % "
                 "of the view, as in 'slf render-scene'); the eye must stay outside the bounding sphere")
      ->check(finite_camera_number(true));
  sub.add_option("--target", o->target, "Orbit target X,Y,Z (default: the field's centre)");
  sub.add_option("--fov", o->fov, "Perspective: full vertical field of view, degrees")->capture_default_str()
      ->check(finite_camera_number(true));
  sub.add_flag("--parallel", o->parallel, "Parallel projection (one lookup direction per frame)");
  sub.add_flag("--perspective", o->perspective, "Perspective projection (the default; one direction per vertex)");
  sub.add_option("--ortho-height", o->ortho_height,
                 "Parallel: world height of the view (default: fit the bounding sphere)")
      ->check(finite_camera_number(true));
  sub.add_option("--up", o->up, "World up axis: z or y")->capture_default_str();
  sub.add_option("--size", o->size, "Image size WxH, at most " + std::to_string(CameraDefaults::kMaxSide) +
                                     " a side (as 'slf render-scene')")->capture_default_str();
  sub.add_option("--compare", o->compare,
                 "Print the PSNR of the -o image's RGB against this ground truth (e.g. 'slf render-scene "
                 "--image' of the same scene: both commands share the camera defaults)");
  add_filter_option(sub, o->filter,
                    "Directional lookup: nearest (the paper's choice) or interpolated (weighted over the "
                    "neighbouring directional samples)");
  sub.add_option("--background", o->background,
                 "Background R,G,B[,A] in [0, 1] (A < 1 leaves the image transparent there)")->capture_default_str();
  sub.add_option("--turntable", o->turntable,
                 "Render N frames, the azimuth advancing 360/N degrees each, and print the "
                 "per-frame time split into lookup (CPU) and drawing (GL, to glFinish), first "
                 "frame and steady state apart")->check(CLI::Range(1, 1000000));
  sub.add_option("--frames-dir", o->frames_dir, "With --turntable: save frame_NNNNN.png there");
  sub.add_option("--animation", o->animation,
                 "With --turntable: write every frame into one animated PNG (APNG; viewers without "
                 "APNG support show frame 0), RGB when the background is opaque, else RGBA");
  sub.add_option("--fps", o->fps, "Frames per second of --animation")->capture_default_str()->check(CLI::Range(1, 1000));
  sub.add_option("--mesh", o->meshes,
                 "Polygon mesh (.ply, .obj, .drc) drawn in the same frame with a shared depth "
                 "buffer (hybrid rendering); repeatable. Correct only outside the field's "
                 "bounding sphere (spec/viewer.md)");
  sub.add_option("--mesh-transform", o->mesh_transforms,
                 "S,TX,TY,TZ: uniform scale then translation placing the i-th --mesh in the world; "
                 "repeatable, in --mesh order (default identity)");
  sub.add_option("--mesh-colour", o->mesh_colour,
                 "R,G,B in [0, 1] for meshes without vertex colours")->capture_default_str();
  sub.add_option("--light", o->light,
                 "World direction X,Y,Z towards the light that shades the meshes (two-sided "
                 "Lambert, 30 % ambient; fixed in the world like the field's own lighting)")->capture_default_str();
  sub.add_option("--lod", o->lod,
                 "Level of detail: serve lookups at directional level L - K from the codec's coarser "
                 "wavelet averages (K = 3: the LL3 averages alone, no detail decoding; 0: full detail)")
      ->capture_default_str()->check(CLI::Range(0, 3));
  sub.add_flag("--gpu-decode", o->gpu_decode,
               "Decode on the GPU: the field's units, index and colour tables go into GL buffers and a "
               "compute shader reconstructs every front-facing vertex's colour (no CPU lookups; the "
               "same image as the CPU path; octahedral map; with --lod too; spec/viewer.md section 11). With "
               "--depth-correct: the per-pixel depth correction runs in a compute shader too (section 8.3)");
  sub.add_option("--threads", o->threads, "Lookup threads (0: all cores or SLF_THREADS)")->capture_default_str();
  sub.add_flag("--depth-correct", o->depth_correct,
               "Depth-corrected rendering (per pixel, CPU or with --gpu-decode GPU; spec/viewer.md section 8): each pixel's ray "
               "meets the depth proxy at x and blends the stored rays that pass nearest x (see --correct-by), "
               "so detail away from the sphere stays sharp. Uses the file's proxy (prxy chunk) or --proxy; "
               "pixels that miss it blend stored rays that miss it too (rays) or get the plain lookup "
               "(vertices). A file's visual hull that slf convert found not photo-consistent (a translucent "
               "volume's) is not used: every pixel plain. Not with --mesh");
  sub.add_option("--correct-by", o->correct_by,
                 "With --depth-correct: rays = the 4 stored rays that meet the surface nearest x among the cells "
                 "within 2 cell angles of the pixel's direction (ULR ray selection); vertices = each vertex of the pixel's triangle looks along its "
                 "own line through x (the Lumigraph's correction)")
      ->check(CLI::IsMember({"rays", "vertices"}))
      ->capture_default_str();
  sub.add_option("--proxy", o->proxy,
                 "With --depth-correct: a proxy mesh (.ply, .obj, .drc) in the field's model frame, "
                 "instead of the file's");
  sub.add_flag("--no-occlusion", o->no_occlusion,
               "With --depth-correct: keep vertices whose segment to the surface point the proxy blocks");
  return [o]() -> int {
    auto rc = run_view(*o);
    if (!rc.ok()) return report_error("view", rc.status());
    return *rc;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(view, "view",
                     "Render a field by object-space rendering (OSMesa), optionally with polygon "
                     "meshes; time a turntable",
                     slf::cli::setup_view)
