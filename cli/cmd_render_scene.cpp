// slf render-scene: ray-cast a scene (JSON, or a built-in: the phantom, the textured mesh,
// the CT volume) into ground-truth images, light slabs, lumigraph cubes or a .slf field
// sampled from exact rays.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "cli/options.h"
#include "converters/field_builder.h"
#include "format/core/checked.h"
#include "format/core/memory.h"
#include "format/core/parallel.h"
#include "format/image/image.h"
#include "scene/scene.h"
#include "viewer/view_camera.h"

namespace slf::cli {
namespace {

struct RenderSceneOptions {
  MeshStorageArgs mesh_storage;
  std::string scene_path;
  std::string builtin;
  bool phantom = false;
  bool no_skin = false;
  bool describe = false;
  std::string image;
  std::string projection = "perspective";
  double azimuth = CameraDefaults::kAzimuth, elevation = CameraDefaults::kElevation, fov = CameraDefaults::kFov;
  double distance = 0, ortho_height = 0;  // 0: fitted (place_camera) to the sphere --slf would sample
  std::string size = CameraDefaults::kSize;
  std::string up = "z";
  std::vector<double> target;  // empty: that sphere's centre
  std::string cube_dir, slab_dir, slab_face = "px", format = "png";
  int cube_uv = 8, cube_st = 64;
  double st_distance = 0.0, st_half = 1.8, uv_distance = 3.0, uv_half = 4.5;
  std::string slf_path;
  std::string positional = "octahedron";
  int positional_level = 5, directional_level = 4;
  double alpha = 0.10, radius = 0.0;
  bool rgba = false;
  bool no_proxy = false;
  int proxy_resolution = 128;
  int threads = 0;
  bool quiet = false;
};

// About how many bytes one image of `pixels` takes from rendering to its file: the float
// RGBA render, write_render's RGB copy and the encoder's samples and output.
uint64_t image_job_bytes(uint64_t pixels, ImageFileType type) {
  const uint64_t per_pixel = type == ImageFileType::kExr ? 64 : type == ImageFileType::kTiff ? 40 : 34;
  return checked_mul(pixels, per_pixel).value_or(UINT64_MAX);
}

// The sphere `--slf` would sample (derive_sphere): the default camera aims at it.
StatusOr<BoundingSphere> field_sphere(const RadianceSource& scene, const RenderSceneOptions& o) {
  BuildOptions bo;
  if (o.radius > 0.0) {
    bo.centre = glm::dvec3(0.0);
    bo.radius = o.radius;
  }
  glm::dvec3 centre(0.0);
  double radius = 0;
  SLF_RETURN_IF_ERROR(derive_sphere(scene, bo, &centre, &radius));
  return BoundingSphere{centre, radius};
}

StatusOr<Camera> make_camera(const RenderSceneOptions& o, const RadianceSource& scene) {
  Camera c;
  if (o.projection == "parallel") c.projection = Projection::kParallel;
  else if (o.projection == "perspective") c.projection = Projection::kPerspective;
  else return InvalidArgument("--projection: expected parallel or perspective");
  if (o.up == "z") c.up_axis = UpAxis::kZ;
  else if (o.up == "y") c.up_axis = UpAxis::kY;
  else return InvalidArgument("--up: expected z or y");
  SLF_ASSIGN_OR_RETURN(auto wh, parse_image_size(o.size));
  c.width = wh.first;
  c.height = wh.second;
  c.azimuth_deg = o.azimuth;
  c.elevation_deg = o.elevation;
  c.fov_y_deg = o.fov;
  CameraPlacement placement{.target = std::nullopt, .distance = o.distance, .ortho_height = o.ortho_height};
  if (!o.target.empty()) placement.target = glm::dvec3(o.target[0], o.target[1], o.target[2]);
  SLF_RETURN_IF_ERROR(place_camera(c, placement, [&] { return field_sphere(scene, o); }));
  return c;
}

StatusOr<PositionalBase> parse_base(const std::string& s) {
  if (s == "octahedron") return PositionalBase::kOctahedron;
  if (s == "icosahedron") return PositionalBase::kIcosahedron;
  return InvalidArgument("--positional: expected octahedron or icosahedron, got \"" + s + "\"");
}

int run(const RenderSceneOptions& o) {
  const char* cmd = "render-scene";
  if (o.phantom && !o.builtin.empty() && o.builtin != "phantom") {
    std::cerr << "slf render-scene: --phantom is --builtin phantom: give one of them\n";
    return kExitUsage;
  }
  const std::string builtin = o.phantom ? std::string("phantom") : o.builtin;
  if (builtin.empty() == o.scene_path.empty()) {
    std::cerr << "slf render-scene: give a SCENE.json or --builtin NAME (--phantom), not both\n";
    return kExitUsage;
  }
  if (o.no_skin && builtin != "phantom") {
    std::cerr << "slf render-scene: --no-skin is for the phantom only\n";
    return kExitUsage;
  }
  if (o.image.empty() && o.cube_dir.empty() && o.slab_dir.empty() && o.slf_path.empty() && !o.describe) {
    std::cerr << "slf render-scene: nothing to do: give --image, --cube, --slab, --slf or --describe\n";
    return kExitUsage;
  }
  if (!o.image.empty())
    if (Status s = check_render_path(o.image); !s.ok()) return report_error(cmd, s);
  std::unique_ptr<Scene> scene;
  if (builtin == "phantom") {
    PhantomOptions po;
    po.skin = !o.no_skin;
    scene = make_phantom_scene(po);
  } else if (!builtin.empty()) {
    auto made = make_builtin_scene(builtin);
    if (!made.ok()) return report_error(cmd, made.status().with_context("--builtin"));
    scene = std::move(made).value();
  } else {
    auto loaded = load_scene(o.scene_path);
    if (!loaded.ok()) return report_error(cmd, loaded.status());
    scene = std::move(loaded).value();
  }
  if (o.describe) std::cout << scene->describe() << "\n";
  RenderOptions ro;
  ro.threads = o.threads;
  ro.progress = o.quiet ? Progress::Mode::kQuiet : Progress::Mode::kAuto;

  if (!o.image.empty()) {
    auto camera = make_camera(o, *scene);
    if (!camera.ok()) return report_error(cmd, camera.status());
    const uint64_t pixels = uint64_t(camera->width) * uint64_t(camera->height);
    if (Status s = check_memory("a " + o.size + " image", image_job_bytes(pixels, image_type_from_path(o.image))); !s.ok())
      return report_error(cmd, s);
    auto image = render_image(*scene, *camera, ro);
    if (!image.ok()) return report_error(cmd, image.status());
    if (Status s = write_render(*image, o.image); !s.ok()) return report_error(cmd, s);
    if (!o.quiet) std::cerr << "wrote " << o.image << "\n";
  }
  CubeOptions co;
  co.st_half = o.st_half;
  co.uv_distance = o.uv_distance;
  co.uv_half = o.uv_half;
  co.st_distance = o.st_distance;
  co.samples_uv = o.cube_uv;
  co.samples_st = o.cube_st;
  co.extension = o.format;
  co.render = ro;
  // Each worker holds one slab image at a time: refuse before the folder exists.
  if (!o.cube_dir.empty() || !o.slab_dir.empty()) {
    const uint64_t images = uint64_t(o.cube_uv) * uint64_t(o.cube_uv);
    const uint64_t workers = std::min<uint64_t>(uint64_t(resolve_thread_count(o.threads)), images);
    const uint64_t pixels = uint64_t(o.cube_st) * uint64_t(o.cube_st);
    const std::string job = "rendering " + std::to_string(workers) + " slab image(s) of " + std::to_string(o.cube_st) +
                            " x " + std::to_string(o.cube_st) + " at once (one per worker)";
    if (Status s = check_memory(job, checked_mul(workers, image_job_bytes(pixels, image_type_from_path("x." + o.format))).value_or(UINT64_MAX));
        !s.ok())
      return report_error(cmd, s);
  }
  if (!o.cube_dir.empty()) {
    if (Status s = render_cube(*scene, co, o.cube_dir); !s.ok()) return report_error(cmd, s);
    if (!o.quiet) std::cerr << "wrote " << o.cube_dir << "/cube.lid and 6 x " << co.samples_uv * co.samples_uv
                            << " images\n";
  }
  if (!o.slab_dir.empty()) {
    const auto slabs = cube_slabs(co);
    const SlabLayout* face = nullptr;
    for (const auto& s : slabs)
      if (s.name == "cube_" + o.slab_face) face = &s;
    if (!face) {
      std::cerr << "slf render-scene: --face: expected px, nx, py, ny, pz or nz\n";
      return kExitUsage;
    }
    if (Status s = render_slab_images(*scene, *face, o.slab_dir, o.format, ro); !s.ok()) return report_error(cmd, s);
    if (Status s = write_slab_lid({*face}, o.slab_dir, "slab.lid", o.format); !s.ok()) return report_error(cmd, s);
    if (!o.quiet) std::cerr << "wrote " << o.slab_dir << "/slab.lid\n";
  }
  if (!o.slf_path.empty()) {
    BuildOptions bo;
    auto base = parse_base(o.positional);
    if (!base.ok()) return report_error(cmd, base.status());
    bo.positional_base = *base;
    bo.positional_level = o.positional_level;
    bo.directional_level = o.directional_level;
    bo.alpha = o.alpha;
    bo.threads = o.threads;
    bo.progress = ro.progress;
    if (o.radius > 0.0) {
      bo.centre = glm::dvec3(0.0);
      bo.radius = o.radius;
    }
    bo.rgba = o.rgba;
    bo.mesh_encoding = o.mesh_storage.encoding();
    bo.store_generated_mesh = !o.mesh_storage.omit;
    bo.metadata.push_back({"source", builtin.empty() ? o.scene_path : "built-in scene " + builtin});
    bo.metadata.push_back({"sampling", "exact rays from slf render-scene"});
    // The scene's own surface is the exact depth proxy, so an exact-ray field renders sharp
    // through `slf view --depth-correct` too.
    uint64_t proxy_triangles = 0;
    if (!o.no_proxy) {
      SurfaceOptions so;
      so.resolution = o.proxy_resolution;
      so.threads = o.threads;
      auto surface = scene->surface(so);
      if (!surface.ok()) return report_error(cmd, surface.status().with_context("the scene's surface"));
      proxy_triangles = surface->triangles.size();
      if (proxy_triangles > 0) {
        bo.proxy = std::move(surface).value();
        bo.proxy_origin = ProxyOrigin::kSceneSurface;
        bo.metadata.push_back({kProxySurfaceKey, scene->is_surface() ? kProxySurfaceExact : "first-hit iso-surface"});
      }
    }
    // The scene's samples are premultiplied; a 4-channel field holds straight alpha.
    const StraightAlphaSource straight(*scene);
    const RadianceSource& source = o.rgba ? static_cast<const RadianceSource&>(straight) : *scene;
    auto report = build_field(source, bo, o.slf_path);
    if (!report.ok()) return report_error(cmd, report.status());
    if (!o.quiet)
      std::cerr << "wrote " << o.slf_path << ": " << report->vertex_count << " vertices, coverage "
                << report->coverage() * 100.0 << " %, depth proxy "
                << (proxy_triangles > 0 ? "the scene's surface, " + std::to_string(proxy_triangles) + " triangles"
                                        : std::string("none")) << "\n";
  }
  return kExitOk;
}

std::function<int()> setup_render_scene(CLI::App& sub) {
  auto o = std::make_shared<RenderSceneOptions>();
  sub.add_option("scene", o->scene_path, "Scene description (JSON, spec/scene.md)");
  sub.add_option("--builtin", o->builtin,
                 "A built-in scene (spec/scene.md 1.4): phantom (the Kak-Slaney 3-D Shepp-Logan head), "
                 "textured-mesh (an opaque textured torus and post), ct-volume (a 16-bit raw CT head)")
      ->check(CLI::IsMember(builtin_scene_names()));
  sub.add_flag("--phantom", o->phantom, "The same as --builtin phantom (the embedded default)");
  sub.add_flag("--no-skin", o->no_skin, "With the phantom: leave out the semi-transparent skin ellipsoid");
  sub.add_flag("--describe", o->describe, "Print what the scene holds and which effects it computes");
  sub.add_option("--image", o->image,
                 "Ground-truth image: .png (8-bit RGB), .exr (float RGBA, premultiplied), .tif (16-bit RGB)");
  sub.add_option("--projection", o->projection, "parallel or perspective")->capture_default_str();
  sub.add_option("--azimuth", o->azimuth, "Orbit azimuth in degrees (up z: 0 = eye on +x, 90 = on +y)")
      ->capture_default_str()
      ->check(finite_camera_number(false));
  sub.add_option("--elevation", o->elevation, "Orbit elevation in degrees (90 = above)")->capture_default_str()
      ->check(finite_camera_number(false));
  sub.add_option("--distance", o->distance,
                 "Eye distance from the target (default: the sphere --slf samples fills 90 % of the view, "
                 "as 'slf view' fits a field's sphere)")
      ->check(finite_camera_number(true));
  sub.add_option("--fov", o->fov, "Perspective: full vertical field of view in degrees")->capture_default_str()
      ->check(finite_camera_number(true));
  sub.add_option("--ortho-height", o->ortho_height,
                 "Parallel: full vertical extent of the view (default: fit that sphere)")
      ->check(finite_camera_number(true));
  sub.add_option("--size", o->size, "Image size WxH, at most " + std::to_string(CameraDefaults::kMaxSide) +
                                     " a side (as 'slf view')")->capture_default_str();
  sub.add_option("--up", o->up, "Up axis: z or y (spec/scene.md, camera model)")->capture_default_str();
  sub.add_option("--target", o->target, "Orbit centre X,Y,Z (or x y z; default: the centre of that sphere)")
      ->delimiter(',')
      ->expected(3);
  sub.add_option("--cube", o->cube_dir, "Write a lumigraph cube (6 slabs, cube.lid + images) into this folder");
  sub.add_option("--slab", o->slab_dir, "Write one slab (slab.lid + images), the cube face --face");
  sub.add_option("--face", o->slab_face, "With --slab: px, nx, py, ny, pz or nz")->capture_default_str();
  sub.add_option("--format", o->format, "Slab image format: png, exr or tif")->capture_default_str();
  sub.add_option("--cube-uv", o->cube_uv, "Cameras per side of each slab")
      ->check(CLI::Range(1, kMaxSlabCameras))->capture_default_str();
  sub.add_option("--cube-st", o->cube_st, "Pixels per side of each slab image")
      ->check(CLI::Range(1, kMaxSlabPixels))->capture_default_str();
  sub.add_option("--st-distance", o->st_distance,
                 "Distance of each face's st plane from the centre (0: all through the centre)")
      ->capture_default_str();
  sub.add_option("--st-half", o->st_half, "Half size of each st quad")->capture_default_str();
  sub.add_option("--uv-distance", o->uv_distance, "Distance of the uv (camera) planes from the centre")
      ->capture_default_str();
  sub.add_option("--uv-half", o->uv_half, "Half size of each uv quad")->capture_default_str();
  sub.add_option("--slf", o->slf_path, "Write a .slf field sampled from exact rays (no slab resampling)");
  sub.add_option("--positional", o->positional, "With --slf: octahedron or icosahedron")->capture_default_str();
  sub.add_option("--positional-level", o->positional_level, "With --slf: positional subdivision level")
      ->capture_default_str();
  sub.add_option("--directional-level", o->directional_level, "With --slf: directional level")
      ->capture_default_str();
  sub.add_option("--alpha", o->alpha, "With --slf: fraction of wavelet coefficients kept")->capture_default_str();
  sub.add_option("--radius", o->radius,
                 "With --slf: positional sphere radius about the origin (default: from the scene's bounds); "
                 "1e-15 to 1e15")->check(radius_range());
  add_mesh_storage_options(sub, o->mesh_storage, "With --slf: ");
  sub.add_flag("--rgba", o->rgba,
               "With --slf: 4 channels, straight alpha (rays that see nothing have alpha 0), so the field "
               "composites over other geometry in hybrid views");
  sub.add_flag("--no-proxy", o->no_proxy,
               "With --slf: do not store the scene's surface as the depth proxy (prxy chunk)");
  sub.add_option("--proxy-resolution", o->proxy_resolution,
                 "With --slf, volume scenes: voxels along the longest side of the grid the first-hit "
                 "surface is carved in (mesh scenes store their own triangles)")
      ->check(CLI::Range(4, 1024))->capture_default_str();
  sub.add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  sub.add_flag("--quiet", o->quiet, "No progress output");
  return [o]() { return run(*o); };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(render_scene, "render-scene",
                     "Ray-cast a scene (or a built-in one) into images, slabs, cubes or a .slf",
                     slf::cli::setup_render_scene)
