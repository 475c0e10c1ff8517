#include "converters/exporters.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>

#include <glm/geometric.hpp>

#include "converters/slab_geometry.h"
#include "format/core/file_io.h"
#include "format/core/parallel.h"
#include "slf/advanced.h"

namespace slf {

namespace fs = std::filesystem;

void FieldSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  const FieldDescription& d = field_.description();
  const size_t n = std::min(rays.size(), out.size());
  for (size_t i = 0; i < n; ++i) {
    out[i] = RaySample{};
    const glm::dvec3 dir = rays[i].direction;
    const double len = glm::length(dir);
    if (!(len > 0) || !std::isfinite(len)) continue;
    const glm::dvec3 u = dir / len;
    // |o + l u - c|^2 = r^2: the entry point is the smaller root.
    const glm::dvec3 oc = rays[i].origin - d.centre;
    const double b = glm::dot(oc, u), c = glm::dot(oc, oc) - d.radius * d.radius;
    const double disc = b * b - c;
    if (!(disc > 0) || !std::isfinite(disc)) continue;
    const glm::dvec3 p = rays[i].origin + u * (-b - std::sqrt(disc));
    auto rgba = field_.ray(p, u, filter_);
    if (!rgba.ok()) continue;
    const Rgba& px = *rgba;
    // Alpha 0: every sample the blend touched was uncovered (the builder stores those as
    // alpha 0), so the ray is not covered either and the caller's background applies.
    if (d.channels == 4 && px[3] == 0) continue;
    float rgb[3] = {px[0] / 255.0f, px[1] / 255.0f, px[2] / 255.0f};
    // A premultiplied field blends exactly; dividing by the blended alpha gives the straight
    // colour of the covered part of the footprint (slabs hold straight alpha).
    if (d.alpha_mode == AlphaMode::kPremultiplied)
      for (float& x : rgb) x = std::min(1.0f, x * 255.0f / float(px[3]));
    out[i] = RaySample{rgb[0], rgb[1], rgb[2], px[3] / 255.0f, true, 0};
  }
}

bool FieldSource::bounds(glm::dvec3& lo, glm::dvec3& hi) const {
  const FieldDescription& d = field_.description();
  lo = d.centre - glm::dvec3(d.radius);
  hi = d.centre + glm::dvec3(d.radius);
  return true;
}

bool CameraFilter::selects(int u, int v) const {
  if (only.empty()) return true;
  for (const auto& c : only)
    if (c[0] == u && c[1] == v) return true;
  return false;
}

Status check_camera_filter(const CameraFilter& cameras, const std::vector<SlabDescription>& geometry) {
  for (const auto& c : cameras.only)
    for (const SlabDescription& d : geometry)
      if (c[0] < 0 || c[1] < 0 || c[0] >= d.nu || c[1] >= d.nv)
        return InvalidArgument("camera " + std::to_string(c[0]) + "," + std::to_string(c[1]) + " is outside slab " +
                               std::to_string(d.id) + " '" + d.basename + "' (" + std::to_string(d.nu) + " x " +
                               std::to_string(d.nv) + " cameras: u in 0.." + std::to_string(d.nu - 1) +
                               ", v in 0.." + std::to_string(d.nv - 1) + ")");
  return Status::Ok();
}

CoverageMask camera_mask(const std::vector<SlabDescription>& geometry, const CameraFilter& cameras) {
  CoverageMask mask;
  for (const SlabDescription& d : geometry) {
    const size_t per_camera = size_t(d.nt) * d.ns;
    std::vector<uint8_t> m(size_t(d.nu) * d.nv * per_camera, 0);
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v)
        if (cameras.selects(u, v))
          std::fill_n(m.begin() + std::ptrdiff_t((size_t(u) * d.nv + v) * per_camera), per_camera, uint8_t(1));
    mask.push_back(std::move(m));
  }
  return mask;
}

StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabExportOptions& options, CoverageMask* mask) {
  SLF_RETURN_IF_ERROR(check_camera_filter(options.cameras, geometry));
  LightPack pack;
  pack.conventions = options.conventions;
  if (mask) mask->clear();
  for (const auto& desc : geometry) {
    SLF_ASSIGN_OR_RETURN(SlabGeometry g, SlabGeometry::Create(desc, options.conventions));
    SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(desc, SampleStorage::kU8));
    std::vector<uint8_t> covered(mask ? size_t(desc.nu) * desc.nv * desc.nt * desc.ns : 0);
    parallel_for(0, int64_t(desc.nu) * desc.nv, [&](int64_t i) {
      const int u = int(i / desc.nv), v = int(i % desc.nv);
      if (!options.cameras.selects(u, v)) {
        for (int t = 0; t < desc.nt; ++t)
          for (int s = 0; s < desc.ns; ++s) slab.set_sample(u, v, s, t, options.background.data());
        return;
      }
      std::vector<Ray> rays(size_t(desc.ns) * desc.nt);
      std::vector<RaySample> samples(rays.size());
      for (int t = 0; t < desc.nt; ++t)
        for (int s = 0; s < desc.ns; ++s)
          rays[size_t(t) * desc.ns + s] = g.sample_ray(u, v, s, t, desc.nu, desc.nv, desc.ns, desc.nt);
      source.sample(rays, samples);
      for (int t = 0; t < desc.nt; ++t)
        for (int s = 0; s < desc.ns; ++s) {
          const RaySample& r = samples[size_t(t) * desc.ns + s];
          float px[4] = {r.r, r.g, r.b, r.a};
          slab.set_sample(u, v, s, t, r.covered ? px : options.background.data());
          if (mask) covered[((size_t(u) * desc.nv + v) * desc.nt + t) * desc.ns + s] = r.covered;
        }
    }, options.threads);
    pack.slabs.push_back(std::move(slab));
    if (mask) mask->push_back(std::move(covered));
  }
  return pack;
}

StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabConventions& conventions, const std::array<float, 4>& background,
                                   int threads, CoverageMask* mask) {
  SlabExportOptions options;
  options.conventions = conventions;
  options.background = background;
  options.threads = threads;
  return resample_slabs(source, geometry, options, mask);
}

Status write_lid_cameras(const std::string& path, const LightPack& pack, const CameraFilter& cameras,
                         const LidWriteOptions& options) {
  if (cameras.only.empty()) return write_lid(path, pack, options);
  std::vector<SlabDescription> geometry;
  for (const auto& s : pack.slabs) geometry.push_back(s.description());
  SLF_RETURN_IF_ERROR(check_camera_filter(cameras, geometry));
  const fs::path root = fs::path(path).parent_path();
  ImageWriteOptions w;
  w.bits = options.bits;
  for (const LightSlab& slab : pack.slabs) {
    const SlabDescription& d = slab.description();
    // The same rule as write_lid: images stay under the .lid's folder.
    const fs::path b(d.basename);
    bool bad = d.basename.empty() || b.is_absolute();
    for (const auto& part : b) bad = bad || part == "..";
    if (bad)
      return InvalidArgument("'" + path + "': slab " + std::to_string(d.id) + ": basename \"" + d.basename +
                             "\" must be a relative path without \"..\"");
    std::error_code ec;
    if (const fs::path dir = (root / b).parent_path(); !dir.empty()) fs::create_directories(dir, ec);
    if (ec) return IoError("'" + path + "': cannot create the folder of slab " + std::to_string(d.id) + ": " + ec.message());
    for (const auto& c : cameras.only)
      SLF_RETURN_IF_ERROR(write_image(slab_image_path(root.string(), d, c[0], c[1], options.extension),
                                      slab.image(c[0], c[1], options.conventions.rows), w));
  }
  const std::string text = format_lid(geometry);
  return write_file_atomic(path, text.data(), text.size());
}

namespace {

struct SquaredError {
  double sum = 0;
  uint64_t samples = 0;
  void add(const SquaredError& o) {
    sum += o.sum;
    samples += o.samples;
  }
  PackComparison comparison() const {
    PackComparison out;
    out.samples = samples;
    out.mse = samples ? sum / double(samples) : 0.0;
    out.psnr = out.mse > 0 ? 10.0 * std::log10(1.0 / out.mse) : std::numeric_limits<double>::infinity();
    return out;
  }
};

// RGB squared error of one slab pair; with `mask`, only the samples it marks.
StatusOr<SquaredError> slab_error(const LightSlab& a, const LightSlab& b, const std::vector<uint8_t>* mask) {
  const auto& d = a.description();
  const auto& e = b.description();
  if (d.nu != e.nu || d.nv != e.nv || d.ns != e.ns || d.nt != e.nt)
    return InvalidArgument("compare: slab " + std::to_string(d.id) + " differs in sample counts");
  const size_t n = size_t(d.nu) * d.nv * d.nt * d.ns;
  if (mask && mask->size() != n) return InvalidArgument("compare: the mask does not fit slab " + std::to_string(d.id));
  SquaredError out;
  for (int u = 0; u < d.nu; ++u)
    for (int v = 0; v < d.nv; ++v)
      for (int t = 0; t < d.nt; ++t)
        for (int s = 0; s < d.ns; ++s) {
          if (mask && !(*mask)[((size_t(u) * d.nv + v) * d.nt + t) * d.ns + s]) continue;
          for (int c = 0; c < 3; ++c) {
            const double x = double(a.sample(u, v, s, t, c)) - double(b.sample(u, v, s, t, c));
            out.sum += x * x;
            ++out.samples;
          }
        }
  return out;
}

}  // namespace

