#include "format/codec/unit_layout.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace slf {

StatusOr<UnitLayout> UnitLayout::Create(int dir_level, int64_t vertex_count) {
  if (dir_level < kMinLevel || dir_level > kMaxLevel)
    return InvalidArgument("unit layout: directional level must lie in [0, 8], got " +
                           std::to_string(dir_level));
  // 2^40 vertices is far beyond any positional subdivision and keeps unit counts exact.
  if (vertex_count < 1 || vertex_count > (int64_t(1) << 40))
    return InvalidArgument("unit layout: vertex count must lie in [1, 2^40], got " +
                           std::to_string(vertex_count));
  return UnitLayout(dir_level, vertex_count);
}

// A sphere is 2^(L+2) x 2^(L+1) texels, a unit 2^7 x 2^7.
UnitLayout::UnitLayout(int level, int64_t vertices)
    : level_(level),
      vertices_(vertices),
      spheres_shift_(std::max(0, 5 - level) + std::max(0, 6 - level)),
      spheres_across_shift_(std::max(0, 5 - level)),
      tiles_shift_(std::max(0, level - 5) + std::max(0, level - 6)),
      tiles_across_shift_(std::max(0, level - 5)) {
  static_assert(kUnitSize == 1 << kUnitShift);
}

int UnitLayout::spheres_across() const { return std::max(1, kUnitSize / sphere_width()); }
int UnitLayout::spheres_down() const { return std::max(1, kUnitSize / sphere_height()); }
int UnitLayout::spheres_per_unit() const { return spheres_across() * spheres_down(); }
int UnitLayout::tiles_across() const { return std::max(1, sphere_width() / kUnitSize); }
int UnitLayout::tiles_down() const { return std::max(1, sphere_height() / kUnitSize); }
int UnitLayout::units_per_sphere() const { return tiles_across() * tiles_down(); }

int64_t UnitLayout::unit_count() const {
  const int64_t per = spheres_per_unit();
  return (vertices_ + per - 1) / per * units_per_sphere();
}

int64_t UnitLayout::first_vertex(int64_t unit) const {
  if (units_per_sphere() > 1) return unit / units_per_sphere();
  return unit * spheres_per_unit();
}

int64_t UnitLayout::vertices_in_unit(int64_t unit) const {
  if (unit < 0 || unit >= unit_count()) return 0;
  if (units_per_sphere() > 1) return 1;
  return std::min<int64_t>(spheres_per_unit(), vertices_ - first_vertex(unit));
}

namespace {

// Calls copy(vertex, sphere_row, unit_row, unit_col, width) for each run of texels of
// `unit` that one sphere row contributes.
template <typename Copy>
void for_each_run(const UnitLayout& l, int64_t unit, Copy copy) {
  const int64_t first = l.first_vertex(unit);
  const int64_t count = l.vertices_in_unit(unit);
  if (l.units_per_sphere() > 1) {
    const int tile = int(unit % l.units_per_sphere());
    const int r0 = (tile / l.tiles_across()) * kUnitSize;
    const int c0 = (tile % l.tiles_across()) * kUnitSize;
    for (int r = 0; r < kUnitSize; ++r) copy(first, r0 + r, c0, r, 0, kUnitSize);
    return;
  }
  for (int64_t v = first; v < first + count; ++v) {
    const UnitLayout::Location at = l.locate(v, 0, 0);
    for (int r = 0; r < l.sphere_height(); ++r) copy(v, r, 0, at.row + r, at.col, l.sphere_width());
  }
}

Status check_args(const UnitLayout& l, int64_t unit, int channels) {
  if (channels != 3 && channels != 4)
    return InvalidArgument("unit layout: channels must be 3 or 4, got " + std::to_string(channels));
  if (unit < 0 || unit >= l.unit_count())
    return OutOfRange("unit layout: unit " + std::to_string(unit) + " outside [0, " +
                      std::to_string(l.unit_count()) + ")");
  return Status::Ok();
}

}  // namespace

StatusOr<UnitImage> UnitLayout::gather_unit(
    int64_t unit, int channels, const std::function<const uint8_t*(int64_t)>& sphere) const {
  SLF_RETURN_IF_ERROR(check_args(*this, unit, channels));
  UnitImage img;
  img.channels = channels;
  img.pixels.assign(size_t(kUnitPixels) * channels, 0);
  const size_t sphere_stride = size_t(sphere_width()) * channels;
  int64_t current = -1;
  const uint8_t* src = nullptr;
  bool missing = false;
  for_each_run(*this, unit, [&](int64_t v, int srow, int scol, int urow, int ucol, int width) {
    if (v != current) { current = v; src = sphere(v); }
    if (!src) { missing = true; return; }
    std::memcpy(&img.pixels[(size_t(urow) * kUnitSize + ucol) * channels],
                src + srow * sphere_stride + size_t(scol) * channels, size_t(width) * channels);
  });
  if (missing) return InvalidArgument("unit layout: no sphere data for a vertex of unit " +
                                      std::to_string(unit));
  return img;
}

Status UnitLayout::scatter_unit(int64_t unit, int channels, const uint8_t* unit_pixels,
                                const std::function<uint8_t*(int64_t)>& sphere) const {
  SLF_RETURN_IF_ERROR(check_args(*this, unit, channels));
  const size_t sphere_stride = size_t(sphere_width()) * channels;
  int64_t current = -1;
  uint8_t* dst = nullptr;
  bool missing = false;
  for_each_run(*this, unit, [&](int64_t v, int srow, int scol, int urow, int ucol, int width) {
    if (v != current) { current = v; dst = sphere(v); }
    if (!dst) { missing = true; return; }
    std::memcpy(dst + srow * sphere_stride + size_t(scol) * channels,
                &unit_pixels[(size_t(urow) * kUnitSize + ucol) * channels], size_t(width) * channels);
  });
  if (missing) return InvalidArgument("unit layout: no sphere buffer for a vertex of unit " +
                                      std::to_string(unit));
  return Status::Ok();
}

}  // namespace slf
