// slf export: a .slf back out as light slabs (.lid + images, or .lif), as sphere or unit
// images, or as the positional mesh coloured for one view (PLY, Draco).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/command.h"
#include "cli/options.h"
#include "converters/exporters.h"
#include "converters/inputs.h"
#include "converters/lif.h"
#include "converters/text_tokens.h"
#include "format/core/path.h"

namespace slf::cli {
namespace {

struct ExportArgs {
  std::string field, output, slab, view, filter = "interpolated", image_ext = "png";
  std::vector<std::string> only;
  int64_t sphere = -1, unit = -1;
  bool mesh = false, no_compare = false;
  int bits = 8, threads = 0;
};

std::string camera_list(const CameraFilter& cameras) {
  std::string s;
  for (const auto& c : cameras.only) s += (s.empty() ? "" : " ") + std::to_string(c[0]) + "," + std::to_string(c[1]);
  return s;
}

int export_slab(const ExportArgs& a, const Field& field, Filter filter) {
  CameraFilter cameras;
  if (Status st = parse_cameras("--only", a.only, &cameras.only); !st.ok()) return report_error("export", st);
  const std::string ext = lower_extension(a.slab);
  std::vector<SlabDescription> geometry;
  SlabConventions conv;
  std::optional<LightPack> reference;
  if (ext == "lid") {
    auto slabs = parse_lid(a.slab);
    if (!slabs.ok()) return report_error("export", slabs.status());
    geometry = *slabs;
    if (!a.no_compare) {
      auto pack = load_lid(a.slab);
      if (pack.ok()) reference = std::move(*pack);
      else std::fprintf(stderr, "slf export: no PSNR: %s\n", pack.status().to_string().c_str());
    }
  } else if (ext == "lif") {
    auto pack = read_lif(a.slab);
    if (!pack.ok()) return report_error("export", pack.status());
    for (const auto& s : pack->slabs) geometry.push_back(s.description());
    if (!a.no_compare) reference = std::move(*pack);
  } else if (ext == "json") {
    std::string root;
    auto slabs = parse_slab_json(a.slab, &conv, &root);
    if (!slabs.ok()) return report_error("export", slabs.status());
    geometry = *slabs;
  } else {
    return report_error("export", InvalidArgument("--slab: expected a .lid, .lif or .json geometry"));
  }
  if (Status st = check_camera_filter(cameras, geometry); !st.ok())
    return report_error("export", st.with_context("--only: '" + a.slab + "'"));
  const std::string out_ext = lower_extension(a.output);
  if (!cameras.only.empty() && out_ext != "lid")
    return report_error("export", InvalidArgument("--only writes a .lid and the chosen cameras' images; a .lif "
                                                  "holds every camera (-o '" + a.output + "')"));
  FieldSource source(field, filter);
  CoverageMask covered;
  SlabExportOptions options;
  options.conventions = conv;
  options.threads = a.threads;
  options.cameras = cameras;
  auto pack = resample_slabs(source, geometry, options, &covered);
  if (!pack.ok()) return report_error("export", pack.status());
  Status st;
  if (out_ext == "lif") {
    st = write_lif(a.output, *pack);
  } else if (out_ext == "lid") {
    LidWriteOptions w;
    w.extension = a.image_ext;
    w.bits = a.bits;
    w.threads = a.threads;
    st = write_lid_cameras(a.output, *pack, cameras, w);
  } else {
    st = InvalidArgument("-o: a slab export writes .lid (+ images) or .lif");
  }
  if (!st.ok()) return report_error("export", st);
  if (cameras.only.empty())
    std::printf("wrote %s: %zu slabs\n", a.output.c_str(), pack->slabs.size());
  else
    std::printf("wrote %s: %zu slabs, images of camera(s) %s only (%zu)\n", a.output.c_str(), pack->slabs.size(),
                camera_list(cameras).c_str(), pack->slabs.size() * cameras.only.size());
  if (reference) {
    auto score = score_slabs(*reference, *pack, covered, cameras);
    if (!score.ok()) return report_error("export", score.status());
    const std::string over = cameras.only.empty() ? "" : ", camera(s) " + camera_list(cameras) + " of every slab";
    auto line = [](const PackComparison& all, const PackComparison& seen) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%.2f dB over all %llu RGB samples, %.2f dB over the %llu whose ray meets the "
                    "positional sphere", all.psnr, (unsigned long long)all.samples, seen.psnr,
                    (unsigned long long)seen.samples);
      return std::string(buf);
    };
    std::printf("PSNR against %s%s: %s\n", a.slab.c_str(), over.c_str(), line(score->all, score->covered).c_str());
    // Each slab's camera is another viewpoint: score them apart too.
    if (!cameras.only.empty())
      for (size_t i = 0; i < pack->slabs.size(); ++i)
        std::printf("  slab %d '%s': %s\n", pack->slabs[i].description().id,
                    pack->slabs[i].description().basename.c_str(),
                    line(score->slab_all[i], score->slab_covered[i]).c_str());
  }
  return kExitOk;
}