StatusOr<PackComparison> compare_packs(const LightPack& a, const LightPack& b, const CoverageMask* mask) {
  if (a.slabs.size() != b.slabs.size()) return InvalidArgument("compare: the packs have different slab counts");
  if (mask && mask->size() != a.slabs.size()) return InvalidArgument("compare: the mask has another slab count");
  SquaredError total;
  for (size_t i = 0; i < a.slabs.size(); ++i) {
    SLF_ASSIGN_OR_RETURN(SquaredError e, slab_error(a.slabs[i], b.slabs[i], mask ? &(*mask)[i] : nullptr));
    total.add(e);
  }
  return total.comparison();
}

StatusOr<SlabScores> score_slabs(const LightPack& reference, const LightPack& exported, const CoverageMask& covered,
                                 const CameraFilter& cameras) {
  if (reference.slabs.size() != exported.slabs.size())
    return InvalidArgument("compare: the packs have different slab counts");
  if (covered.size() != exported.slabs.size()) return InvalidArgument("compare: the mask has another slab count");
  std::vector<SlabDescription> geometry;
  for (const auto& s : exported.slabs) geometry.push_back(s.description());
  SLF_RETURN_IF_ERROR(check_camera_filter(cameras, geometry));
  const CoverageMask chosen = camera_mask(geometry, cameras);
  SlabScores out;
  SquaredError all, seen;
  for (size_t i = 0; i < exported.slabs.size(); ++i) {
    // resample_slabs leaves unchosen cameras uncovered; a mask from elsewhere may not.
    std::vector<uint8_t> chosen_covered(chosen[i].size());
    if (covered[i].size() != chosen[i].size())
      return InvalidArgument("compare: the mask does not fit slab " + std::to_string(geometry[i].id));
    for (size_t k = 0; k < chosen_covered.size(); ++k) chosen_covered[k] = chosen[i][k] & covered[i][k];
    SLF_ASSIGN_OR_RETURN(SquaredError a, slab_error(reference.slabs[i], exported.slabs[i], &chosen[i]));
    SLF_ASSIGN_OR_RETURN(SquaredError c, slab_error(reference.slabs[i], exported.slabs[i], &chosen_covered));
    out.slab_all.push_back(a.comparison());
    out.slab_covered.push_back(c.comparison());
    all.add(a);
    seen.add(c);
  }
  out.all = all.comparison();
  out.covered = seen.comparison();
  return out;
}

namespace {
Image bytes_to_image(const uint8_t* p, int width, int height, int channels) {
  Image img;
  img.width = width;
  img.height = height;
  img.channels = channels;
  img.data.resize(size_t(width) * height * channels);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = p[i] / 255.0f;
  return img;
}
}  // namespace

StatusOr<Image> sphere_image(const Field& field, uint64_t vertex) {
  if (vertex >= field.vertex_count())
    return OutOfRange("vertex " + std::to_string(vertex) + " >= " + std::to_string(field.vertex_count()));
  SLF_ASSIGN_OR_RETURN(auto bytes, field.decode_sphere(vertex));
  const auto& s = slf::advanced::directional_sphere(field);
  return bytes_to_image(bytes.data(), s.width(), s.height(), field.channels());
}

StatusOr<Image> unit_image(const Field& field, uint64_t unit) {
  if (unit >= field.unit_count()) return OutOfRange("unit " + std::to_string(unit) + " >= " + std::to_string(field.unit_count()));
  SLF_ASSIGN_OR_RETURN(UnitImage u, slf::advanced::decode_unit(field, unit));
  return bytes_to_image(u.pixels.data(), kUnitSize, kUnitSize, u.channels);
}

StatusOr<Mesh> view_mesh(const Field& field, const glm::dvec3& view, Filter filter) {
  SLF_ASSIGN_OR_RETURN(const TriangleMesh* tm, field.mesh());
  SLF_ASSIGN_OR_RETURN(auto verts, field.model_vertices());
  std::vector<Rgba> colours(verts.size());
  SLF_RETURN_IF_ERROR(field.lookup_vertices(view, 0, colours, filter));
  Mesh m;
  m.positions.reserve(verts.size());
  for (const auto& v : verts) m.positions.emplace_back(float(v.x), float(v.y), float(v.z));
  m.triangles = tm->triangles;
  m.colours.assign(colours.begin(), colours.end());
  return m;
}

}  // namespace slf
