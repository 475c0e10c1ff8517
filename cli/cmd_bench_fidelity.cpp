// slf bench --fidelity (see bench_fidelity.h).
#include "cli/bench_fidelity.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "cli/bench_truth.h"
#include "cli/command.h"
#include "converters/depth/conversion.h"
#include "converters/exporters.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "format/core/parallel.h"
#include "scene/scene.h"
#include "viewer/depth_corrected_view.h"
#include "viewer/hybrid_view.h"
#include "viewer/output_image.h"
#include "viewer/reader_colour_source.h"

namespace slf::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Variant {
  const char* name;
  FitMode fit;
  ResampleMode resample;
};
constexpr Variant kVariants[] = {
    {"box, quadrilinear", FitMode::kBox, ResampleMode::kQuadrilinear},
    {"silhouette, quadrilinear", FitMode::kSilhouette, ResampleMode::kQuadrilinear},
    {"silhouette, depth", FitMode::kSilhouette, ResampleMode::kDepth},
    // Only where the depth row found the hull not photo-consistent: what slf convert then does.
    {"silhouette, volume", FitMode::kSilhouette, ResampleMode::kVolume},
};

struct Score {
  double mean = 0, worst = 0;
};

StatusOr<Score> score_field(const std::string& path, RenderBackend* backend, const Views& views, int threads) {
  OpenFieldOptions open;
  open.threads = threads;
  SLF_ASSIGN_OR_RETURN(LoadedField loaded, open_field(path, open));
  SLF_ASSIGN_OR_RETURN(FieldRenderer renderer, FieldRenderer::Create(std::move(loaded.geometry), loaded.source.get()));
  HybridView view(backend, &renderer, {});
  ViewOptions vo;
  vo.filter = ColourFilter::kInterpolated;
  std::vector<double> psnr(views.cameras.size());
  auto on_frame = [&](int k, const RgbaImage& image) -> Status {
    psnr[size_t(k)] = masked_psnr(image, views.truth[size_t(k)], views.mask[size_t(k)]);
    return Status();
  };
  SLF_RETURN_IF_ERROR(run_turntable(view, views.cameras[0], int(views.cameras.size()), vo, on_frame).status());
  Score s{0, kPsnrCapDb};
  for (double p : psnr) {
    s.mean += p / double(psnr.size());
    s.worst = std::min(s.worst, p);
  }
  return s;
}

// The per-pixel CPU renderer over every view: plain (proxy null: each pixel's own ray,
// Field::ray), depth-corrected through the proxy by ray selection, and by vertex directions
// (Field::ray_through). Each pass renders the turntable with fresh renderers of the three
// kinds, kept from view to view as the viewer keeps one (their lookup cursors warm up over
// the views as they do there), the kinds interleaved view by view on the same threads; a
// view's frame time is its least over kFramePasses passes. So no kind is timed under a
// different load than the others, and a busy moment inflates one pass, not the ratio (the
// report's first versions ran each kind's turntable once, one after another, and read
// 2.6-3.2x for the same exact-ray row). Rendering one view again with the same renderer
// would not do: its cursors then hold every decoded path, which halves the plain frame and
// measures a still picture, not a turntable.
constexpr int kFramePasses = 3;

struct PixelScore {
  Score score{0, kPsnrCapDb};
  double frame_s = 0;             // mean over the views of the least wall time of a frame
  double corrected_share = 0;     // of the pixels in the sphere, those the proxy corrected
};

struct PixelScores {
  PixelScore plain, corrected, vertex;
};

