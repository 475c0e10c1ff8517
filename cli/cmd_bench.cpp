// slf bench: what accuracy costs in time and space (spec/bench.md). Builds fields from the
// embedded phantom with the encoder settings varied one at a time around a default row, views
// each on a 36-frame turntable with the viewer, compares every frame with the scene
// renderer's ground truth under the same camera, and runs the baselines (raw, zstd, JPEG) in
// the same run. --table1 reproduces the paper's Table 1 instead. Writes report.json and
// report.md (scripts/plot_bench.py draws the plots from the JSON).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>


#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/report/bench_sources.h"
#include "cli/bench_fidelity.h"
#include "cli/bench_truth.h"
#include "cli/command.h"
#include "converters/field_builder.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"
#include "format/image/image.h"
#include "format/rays/camera.h"
#include "scene/scene.h"
#include "viewer/hybrid_view.h"
#include "viewer/reader_colour_source.h"
#include "viewer/view_camera.h"

namespace slf::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

enum class RowKind { kSlf, kRaw, kZstd, kJpeg };

const char* kind_name(RowKind k) {
  switch (k) {
    case RowKind::kSlf: return "slf";
    case RowKind::kRaw: return "raw";
    case RowKind::kZstd: return "zstd";
    case RowKind::kJpeg: return "jpeg";
  }
  return "?";
}

struct RowSpec {
  std::string name;
  std::string factor;  // which setting differs from the default row
  RowKind kind = RowKind::kSlf;
  int directional_level = 4;
  double alpha = 0.10;
  bool vq = true;
  int group_size = 8;
  ColourFilter filter = ColourFilter::kNearest;
  Projection projection = Projection::kParallel;
  std::string match_row;  // JPEG: the slf row whose file size the quality is chosen to match
  std::string copy_of;    // slf: time a byte-identical copy of that row's file (the noise check)
};

struct RowResult {
  RowSpec spec;
  uint64_t bytes = 0;
  uint64_t raw_bytes = 0;
  double psnr_mean = 0, psnr_min = 0;
  double lookup_ms = 0, draw_ms = 0, first_lookup_ms = 0;  // medians over the repeats
  double lookup_min_ms = 0, draw_min_ms = 0, first_lookup_min_ms = 0;
  std::vector<double> lookup_runs, draw_runs, first_runs;  // one per repeat
  fs::path file;  // slf rows: the file timed
  double convert_s = 0;  // encoding + writing (ray casting is shared: see the sampling lines)
  double kept_alpha = -1;  // slf: coefficients kept / samples, as the file states it
  int jpeg_quality = 0;
};

struct Settings {
  bool small = false;
  PositionalBase base = PositionalBase::kOctahedron;
  int positional_level = 5;
  int views = 36;
  int image_side = 256;
  double elevation_deg = 20;
  int threads = 0;
  int repeats = 5;  // timed turntables per row, interleaved across the rows
  Progress::Mode progress = Progress::Mode::kAuto;
};

std::string alpha_label(double a) {
  char s[32];
  std::snprintf(s, sizeof s, "%g%%", a * 100.0);
  return s;
}

// (snprintf: g++ 12 warns falsely, -Wrestrict, on "L" + std::to_string(level) here.)
std::string level_name(int level) {
  char s[16];
  std::snprintf(s, sizeof s, "L%d", level);
  return s;
}

std::vector<RowSpec> sweep_rows(bool small) {
  std::vector<RowSpec> rows;
  RowSpec d;
  d.name = "default";
  d.factor = "default";
  rows.push_back(d);
  const std::vector<double> alphas = small ? std::vector<double>{0.05, 0.25}
                                           : std::vector<double>{0.05, 0.07, 0.15, 0.25, 1.00};
  const std::vector<int> levels = small ? std::vector<int>{4} : std::vector<int>{4, 5};
  for (int level : levels) {
    if (level != 4) {
      RowSpec r = d;
      r.directional_level = level;
      r.name = level_name(level);
      r.factor = "directional level";
      rows.push_back(r);
    }
    for (double a : alphas) {
      RowSpec r = d;
      r.directional_level = level;
      r.alpha = a;
      r.name = level_name(level) + " alpha " + alpha_label(a);
      r.factor = "alpha";
      rows.push_back(r);
    }
  }
  auto vary = [&](const std::string& name, const std::string& factor, auto&& change) {
    RowSpec r = d;
    r.name = name;
    r.factor = factor;
    change(r);
    rows.push_back(r);
  };
  vary("VQ off", "VQ", [](RowSpec& r) { r.vq = false; });
  vary("G 1", "G", [](RowSpec& r) { r.group_size = 1; });
  if (!small) vary("G 4", "G", [](RowSpec& r) { r.group_size = 4; });
  vary("interpolated", "lookup", [](RowSpec& r) { r.filter = ColourFilter::kInterpolated; });
  vary("perspective", "projection", [](RowSpec& r) { r.projection = Projection::kPerspective; });
  vary("raw", "baseline", [](RowSpec& r) { r.kind = RowKind::kRaw; });
  vary("raw perspective", "baseline", [](RowSpec& r) {
    r.kind = RowKind::kRaw;
    r.projection = Projection::kPerspective;
  });
  vary("zstd", "baseline", [](RowSpec& r) { r.kind = RowKind::kZstd; });
  vary("JPEG = default size", "baseline", [](RowSpec& r) {
    r.kind = RowKind::kJpeg;
    r.match_row = "default";
  });
  vary("JPEG = alpha 5% size", "baseline", [](RowSpec& r) {
    r.kind = RowKind::kJpeg;
    r.match_row = "L4 alpha 5%";
  });
  vary("default (copy)", "noise check", [](RowSpec& r) { r.copy_of = "default"; });
  return rows;
}

