// Builds a spherical light field (.slf) from any RadianceSource: for each positional vertex p
// and each directional cell omega, the source is sampled with the viewing ray Ray{p, omega};
// the spheres are packed into units, coded in groups of G and streamed to the file.
// Memory: the source plus at most `groups_in_flight` groups (see spec/converters.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "format/container/field_description.h"
#include "format/container/mesh_chunk.h"
#include "format/container/proxy.h"
#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/geometry/directional_sphere.h"
#include "format/geometry/positional_sphere.h"
#include "format/rays/radiance_source.h"

namespace slf {

struct BuildOptions {
  PositionalBase positional_base = PositionalBase::kOctahedron;
  int positional_level = 5;
  int directional_level = 4;
  DirectionalMap directional_map = DirectionalMap::kOctahedral;

  int group_size = 0;                // G in 1..8; 0 = 8 for directional levels <= 4, else 4
  bool vq = true;                    // colour tables (off: coefficients stored as RGB(A))
  std::optional<double> tau;         // threshold; unset: keep a fraction `alpha`
  double alpha = 0.10;
  bool zstd = true;                  // zstd over the unit data, index and tables
  int zstd_level = 3;
  // Framed unit data (spec/slf.md section 8.1): UDAT as independent frames of this many
  // groups, so a reader decodes only the frames its lookups touch. 0: one frame (format 1.0).
  int unit_frame_groups = 0;
  MeshEncoding mesh_encoding = MeshEncoding::kDraco;  // PMSH and prxy: raw or Draco
  bool store_generated_mesh = true;  // false: no PMSH, readers regenerate it (format 1.1)

  // Positional sphere. Unset values are derived from the source's bounds(): the centre of
  // the box and radius = half its diagonal (the smallest sphere about the centre that
  // holds the box), times `radius_scale`. A source without bounds needs both given.
  std::optional<glm::dvec3> centre;
  std::optional<double> radius;
  double radius_scale = 1.0;

  bool rgba = false;                               // 4 channels (straight alpha)
  std::array<float, 4> background = {0, 0, 0, 0};  // RGBA of uncovered rays (RGB fields: a ignored)
  ColourSpace colour_space = ColourSpace::kSrgb;      // what the source's values are

  int threads = 0;            // 0: all cores (resolve_thread_count)
  int groups_in_flight = 0;   // 0: 2 per thread. Bounds memory; does not change the output.
  Progress::Mode progress = Progress::Mode::kAuto;

  // Shard k of N (0-based k): only groups [k * groups / N, (k + 1) * groups / N) are built
  // and written to a shard file (spec/converters.md); merge_shards() joins them.
  int shard_index = 0;
  int shard_count = 1;

  // Stored in the file's metadata chunk (e.g. "source" -> input path).
  std::vector<std::pair<std::string, std::string>> metadata;

  // A depth proxy for the file's prxy chunk (spec/slf.md section 11): the surface the
  // conversion resampled through, in the source's (the model) frame.
  std::optional<TriangleMesh> proxy;
  ProxyOrigin proxy_origin = ProxyOrigin::kUnspecified;
};

struct BuildReport {
  uint64_t vertex_count = 0;
  uint64_t unit_count = 0;
  uint64_t group_count = 0;       // in the whole field
  uint64_t first_group = 0;       // this run's range (all groups unless sharded)
  uint64_t end_group = 0;
  uint64_t rays = 0;              // rays sampled (vertices in range x directions)
  uint64_t covered = 0;           // rays some part of the source saw
  std::vector<std::string> part_names;
  std::vector<uint64_t> part_covered;  // rays attributed to each part (RaySample::source)
  glm::dvec3 centre{0.0};
  double radius = 0;
  double seconds = 0;
  int max_groups_in_flight = 0;   // the bound that was used
  double coverage() const { return rays ? double(covered) / double(rays) : 0.0; }
};

// The positional sphere that `options` and the source give (the rule above).
Status derive_sphere(const RadianceSource& source, const BuildOptions& options, glm::dvec3* centre,
                     double* radius);

// Writes `out_path` atomically: a .slf, or with shard_count > 1 a shard file.
StatusOr<BuildReport> build_field(const RadianceSource& source, const BuildOptions& options,
                                  const std::string& out_path);

// Joins shard files (any order; all N shards of one conversion) into `out_path`, byte-identical
// to the one-pass conversion. Returns the summed coverage of the shards.
StatusOr<BuildReport> merge_shards(const std::vector<std::string>& shard_paths, const std::string& out_path);

}  // namespace slf