StatusOr<PixelScores> score_per_pixel(const Field& field, const MeshIntersector* proxy, const Views& views,
                                      int threads, const fs::path& images) {
  PixelScores scores;
  PixelScore* out[3] = {&scores.plain, &scores.corrected, &scores.vertex};
  const char* png[3] = {"-plain.png", "-corrected.png", "-vertex.png"};
  const size_t n_views = views.cameras.size();
  const double n = double(n_views);
  std::vector<std::array<double, 3>> least(n_views, {std::numeric_limits<double>::infinity(),
                                                     std::numeric_limits<double>::infinity(),
                                                     std::numeric_limits<double>::infinity()});
  int64_t sphere[3] = {0, 0, 0}, corrected[3] = {0, 0, 0};
  for (int pass = 0; pass < kFramePasses; ++pass) {
    DepthCorrectedRenderer renderers[3] = {DepthCorrectedRenderer(field, nullptr, threads),
                                           DepthCorrectedRenderer(field, proxy, threads),
                                           DepthCorrectedRenderer(field, proxy, threads)};
    for (size_t k = 0; k < n_views; ++k)
      for (int i = 0; i < 3; ++i) {
        DepthCorrectOptions options;
        options.filter = ColourFilter::kInterpolated;
        options.mode = i == 2 ? DepthCorrectMode::kVertexDirections : DepthCorrectMode::kNearestRays;
        DepthCorrectStats stats;
        SLF_ASSIGN_OR_RETURN(RgbaImage image, renderers[i].render(views.cameras[k], options, &stats));
        least[k][size_t(i)] = std::min(least[k][size_t(i)], stats.seconds);
        if (pass > 0) continue;  // the same picture every pass
        const double p = masked_psnr(image, views.truth[k], views.mask[k]);
        out[i]->score.mean += p / n;
        out[i]->score.worst = std::min(out[i]->score.worst, p);
        sphere[i] += stats.sphere_pixels;
        corrected[i] += stats.corrected_pixels;
        if (k == 0 && !images.empty()) SLF_RETURN_IF_ERROR(write_rgba_image(images.string() + png[i], image, {}));
      }
  }
  for (int i = 0; i < 3; ++i) {
    for (size_t k = 0; k < n_views; ++k) out[i]->frame_s += least[k][size_t(i)] / n;
    out[i]->corrected_share = sphere[i] > 0 ? double(corrected[i]) / double(sphere[i]) : 0.0;
  }
  return scores;
}

// Plain and depth-corrected per-pixel rendering of one field with its own proxy chunk, as
// report fields (issue 13's measurement); `images`: view 0 of each as PNG with this prefix.
StatusOr<json> depth_correct_scores(const std::string& path, const Views& views, int threads,
                                    const fs::path& images) {
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> field, Field::Open(path));
  SLF_ASSIGN_OR_RETURN(const MeshIntersector* proxy, field->proxy_intersector());
  if (!proxy) return InvalidArgument("'" + path + "' has no depth proxy");
  SLF_ASSIGN_OR_RETURN(PixelScores s, score_per_pixel(*field, proxy, views, threads, images));
  const PixelScore &plain = s.plain, &corrected = s.corrected, &vertex = s.vertex;
  return json{{"plain_psnr_db", plain.score.mean},          {"plain_psnr_min_db", plain.score.worst},
              {"vertex_psnr_db", vertex.score.mean},        {"vertex_frame_ms", 1e3 * vertex.frame_s},
              {"corrected_psnr_db", corrected.score.mean},  {"corrected_psnr_min_db", corrected.score.worst},
              {"corrected_gain_db", corrected.score.mean - plain.score.mean},
              {"plain_frame_ms", 1e3 * plain.frame_s},      {"corrected_frame_ms", 1e3 * corrected.frame_s},
              {"frame_time_ratio", plain.frame_s > 0 ? corrected.frame_s / plain.frame_s : 0.0},
              {"corrected_pixel_share", corrected.corrected_share}};
}

void log_depth_correct(const char* scene, int n, const char* field, const json& dc) {
  std::fprintf(stderr,
               "fidelity: %s %dx%d %s per pixel: plain %.2f dB, depth-corrected %.2f dB (%+.2f; vertex directions "
               "%.2f dB), %.0f / %.0f / %.0f ms\n",
               scene, n, n, field, dc["plain_psnr_db"].get<double>(), dc["corrected_psnr_db"].get<double>(),
               dc["corrected_gain_db"].get<double>(), dc["vertex_psnr_db"].get<double>(),
               dc["plain_frame_ms"].get<double>(), dc["corrected_frame_ms"].get<double>(),
               dc["vertex_frame_ms"].get<double>());
}

// The truth of view 0 as a PNG (beside the rendered ones).
Status write_truth_png(const Views& views, const fs::path& path) {
  const Camera& c = views.cameras[0];
  RgbaImage image;
  image.width = c.width;
  image.height = c.height;
  image.rgba.resize(size_t(c.width) * size_t(c.height) * 4);
  for (size_t i = 0; i < size_t(c.width) * size_t(c.height); ++i) {
    for (int ch = 0; ch < 3; ++ch) image.rgba[i * 4 + size_t(ch)] = views.truth[0][i * 3 + size_t(ch)];
    image.rgba[i * 4 + 3] = 255;
  }
  return write_rgba_image(path.string(), image, {});
}

