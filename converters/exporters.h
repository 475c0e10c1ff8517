// Out of a .slf: light slabs of a given geometry (for .lid + images or .lif), images of one
// directional sphere or one unit, and the positional mesh coloured for one view.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "converters/lightpack.h"
#include "format/core/status.h"
#include "format/image/image.h"
#include "format/mesh/mesh.h"
#include "format/rays/radiance_source.h"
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

// The cameras (u, v) of every slab an export samples, writes and scores (`slf export --only`),
// so a field can be scored on a camera its conversion never saw (`slf convert --hold-out`).
struct CameraFilter {
  std::vector<std::array<int, 2>> only;  // empty: every camera
  bool selects(int u, int v) const;
};
// Ok when every chosen camera exists in every slab; else an error naming the camera, the
// slab and its nu x nv.
Status check_camera_filter(const CameraFilter& cameras, const std::vector<SlabDescription>& geometry);
// Per slab, 1 for every sample of a chosen camera (CoverageMask's order).
CoverageMask camera_mask(const std::vector<SlabDescription>& geometry, const CameraFilter& cameras);

struct SlabExportOptions {
  SlabConventions conventions;
  std::array<float, 4> background = {0, 0, 0, 0};  // RGBA of uncovered samples
  int threads = 0;
  // Cameras left out are not sampled: they hold `background` and are marked uncovered.
  CameraFilter cameras;
};

// Slabs with the geometry (quads, sample counts, format) of `geometry`, sampled from `source`;
// uncovered samples get the background. Storage is 8-bit. `mask`, if given, receives coverage.
StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabExportOptions& options, CoverageMask* mask = nullptr);
StatusOr<LightPack> resample_slabs(const RadianceSource& source, const std::vector<SlabDescription>& geometry,
                                   const SlabConventions& conventions, const std::array<float, 4>& background,
                                   int threads = 0, CoverageMask* mask = nullptr);
// Writes the .lid of the whole geometry and the images of the chosen cameras only (all of
// them when the filter is empty: then it is write_lid).
Status write_lid_cameras(const std::string& path, const LightPack& pack, const CameraFilter& cameras,
                         const LidWriteOptions& options = {});

struct PackComparison {
  double mse = 0;   // mean squared error of RGB on the 0..1 scale
  double psnr = 0;  // 10 log10(1 / mse) dB; +inf when identical
  uint64_t samples = 0;
};
// Compares two packs of the same geometry sample by sample (RGB); with `mask`, only the
// samples it marks.
StatusOr<PackComparison> compare_packs(const LightPack& a, const LightPack& b, const CoverageMask* mask = nullptr);

// An export scored against the geometry's own samples, over the chosen cameras only: every
// sample of them (`all`) and those the field covered (`covered`, from resample_slabs' mask),
// in total and per slab (same order as the packs).
struct SlabScores {
  PackComparison all, covered;
  std::vector<PackComparison> slab_all, slab_covered;
};
StatusOr<SlabScores> score_slabs(const LightPack& reference, const LightPack& exported, const CoverageMask& covered,
                                 const CameraFilter& cameras = {});

// Vertex v's directional sphere (height() x width(), row 0 at the top), or unit u.
StatusOr<Image> sphere_image(const Field& field, uint64_t vertex);
StatusOr<Image> unit_image(const Field& field, uint64_t unit);
// The positional mesh (model frame) with per-vertex colours seen along `view` (a parallel
// projection: one direction for every vertex).
StatusOr<Mesh> view_mesh(const Field& field, const glm::dvec3& view, Filter filter);

}  // namespace slf
