// What `slf bench` measures fields and baselines with (spec/bench.md), the library
// slf_bench_sources (bench/report/):
//  - SampledField: every (vertex, direction) sample of a source exactly as the converter takes
//    it, ray cast once per geometry and replayed to the converter for every encoder setting;
//  - the baselines' colour sources: the raw field in memory, the raw field cut into units and
//    compressed losslessly with zstd, and each unit image coded with JPEG (libjpeg), both
//    decoded per access (every unit a frame needs is decoded once in that frame; nothing is
//    kept between frames).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "converters/field_builder.h"
#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"
#include "format/rays/radiance_source.h"
#include "viewer/field_renderer.h"

namespace slf::bench {

struct SampledField {
  PositionalBase base = PositionalBase::kOctahedron;
  int positional_level = 0;
  TriangleMesh mesh;
  // Level 0 until sample_field sets it (DirectionalSphere has no default constructor).
  DirectionalSphere sphere = DirectionalSphere::Create(0, DirectionalMap::kOctahedral).value();
  glm::dvec3 centre{0.0};
  double radius = 1.0;
  std::vector<glm::dvec3> directions;  // cell centres, row-major: the converter's ray order
  // 4 bytes per (vertex, direction), vertex-major: the converter's RGB codes and 1 if covered.
  std::vector<uint8_t> samples;
  double seconds = 0;  // ray casting

  int64_t vertex_count() const { return int64_t(mesh.vertices.size()); }
  int64_t sphere_size() const { return int64_t(directions.size()); }
  uint64_t raw_bytes() const { return uint64_t(vertex_count()) * uint64_t(sphere_size()) * 3; }
  const uint8_t* sphere_samples(int64_t vertex) const {
    return samples.data() + size_t(vertex) * directions.size() * 4;
  }
};

// Ray casts `source` along every ray the converter would take for these spheres (centre and
// radius from derive_sphere with default BuildOptions of that geometry).
StatusOr<SampledField> sample_field(const RadianceSource& source, PositionalBase base,
                                    int positional_level, int directional_level, int threads,
                                    Progress::Mode progress);

// A RadianceSource that answers the converter's rays for `field` from its samples (exact:
// the same rays were cast) and passes any other ray to `fallback`.
class ReplaySource final : public RadianceSource {
 public:
  ReplaySource(const SampledField& field, const RadianceSource& fallback);
  void sample(std::span<const Ray> rays, std::span<RaySample> out) const override;
  std::vector<std::string> part_names() const override { return fallback_.part_names(); }
  bool bounds(glm::dvec3& lo, glm::dvec3& hi) const override { return fallback_.bounds(lo, hi); }

 private:
  int64_t find_vertex(const glm::dvec3& origin) const;
  const SampledField& field_;
  const RadianceSource& fallback_;
  std::vector<std::pair<glm::dvec3, int64_t>> sorted_origins_;
};

// The renderer's geometry for a sampled field (unit positional sphere, centre, radius).
FieldGeometry field_geometry(const SampledField& field);

// Baseline 1: the raw field, 3 bytes per sample, in memory. No decoding at all.
std::unique_ptr<VertexColourSource> make_raw_source(const SampledField& field, int threads);

// Units for the baselines: 128 x 128 samples like the paper's (spheres tiled into the image),
// so 16384 / (8 * 4^L) spheres per unit, at least one.
struct UnitTiling {
  int spheres_per_unit = 1;
  int columns = 1;  // spheres side by side
  int width = 0, height = 0;
};
UnitTiling unit_tiling(const DirectionalSphere& sphere);

struct CodedBaseline {
  std::unique_ptr<VertexColourSource> source;
  uint64_t bytes = 0;  // coded units plus an 8-byte offset per unit
  double encode_seconds = 0;
};

// Baseline 2: each unit's raw bytes compressed with zstd (lossless).
StatusOr<CodedBaseline> make_zstd_source(const SampledField& field, int zstd_level, int threads);

// Baseline 3: each unit image coded as a baseline JPEG (libjpeg, 4:2:0, `quality` 1..100).
StatusOr<CodedBaseline> make_jpeg_source(const SampledField& field, int quality, int threads);
// The quality whose total size is nearest `target_bytes` (bisection; sizes grow with quality).
StatusOr<int> jpeg_quality_for_size(const SampledField& field, uint64_t target_bytes, int threads);

}  // namespace slf::bench
