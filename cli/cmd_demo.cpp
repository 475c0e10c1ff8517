// slf demo: the main job on the embedded default, end to end. A built-in scene (by default
// the opaque textured torus and post) is ray-cast into a lumigraph cube, the cube converted
// into a spherical light field with slf convert's defaults (sphere fitted to the visual
// hull, depth-aware resampling), the file validated, a view rendered by the object-space
// viewer and compared (PSNR) with the ray caster's ground truth for the same camera. A
// second field sampled from the scene's exact rays at the same sphere shows what the
// conversion itself costs.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/command.h"
#include "converters/depth/conversion.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "converters/slab_source.h"
#include "format/image/image.h"
#include "scene/scene.h"
#include "validator/validator.h"
#include "viewer/hybrid_view.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"

namespace slf::cli {
namespace {

struct DemoOptions {
  std::string out_dir = "slf-demo";
  std::string scene = "textured-mesh";
  int threads = 0;
  int positional_level = 6;
  int directional_level = 4;
  double alpha = 0.15;
  int cube_cameras = 8;
  int cube_pixels = 128;
  int image_size = 256;
  bool quadrilinear = false;
};

// Ground truth, converted view and exact-ray view side by side.
RgbaImage side_by_side(const std::vector<const RgbaImage*>& frames) {
  RgbaImage out;
  const int gap = 4;
  out.height = frames[0]->height;
  for (const RgbaImage* f : frames) out.width += f->width + (out.width ? gap : 0);
  out.rgba.assign(size_t(out.width) * out.height * 4, 255);
  int x0 = 0;
  for (const RgbaImage* f : frames) {
    for (int y = 0; y < std::min(f->height, out.height); ++y)
      std::copy_n(&f->rgba[size_t(y) * f->width * 4], size_t(f->width) * 4,
                  &out.rgba[(size_t(y) * out.width + x0) * 4]);
    x0 += f->width + gap;
  }
  return out;
}

class Stopwatch {
 public:
  double lap() {
    auto now = std::chrono::steady_clock::now();
    double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

StatusOr<RgbaImage> view_field(const std::string& path, const Camera& camera, int threads,
                               FrameTiming* timing) {
  OpenFieldOptions open;
  open.threads = threads;
  SLF_ASSIGN_OR_RETURN(LoadedField loaded, open_field(path, open));
  SLF_ASSIGN_OR_RETURN(FieldRenderer renderer,
                       FieldRenderer::Create(std::move(loaded.geometry), loaded.source.get()));
  SLF_ASSIGN_OR_RETURN(auto backend, make_osmesa_backend());
  HybridView view(backend.get(), &renderer, {});
  ViewOptions options;
  options.filter = ColourFilter::kInterpolated;
  SLF_ASSIGN_OR_RETURN(*timing, view.render(camera, options));
  return view.image();
}

int run_demo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  const std::string dir = o.out_dir;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "cube", ec);
  if (ec) return report_error("demo", IoError("cannot create '" + dir + "': " + ec.message()));
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // keep our lines in order with progress on stderr
  std::printf("slf demo: writing into '%s/'\n", dir.c_str());
  Stopwatch clock, total;

  // 1. The embedded default scene, ray-cast into a lumigraph cube.
  auto made = make_builtin_scene(o.scene);
  if (!made.ok()) return report_error("demo", made.status());
  std::unique_ptr<Scene> scene = std::move(*made);
  std::printf("[1/5] scene: %s\n", scene->describe().c_str());
  CubeOptions cube;
  cube.samples_uv = o.cube_cameras;
  cube.samples_st = o.cube_pixels;
  cube.render.threads = o.threads;
  const std::string cube_dir = (fs::path(dir) / "cube").string();
  if (Status s = render_cube(*scene, cube, cube_dir); !s.ok()) return report_error("demo", s);
  std::printf("      lumigraph cube: 6 slabs of %dx%d cameras, %dx%d pixels -> %s/cube.lid (%.1f s)\n",
              o.cube_cameras, o.cube_cameras, o.cube_pixels, o.cube_pixels, cube_dir.c_str(), clock.lap());

  // 2. Conversion of the cube into a spherical light field.
  auto pack = load_input(cube_dir + "/cube.lid");
  if (!pack.ok()) return report_error("demo", pack.status());
  auto source = SlabSource::Create(std::make_shared<const LightPack>(std::move(*pack)));
  if (!source.ok()) return report_error("demo", source.status());
  ConversionOptions conversion;  // slf convert's defaults: fit and resampling chosen by the source
  if (o.quadrilinear) conversion.resample = ResampleMode::kQuadrilinear;
  conversion.silhouette.threads = conversion.depth.threads = o.threads;
  auto prepared = prepare_conversion(std::shared_ptr<const SlabSource>(std::move(*source)), conversion);
  if (!prepared.ok()) return report_error("demo", prepared.status());
  for (const auto& w : prepared->warnings) std::fprintf(stderr, "slf demo: warning: %s\n", w.c_str());
  BuildOptions build;
  build.positional_base = PositionalBase::kOctahedron;
  build.positional_level = o.positional_level;
  build.directional_level = o.directional_level;
  build.alpha = o.alpha;
  build.centre = prepared->centre;
  build.radius = prepared->radius;
  build.threads = o.threads;
  build.metadata = {{"source", "slf demo: " + o.scene + " lumigraph cube"}};
  for (const auto& kv : prepared->metadata) build.metadata.push_back(kv);
  build.proxy = prepared->proxy;
  build.proxy_origin = prepared->proxy_origin;
  const std::string field_path = (fs::path(dir) / (o.scene + ".slf")).string();
  auto report = build_field(*prepared->source, build, field_path);
  if (!report.ok()) return report_error("demo", report.status());
  std::printf("[2/5] convert: sphere %s (centre %.3g,%.3g,%.3g radius %.3f), resampling %s; %llu vertices x %d "
              "directions, coverage %.1f %% -> %s (%llu bytes, %.1f s)\n",
              prepared->fit.c_str(), prepared->centre.x, prepared->centre.y, prepared->centre.z, prepared->radius,
              prepared->resample.c_str(), (unsigned long long)report->vertex_count, 8 << (2 * o.directional_level),
              100.0 * report->coverage(), field_path.c_str(), (unsigned long long)fs::file_size(field_path, ec),
              clock.lap());

