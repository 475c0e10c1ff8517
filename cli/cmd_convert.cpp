// slf convert: light slabs, lumigraph cubes and camera grids -> a spherical light field.
#include <CLI/CLI.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "cli/command.h"
#include "cli/options.h"
#include "converters/depth/conversion.h"
#include "converters/depth/depth_maps.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "converters/slab_source.h"
#include "converters/text_tokens.h"
#include "format/mesh/mesh.h"

namespace slf::cli {
namespace {

struct ConvertArgs {
  std::string input, output, input_type = "auto";
  std::string base = "octahedron", map = "octahedral", filter = "interpolated", blend = "aligned";
  int positional_level = 6, directional_level = 4, group_size = 0, threads = 0, zstd_level = 3, unit_frames = 0;
  double alpha = 0.10, tau = -1, radius = 0, radius_scale = 1.0;
  bool no_vq = false, no_zstd = false, zstd = false, rgba = false, quiet = false, linear = false;
  std::string centre, background, shard;
  std::string uv_sampling = "edges", st_sampling = "pixel-centres", rows = "top-first", infinite_uv = "camera";
  bool conventions_given = false;
  std::string lif_order = "t-fastest", image_root;
  bool hci_rows_up = false, hci_cols_left = false;
  double scale = 1.0, plane_distance = 0, plane_width = 0;
  bool flip_y = false, lawnmower = false;
  std::string fit = "auto", resample = "auto", key_colour, proxy;
  double key_threshold = 0.06;
  int cameras_per_ray = 4, refine_steps = 16, hull_resolution = 96, volume_resolution = 0, volume_epochs = 12;
  bool no_occlusion = false, no_proxy_chunk = false, no_depth_maps = false;
  MeshStorageArgs mesh_storage;
  std::vector<std::string> hold_out;
};

template <typename E>
CLI::Option* choice(CLI::App& sub, const std::string& name, std::string& target, const std::map<std::string, E>& m,
                    const std::string& help) {
  std::vector<std::string> names;
  for (const auto& [k, v] : m) names.push_back(k);
  return sub.add_option(name, target, help)->check(CLI::IsMember(names))->capture_default_str();
}

int run_convert(const ConvertArgs& a) {
  InputOptions in;
  static const std::map<std::string, InputKind> kinds = {{"auto", InputKind::kAuto}, {"lid", InputKind::kLid},
                                                         {"lif", InputKind::kLif},   {"json", InputKind::kJson},
                                                         {"hci", InputKind::kHci},   {"gantry", InputKind::kGantry}};
  in.kind = kinds.at(a.input_type);
  SlabConventions conv;
  conv.uv = a.uv_sampling == "edges" ? UvSampling::kEdges : UvSampling::kCellCentres;
  conv.st = a.st_sampling == "pixel-centres" ? StSampling::kPixelCentres : StSampling::kEdges;
  conv.rows = a.rows == "top-first" ? RowOrder::kTopFirst : RowOrder::kBottomFirst;
  conv.infinite_uv = a.infinite_uv == "camera" ? InfiniteUv::kCameraDirection : InfiniteUv::kViewDirection;
  if (a.conventions_given) in.conventions = conv;
  in.lid.image_root = a.image_root;
  in.lid.threads = a.threads;
  in.lif.order = a.lif_order == "t-fastest" ? LifSampleOrder::kTFastest : LifSampleOrder::kSFastest;
  in.hci.rows_downward = !a.hci_rows_up;
  in.hci.cols_rightward = !a.hci_cols_left;
  in.hci.scale = a.scale;
  in.gantry.scale = a.scale;
  in.gantry.flip_y = a.flip_y;
  in.gantry.lawnmower = a.lawnmower;
  if (a.plane_distance > 0) in.gantry.plane_distance = a.plane_distance;
  if (a.plane_width > 0) in.gantry.plane_width = a.plane_width;

  BuildOptions o;
  static const std::map<std::string, PositionalBase> bases = {{"octahedron", PositionalBase::kOctahedron},
                                                              {"icosahedron", PositionalBase::kIcosahedron},
                                                              {"bipyramid16", PositionalBase::kBipyramid16}};
  o.positional_base = bases.at(a.base);
  o.positional_level = a.positional_level;
  o.directional_level = a.directional_level;
  o.directional_map = a.map == "octahedral" ? DirectionalMap::kOctahedral : DirectionalMap::kEqualArea;
  o.group_size = a.group_size;
  o.vq = !a.no_vq;
  o.alpha = a.alpha;
  if (a.tau >= 0) o.tau = a.tau;
  o.zstd = !a.no_zstd;
  o.zstd_level = a.zstd_level;
  o.unit_frame_groups = a.unit_frames;
  o.mesh_encoding = a.mesh_storage.encoding();
  o.store_generated_mesh = !a.mesh_storage.omit;
  o.rgba = a.rgba;
  o.colour_space = a.linear ? ColourSpace::kLinear : ColourSpace::kSrgb;
  o.threads = a.threads;
  o.progress = a.quiet ? Progress::Mode::kQuiet : Progress::Mode::kAuto;
  o.radius_scale = a.radius_scale;
  std::vector<double> v;
  if (!a.centre.empty()) {
    if (!parse_number_list(a.centre, &v) || v.size() != 3)
      return report_error("convert", InvalidArgument("--centre: expected x,y,z, got \"" + a.centre + "\""));
    o.centre = glm::dvec3(v[0], v[1], v[2]);
  }
  if (a.radius > 0) o.radius = a.radius;
  if (!a.background.empty()) {
    if (!parse_number_list(a.background, &v) || (v.size() != 3 && v.size() != 4))
      return report_error("convert", InvalidArgument("--background: expected r,g,b or r,g,b,a in [0, 1]"));
    for (size_t i = 0; i < v.size(); ++i) o.background[i] = float(v[i]);
    if (v.size() == 3) o.background[3] = 1.0f;
  }
  if (!a.shard.empty()) {
    auto slash = a.shard.find('/');
    int64_t k = -1, n = -1;
    if (slash == std::string::npos || !parse_int64(a.shard.substr(0, slash), &k) ||
        !parse_int64(a.shard.substr(slash + 1), &n) || n < 1 || k < 0 || k >= n || n > 1 << 20)
      return report_error("convert", InvalidArgument("--shard: expected k/N with 0 <= k < N, got \"" + a.shard + "\""));
    o.shard_index = int(k);
    o.shard_count = int(n);
  }
  o.metadata = {{"converter", "slf convert"}, {"source", a.input}};

  ConversionOptions co;
  static const std::map<std::string, FitMode> fits = {
      {"auto", FitMode::kAuto}, {"box", FitMode::kBox}, {"silhouette", FitMode::kSilhouette}};
  static const std::map<std::string, ResampleMode> resamples = {
      {"auto", ResampleMode::kAuto}, {"quadrilinear", ResampleMode::kQuadrilinear}, {"depth", ResampleMode::kDepth},
      {"volume", ResampleMode::kVolume}};
  co.fit = fits.at(a.fit);
  co.resample = resamples.at(a.resample);
  co.centre = o.centre;
  co.radius = o.radius;
  co.silhouette.threshold = a.key_threshold;
  co.silhouette.proxy_resolution = a.hull_resolution;
  co.silhouette.threads = a.threads;
  co.silhouette.progress = o.progress;
  if (!a.key_colour.empty()) {
    if (!parse_number_list(a.key_colour, &v) || v.size() != 3)
      return report_error("convert", InvalidArgument("--key-colour: expected r,g,b in [0, 1], got \"" + a.key_colour + "\""));
    co.silhouette.key = BackgroundKey::kColour;
    co.silhouette.key_colour = std::array<float, 3>{float(v[0]), float(v[1]), float(v[2])};
  }
  co.depth.cameras = a.cameras_per_ray;
  co.depth.occlusion = !a.no_occlusion;
  co.depth.refine_steps = a.refine_steps;
  co.volume.resolution = a.volume_resolution;
  co.volume.epochs = a.volume_epochs;
  co.depth.threads = a.threads;
  co.depth.progress = o.progress;
  if (!a.proxy.empty()) {
    auto mesh = read_mesh(a.proxy);
    if (!mesh.ok()) return report_error("convert", mesh.status().with_context("--proxy"));
    TriangleMesh proxy;
    for (const auto& p : mesh->positions) proxy.vertices.emplace_back(p);
    proxy.triangles = mesh->triangles;
    co.proxy_mesh = std::move(proxy);
  }
  std::vector<std::array<int, 2>> held_out;
  if (Status st = parse_cameras("--hold-out", a.hold_out, &held_out); !st.ok()) return report_error("convert", st);

  auto pack = load_input(a.input, in);
  if (!pack.ok()) return report_error("convert", pack.status());
  if (!held_out.empty()) {
    if (Status st = hold_out_cameras(*pack, held_out); !st.ok()) return report_error("convert", st.with_context(a.input));
  }
  if (a.proxy.empty() && !a.no_depth_maps) {
    auto shipped = shipped_depth_proxy(a.input, in, *pack);
    if (!shipped.ok()) return report_error("convert", shipped.status());
    if (*shipped) {
      std::printf("depth proxy: %s\n", (*shipped)->summary.c_str());
      co.proxy_mesh = std::move((*shipped)->mesh);
    }
  }
  SlabSourceOptions so;
  so.filter = a.filter == "nearest" ? SlabFilter::kNearest : SlabFilter::kLinear;
  so.blend = a.blend == "aligned" ? SlabBlend::kMostAligned : SlabBlend::kWeighted;
  auto source = SlabSource::Create(std::make_shared<LightPack>(std::move(*pack)), so);
  if (!source.ok()) return report_error("convert", source.status());
  auto prepared = prepare_conversion(std::shared_ptr<const SlabSource>(std::move(*source)), co, o.radius_scale);
  if (!prepared.ok()) return report_error("convert", prepared.status().with_context(a.input));
  for (const auto& w : prepared->warnings) std::fprintf(stderr, "slf convert: warning: %s\n", w.c_str());
  const HullFit& hull = prepared->hull;
  if (hull.fitted && !a.quiet)
    std::printf("fit: silhouette hull (background %s) from %d cameras (%d closed), %llu of %llu voxels kept -> "
                "centre (%g, %g, %g) radius %g%s\n",
                hull.background.c_str(), hull.cameras_used, hull.cameras_closed, (unsigned long long)hull.voxels_kept,
                (unsigned long long)hull.voxels_total, hull.centre.x, hull.centre.y, hull.centre.z, hull.radius,
                prepared->fit == "silhouette" ? "" : " (not used for the sphere)");
  if (!a.quiet) std::printf("sphere: %s, resampling: %s\n", prepared->fit.c_str(), prepared->resample.c_str());
  o.centre = prepared->centre;
  o.radius = prepared->radius;
  o.radius_scale = 1.0;
  for (const auto& kv : prepared->metadata) o.metadata.push_back(kv);
  if (prepared->proxy && !a.no_proxy_chunk) {
    o.proxy = std::move(prepared->proxy);
    o.proxy_origin = prepared->proxy_origin;
  }
  for (const auto& h : held_out) o.metadata.emplace_back("held_out", std::to_string(h[0]) + "," + std::to_string(h[1]));
  auto report = build_field(*prepared->source, o, a.output);
  if (!report.ok()) return report_error("convert", report.status());
  const BuildReport& r = *report;
  if (a.quiet) return kExitOk;
  std::printf("wrote %s: %llu vertices, %llu units, groups %llu..%llu of %llu, sphere centre (%g, %g, %g) radius %g\n",
              a.output.c_str(), (unsigned long long)r.vertex_count, (unsigned long long)r.unit_count,
              (unsigned long long)r.first_group, (unsigned long long)r.end_group, (unsigned long long)r.group_count,
              r.centre.x, r.centre.y, r.centre.z, r.radius);
  std::printf("coverage: %.2f %% of %llu rays\n", 100.0 * r.coverage(), (unsigned long long)r.rays);
  for (size_t i = 0; i < r.part_names.size(); ++i)
    std::printf("  %s: %.2f %%\n", r.part_names[i].c_str(), r.rays ? 100.0 * r.part_covered[i] / r.rays : 0.0);
  std::printf("time: %.2f s\n", r.seconds);
  return kExitOk;
}

std::function<int()> setup_convert(CLI::App& sub) {
  auto a = std::make_shared<ConvertArgs>();
  sub.description(
      "Convert a light-field source into a .slf. INPUT is a .lid (Stanford lightpack: slabs + images "
      "<basename>.<u>.<v>.<ext>), a .lif (Stanford light field file, raw or VQ), a .json slab set or "
      "lumigraph cube, an HCI benchmark folder (parameters.cfg + input_CamNNN.png) or a Stanford gantry "
      "folder (out_RR_CC_Y_X_.png). For each positional vertex p and directional cell omega the source is "
      "sampled along the viewing ray through p in direction omega; rays no slab sees get the background. "
      "Conventions: spec/converters.md.");
  sub.add_option("INPUT", a->input, "Input file or folder")->required();
  sub.add_option("-o,--output", a->output, "Output .slf (with --shard: a shard file for 'slf merge')")->required();
  sub.add_option("--input-type", a->input_type, "Input kind instead of guessing from the path")
      ->check(CLI::IsMember({"auto", "lid", "lif", "json", "hci", "gantry"}))->capture_default_str();
  auto& g = *sub.add_option_group("Field", "The spheres and the codec (paper sections 2-3)");
  g.add_option("--positional-base", a->base, "Base polyhedron of the positional sphere")
      ->check(CLI::IsMember({"octahedron", "icosahedron", "bipyramid16"}))->capture_default_str();
  g.add_option("--positional-level", a->positional_level, "Subdivision level of the positional sphere (0-10)")
      ->check(CLI::Range(0, 10))->capture_default_str();
  g.add_option("--directional-level", a->directional_level, "Directional sphere level (0-8; 4: 64x32, 5: 128x64)")
      ->check(CLI::Range(0, 8))->capture_default_str();
  g.add_option("--map", a->map, "Direction -> octahedron map")
      ->check(CLI::IsMember({"octahedral", "equal-area"}))->capture_default_str();
  auto* alpha = g.add_option("--alpha", a->alpha, "Fraction of coefficients kept per unit (0, 1]")
                    ->check(CLI::Range(1e-9, 1.0))->capture_default_str();
  auto* tau = g.add_option("--tau", a->tau, "Delete details with L2 norm below tau (instead of --alpha)")
                  ->check(CLI::NonNegativeNumber);
  alpha->excludes(tau);
  g.add_option("--group-size", a->group_size, "Units per colour table G (1-8; 0: 8 for levels <= 4, else 4)")
      ->check(CLI::Range(0, 8))->capture_default_str();
  g.add_flag("--no-vq", a->no_vq, "No colour tables: store coefficients as RGB(A) bytes");
  auto* z = g.add_flag("--zstd", a->zstd, "zstd over unit data, index and tables (the default)");
  auto* nz = g.add_flag("--no-zstd", a->no_zstd, "No zstd");
  z->excludes(nz);
  g.add_option("--zstd-level", a->zstd_level, "zstd level")->check(CLI::Range(-7, 22))->capture_default_str();
  g.add_option("--unit-frames", a->unit_frames,
               "Framed unit data (format 1.1, spec/slf.md section 8.1): the unit data as independent frames of N "
               "groups each, so a reader decodes only the frames it touches; 0: one frame (format 1.0)")
      ->check(CLI::Range(0, 1 << 20))->capture_default_str();
  add_mesh_storage_options(g, a->mesh_storage);
  g.add_flag("--rgba", a->rgba, "RGBA8 field (straight alpha; uncovered rays get the background's alpha, 0 by default)");
  g.add_flag("--linear", a->linear, "Mark the values as linear (default: sRGB-encoded, as image files hold them)");
  auto& s = *sub.add_option_group("Sampling", "Resampling the source");
  add_filter_option(s, a->filter, "Sampling in (u, v, s, t): nearest, or interpolated (quadrilinear)");
  s.add_option("--blend", a->blend, "Where several slabs see a ray: the most aligned slab, or all weighted by cos^4")
      ->check(CLI::IsMember({"aligned", "weighted"}))->capture_default_str();
  s.add_option("--fit", a->fit, "Positional sphere: fitted to the silhouettes' visual hull (silhouette), the st "
                                 "quads' box (box), or silhouette when the source has a background (auto: alpha, "
                                 "--key-colour, or a uniform colour at the image borders), else box")
      ->check(CLI::IsMember({"auto", "box", "silhouette"}))->capture_default_str();
  s.add_option("--key-colour", a->key_colour, "Background colour r,g,b in [0, 1] that silhouettes are cut from "
                                              "(default: alpha of RGBA slabs, else detected at the image borders)");
  s.add_option("--key-threshold", a->key_threshold, "Largest channel difference from the background (or alpha) "
                                                    "that still counts as background")
      ->check(CLI::Range(0.0, 0.99))->capture_default_str();
  s.add_option("--resample", a->resample, "Through a depth proxy (depth: blends the cameras nearest in angle where "
                                          "they see the ray's surface point), through a volume fitted to every "
                                          "source image inside the proxy (volume: for translucent objects), in "
                                          "(u, v, s, t) (quadrilinear), or auto: volume where the carved hull is "
                                          "not photo-consistent (a translucent object), else depth whenever there "
                                          "is a proxy")
      ->check(CLI::IsMember({"auto", "quadrilinear", "depth", "volume"}))->capture_default_str();
  s.add_option("--proxy", a->proxy, "Depth proxy mesh (.ply, .obj, .drc) in the source's frame, instead of the "
                                    "carved hull");
  s.add_flag("--no-depth-maps", a->no_depth_maps,
             "Ignore the depth maps a source ships (HCI: gt_depth_lowres_CamNNN.pfm or gt_depth_lowres.pfm), "
             "which are otherwise the depth proxy unless --proxy is given");
  s.add_flag("--no-proxy-chunk", a->no_proxy_chunk, "Do not store the depth proxy in the file (prxy chunk)");
  s.add_option("--hull-resolution", a->hull_resolution, "Voxels across the fitted sphere for the carved proxy")
      ->check(CLI::Range(8, 512))->capture_default_str();
  s.add_option("--cameras-per-ray", a->cameras_per_ray, "Depth resampling: cameras blended per ray")
      ->check(CLI::Range(1, 16))->capture_default_str();
  s.add_flag("--no-occlusion", a->no_occlusion, "Depth resampling: blend cameras even where the proxy hides the point");
  s.add_option("--refine-steps", a->refine_steps, "Depth resampling: photo-consistency depths tried per ray, "
                                                  "along its whole chord through the carved hull, or just "
                                                  "behind a given proxy's surface (0: the proxy's depth)")
      ->check(CLI::Range(0, 256))->capture_default_str();
  s.add_option("--volume-resolution", a->volume_resolution, "Volume resampling: voxels along the fitted grid's "
                                                          "side, 8 to 128 (0: 1.25 per source pixel across the "
                                                          "hull, 8 to 48: finer grids fit the cameras with "
                                                          "noise that novel views show)")
      ->check(CLI::IsMember({0}) | CLI::Range(8, 128))->capture_default_str();
  s.add_option("--volume-epochs", a->volume_epochs, "Volume resampling: passes over the source rays (at most "
                                                  "1.25 M rays each)")
      ->check(CLI::Range(1, 1000))->capture_default_str();
  s.add_option("--hold-out", a->hold_out, "Leave camera U,V of every slab out (repeatable), to score the field "
                                          "against it with 'slf export --slab ... --only U,V'");
  s.add_option("--centre", a->centre, "Positional sphere centre x,y,z (default: from --fit)");
  s.add_option("--radius", a->radius, "Positional sphere radius (default: from --fit; box: half the diagonal of the "
                                      "st quads' box; parts of the object outside are seen only along lines "
                                      "that also cross the sphere); 1e-15 to 1e15, like each centre "
                                      "component")->check(radius_range());
  s.add_option("--radius-scale", a->radius_scale, "Multiplies the derived radius")->check(CLI::PositiveNumber)
      ->capture_default_str();
  s.add_option("--background", a->background, "Colour of uncovered rays r,g,b[,a] in [0, 1] (default 0,0,0,0)");
  auto& c = *sub.add_option_group("Conventions", "Where the sources disagree (spec/converters.md)");
  auto mark = [a](const std::string&) { a->conventions_given = true; };
  c.add_option("--uv-sampling", a->uv_sampling, "Camera i at i/(nu-1) (edges) or (i+0.5)/nu (cell-centres)")
      ->check(CLI::IsMember({"edges", "cell-centres"}))->capture_default_str()->each(mark);
  c.add_option("--st-sampling", a->st_sampling, "Pixel j at (j+0.5)/ns (pixel-centres) or j/(ns-1) (edges)")
      ->check(CLI::IsMember({"pixel-centres", "edges"}))->capture_default_str()->each(mark);
  c.add_option("--rows", a->rows, "Image row order: top-first (row 0 = largest t) or bottom-first")
      ->check(CLI::IsMember({"top-first", "bottom-first"}))->capture_default_str()->each(mark);
  c.add_option("--infinite-uv", a->infinite_uv, "uv corners with w = 0: where the cameras are (camera: rays run "
                                                "along -(x,y,z)) or the rays' direction (view)")
      ->check(CLI::IsMember({"camera", "view"}))->capture_default_str()->each(mark);
  c.add_option("--lif-order", a->lif_order, "Sample order of uncompressed .lif slabs")
      ->check(CLI::IsMember({"t-fastest", "s-fastest"}))->capture_default_str();
  c.add_option("--image-root", a->image_root, "Folder the .lid/.json basenames are relative to (default: the file's)");
  auto& grid = *sub.add_option_group("Camera grids", "HCI and Stanford gantry folders");
  grid.add_flag("--hci-rows-up", a->hci_rows_up, "HCI: camera row 0 is the bottom row (default: the top row)");
  grid.add_flag("--hci-cols-left", a->hci_cols_left, "HCI: camera column 0 is the rightmost (default: leftmost)");
  grid.add_option("--scale", a->scale, "Multiplies camera positions (HCI: metres; gantry: name units)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  grid.add_flag("--flip-y", a->flip_y, "Gantry: +Y in the file names points down");
  grid.add_flag("--lawnmower", a->lawnmower, "Gantry: odd rows were shot right to left (their CC runs backwards)");
  grid.add_option("--plane-distance", a->plane_distance, "Gantry: distance of the reference plane (required)")
      ->check(CLI::PositiveNumber);
  grid.add_option("--plane-width", a->plane_width, "Gantry: width each image spans on the reference plane (required)")
      ->check(CLI::PositiveNumber);
  sub.add_option("--threads", a->threads, "Worker threads (0: all cores; the output does not depend on it)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  sub.add_option("--shard", a->shard, "Convert only shard k of N (0-based, group-aligned vertex range); join with 'slf merge'");
  sub.add_flag("-q,--quiet", a->quiet, "No progress and no report (fit, sphere, coverage, time): only warnings "
                                       "and errors");
  return [a]() { return run_convert(*a); };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(convert, "convert", "Convert light slabs, lumigraph cubes or camera grids into a .slf",
                     slf::cli::setup_convert)