// The codec settings of every field in the report, at the given levels and sphere.
BuildOptions field_options(const FidelityBenchOptions& o, int positional_level, int directional_level, double alpha,
                           const glm::dvec3& centre, double radius, int threads) {
  BuildOptions b;
  b.positional_level = positional_level;
  b.directional_level = directional_level;
  b.alpha = alpha;
  b.centre = centre;
  b.radius = radius;
  b.threads = threads;
  b.progress = o.progress;
  return b;
}

struct Measured {
  BuildReport build;
  double seconds = 0;  // building the field
  uint64_t bytes = 0;
  Score score;
};

// Builds `path` from `source` and scores its views against the truth.
StatusOr<Measured> build_and_score(const RadianceSource& source, const BuildOptions& options, const fs::path& path,
                                   RenderBackend* backend, const Views& views, int threads) {
  Measured m;
  const auto t0 = std::chrono::steady_clock::now();
  SLF_ASSIGN_OR_RETURN(m.build, build_field(source, options, path.string()));
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  m.bytes = fs::file_size(path, ec);
  SLF_ASSIGN_OR_RETURN(m.score, score_field(path.string(), backend, views, threads));
  return m;
}

// PSNR of the field against the held-out cameras' own images (every sample of them).
StatusOr<double> held_out_psnr(const std::string& path, const LightPack& reference, const CameraFilter& cameras,
                               int threads) {
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> field, Field::Open(path));
  FieldSource source(*field, Filter::kInterpolated);
  std::vector<SlabDescription> geometry;
  for (const auto& slab : reference.slabs) geometry.push_back(slab.description());
  SlabExportOptions eo;
  eo.conventions = reference.conventions;
  eo.threads = threads;
  eo.cameras = cameras;
  CoverageMask covered;
  SLF_ASSIGN_OR_RETURN(LightPack exported, resample_slabs(source, geometry, eo, &covered));
  SLF_ASSIGN_OR_RETURN(SlabScores scores, score_slabs(reference, exported, covered, cameras));
  return std::min(kPsnrCapDb, scores.all.psnr);
}