// The turntable's cameras: the field's bounding sphere fitted as `slf view` fits it.
Camera base_camera(const Settings& s, Projection projection, const bench::SampledField& f) {
  Camera c;
  c.projection = projection;
  c.width = c.height = s.image_side;
  c.elevation_deg = s.elevation_deg;
  fit_view(c, BoundingSphere{f.centre, f.radius});
  return c;
}

StatusOr<Views> render_truth(const Scene& scene, const Camera& base, const Settings& s) {
  return render_truth_views(scene, base, s.views, s.threads, s.progress);
}

// ---------------------------------------------------------------- one row
struct Context {
  const Scene* scene = nullptr;
  Settings settings;
  RenderBackend* backend = nullptr;
  fs::path work_dir;
  std::vector<std::unique_ptr<bench::SampledField>> sampled;  // per directional level
  Views parallel_views, perspective_views;
};

Status render_row(Context& ctx, FieldGeometry geometry, VertexColourSource* source, RowResult& row) {
  const Views& views = row.spec.projection == Projection::kParallel ? ctx.parallel_views : ctx.perspective_views;
  SLF_ASSIGN_OR_RETURN(FieldRenderer renderer, FieldRenderer::Create(std::move(geometry), source));
  HybridView view(ctx.backend, &renderer, {});
  ViewOptions vo;
  vo.filter = row.spec.filter;
  std::vector<double> psnr(views.cameras.size());
  auto on_frame = [&](int k, const RgbaImage& image) -> Status {
    psnr[size_t(k)] = masked_psnr(image, views.truth[size_t(k)], views.mask[size_t(k)]);
    return Status();
  };
  SLF_ASSIGN_OR_RETURN(TurntableReport t,
                       run_turntable(view, views.cameras[0], int(views.cameras.size()), vo, on_frame));
  double sum = 0, lo = kPsnrCapDb;
  for (double p : psnr) {
    sum += p;
    lo = std::min(lo, p);
  }
  row.psnr_mean = sum / double(psnr.size());
  row.psnr_min = lo;
  row.lookup_runs.push_back(1e3 * (t.steady.cull + t.steady.lookup));
  row.draw_runs.push_back(1e3 * t.steady.draw);
  row.first_runs.push_back(1e3 * (t.first.cull + t.first.lookup));
  return Status();
}

StatusOr<const bench::SampledField*> sampled_for(Context& ctx, int level) {
  for (const auto& f : ctx.sampled)
    if (f->sphere.level() == level) return f.get();
  SLF_ASSIGN_OR_RETURN(bench::SampledField f,
                       bench::sample_field(*ctx.scene, ctx.settings.base, ctx.settings.positional_level, level,
                                           ctx.settings.threads, ctx.settings.progress));
  ctx.sampled.push_back(std::make_unique<bench::SampledField>(std::move(f)));
  return ctx.sampled.back().get();
}

BuildOptions build_options(const Settings& s, const RowSpec& r) {
  BuildOptions o;
  o.positional_base = s.base;
  o.positional_level = s.positional_level;
  o.directional_level = r.directional_level;
  o.alpha = r.alpha;
  o.vq = r.vq;
  o.group_size = r.group_size;
  o.threads = s.threads;
  o.progress = Progress::Mode::kQuiet;
  return o;
}

std::string build_key(const RowSpec& r) {
  std::ostringstream k;
  k << "L" << r.directional_level << "_a" << r.alpha << "_vq" << r.vq << "_g" << r.group_size;
  return k.str();
}