int run_export(const ExportArgs& a) {
  int modes = !a.slab.empty() + (a.sphere >= 0) + (a.unit >= 0) + a.mesh;
  if (modes != 1) return report_error("export", InvalidArgument("give exactly one of --slab, --sphere, --unit, --mesh"));
  if (!a.only.empty() && a.slab.empty()) return report_error("export", InvalidArgument("--only needs --slab"));
  auto field = Field::Open(a.field);
  if (!field.ok()) return report_error("export", field.status());
  const Filter filter = a.filter == "nearest" ? Filter::kNearest : Filter::kInterpolated;
  if (!a.slab.empty()) return export_slab(a, **field, filter);
  if (a.mesh) {
    std::vector<double> v;
    if (!parse_number_list(a.view, &v) || v.size() != 3)
      return report_error("export", InvalidArgument("--view: expected the viewing direction x,y,z"));
    auto mesh = view_mesh(**field, glm::dvec3(v[0], v[1], v[2]), filter);
    if (!mesh.ok()) return report_error("export", mesh.status());
    Status st = write_mesh(a.output, *mesh);
    if (!st.ok()) return report_error("export", st);
    std::printf("wrote %s: %zu vertices coloured for view (%g, %g, %g)\n", a.output.c_str(), mesh->positions.size(),
                v[0], v[1], v[2]);
    return kExitOk;
  }
  auto img = a.sphere >= 0 ? sphere_image(**field, uint64_t(a.sphere)) : unit_image(**field, uint64_t(a.unit));
  if (!img.ok()) return report_error("export", img.status());
  ImageWriteOptions w;
  w.bits = lower_extension(a.output) == "exr" && a.bits == 8 ? 16 : a.bits;
  Status st = write_image(a.output, *img, w);
  if (!st.ok()) return report_error("export", st);
  std::printf("wrote %s: %dx%d\n", a.output.c_str(), img->width, img->height);
  return kExitOk;
}

std::function<int()> setup_export(CLI::App& sub) {
  auto a = std::make_shared<ExportArgs>();
  sub.description(
      "Export a .slf. --slab GEOMETRY resamples the field into slabs of the geometry of a .lid, .lif or .json "
      "(each slab ray's line enters the positional sphere at p; the field's ray(p, direction) gives its colour; "
      "lines that miss the sphere get black, alpha 0) and writes a .lid with images, or a .lif; when GEOMETRY "
      "has samples (a .lid with images, a .lif) it prints the PSNR of the round trip, over all samples and over those the field covers (the ray meets the positional sphere and, in an RGBA field, its blend is not transparent). --sphere V / --unit U "
      "write one directional sphere / unit as an image (PNG, TIFF, EXR, SGI by extension). --mesh --view x,y,z "
      "writes the positional mesh with per-vertex colours for that viewing direction (.ply or .drc). "
      "--only U,V (repeatable: --only 3,4 --only 0,7) limits --slab to camera (U, V) of every slab: only its "
      "images are written (the .lid still describes the whole geometry) and the PSNR, in total and per slab, "
      "counts only its samples, so a view the conversion never saw (slf convert --hold-out U,V) is scored "
      "against the geometry's own image.");
  sub.add_option("FIELD", a->field, "Input .slf")->required();
  sub.add_option("-o,--output", a->output, "Output file")->required();
  sub.add_option("--slab", a->slab, "Slab geometry to export into (.lid, .lif, .json)");
  sub.add_option("--only", a->only,
                 "With --slab: export and score only camera U,V (0-based indices in the slab's nu x nv grid) "
                 "of every slab; repeat for more cameras")
      ->allow_extra_args(false);
  sub.add_option("--sphere", a->sphere, "Vertex whose directional sphere to write")->check(CLI::NonNegativeNumber);
  sub.add_option("--unit", a->unit, "Unit to write as a 128x128 image")->check(CLI::NonNegativeNumber);
  sub.add_flag("--mesh", a->mesh, "Write the positional mesh coloured for --view");
  sub.add_option("--view", a->view, "Viewing direction x,y,z for --mesh (a parallel projection)");
  add_filter_option(sub, a->filter, "Directional lookup: nearest or interpolated");
  sub.add_option("--image-ext", a->image_ext, "Image type of a .lid export")
      ->check(CLI::IsMember({"png", "tif", "exr", "rgb"}))->capture_default_str();
  sub.add_option("--bits", a->bits, "Bits per channel of written images (8, 16; EXR 16 or 32)")
      ->check(CLI::IsMember({8, 16, 32}))->capture_default_str();
  sub.add_flag("--no-compare", a->no_compare, "Do not load the geometry's samples for the PSNR");
  sub.add_option("--threads", a->threads, "Worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  return [a]() { return run_export(*a); };
}

}  // namespace
}  // namespace slf::cli

SLF_REGISTER_COMMAND(export, "export", "Export a .slf as light slabs, sphere/unit images or a coloured mesh",
                     slf::cli::setup_export)
