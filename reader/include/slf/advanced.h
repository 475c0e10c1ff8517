// Unit- and group-level access to an open Field, for tools inside this project (converters
// joining files without re-encoding, the GPU decoder, benchmarks, tests): the coded units as
// the codec sees them, and the directional sphere's geometry. Opt-in and NOT installed: it
// exposes format/ types (format/codec/unit_codec.h, format/geometry/directional_sphere.h),
// which are not part of the public API. Include slf/field.h for the public API.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "format/codec/unit_codec.h"
#include "format/geometry/directional_sphere.h"
#include "slf/field.h"

namespace slf::advanced {

// The field's directional sphere (level, map, locate and stencil of directions).
const DirectionalSphere& directional_sphere(const Field& field);
// A checked view into the file's bytes; valid while the Field lives.
StatusOr<UnitView> unit_view(const Field& field, uint64_t unit);
StatusOr<UnitImage> decode_unit(const Field& field, uint64_t unit);
// The codec's level-m block average (decode_block_average, m = coarsening in 0..3) of the
// 2^m x 2^m block holding pixel (row, col) of `unit` (row, col modulo 128), channels bytes into
// px. At m = 3 (the LL3 average alone) a unit not checked yet is checked only as far as that
// read needs (check_unit_averages: its first 18 subblocks), so a coarse frame costs a fraction
// of the whole check; other levels need the whole unit checked (as unit_view).
Status block_average(const Field& field, uint64_t unit, int row, int col, int coarsening, uint8_t* px);
// Completes the whole check of every unit that only LL3 reads have checked so far (e.g. the
// units a coarse frame touched), so that full-detail reads of them check nothing more. For a
// background thread: thread-safe beside lookups. Returns how many units it completed.
StatusOr<uint64_t> complete_coarse_checks(const Field& field);
// Group j's units and table as the encoder produced them (for joining files without
// re-encoding: FieldWriter::add_group accepts it).
StatusOr<EncodedGroup> encoded_group(const Field& field, uint64_t group);

// The tables Field::ray locates a point's positional triangle with (reader/src/
// triangle_locator.h), for a port of it (viewer/gpu_depth_corrected.h): per triangle its
// vertices, its neighbours across edges (v0 v1), (v1 v2), (v2 v0) (kNoNeighbour where the
// mesh has none) and its orientation (+1 counter-clockwise seen from outside, else -1); per
// cell of an octahedral directional sphere of level grid_level, the triangle a walk
// starts from; walks give up after max_steps and test every triangle.
struct PositionalLocatorTables {
  static constexpr uint32_t kNoNeighbour = 0xFFFFFFFFu;
  int grid_level = 0;
  uint32_t max_steps = 0;
  std::vector<std::array<uint32_t, 3>> triangles, neighbours;
  std::vector<int8_t> orientation;
  std::vector<uint32_t> start;  // row-major over the grid sphere's cells
};
StatusOr<PositionalLocatorTables> positional_locator_tables(const Field& field);

}  // namespace slf::advanced