StatusOr<RowResult> run_row(Context& ctx, const RowSpec& spec, const std::vector<RowResult>& done) {
  RowResult row;
  row.spec = spec;
  SLF_ASSIGN_OR_RETURN(const bench::SampledField* field, sampled_for(ctx, spec.directional_level));
  row.raw_bytes = field->raw_bytes();
  switch (spec.kind) {
    case RowKind::kSlf: {
      const fs::path built = ctx.work_dir / (build_key(spec) + ".slf");
      const fs::path path = spec.copy_of.empty() ? built : ctx.work_dir / (build_key(spec) + "_copy.slf");
      if (!spec.copy_of.empty()) {
        std::error_code ec;
        if (!fs::exists(built)) return Internal("row '" + spec.name + "' runs before the row it copies");
        fs::copy_file(built, path, fs::copy_options::overwrite_existing, ec);
        if (ec) return IoError("'" + path.string() + "': " + ec.message());
        for (const RowResult& r : done)
          if (r.spec.name == spec.copy_of) row.convert_s = r.convert_s;
      } else if (!fs::exists(path)) {
        bench::ReplaySource replay(*field, *ctx.scene);
        SLF_ASSIGN_OR_RETURN(BuildReport br, build_field(replay, build_options(ctx.settings, spec), path.string()));
        row.convert_s = br.seconds;
      } else {
        for (const RowResult& r : done)
          if (r.spec.kind == RowKind::kSlf && build_key(r.spec) == build_key(spec)) row.convert_s = r.convert_s;
      }
      row.bytes = fs::file_size(path);
      row.file = path;
      {
        SLF_ASSIGN_OR_RETURN(std::unique_ptr<Field> stated, Field::Open(path.string()));
        row.kept_alpha = stated->description().stated_alpha;
      }
      OpenFieldOptions oo;
      oo.threads = ctx.settings.threads;
      SLF_ASSIGN_OR_RETURN(LoadedField loaded, open_field(path.string(), oo));
      SLF_RETURN_IF_ERROR(render_row(ctx, std::move(loaded.geometry), loaded.source.get(), row));
      break;
    }
    case RowKind::kRaw: {
      auto source = bench::make_raw_source(*field, ctx.settings.threads);
      row.bytes = row.raw_bytes;
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), source.get(), row));
      break;
    }
    case RowKind::kZstd: {
      SLF_ASSIGN_OR_RETURN(bench::CodedBaseline b, bench::make_zstd_source(*field, 3, ctx.settings.threads));
      row.bytes = b.bytes;
      row.convert_s = b.encode_seconds;
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), b.source.get(), row));
      break;
    }
    case RowKind::kJpeg: {
      uint64_t target = 0;
      for (const RowResult& r : done)
        if (r.spec.name == spec.match_row) target = r.bytes;
      if (target == 0) return Internal("JPEG row '" + spec.name + "' runs before the row it matches");
      SLF_ASSIGN_OR_RETURN(row.jpeg_quality, bench::jpeg_quality_for_size(*field, target, ctx.settings.threads));
      SLF_ASSIGN_OR_RETURN(bench::CodedBaseline b,
                           bench::make_jpeg_source(*field, row.jpeg_quality, ctx.settings.threads));
      row.bytes = b.bytes;
      row.convert_s = b.encode_seconds;
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), b.source.get(), row));
      break;
    }
  }
  return row;
}

// One more timed turntable of a row that ran (its source made again: a fresh open for slf
// rows, so the first frame is a first frame again); PSNR is not recomputed from it.
Status retime_row(Context& ctx, RowResult& row) {
  const double psnr_mean = row.psnr_mean, psnr_min = row.psnr_min;
  SLF_ASSIGN_OR_RETURN(const bench::SampledField* field, sampled_for(ctx, row.spec.directional_level));
  switch (row.spec.kind) {
    case RowKind::kSlf: {
      OpenFieldOptions oo;
      oo.threads = ctx.settings.threads;
      SLF_ASSIGN_OR_RETURN(LoadedField loaded, open_field(row.file.string(), oo));
      SLF_RETURN_IF_ERROR(render_row(ctx, std::move(loaded.geometry), loaded.source.get(), row));
      break;
    }
    case RowKind::kRaw: {
      auto source = bench::make_raw_source(*field, ctx.settings.threads);
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), source.get(), row));
      break;
    }
    case RowKind::kZstd: {
      SLF_ASSIGN_OR_RETURN(bench::CodedBaseline b, bench::make_zstd_source(*field, 3, ctx.settings.threads));
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), b.source.get(), row));
      break;
    }
    case RowKind::kJpeg: {
      SLF_ASSIGN_OR_RETURN(bench::CodedBaseline b,
                           bench::make_jpeg_source(*field, row.jpeg_quality, ctx.settings.threads));
      SLF_RETURN_IF_ERROR(render_row(ctx, bench::field_geometry(*field), b.source.get(), row));
      break;
    }
  }
  row.psnr_mean = psnr_mean;
  row.psnr_min = psnr_min;
  return Status();
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double min_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()); }

void summarise_times(RowResult& r) {
  r.lookup_ms = median_of(r.lookup_runs);
  r.draw_ms = median_of(r.draw_runs);
  r.first_lookup_ms = median_of(r.first_runs);
  r.lookup_min_ms = min_of(r.lookup_runs);
  r.draw_min_ms = min_of(r.draw_runs);
  r.first_lookup_min_ms = min_of(r.first_runs);
}

