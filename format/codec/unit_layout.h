// Placement of directional spheres in 128 x 128 units (spec/codec.md §1).
//
// A level-L directional sphere is W = 2^(L+2) wide and H = 2^(L+1) tall. Levels 0..5 pack
// S = (128 / W) * (128 / H) spheres of consecutive positional vertices into one unit, in
// row-major slots (slot s at rows (s / (128/W)) * H.., cols (s % (128/W)) * W..): level 4
// is 2 across x 4 down, level 5 is 1 across x 2 down. Levels 6..8 tile one sphere over
// (W / 128) * (H / 128) units, tiles row-major. Slots past the last vertex hold zeros.
#pragma once

#include <cstdint>
#include <functional>

#include "format/codec/unit_codec.h"
#include "format/core/status.h"

namespace slf {

class UnitLayout {
 public:
  static constexpr int kMinLevel = 0;
  static constexpr int kMaxLevel = 8;

  // dir_level in [0, 8], vertex_count >= 1 (and small enough that unit_count fits).
  static StatusOr<UnitLayout> Create(int dir_level, int64_t vertex_count);

  int dir_level() const { return level_; }
  int64_t vertex_count() const { return vertices_; }
  int sphere_width() const { return 4 << level_; }
  int sphere_height() const { return 2 << level_; }
  int spheres_across() const;      // per unit row (1 for levels >= 5)
  int spheres_down() const;        // per unit column (1 for levels >= 6)
  int spheres_per_unit() const;    // 1 for levels >= 6
  int tiles_across() const;        // units across one sphere (1 for levels <= 5)
  int tiles_down() const;
  int units_per_sphere() const;    // 1 for levels <= 5
  int64_t unit_count() const;

  struct Location {
    int64_t unit;
    int row;
    int col;
  };
  // Where texel (sphere_row, sphere_col) of `vertex`'s sphere lives. Arguments must be in
  // range (vertex < vertex_count, row < sphere_height, col < sphere_width).
  // Inline, with shifts: it runs once per looked-up sample (every size here is a power of 2).
  Location locate(int64_t vertex, int sphere_row, int sphere_col) const {
    if (tiles_shift_ > 0) {
      const int tile = ((sphere_row >> kUnitShift) << tiles_across_shift_) + (sphere_col >> kUnitShift);
      return {(vertex << tiles_shift_) + tile, sphere_row & (kUnitSize - 1), sphere_col & (kUnitSize - 1)};
    }
    const int slot = int(vertex & ((int64_t(1) << spheres_shift_) - 1));
    return {vertex >> spheres_shift_, ((slot >> spheres_across_shift_) << (level_ + 1)) + sphere_row,
            ((slot & ((1 << spheres_across_shift_) - 1)) << (level_ + 2)) + sphere_col};
  }

  // Vertices with a texel in `unit`: [first, first + count); count = 0 past the end.
  int64_t first_vertex(int64_t unit) const;
  int64_t vertices_in_unit(int64_t unit) const;

  // The paper's colour-table group size: 8 units for levels <= 4, 4 for levels >= 5.
  int default_group_size() const { return level_ <= 4 ? 8 : 4; }

  // Builds unit `unit` from spheres: sphere(v) returns sphere_width * sphere_height *
  // channels bytes of vertex v's sphere (row-major, row 0 at the top, channels
  // interleaved), valid until the next call. Unused slots are zero.
  StatusOr<UnitImage> gather_unit(int64_t unit, int channels,
                                  const std::function<const uint8_t*(int64_t vertex)>& sphere) const;
  // The inverse: copies the texels of `unit_pixels` back into the spheres they belong to;
  // sphere(v) returns the writable sphere_width * sphere_height * channels bytes of v.
  Status scatter_unit(int64_t unit, int channels, const uint8_t* unit_pixels,
                      const std::function<uint8_t*(int64_t vertex)>& sphere) const;

 private:
  UnitLayout(int level, int64_t vertices);
  static constexpr int kUnitShift = 7;  // kUnitSize = 2^7
  int level_;
  int64_t vertices_;
  // log2 of spheres_per_unit(), spheres_across(), units_per_sphere() and tiles_across().
  int spheres_shift_, spheres_across_shift_, tiles_shift_, tiles_across_shift_;
};

}  // namespace slf