std::string markdown(const json& report) {
  std::ostringstream md;
  const json& st = report["settings"];
  md << "# Conversion fidelity\n\n"
     << (report.contains("partial") ? "**Partial**: the run had not finished when this was written.\n\n" : "")
     << "Lumigraph cubes (6 slabs of n x n cameras, " << st["cube_pixels"].get<int>() << " x "
     << st["cube_pixels"].get<int>() << " pixels) ray-cast from each scene, converted at octahedron level "
     << st["positional_level"].get<int>() << " / directional level " << st["directional_level"].get<int>()
     << ", alpha " << fmt("%g", st["alpha"].get<double>()) << "; " << st["views"].get<int>() << " perspective views ("
     << st["image_side"].get<int>() << " px, elevation 20 degrees, interpolated lookup) scored against the ray "
     << "caster (PSNR over the pixels whose ray meets the scene's box). *exact* is the field sampled from the "
     << "scene's exact rays at the silhouette-fitted sphere: what the representation can hold there. Every "
     << "conversion leaves camera (n/2 - 1, n/2) of each slab out; *held-out* is the PSNR of the field "
     << "exported into those cameras against their own images (photographs the conversion never saw). "
     << "*silhouette, volume* (only where the depth row's hull was not photo-consistent: a translucent object) "
     << "fits an emission-absorption volume to the source images inside the hull, as `slf convert` then does "
     << "by default.\n\n"
     << "| scene | cameras | fit, resampling | radius | mean PSNR | worst | vs exact | held-out PSNR | convert s | M rays/s |\n"
     << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : report["rows"]) {
    md << "| " << r["scene"].get<std::string>() << " | " << r["cameras"].get<int>() << "x" << r["cameras"].get<int>()
       << " | " << r["variant"].get<std::string>() << " | " << fmt("%.3f", r["radius"].get<double>()) << " | "
       << fmt("%.2f", r["psnr_db"].get<double>()) << " | " << fmt("%.2f", r["psnr_min_db"].get<double>()) << " | "
       << fmt("%+.2f", r["vs_exact_db"].get<double>()) << " | "
       << (r.contains("held_out_psnr_db") ? fmt("%.2f", r["held_out_psnr_db"].get<double>()) : std::string("")) << " | "
       << fmt("%.1f", r["convert_s"].get<double>()) << " | "
       << fmt("%.2f", r["rays_per_s"].get<double>() / 1e6) << " |\n";
  }
  if (report.contains("levels")) {
    md << "\nWhat a level costs (textured mesh, 8x8 cameras, silhouette sphere; depth-resampled and exact-ray "
          "fields):\n\n| levels (positional / directional) | vertices | fields | size MB | mean PSNR | worst | "
          "convert s |\n|---|---|---|---|---|---|---|\n";
    for (const json& r : report["levels"])
      md << "| " << r["positional_level"].get<int>() << " / " << r["directional_level"].get<int>() << " | "
         << r["vertices"].get<uint64_t>() << " | " << r["variant"].get<std::string>() << " | "
         << fmt("%.1f", double(r["bytes"].get<uint64_t>()) / 1e6) << " | " << fmt("%.2f", r["psnr_db"].get<double>())
         << " | " << fmt("%.2f", r["psnr_min_db"].get<double>()) << " | " << fmt("%.1f", r["convert_s"].get<double>())
         << " |\n";
  }
  md << "\n## Depth-corrected rendering\n\nThe same fields rendered per pixel on the CPU (interpolated lookup, same "
        "views and threads; `slf view --depth-correct`): *plain* blends the three vertex samples along the pixel's own "
        "direction (Field::ray, the paper's method); where the pixel's ray meets the file's proxy at x (the scene's "
        "surface for exact rays, the carved visual hull refined by photo-consistency for depth conversions), "
        "*corrected* blends the 4 stored "
        "rays that meet the surface nearest x among the cells within 2 cell angles of the pixel's direction (ULR "
        "ray selection, occluded rays skipped; pixels that miss the proxy blend stored rays that miss it too; the "
        "default), *vertex dirs* looks up at each vertex the direction towards x (Field::ray_through, "
        "the Lumigraph's correction). A hull the conversion found not photo-consistent (the translucent volumes': "
        "the bare hull is stored) is not used, as the viewer does not use it: every pixel plain, share 0 %. "
        "*share*: pixels in the sphere whose ray met the proxy.\n\n"
        "| scene | cameras | field | levels | plain PSNR | corrected | gain | vertex dirs | worst plain / corrected | "
        "frame ms plain / corrected | ratio | share |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto dc_row = [&](const std::string& scene, const std::string& grid, const std::string& field, int pl, int dl,
                    const json& dc) {
    md << "| " << scene << " | " << grid << " | " << field << " | " << pl << " / " << dl << " | "
       << fmt("%.2f", dc["plain_psnr_db"].get<double>()) << " | " << fmt("%.2f", dc["corrected_psnr_db"].get<double>())
       << " | " << fmt("%+.2f", dc["corrected_gain_db"].get<double>()) << " | "
       << fmt("%.2f", dc["vertex_psnr_db"].get<double>()) << " | " << fmt("%.2f", dc["plain_psnr_min_db"].get<double>()) << " / "
       << fmt("%.2f", dc["corrected_psnr_min_db"].get<double>()) << " | "
       << fmt("%.0f", dc["plain_frame_ms"].get<double>()) << " / " << fmt("%.0f", dc["corrected_frame_ms"].get<double>())
       << " | " << fmt("%.2f", dc["frame_time_ratio"].get<double>()) << " | "
       << fmt("%.0f %%", 100.0 * dc["corrected_pixel_share"].get<double>()) << " |\n";
  };
  for (const json& r : report["rows"])
    if (r.contains("depth_correct"))
      dc_row(r["scene"].get<std::string>(), std::to_string(r["cameras"].get<int>()) + "x" +
             std::to_string(r["cameras"].get<int>()), r["variant"].get<std::string>(),
             st["positional_level"].get<int>(), st["directional_level"].get<int>(), r["depth_correct"]);
  if (report.contains("levels"))
    for (const json& r : report["levels"])
      if (r.contains("depth_correct"))
        dc_row("textured-mesh", "8x8", r["variant"].get<std::string>(), r["positional_level"].get<int>(),
               r["directional_level"].get<int>(), r["depth_correct"]);
  md << "\nTargets (issue 12), for slf convert's default (silhouette + volume where it was fitted, else + depth): "
        "within 1 dB of the exact-ray field from 8x8 cameras and within 3 dB from 4x4; held-out PSNR at least "
        "3 dB above quadrilinear at 4x4. Issue 13: "
        "depth-corrected at least 4 dB above plain on exact-ray fields at levels 6 / 4, 3 dB on converted ones, "
        "frame time at most 3x plain (checked at the report's levels; the --small report's level 5 is marked).\n\n";
  for (const json& t : report["targets"])
    md << "- " << t["what"].get<std::string>() << ": "
       << (t.contains("value_x") ? fmt("%.2f", t["value_x"].get<double>()) + " x, "
                                 : fmt("%.2f", t["value_db"].get<double>()) + " dB, ")
       << (t["met"].get<bool>() ? "met" : "**not met**") << "\n";
  return md.str();
}