// Two rows timing byte-identical files: their medians must agree within 10 % (lookup and
// drawing), or the report says the machine was too noisy for its times.
constexpr double kNoiseTolerance = 0.10;
json noise_check(const std::vector<RowResult>& rows, int repeats) {
  const RowResult *a = nullptr, *b = nullptr;
  for (const RowResult& r : rows)
    if (!r.spec.copy_of.empty()) {
      b = &r;
      for (const RowResult& s : rows)
        if (s.spec.name == r.spec.copy_of) a = &s;
    }
  if (!a || !b) return json();
  const auto spread = [](double x, double y) { return std::min(x, y) > 0 ? std::abs(x - y) / std::min(x, y) : 0.0; };
  const double lookup = spread(a->lookup_ms, b->lookup_ms), draw = spread(a->draw_ms, b->draw_ms);
  return {{"rows", {a->spec.name, b->spec.name}},
          {"repeats", repeats},
          {"tolerance", kNoiseTolerance},
          {"lookup_spread", lookup},
          {"draw_spread", draw},
          {"ok", lookup <= kNoiseTolerance && draw <= kNoiseTolerance}};
}

// ---------------------------------------------------------------- Table 1
struct Table1Spec {
  PositionalBase base;
  int level;
  int directional_level;
  double alpha;
  double paper_raw_mb, paper_coded_mb, paper_ratio;  // at the paper's levels
};

std::vector<Table1Spec> table1_specs(bool full) {
  // The paper's rows (shared/notes/paper-notes.md); the reduced run lowers positional levels.
  const int oct = full ? 7 : 4, ico = full ? 6 : 3, bip = full ? 6 : 3;
  return {{PositionalBase::kOctahedron, oct, 4, 0.15, 384.0, 35.2, 10.9},
          {PositionalBase::kOctahedron, oct, 4, 0.10, 384.0, 28.6, 13.5},
          {PositionalBase::kIcosahedron, ico, 4, 0.15, 233.5, 22.0, 10.6},
          {PositionalBase::kIcosahedron, ico, 4, 0.10, 233.5, 17.8, 13.1},
          {PositionalBase::kBipyramid16, bip, 5, 0.10, 768.1, 49.9, 15.4},
          {PositionalBase::kBipyramid16, bip, 5, 0.05, 768.1, 34.3, 22.4}};
}

StatusOr<json> run_table1(const Scene& scene, const Settings& s, bool full, const fs::path& work_dir) {
  json rows = json::array();
  std::unique_ptr<bench::SampledField> field;
  for (const Table1Spec& t : table1_specs(full)) {
    if (!field || field->base != t.base || field->positional_level != t.level ||
        field->sphere.level() != t.directional_level) {
      field.reset();  // one geometry's samples in memory at a time
      SLF_ASSIGN_OR_RETURN(bench::SampledField f,
                           bench::sample_field(scene, t.base, t.level, t.directional_level, s.threads, s.progress));
      field = std::make_unique<bench::SampledField>(std::move(f));
    }
    bench::ReplaySource replay(*field, scene);
    json row;
    row["base"] = positional_base_name(t.base);
    row["positional_level"] = t.level;
    row["vertices"] = field->vertex_count();
    row["directional_level"] = t.directional_level;
    row["alpha"] = t.alpha;
    row["raw_bytes"] = field->raw_bytes();
    row["sampling_s"] = field->seconds;
    // The full run skips the second encoding with zstd on: it would double a long run, and the
    // paper's coded sizes are without it.
    const std::vector<bool> zstd_modes = full ? std::vector<bool>{false} : std::vector<bool>{false, true};
    for (bool zstd : zstd_modes) {
      BuildOptions o;
      o.positional_base = t.base;
      o.positional_level = t.level;
      o.directional_level = t.directional_level;
      o.alpha = t.alpha;
      o.zstd = zstd;
      o.threads = s.threads;
      o.progress = s.progress;
      const fs::path path = work_dir / ("table1_" + std::to_string(int(t.base)) + (zstd ? "_z" : "") + ".slf");
      SLF_ASSIGN_OR_RETURN(BuildReport br, build_field(replay, o, path.string()));
      const uint64_t bytes = fs::file_size(path);
      fs::remove(path);
      row[zstd ? "zstd_bytes" : "coded_bytes"] = bytes;
      row[zstd ? "zstd_convert_s" : "convert_s"] = br.seconds;
    }
    row["group_size"] = t.directional_level <= 4 ? 8 : 4;
    row["paper_raw_mb"] = t.paper_raw_mb;
    row["paper_coded_mb"] = t.paper_coded_mb;
    row["paper_ratio"] = t.paper_ratio;
    rows.push_back(row);
  }
  return rows;
}

// ---------------------------------------------------------------- output
double mib(uint64_t b) { return double(b) / (1024.0 * 1024.0); }

