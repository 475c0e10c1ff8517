// A set of light slabs as a RadianceSource: each viewing ray is intersected with every
// slab's planes and the samples are interpolated in (u, v, s, t).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "converters/lightpack.h"
#include "converters/slab_geometry.h"
#include "format/core/status.h"
#include "format/rays/radiance_source.h"

namespace slf {

enum class SlabFilter : uint8_t {
  kNearest,  // the nearest of the 16 neighbouring samples in (u, v, s, t)
  kLinear,   // quadrilinear interpolation of the 16 neighbours (clamped at the edges)
};

// Where more than one slab sees a ray.
enum class SlabBlend : uint8_t {
  kMostAligned,  // the slab whose viewing axis is closest to the ray's direction
  kWeighted,     // all of them, weighted by cos^4 of the angle to each viewing axis
};

struct SlabSourceOptions {
  SlabFilter filter = SlabFilter::kLinear;
  SlabBlend blend = SlabBlend::kMostAligned;
  double tolerance = 1e-9;  // how far outside [0, 1] a texture coordinate still counts
  // At most this many bytes of 8-bit slabs kept a second time as 4 floats a texel (16 bytes,
  // the faster quadrilinear fetch, so none with the nearest filter; slabs in order, each whole
  // or not at all). A slab past it is read from its 8-bit samples, to the same bits: a 32 x 32
  // array of 256 px images (67 M texels) would otherwise take 1 GiB more per slab.
  size_t float_texel_bytes = size_t(256) << 20;
};

class SlabSource final : public RadianceSource {
 public:
  static StatusOr<std::unique_ptr<SlabSource>> Create(std::shared_ptr<const LightPack> pack,
                                                      const SlabSourceOptions& options = {});

  // Runs of rays from one origin (as the converter casts them) share the per-origin terms.
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  RaySample sample_one(const Ray& ray) const;
  // Keeps each direction's unit vector, the slabs' denominators and alignments, and the
  // slabs in order of alignment: with the most-aligned blend the first slab that sees a ray
  // in that order is the answer, and the rest go untested.
  std::unique_ptr<const DirectionSet> prepare_directions(std::span<const glm::dvec3> directions) const override;
  void sample_directions(const glm::dvec3& origin, const DirectionSet& set, std::span<RaySample> out) const override;
  // The straightforward path (SlabGeometry::intersect per slab, LightSlab::sample per
  // texel): the same samples as sample() and sample_one() bit for bit, kept as the
  // reference for tests and for bench_convert's baseline.
  RaySample sample_reference(const Ray& ray) const;
  // "slab <id> (<basename>)" per slab, in pack order (RaySample::source indexes them).
  std::vector<std::string> part_names() const override;
  // The box of the finite st-quad corners (the object sits near the st planes in every
  // published configuration); if no st quad is finite, the box of the finite uv corners.
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override;

  const LightPack& pack() const { return *pack_; }
  const std::vector<SlabGeometry>& geometry() const { return geometry_; }

 private:
  SlabSource() = default;
  // terms: the slabs' SlabGeometry::origin_terms(origin), or null to compute them.
  RaySample sample_from(const glm::dvec3& origin, const SlabGeometry::OriginTerms* terms,
                        const glm::dvec3& unit_direction) const;
  RaySample fetch(size_t slab, const SlabHit& hit) const;
  RaySample fetch_reference(size_t slab, const SlabHit& hit) const;

  // One 8-bit sample as fetch() reads it: channel / 255 (alpha 0 for RGB), 16-byte aligned.
  struct alignas(16) Texel4 {
    float v[4] = {0, 0, 0, 0};
  };
  // Per slab, for fetch(): sample counts (u, v, s, t), strides, channels, conventions.
  struct Layout {
    int n[4] = {1, 1, 1, 1};
    size_t stride[4] = {0, 0, 0, 0};
    int channels = 3;
    bool uv_edges = false, st_edges = false;
    // 8-bit slabs below 2^29 texels, within SlabSourceOptions::float_texel_bytes: the samples
    // converted once to 4 floats a texel (texels4_), so that the quadrilinear sum reads a
    // corner's channels in one load; stride4 its strides in texels. Null otherwise.
    const Texel4* texels4 = nullptr;
    uint32_t stride4[4] = {0, 0, 0, 0};
  };

  std::shared_ptr<const LightPack> pack_;
  std::vector<SlabGeometry> geometry_;
  std::vector<Layout> layout_;
  std::vector<std::vector<Texel4>> texels4_;
  SlabSourceOptions options_;
};

}  // namespace slf
