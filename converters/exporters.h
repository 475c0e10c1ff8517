// Out of a .slf: light slabs of a given geometry (for .lid + images or .lif), images of one
// directional sphere or one unit, and the positional mesh coloured for one view.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec3.hpp>

#include "converters/lightpack.h"
#include "converters/source/radiance_source.h"
#include "format/core/status.h"
#include "format/image/image.h"
#include "format/mesh/mesh.h"
#include "slf/field.h"

namespace slf {

// A field as a RadianceSource: the viewing ray's line enters the positional sphere at p and
// the field's ray(p, direction) answers (the three vertices of p's triangle, blended).
// Lines that miss the sphere are not covered, nor (4 channels) rays whose blend is alpha 0.
// Premultiplied fields are returned straight (divided by the blended alpha). A straight-alpha
// or RGB field blends uncovered samples (background) into rays at the rim of what the source
// covered: see spec/converters.md 5. Thread-safe (cursor-free lookups).
class FieldSource final : public RadianceSource {
 public:
  FieldSource(const Field& field, Filter filter) : field_(field), filter_(filter) {}
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override;

 private:
  const Field& field_;
  Filter filter_;
};

// Per slab, one byte per sample (u, v, t, s order): 1 where the source covered the ray.
using CoverageMask = std::vector<std::vector<uint8_t>>;

// Slabs with the geometry (quads, sample counts, format) of `geometry`, sampled from `source`;
// uncovered samples get `background`. Storage is 8-bit. `mask`, if given, receives coverage.
StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabConventions& conventions, const std::array<float, 4>& background,
                                   int threads = 0, CoverageMask* mask = nullptr);

struct PackComparison {
  double mse = 0;   // mean squared error of RGB on the 0..1 scale
  double psnr = 0;  // 10 log10(1 / mse) dB; +inf when identical
  uint64_t samples = 0;
};
// Compares two packs of the same geometry sample by sample (RGB); with `mask`, only the
// samples it marks.
StatusOr<PackComparison> compare_packs(const LightPack& a, const LightPack& b, const CoverageMask* mask = nullptr);

// Vertex v's directional sphere (height() x width(), row 0 at the top), or unit u.
StatusOr<Image> sphere_image(const Field& field, uint64_t vertex);
StatusOr<Image> unit_image(const Field& field, uint64_t unit);
// The positional mesh (model frame) with per-vertex colours seen along `view` (a parallel
// projection: one direction for every vertex).
StatusOr<Mesh> view_mesh(const Field& field, const glm::dvec3& view, Filter filter);

}  // namespace slf