json row_json(const RowResult& r) {
  json j;
  j["name"] = r.spec.name;
  j["factor"] = r.spec.factor;
  j["kind"] = kind_name(r.spec.kind);
  j["directional_level"] = r.spec.directional_level;
  j["alpha"] = r.spec.alpha;
  j["vq"] = r.spec.vq;
  j["group_size"] = r.spec.group_size;
  j["filter"] = r.spec.filter == ColourFilter::kNearest ? "nearest" : "interpolated";
  j["projection"] = r.spec.projection == Projection::kParallel ? "parallel" : "perspective";
  j["bytes"] = r.bytes;
  j["raw_bytes"] = r.raw_bytes;
  j["ratio"] = r.bytes ? double(r.raw_bytes) / double(r.bytes) : 0.0;
  j["psnr_db"] = r.psnr_mean;
  j["psnr_min_db"] = r.psnr_min;
  j["lookup_ms"] = r.lookup_ms;
  j["draw_ms"] = r.draw_ms;
  j["first_frame_lookup_ms"] = r.first_lookup_ms;
  j["lookup_min_ms"] = r.lookup_min_ms;
  j["draw_min_ms"] = r.draw_min_ms;
  j["first_frame_lookup_min_ms"] = r.first_lookup_min_ms;
  j["convert_s"] = r.convert_s;
  if (r.kept_alpha >= 0) j["kept_alpha"] = r.kept_alpha;
  if (r.spec.kind == RowKind::kJpeg) {
    j["jpeg_quality"] = r.jpeg_quality;
    j["matches"] = r.spec.match_row;
  }
  return j;
}

std::string min_median(const json& r, const char* min_key, const char* median_key) {
  const double median = r[median_key].get<double>();
  return (r.contains(min_key) ? fmt("%.2f", r[min_key].get<double>()) : std::string("-")) + " / " + fmt("%.2f", median);
}

// The noise check's verdict, a paragraph before the table.
std::string noise_line(const json& report) {
  if (!report.contains("noise") || !report["noise"].is_object()) return "";
  const json& n = report["noise"];
  const std::string spreads = fmt("%.1f", 100 * n["lookup_spread"].get<double>()) + " % (lookup) and " +
                              fmt("%.1f", 100 * n["draw_spread"].get<double>()) + " % (drawing)";
  const std::string rows = "'" + n["rows"][0].get<std::string>() + "' and '" + n["rows"][1].get<std::string>() + "'";
  if (n["ok"].get<bool>())
    return "Noise check: " + rows + " time byte-identical files; their medians differ by " + spreads +
           ", within " + fmt("%.0f", 100 * n["tolerance"].get<double>()) + " %.\n\n";
  return "**TOO NOISY: the machine was too noisy for these times.** " + rows +
         " time byte-identical files, yet their medians differ by " + spreads + ", more than " +
         fmt("%.0f", 100 * n["tolerance"].get<double>()) + " %: read no time below as a difference between rows.\n\n";
}

std::string markdown(const json& report) {
  std::ostringstream md;
  const json& st = report["settings"];
  if (report.contains("rows")) {
    md << "# slf bench: " << st["positional_base"].get<std::string>() << " level " << st["positional_level"].get<int>()
       << " (" << st["vertices"].get<int64_t>() << " vertices), " << st["views"].get<int>() << " views at "
       << st["image_side"].get<int>() << "x" << st["image_side"].get<int>() << "\n\n"
       << "Default row: directional level 4, alpha 10 %, VQ on, G 8, nearest lookup, parallel projection; "
          "each other row changes one setting. PSNR: RGB over the pixels whose ray meets the phantom's box, "
          "against the scene renderer (mean and worst of " << st["views"].get<int>()
       << " turntable views, elevation " << st["elevation_deg"].get<double>()
       << " deg). Times per frame in the steady state (frames 2..N), " << st["threads"].get<int>()
       << " lookup thread(s), min / median of " << (report.contains("noise") && report["noise"].is_object()
                                                        ? report["noise"]["repeats"].get<int>() : 1)
       << " turntables per row, the rows interleaved; conversion = encoding and writing (ray casting is shared, below). "
          "Kept = coefficients kept / samples as the file states it: the encoder never keeps a zero "
          "detail, so past the share of non-zero details (the phantom's spheres are partly black) a "
          "higher alpha changes nothing.\n\n"
       << noise_line(report)
       << "| row | varies | kept | size KiB | ratio | PSNR dB | worst dB | lookup ms min / median | draw ms min / median | first-frame lookup ms min / median | convert s |\n"
       << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const json& r : report["rows"]) {
      std::string name = r["name"].get<std::string>();
      if (r.contains("jpeg_quality")) name += " (q " + std::to_string(r["jpeg_quality"].get<int>()) + ")";
      md << "| " << name << " | " << r["factor"].get<std::string>() << " | "
         << (r.contains("kept_alpha") ? fmt("%.1f%%", 100.0 * r["kept_alpha"].get<double>()) : std::string("-")) << " | "
         << fmt("%.1f", double(r["bytes"].get<uint64_t>()) / 1024.0) << " | " << fmt("%.1f", r["ratio"].get<double>())
         << " | " << fmt("%.2f", r["psnr_db"].get<double>()) << " | " << fmt("%.2f", r["psnr_min_db"].get<double>())
         << " | " << min_median(r, "lookup_min_ms", "lookup_ms") << " | " << min_median(r, "draw_min_ms", "draw_ms")
         << " | " << min_median(r, "first_frame_lookup_min_ms", "first_frame_lookup_ms") << " | "
         << fmt("%.2f", r["convert_s"].get<double>()) << " |\n";
    }
    md << "\nRay casting the phantom (shared by the rows of one directional level):";
    for (const json& s : report["sampling"])
      md << " level " << s["directional_level"].get<int>() << ": " << fmt("%.1f", s["seconds"].get<double>()) << " s;";
    md << " ground truth: " << fmt("%.1f", report["truth_seconds"].get<double>()) << " s.\n\n"
       << "![PSNR against lookup + drawing time per frame](psnr_vs_time.png)\n"
       << "![PSNR against file size](psnr_vs_size.png)\n";
  }
  if (report.contains("table1")) {
    md << "\n## Table 1 of the paper on the phantom" << (report["table1_full"].get<bool>() ? " (full size)" : " (reduced positional levels)")
       << "\n\nRaw = vertices x directions x 3 bytes. Coded = the .slf file without zstd (the paper's coder alone); "
          "+zstd = the file as written by default (not built in the full run). MB = 2^20 bytes. Paper figures at its own (full) levels.\n\n"
       << "| base | level | vertices | dir. level | alpha | raw MB | coded MB | ratio | +zstd MB | ratio | paper raw MB | paper coded MB | paper ratio |\n"
       << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const json& r : report["table1"]) {
      const uint64_t raw = r["raw_bytes"], coded = r["coded_bytes"];
      const uint64_t z = r.contains("zstd_bytes") ? r["zstd_bytes"].get<uint64_t>() : 0;
      md << "| " << r["base"].get<std::string>() << " | " << r["positional_level"].get<int>() << " | "
         << r["vertices"].get<int64_t>() << " | " << r["directional_level"].get<int>() << " | "
         << alpha_label(r["alpha"].get<double>()) << " | " << fmt("%.1f", mib(raw)) << " | " << fmt("%.1f", mib(coded))
         << " | " << fmt("%.1f", double(raw) / double(coded)) << " | "
         << (z ? fmt("%.1f", mib(z)) + " | " + fmt("%.1f", double(raw) / double(z)) : std::string("- | -")) << " | " << fmt("%.1f", r["paper_raw_mb"].get<double>()) << " | "
         << fmt("%.1f", r["paper_coded_mb"].get<double>()) << " | " << fmt("%.1f", r["paper_ratio"].get<double>())
         << " |\n";
    }
  }
  return md.str();
}