const json* find_row(const json& rows, const std::string& scene, int cameras, const std::string& variant) {
  for (const json& r : rows)
    if (r["scene"] == scene && r["cameras"] == cameras && r["variant"] == variant) return &r;
  return nullptr;
}

// The targets, per scene and grid, from the rows.
json targets(const json& rows, const std::string& levels) {
  json out = json::array();
  for (const json& r : rows) {
    if (r.contains("depth_correct")) {
      const json& dc = r["depth_correct"];
      const bool exact = r["variant"] == "exact rays";
      const std::string what = r["scene"].get<std::string>() + " " + std::to_string(r["cameras"].get<int>()) + "x" +
                               std::to_string(r["cameras"].get<int>()) + " " + r["variant"].get<std::string>() +
                               " at " + levels;
      const double gain = dc["corrected_gain_db"].get<double>();
      out.push_back({{"what", what + ": depth-corrected gain over plain"}, {"value_db", gain},
                     {"met", gain >= (exact ? 4.0 : 3.0)}});
      const double ratio = dc["frame_time_ratio"].get<double>();
      out.push_back({{"what", what + ": depth-corrected frame time over plain"}, {"value_x", ratio},
                     {"met", ratio <= 3.0}});
    }
    // slf convert's default: the volume where one was fitted, else depth.
    const std::string scene = r["scene"];
    const int n = r["cameras"];
    const std::string variant = r["variant"];
    if (variant != "silhouette, volume" &&
        (variant != "silhouette, depth" || find_row(rows, scene, n, "silhouette, volume")))
      continue;
    const std::string method = variant == "silhouette, volume" ? "volume" : "depth";
    const std::string grid = std::to_string(n) + "x" + std::to_string(n);
    if (n == 8 || n == 4) {
      double gap = -r["vs_exact_db"].get<double>();
      out.push_back({{"what", scene + " " + grid + ": " + method + " below exact rays"}, {"value_db", gap},
                     {"met", gap <= (n == 8 ? 1.0 : 3.0)}});
    }
    if (n == 4) {
      const json* q = find_row(rows, scene, n, "silhouette, quadrilinear");
      if (q) {
        double gain = r["held_out_psnr_db"].get<double>() - (*q)["held_out_psnr_db"].get<double>();
        out.push_back({{"what", scene + " " + grid + ": held-out gain of " + method + " over quadrilinear"},
                       {"value_db", gain}, {"met", gain >= 3.0}});
      }
    }
  }
  return out;
}

}  // namespace

