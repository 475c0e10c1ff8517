// slf bench --fidelity (see bench_fidelity.h).
#include "cli/bench_fidelity.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "cli/bench_truth.h"
#include "cli/command.h"
#include "converters/depth/conversion.h"
#include "converters/field_builder.h"
#include "converters/inputs.h"
#include "format/core/parallel.h"
#include "scene/scene.h"
#include "viewer/hybrid_view.h"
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
  vo.filter = ColourFilter::kLinear;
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

std::string markdown(const json& report) {
  std::ostringstream md;
  const json& st = report["settings"];
  md << "# Conversion fidelity\n\n"
     << "Lumigraph cubes (6 slabs of n x n cameras, " << st["cube_pixels"].get<int>() << " x "
     << st["cube_pixels"].get<int>() << " pixels) ray-cast from each scene, converted at octahedron level "
     << st["positional_level"].get<int>() << " / directional level " << st["directional_level"].get<int>()
     << ", alpha " << fmt("%g", st["alpha"].get<double>()) << "; " << st["views"].get<int>() << " perspective views ("
     << st["image_side"].get<int>() << " px, elevation 20 degrees, interpolated lookup) scored against the ray "
     << "caster (PSNR over the pixels whose ray meets the scene's box). *exact* is the field sampled from the "
     << "scene's exact rays at the silhouette-fitted sphere: what the representation can hold there.\n\n"
     << "| scene | cameras | fit, resampling | radius | mean PSNR | worst | vs exact | convert s | M rays/s |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : report["rows"]) {
    md << "| " << r["scene"].get<std::string>() << " | " << r["cameras"].get<int>() << "x" << r["cameras"].get<int>()
       << " | " << r["variant"].get<std::string>() << " | " << fmt("%.3f", r["radius"].get<double>()) << " | "
       << fmt("%.2f", r["psnr_db"].get<double>()) << " | " << fmt("%.2f", r["psnr_min_db"].get<double>()) << " | "
       << fmt("%+.2f", r["vs_exact_db"].get<double>()) << " | " << fmt("%.1f", r["convert_s"].get<double>()) << " | "
       << fmt("%.2f", r["rays_per_s"].get<double>() / 1e6) << " |\n";
  }
  return md.str();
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
  json rows = json::array();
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
    for (int n : grids) {
      const fs::path cube_dir = work / (std::string(scene_name) + "-" + std::to_string(n));
      CubeOptions cube;
      cube.samples_uv = n;
      cube.samples_st = cube_pixels;
      cube.render.threads = threads;
      cube.render.progress = o.progress;
      SLF_RETURN_IF_ERROR(render_cube(*scene, cube, cube_dir.string()));
      SLF_ASSIGN_OR_RETURN(LightPack pack, load_input((cube_dir / "cube.lid").string()));
      SLF_ASSIGN_OR_RETURN(std::unique_ptr<SlabSource> slabs_u,
                           SlabSource::Create(std::make_shared<const LightPack>(std::move(pack))));
      std::shared_ptr<const SlabSource> slabs(std::move(slabs_u));
      glm::dvec3 fitted_centre(0.0);
      double fitted_radius = 0;
      std::vector<json> scene_rows;
      for (const Variant& v : kVariants) {
        auto t0 = std::chrono::steady_clock::now();
        ConversionOptions co;
        co.fit = v.fit;
        co.resample = v.resample;
        co.silhouette.threads = co.depth.threads = threads;
        co.silhouette.progress = co.depth.progress = o.progress;
        SLF_ASSIGN_OR_RETURN(PreparedConversion prep, prepare_conversion(slabs, co));
        BuildOptions bo;
        bo.positional_level = o.positional_level;
        bo.directional_level = o.directional_level;
        bo.alpha = alpha;
        bo.centre = prep.centre;
        bo.radius = prep.radius;
        bo.threads = threads;
        bo.progress = o.progress;
        const fs::path field = work / "field.slf";
        SLF_ASSIGN_OR_RETURN(BuildReport br, build_field(*prep.source, bo, field.string()));
        double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        SLF_ASSIGN_OR_RETURN(Score sc, score_field(field.string(), backend.get(), views, threads));
        if (v.fit == FitMode::kSilhouette) {
          fitted_centre = prep.centre;
          fitted_radius = prep.radius;
        }
        json row = {{"scene", scene_name},          {"cameras", n},         {"variant", v.name},
                    {"radius", prep.radius},    {"psnr_db", sc.mean},   {"psnr_min_db", sc.worst},
                    {"convert_s", seconds},     {"rays", br.rays},      {"rays_per_s", double(br.rays) / seconds},
                    {"coverage", br.coverage()}};
        scene_rows.push_back(row);
        std::fprintf(stderr, "fidelity: %s %dx%d %s: %.2f dB (worst %.2f), %.1f s\n", scene_name, n, n, v.name, sc.mean,
                     sc.worst, seconds);
      }
      // The bound: exact rays at the fitted sphere.
      auto t0 = std::chrono::steady_clock::now();
      BuildOptions bo;
      bo.positional_level = o.positional_level;
      bo.directional_level = o.directional_level;
      bo.alpha = alpha;
      bo.centre = fitted_centre;
      bo.radius = fitted_radius;
      bo.threads = threads;
      bo.progress = o.progress;
      const fs::path field = work / "exact.slf";
      SLF_ASSIGN_OR_RETURN(BuildReport br, build_field(*scene, bo, field.string()));
      double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      SLF_ASSIGN_OR_RETURN(Score exact, score_field(field.string(), backend.get(), views, threads));
      std::fprintf(stderr, "fidelity: %s %dx%d exact: %.2f dB (worst %.2f)\n", scene_name, n, n, exact.mean, exact.worst);
      scene_rows.push_back({{"scene", scene_name}, {"cameras", n}, {"variant", "exact rays"}, {"radius", fitted_radius},
                            {"psnr_db", exact.mean}, {"psnr_min_db", exact.worst}, {"convert_s", seconds},
                            {"rays", br.rays}, {"rays_per_s", double(br.rays) / seconds}, {"coverage", br.coverage()}});
      for (json& r : scene_rows) {
        r["vs_exact_db"] = r["psnr_db"].get<double>() - exact.mean;
        rows.push_back(r);
      }
      fs::remove_all(cube_dir, ec);
    }
  }
  report["rows"] = rows;
  const std::string md = markdown(report);
  if (!o.out_dir.empty()) {
    fs::create_directories(o.out_dir, ec);
    if (ec) return IoError("'" + o.out_dir + "': " + ec.message());
    std::ofstream(fs::path(o.out_dir) / "fidelity.json") << report.dump(2) << "\n";
    std::ofstream(fs::path(o.out_dir) / "fidelity.md") << md;
    std::printf("wrote %s/fidelity.json and fidelity.md\n", o.out_dir.c_str());
  } else {
    std::fputs(md.c_str(), stdout);
  }
  return kExitOk;
}

}  // namespace slf::cli