// Compares sizes and PSNR (never times) with a committed report; returns the differences.
std::vector<std::string> compare_reports(const json& now, const json& ref, double size_tol, double psnr_tol_db) {
  std::vector<std::string> diffs;
  auto check_rows = [&](const char* key, const char* name_key, const std::vector<std::string>& size_keys,
                        bool has_psnr) {
    if (!ref.contains(key)) return;
    if (!now.contains(key) || now[key].size() != ref[key].size()) {
      diffs.push_back(std::string(key) + ": row count differs");
      return;
    }
    for (size_t i = 0; i < ref[key].size(); ++i) {
      const json &a = now[key][i], &b = ref[key][i];
      const std::string label = std::string(key) + " row " + std::to_string(i) + " (" + b[name_key].dump() + ")";
      if (a[name_key] != b[name_key]) diffs.push_back(label + ": name differs");
      for (const std::string& sk : size_keys) {
        const double x = a[sk].get<double>(), y = b[sk].get<double>();
        if (std::abs(x - y) > size_tol * y)
          diffs.push_back(label + ": " + sk + " " + fmt("%.0f", x) + " vs committed " + fmt("%.0f", y));
      }
      if (has_psnr)
        for (const char* pk : {"psnr_db", "psnr_min_db"}) {
          const double x = a[pk].get<double>(), y = b[pk].get<double>();
          if (std::abs(x - y) > psnr_tol_db)
            diffs.push_back(label + ": " + pk + " " + fmt("%.3f", x) + " vs committed " + fmt("%.3f", y));
        }
    }
  };
  check_rows("rows", "name", {"bytes", "raw_bytes"}, true);
  check_rows("table1", "base", {"raw_bytes", "coded_bytes", "zstd_bytes"}, false);
  return diffs;
}

struct Options {
  bool small = false;
  bool table1 = false;
  bool full = false;
  bool no_sweep = false;
  std::string out_dir;
  std::string check;
  double size_tolerance = 0.02;
  double psnr_tolerance = 0.3;
  int positional_level = -1;
  int views = 0;
  int image_side = 0;
  int threads = 0;
  int repeats = 0;
  bool quiet = false;
  bool fidelity = false;
  std::vector<std::string> scenes;
  std::vector<int> cameras;
  bool levels = false;
  std::string images_dir;
};