  // 3. Validation, by the checker that does not share the reader's code.
  auto validation = validator::validate_file(field_path);
  if (!validation.ok()) return report_error("demo", validation.status());
  std::printf("[3/5] validate: %s (%zu issues)\n", validation->valid() ? "valid" : "INVALID",
              validation->issues.size());
  if (!validation->valid()) return kExitInvalid;

  // 4. A view by the object-space viewer, and the ray caster's ground truth.
  Camera camera;
  camera.projection = Projection::kPerspective;
  camera.azimuth_deg = 30;
  camera.elevation_deg = 20;
  camera.distance = 4.0;
  camera.fov_y_deg = 40;
  camera.width = camera.height = o.image_size;
  FrameTiming timing;
  auto frame = view_field(field_path, camera, o.threads, &timing);
  if (!frame.ok()) return report_error("demo", frame.status());
  RenderOptions render;
  render.threads = o.threads;
  render.progress = Progress::Mode::kQuiet;
  auto truth_image = render_image(*scene, camera, render);
  if (!truth_image.ok()) return report_error("demo", truth_image.status());
  RgbaImage truth = image_to_frame(*truth_image);
  const std::string view_path = (fs::path(dir) / "view.png").string();
  const std::string truth_path = (fs::path(dir) / "truth.png").string();
  if (Status s = write_rgba_image(view_path, *frame, {}); !s.ok()) return report_error("demo", s);
  if (Status s = write_rgba_image(truth_path, truth, {}); !s.ok()) return report_error("demo", s);
  std::printf("[4/5] view: %dx%d perspective, lookup %.1f ms, drawing %.1f ms -> %s (ground truth %s, %.1f s)\n",
              camera.width, camera.height, 1e3 * timing.lookup_seconds, 1e3 * timing.draw_seconds,
              view_path.c_str(), truth_path.c_str(), clock.lap());

  // 5. Accuracy: the converted field, and a field sampled from exact rays (the best case).
  const std::string exact_path = (fs::path(dir) / (o.scene + "-exact.slf")).string();
  build.metadata = {{"source", "slf demo: " + o.scene + ", exact rays"}};
  build.proxy.reset();
  build.progress = Progress::Mode::kQuiet;
  auto exact_report = build_field(*scene, build, exact_path);
  if (!exact_report.ok()) return report_error("demo", exact_report.status());
  FrameTiming exact_timing;
  auto exact_frame = view_field(exact_path, camera, o.threads, &exact_timing);
  if (!exact_frame.ok()) return report_error("demo", exact_frame.status());
  const std::string compare_path = (fs::path(dir) / "compare.png").string();
  if (Status s = write_rgba_image(compare_path, side_by_side({&truth, &*frame, &*exact_frame}), {}); !s.ok())
    return report_error("demo", s);
  std::printf("[5/5] PSNR against ground truth: converted from the cube %.2f dB, from exact rays %.2f dB; "
              "truth | converted | exact -> %s (%.1f s)\n",
              psnr_rgb(*frame, truth), psnr_rgb(*exact_frame, truth), compare_path.c_str(), clock.lap());
  std::printf("slf demo: done in %.1f s\n", total.lap());
  return kExitOk;
}

std::function<int()> setup_demo(CLI::App& sub) {
  auto o = std::make_shared<DemoOptions>();
  sub.add_option("-o,--output", o->out_dir, "Folder for the demo's outputs (created)")->capture_default_str();
  sub.add_option("--scene", o->scene, "Built-in scene: textured-mesh (opaque, textured), phantom or ct-volume")
      ->check(CLI::IsMember(builtin_scene_names()))->capture_default_str();
  sub.add_option("--cameras", o->cube_cameras, "Cameras per side of each cube slab")
      ->check(CLI::Range(2, 64))->capture_default_str();
  sub.add_option("--pixels", o->cube_pixels, "Pixels per side of each cube image")
      ->check(CLI::Range(8, 1024))->capture_default_str();
  sub.add_flag("--quadrilinear", o->quadrilinear, "Resample quadrilinearly instead of through the depth proxy (or fitted volume)");
  sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  sub.add_option("--positional-level", o->positional_level, "Octahedral positional sphere level")
      ->check(CLI::Range(0, 8))->capture_default_str();
  sub.add_option("--directional-level", o->directional_level, "Directional sphere level")
      ->check(CLI::Range(0, 6))->capture_default_str();
  sub.add_option("--alpha", o->alpha, "Fraction of wavelet coefficients kept")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sub.add_option("--size", o->image_size, "Side of the rendered view in pixels")
      ->check(CLI::Range(16, 4096))->capture_default_str();
  return [o] { return run_demo(*o); };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(demo, "demo",
                     "Run the main job on a built-in scene: cube -> fitted, resampled (depth proxy; a fitted volume for a translucent scene) .slf -> validate -> view -> PSNR",
                     slf::cli::setup_demo)