StatusOr<int> run_fidelity_bench(const FidelityBenchOptions& o) {
  const int threads = resolve_thread_count(o.threads);
  const int image_side = o.image_side > 0 ? o.image_side : (o.small ? 128 : 256);
  const int cube_pixels = o.cube_pixels > 0 ? o.cube_pixels : (o.small ? 64 : 128);
  std::vector<int> grids = o.cameras;
  if (grids.empty()) grids = o.small ? std::vector<int>{4, 8} : std::vector<int>{4, 8, 16};
  const double alpha = 0.15;

  std::error_code ec;
  SLF_ASSIGN_OR_RETURN(ScratchDir scratch, ScratchDir::Create("slf-fidelity"));
  const fs::path work = scratch.path();
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<RenderBackend> backend, make_osmesa_backend());

  json report;
  report["settings"] = {{"positional_level", o.positional_level}, {"directional_level", o.directional_level},
                        {"alpha", alpha},   {"views", o.views},  {"image_side", image_side},
                        {"cube_pixels", cube_pixels},           {"threads", threads}};
  json rows = json::array(), level_rows = json::array();
  auto write_reports = [&](bool partial) -> Status {
    report["rows"] = rows;
    if (!level_rows.empty()) report["levels"] = level_rows;
    report["targets"] = targets(rows, "levels " + std::to_string(o.positional_level) + " / " +
                                          std::to_string(o.directional_level));
    if (partial) report["partial"] = true;
    else report.erase("partial");
    const std::string md = markdown(report);
    if (o.out_dir.empty()) {
      std::fputs(md.c_str(), stdout);
      return Status::Ok();
    }
    std::error_code dir_ec;
    fs::create_directories(o.out_dir, dir_ec);
    if (dir_ec) return IoError("'" + o.out_dir + "': " + dir_ec.message());
    SLF_RETURN_IF_ERROR(write_text(fs::path(o.out_dir) / "fidelity.json", report.dump(2) + "\n"));
    SLF_RETURN_IF_ERROR(write_text(fs::path(o.out_dir) / "fidelity.md", md));
    if (!partial) std::printf("wrote %s/fidelity.json and fidelity.md\n", o.out_dir.c_str());
    return Status::Ok();
  };
  std::vector<std::string> names = o.scenes.empty() ? builtin_scene_names() : o.scenes;
  for (const std::string& name : names) {
    SLF_ASSIGN_OR_RETURN(std::unique_ptr<Scene> scene, make_builtin_scene(name));
    const char* scene_name = name.c_str();
    Camera base;
    base.projection = Projection::kPerspective;
    base.elevation_deg = 20;
    base.distance = 4.0;
    base.fov_y_deg = 40;
    base.width = base.height = image_side;
    SLF_ASSIGN_OR_RETURN(Views views, render_truth_views(*scene, base, o.views, threads, o.progress));
    // The scene's own surface: the exact-ray fields' proxy, as render-scene --slf stores it.
    SurfaceOptions surface_options;
    surface_options.threads = threads;
    SLF_ASSIGN_OR_RETURN(TriangleMesh surface, scene->surface(surface_options));
    if (!o.images_dir.empty()) {
      fs::create_directories(o.images_dir, ec);
      if (ec) return IoError("'" + o.images_dir + "': " + ec.message());
      SLF_RETURN_IF_ERROR(write_truth_png(views, fs::path(o.images_dir) / (name + "-truth.png")));
    }
    for (int n : grids) {
      const fs::path cube_dir = work / (std::string(scene_name) + "-" + std::to_string(n));
      CubeOptions cube;
      cube.samples_uv = n;
      cube.samples_st = cube_pixels;
      cube.render.threads = threads;
      cube.render.progress = o.progress;
      SLF_RETURN_IF_ERROR(render_cube(*scene, cube, cube_dir.string()));
      SLF_ASSIGN_OR_RETURN(LightPack reference, load_input((cube_dir / "cube.lid").string()));
      LightPack pack = reference;
      CameraFilter held;
      held.only = {{n / 2 - 1, n / 2}};
      SLF_RETURN_IF_ERROR(hold_out_cameras(pack, held.only));
      SLF_ASSIGN_OR_RETURN(std::unique_ptr<SlabSource> slabs_u,
                           SlabSource::Create(std::make_shared<const LightPack>(std::move(pack))));
      std::shared_ptr<const SlabSource> slabs(std::move(slabs_u));
      glm::dvec3 fitted_centre(0.0);
      double fitted_radius = 0;
      std::shared_ptr<const RadianceSource> depth_source;
      std::optional<TriangleMesh> depth_proxy;
      ProxyOrigin depth_proxy_origin = ProxyOrigin::kUnspecified;
      std::vector<std::pair<std::string, std::string>> depth_metadata;
      // View 0 of the plain and corrected renderings, at the first grid of 8 cameras or more.
      const bool images = !o.images_dir.empty() && n == *std::find_if(grids.begin(), grids.end(), [&](int g) {
        return g >= 8 || g == grids.back();
      });
      // Plain against depth-corrected rendering: every grid; --small only its largest.
      const bool depth_correct = !o.small || n == grids.back();
      auto image_prefix = [&](const char* field) {
        return images ? fs::path(o.images_dir) / (name + "-" + std::to_string(n) + "-" + field) : fs::path();
      };
      std::vector<json> scene_rows;
      bool translucent = false;
      for (const Variant& v : kVariants) {
        if (v.resample == ResampleMode::kVolume && !translucent) continue;
        auto t0 = std::chrono::steady_clock::now();
        ConversionOptions co;
        co.fit = v.fit;
        co.resample = v.resample;
        co.silhouette.threads = co.depth.threads = threads;
        co.silhouette.progress = co.depth.progress = o.progress;
        SLF_ASSIGN_OR_RETURN(PreparedConversion prep, prepare_conversion(slabs, co));
        const double prepare_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const fs::path field = work / "field.slf";
        BuildOptions bo = field_options(o, o.positional_level, o.directional_level, alpha, prep.centre, prep.radius,
                                        threads);
        const bool depth = v.resample == ResampleMode::kDepth && prep.proxy.has_value();
        // What slf convert records and stores (the viewer reads the proxy's photo-consistency
        // test in the metadata).
        bo.metadata = prep.metadata;
        bo.proxy = prep.proxy;
        bo.proxy_origin = prep.proxy_origin;
        if (depth) {
          depth_metadata = prep.metadata;
          depth_proxy = prep.proxy;
          depth_proxy_origin = prep.proxy_origin;
        }
        SLF_ASSIGN_OR_RETURN(Measured m, build_and_score(*prep.source, bo, field, backend.get(), views, threads));
        SLF_ASSIGN_OR_RETURN(double held_psnr, held_out_psnr(field.string(), reference, held, threads));
        if (v.fit == FitMode::kSilhouette) {
          fitted_centre = prep.centre;
          fitted_radius = prep.radius;
        }
        if (v.resample == ResampleMode::kDepth) {
          depth_source = prep.source;
          translucent = prep.translucent;
        }
        // The conversion's time: the fit and the proxy's occlusion maps, then the field.
        const double seconds = prepare_s + m.seconds;
        json row = {{"scene", scene_name},          {"cameras", n},         {"variant", v.name},
                    {"radius", prep.radius},    {"psnr_db", m.score.mean},   {"psnr_min_db", m.score.worst},
                    {"convert_s", seconds},     {"rays", m.build.rays},      {"rays_per_s", double(m.build.rays) / seconds},
                    {"coverage", m.build.coverage()}, {"held_out_psnr_db", held_psnr}};
        std::fprintf(stderr, "fidelity: %s %dx%d %s: %.2f dB (worst %.2f), held-out %.2f dB, %.1f s\n", scene_name, n,
                     n, v.name, m.score.mean, m.score.worst, held_psnr, seconds);
        if (depth && depth_correct) {
          SLF_ASSIGN_OR_RETURN(json dc, depth_correct_scores(field.string(), views, threads, image_prefix("depth")));
          log_depth_correct(scene_name, n, v.name, dc);
          row["depth_correct"] = dc;
        }
        // The volume's views as images too (its hull is not used for correction: plain).
        if (v.resample == ResampleMode::kVolume && images)
          SLF_RETURN_IF_ERROR(depth_correct_scores(field.string(), views, threads, image_prefix("volume")).status());
        scene_rows.push_back(row);
      }
      // The bound: exact rays at the fitted sphere.
      const fs::path exact_field = work / "exact.slf";
      BuildOptions exact_options = field_options(o, o.positional_level, o.directional_level, alpha, fitted_centre,
                                                 fitted_radius, threads);
      exact_options.proxy = surface;
      exact_options.proxy_origin = ProxyOrigin::kSceneSurface;
      exact_options.metadata.push_back(
          {kProxySurfaceKey, scene->is_surface() ? kProxySurfaceExact : "first-hit iso-surface"});
      SLF_ASSIGN_OR_RETURN(Measured exact,
                           build_and_score(*scene, exact_options, exact_field, backend.get(), views, threads));
      SLF_ASSIGN_OR_RETURN(double exact_held, held_out_psnr(exact_field.string(), reference, held, threads));
      std::fprintf(stderr, "fidelity: %s %dx%d exact: %.2f dB (worst %.2f)\n", scene_name, n, n, exact.score.mean,
                   exact.score.worst);
      json exact_dc;
      if (depth_correct) {
        SLF_ASSIGN_OR_RETURN(exact_dc, depth_correct_scores(exact_field.string(), views, threads, image_prefix("exact")));
        log_depth_correct(scene_name, n, "exact rays", exact_dc);
      }
      scene_rows.push_back({{"scene", scene_name}, {"cameras", n}, {"variant", "exact rays"}, {"radius", fitted_radius},
                            {"psnr_db", exact.score.mean}, {"psnr_min_db", exact.score.worst},
                            {"convert_s", exact.seconds}, {"rays", exact.build.rays},
                            {"rays_per_s", double(exact.build.rays) / exact.seconds},
                            {"coverage", exact.build.coverage()}, {"held_out_psnr_db", exact_held}});
      if (depth_correct) scene_rows.back()["depth_correct"] = exact_dc;
      for (json& r : scene_rows) {
        r["vs_exact_db"] = r["psnr_db"].get<double>() - exact.score.mean;
        rows.push_back(r);
      }
      if (name == "textured-mesh" && n == 8 && depth_source && depth_proxy) {
        for (const auto& [pl, dl] : o.levels) {
          for (bool exact_rays : {false, true}) {
            const RadianceSource& src = exact_rays ? static_cast<const RadianceSource&>(*scene) : *depth_source;
            BuildOptions bo = field_options(o, pl, dl, alpha, fitted_centre, fitted_radius, threads);
            bo.proxy = exact_rays ? surface : *depth_proxy;
            bo.proxy_origin = exact_rays ? ProxyOrigin::kSceneSurface : depth_proxy_origin;
            if (!exact_rays) bo.metadata = depth_metadata;
            if (exact_rays)
              bo.metadata.push_back({kProxySurfaceKey, scene->is_surface() ? kProxySurfaceExact : "first-hit iso-surface"});
            const fs::path level_field = work / "level.slf";
            SLF_ASSIGN_OR_RETURN(Measured m, build_and_score(src, bo, level_field, backend.get(), views, threads));
            std::fprintf(stderr, "fidelity: levels %d/%d %s: %.2f dB, %.1f MB, %.1f s\n", pl, dl,
                         exact_rays ? "exact" : "depth", m.score.mean, double(m.bytes) / 1e6, m.seconds);
            SLF_ASSIGN_OR_RETURN(json dc, depth_correct_scores(level_field.string(), views, threads, {}));
            log_depth_correct(scene_name, n, (std::to_string(pl) + "/" + std::to_string(dl)).c_str(), dc);
            level_rows.push_back({{"positional_level", pl}, {"directional_level", dl},
                                  {"variant", exact_rays ? "exact rays" : "silhouette, depth"},
                                  {"vertices", m.build.vertex_count}, {"bytes", m.bytes}, {"psnr_db", m.score.mean},
                                  {"psnr_min_db", m.score.worst}, {"convert_s", m.seconds},
                                  {"rays_per_s", double(m.build.rays) / m.seconds}, {"depth_correct", dc}});
          }
        }
      }
      fs::remove_all(cube_dir, ec);
      // A long run leaves what it has measured so far, marked partial, after every grid.
      if (!o.out_dir.empty()) SLF_RETURN_IF_ERROR(write_reports(true));
    }
  }
  SLF_RETURN_IF_ERROR(write_reports(false));
  if (!o.check.empty()) {
    // PSNR only: times depend on the machine.
    SLF_ASSIGN_OR_RETURN(json ref, read_json(o.check));
    int diffs = 0;
    for (const json& r : rows) {
      const json* q = ref.contains("rows") ? find_row(ref["rows"], r["scene"], r["cameras"], r["variant"]) : nullptr;
      if (!q) {
        std::fprintf(stderr, "slf bench: %s %d %s: not in '%s'\n", r["scene"].get<std::string>().c_str(),
                     r["cameras"].get<int>(), r["variant"].get<std::string>().c_str(), o.check.c_str());
        ++diffs;
        continue;
      }
      for (const char* key : {"psnr_db", "psnr_min_db", "held_out_psnr_db", "plain_psnr_db", "corrected_psnr_db",
                              "vertex_psnr_db"}) {
        // The per-pixel renderings' PSNR sit in the row's depth_correct object.
        const bool nested = std::string(key) != "psnr_db" && std::string(key) != "psnr_min_db" &&
                            std::string(key) != "held_out_psnr_db";
        const json& mine = nested ? (r.contains("depth_correct") ? r["depth_correct"] : json::object()) : r;
        const json& theirs = nested ? (q->contains("depth_correct") ? (*q)["depth_correct"] : json::object()) : *q;
        if (mine.contains(key) != theirs.contains(key)) {
          std::fprintf(stderr, "slf bench: %s %d %s: %s only in one report\n", r["scene"].get<std::string>().c_str(),
                       r["cameras"].get<int>(), r["variant"].get<std::string>().c_str(), key);
          ++diffs;
          continue;
        }
        if (!mine.contains(key)) continue;
        double a = mine[key].get<double>(), b = theirs[key].get<double>();
        if (std::fabs(a - b) > o.psnr_tolerance) {
          std::fprintf(stderr, "slf bench: %s %d %s: %s %.2f, committed %.2f\n", r["scene"].get<std::string>().c_str(),
                       r["cameras"].get<int>(), r["variant"].get<std::string>().c_str(), key, a, b);
          ++diffs;
        }
      }
    }
    if (diffs) return kExitInvalid;
    std::printf("slf bench: fidelity PSNR within %.2f dB of '%s'\n", o.psnr_tolerance, o.check.c_str());
  }
  return kExitOk;
}

}  // namespace slf::cli