StatusOr<int> run_bench(const Options& o) {
  if (o.fidelity) {
    if (o.table1 || o.no_sweep || o.full) return InvalidArgument("--fidelity runs alone (no --table1, --full, --no-sweep)");
    FidelityBenchOptions f;
    f.small = o.small;
    f.scenes = o.scenes;
    f.cameras = o.cameras;
    if (o.levels) f.levels = {{5, 4}, {6, 4}, {6, 5}, {7, 4}};
    if (o.positional_level >= 0) f.positional_level = o.positional_level;
    else if (o.small) f.positional_level = 5;
    if (o.views > 0) f.views = o.views;
    else if (o.small) f.views = 12;
    f.image_side = o.image_side;
    f.images_dir = o.images_dir;
    f.out_dir = o.out_dir;
    if (f.out_dir.empty() && o.check.empty()) f.out_dir = o.small ? "bench/results/small" : "bench/results";
    f.check = o.check;
    f.psnr_tolerance = o.psnr_tolerance;
    f.threads = o.threads;
    f.progress = o.quiet ? Progress::Mode::kQuiet : Progress::Mode::kAuto;
    return run_fidelity_bench(f);
  }
  if (o.full && !o.table1) return InvalidArgument("--full applies to --table1");
  if (o.no_sweep && !o.table1) return InvalidArgument("--no-sweep leaves nothing to do without --table1");
  Settings s;
  s.small = o.small;
  s.positional_level = o.positional_level >= 0 ? o.positional_level : (o.small ? 4 : 5);
  s.views = o.views > 0 ? o.views : 36;
  s.image_side = o.image_side > 0 ? o.image_side : (o.small ? 128 : 256);
  s.threads = resolve_thread_count(o.threads);
  s.repeats = o.repeats > 0 ? o.repeats : (o.small ? 2 : 5);
  s.progress = o.quiet ? Progress::Mode::kQuiet : Progress::Mode::kAuto;
  if (s.positional_level > 8) return InvalidArgument("--positional-level: at most 8 for the sweep");

  std::string out_dir = o.out_dir;
  if (out_dir.empty() && o.check.empty()) out_dir = o.small ? "bench/results/small" : "bench/results";

  std::error_code ec;
  SLF_ASSIGN_OR_RETURN(ScratchDir scratch, ScratchDir::Create("slf-bench"));
  const fs::path work = scratch.path();

  const std::unique_ptr<Scene> scene = make_phantom_scene();
  json report;
  report["settings"] = {{"positional_base", positional_base_name(s.base)},
                        {"positional_level", s.positional_level},
                        {"vertices", positional_vertex_count(s.base, s.positional_level)},
                        {"views", s.views},
                        {"image_side", s.image_side},
                        {"elevation_deg", s.elevation_deg},
                        {"threads", s.threads},
                        {"scene", scene->describe()}};

  if (!o.no_sweep) {
    SLF_ASSIGN_OR_RETURN(std::unique_ptr<RenderBackend> backend, make_osmesa_backend());
    Context ctx;
    ctx.scene = scene.get();
    ctx.settings = s;
    ctx.backend = backend.get();
    ctx.work_dir = work;
    SLF_ASSIGN_OR_RETURN(const bench::SampledField* f4, sampled_for(ctx, 4));
    SLF_ASSIGN_OR_RETURN(ctx.parallel_views, render_truth(*scene, base_camera(s, Projection::kParallel, *f4), s));
    SLF_ASSIGN_OR_RETURN(ctx.perspective_views,
                         render_truth(*scene, base_camera(s, Projection::kPerspective, *f4), s));
    const std::vector<RowSpec> specs = sweep_rows(o.small);
    std::vector<RowResult> done;
    Progress bar("bench rows", specs.size(), "rows", s.progress);
    for (const RowSpec& spec : specs) {
      auto row = run_row(ctx, spec, done);
      if (!row.ok()) return row.status().with_context("row '" + spec.name + "'");
      done.push_back(*row);
      bar.advance();
    }
    bar.finish();
    // Repeats 2..N: every row again, the rows interleaved (each pass starts one row later), so
    // that a slow spell of the machine falls on all rows rather than on one.
    Progress timing("bench timing repeats", uint64_t(s.repeats - 1) * done.size(), "turntables", s.progress);
    for (int pass = 1; pass < s.repeats; ++pass)
      for (size_t k = 0; k < done.size(); ++k) {
        RowResult& r = done[(k + size_t(pass)) % done.size()];
        if (Status st = retime_row(ctx, r); !st.ok()) return st.with_context("row '" + r.spec.name + "'");
        timing.advance();
      }
    timing.finish();
    for (RowResult& r : done) summarise_times(r);
    json rows = json::array();
    for (const RowResult& r : done) rows.push_back(row_json(r));
    report["rows"] = rows;
    report["noise"] = noise_check(done, s.repeats);
    json sampling = json::array();
    for (const auto& f : ctx.sampled)
      sampling.push_back({{"directional_level", f->sphere.level()}, {"seconds", f->seconds}});
    report["sampling"] = sampling;
    report["truth_seconds"] = ctx.parallel_views.seconds + ctx.perspective_views.seconds;
  }
  if (o.table1) {
    SLF_ASSIGN_OR_RETURN(report["table1"], run_table1(*scene, s, o.full, work));
    report["table1_full"] = o.full;
  }

  if (!out_dir.empty()) {
    fs::create_directories(out_dir, ec);
    if (ec) return IoError("'" + out_dir + "': " + ec.message());
    const std::string stem = o.no_sweep ? (o.full ? "table1-full" : "table1") : "report";
    SLF_RETURN_IF_ERROR(write_text(fs::path(out_dir) / (stem + ".json"), report.dump(2) + "\n"));
    SLF_RETURN_IF_ERROR(write_text(fs::path(out_dir) / (stem + ".md"), markdown(report)));
    std::printf("wrote %s/%s.json and %s.md\n", out_dir.c_str(), stem.c_str(), stem.c_str());
  } else {
    std::fputs(markdown(report).c_str(), stdout);
  }

  if (!o.check.empty()) {
    SLF_ASSIGN_OR_RETURN(json ref, read_json(o.check));
    std::vector<std::string> diffs;
    try {
      diffs = compare_reports(report, ref, o.size_tolerance, o.psnr_tolerance);
    } catch (const json::exception& e) {
      return FormatError("'" + o.check + "': unexpected layout: " + e.what());
    }
    for (const std::string& d : diffs) std::fprintf(stderr, "slf bench: %s\n", d.c_str());
    if (!diffs.empty()) return kExitInvalid;
    std::printf("slf bench: sizes within %.1f %% and PSNR within %.2f dB of '%s'\n", 100 * o.size_tolerance,
                o.psnr_tolerance, o.check.c_str());
  }
  return kExitOk;
}

