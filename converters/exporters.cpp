#include "converters/exporters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <glm/geometric.hpp>

#include "converters/slab_geometry.h"
#include "format/core/parallel.h"

namespace slf {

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

StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabConventions& conventions, const std::array<float, 4>& background,
                                   int threads, CoverageMask* mask) {
  LightPack pack;
  pack.conventions = conventions;
  if (mask) mask->clear();
  for (const auto& desc : geometry) {
    SLF_ASSIGN_OR_RETURN(SlabGeometry g, SlabGeometry::Create(desc, conventions));
    SLF_ASSIGN_OR_RETURN(LightSlab slab, LightSlab::Create(desc, SampleStorage::kU8));
    std::vector<uint8_t> covered(mask ? size_t(desc.nu) * desc.nv * desc.nt * desc.ns : 0);
    parallel_for(0, int64_t(desc.nu) * desc.nv, [&](int64_t i) {
      const int u = int(i / desc.nv), v = int(i % desc.nv);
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
          slab.set_sample(u, v, s, t, r.covered ? px : background.data());
          if (mask) covered[((size_t(u) * desc.nv + v) * desc.nt + t) * desc.ns + s] = r.covered;
        }
    }, threads);
    pack.slabs.push_back(std::move(slab));
    if (mask) mask->push_back(std::move(covered));
  }
  return pack;
}

StatusOr<PackComparison> compare_packs(const LightPack& a, const LightPack& b, const CoverageMask* mask) {
  if (a.slabs.size() != b.slabs.size()) return InvalidArgument("compare: the packs have different slab counts");
  if (mask && mask->size() != a.slabs.size()) return InvalidArgument("compare: the mask has another slab count");
  PackComparison out;
  double sum = 0;
  for (size_t i = 0; i < a.slabs.size(); ++i) {
    const auto& d = a.slabs[i].description();
    const auto& e = b.slabs[i].description();
    if (d.nu != e.nu || d.nv != e.nv || d.ns != e.ns || d.nt != e.nt)
      return InvalidArgument("compare: slab " + std::to_string(d.id) + " differs in sample counts");
    const size_t n = size_t(d.nu) * d.nv * d.nt * d.ns;
    if (mask && (*mask)[i].size() != n) return InvalidArgument("compare: the mask does not fit slab " + std::to_string(d.id));
    for (int u = 0; u < d.nu; ++u)
      for (int v = 0; v < d.nv; ++v)
        for (int t = 0; t < d.nt; ++t)
          for (int s = 0; s < d.ns; ++s)
            for (int c = 0; c < 3; ++c) {
              if (mask && !(*mask)[i][((size_t(u) * d.nv + v) * d.nt + t) * d.ns + s]) continue;
              double x = double(a.slabs[i].sample(u, v, s, t, c)) - double(b.slabs[i].sample(u, v, s, t, c));
              sum += x * x;
              ++out.samples;
            }
  }
  out.mse = out.samples ? sum / double(out.samples) : 0.0;
  out.psnr = out.mse > 0 ? 10.0 * std::log10(1.0 / out.mse) : std::numeric_limits<double>::infinity();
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
  const auto& s = field.directional_sphere();
  return bytes_to_image(bytes.data(), s.width(), s.height(), field.channels());
}

StatusOr<Image> unit_image(const Field& field, uint64_t unit) {
  if (unit >= field.unit_count()) return OutOfRange("unit " + std::to_string(unit) + " >= " + std::to_string(field.unit_count()));
  SLF_ASSIGN_OR_RETURN(UnitImage u, field.decode_unit(unit));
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