std::function<int()> setup_bench(CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_flag("--small", o->small,
               "The small report (CI): octahedron level 4, 128x128 views, a subset of the rows; "
               "with --table1 the reduced Table 1 (default output bench/results/small)");
  sub.add_flag("--table1", o->table1,
               "Also reproduce the paper's Table 1 on the phantom (raw, coded and zstd sizes; "
               "reduced positional levels unless --full)");
  sub.add_flag("--full", o->full,
               "With --table1: the paper's levels (octahedron 7, icosahedron 6, 16 faces 6); minutes");
  sub.add_flag("--no-sweep", o->no_sweep, "With --table1: only Table 1 (writes table1[-full].json/.md)");
  sub.add_option("-o,--output,--out", o->out_dir,
                 "Folder for report.json and report.md (default bench/results, or bench/results/small "
                 "with --small; with --check nothing is written unless given); --out is the old spelling, "
                 "deprecated, accepted until slf 1.1");
  sub.add_option("--check", o->check,
                 "Compare sizes and PSNR (not times) with this committed report.json; exit 3 on a "
                 "difference beyond the tolerances");
  sub.add_option("--size-tolerance", o->size_tolerance, "Relative size tolerance for --check")->capture_default_str();
  sub.add_option("--psnr-tolerance", o->psnr_tolerance, "PSNR tolerance for --check, dB")->capture_default_str();
  sub.add_option("--positional-level", o->positional_level,
                 "Octahedron level of the sweep's positional sphere (default 5, --small 4)");
  sub.add_option("--views", o->views, "Turntable views per row (default 36, 10 degrees apart)");
  sub.add_option("--size", o->image_side, "Square view side in pixels (default 256, --small 128)");
  sub.add_option("--threads", o->threads, "Threads for ray casting, encoding and lookup (0: all cores or SLF_THREADS)")
      ->capture_default_str();
  sub.add_option("--repeats", o->repeats,
                 "Timed turntables per row, interleaved across the rows; the report gives min and median "
                 "(default 5, --small 2); a byte-identical copy of the default row checks the noise")
      ->check(CLI::Range(1, 100));
  sub.add_flag("-q,--quiet", o->quiet, "No progress output");
  sub.add_flag("--fidelity", o->fidelity,
               "Conversion fidelity instead: scenes ray-cast into lumigraph cubes, converted with each fit and "
               "resampling, scored by novel views against the ray caster and the exact-ray field, and rendered "
               "per pixel plain and depth-corrected (writes fidelity.json/.md, rewritten after every grid; --small: "
               "4x4 and 8x8 cameras, level 5, 12 views of 128 px)");
  sub.add_option("--scene", o->scenes, "With --fidelity: built-in scenes to run (repeatable; default all)");
  sub.add_option("--cameras", o->cameras, "With --fidelity: cameras per cube side (repeatable; default 4, 8, 16)");
  sub.add_flag("--levels", o->levels,
               "With --fidelity: also what the levels cost (textured mesh, 8x8 cameras, depth and exact rays at "
               "levels 5/4, 6/4, 6/5 and 7/4; minutes)");
  sub.add_option("--images", o->images_dir,
                 "With --fidelity: write view 0 of each scene as DIR/SCENE-truth.png and, at the first grid of 8 "
                 "cameras or more, DIR/SCENE-N-{exact,depth,volume}-{plain,corrected}.png (per-pixel rendering; volume where "
                 "that row runs)");
  return [o]() -> int {
    auto rc = run_bench(*o);
    if (!rc.ok()) return report_error("bench", rc.status());
    return *rc;
  };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(bench, "bench",
                     "Measure what accuracy costs: sizes, PSNR against ground truth and per-frame "
                     "times over encoder settings and baselines; the paper's Table 1",
                     slf::cli::setup_bench)
