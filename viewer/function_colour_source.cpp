#include "viewer/function_colour_source.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>

#include "format/core/parallel.h"

namespace slf {
namespace {

constexpr int64_t kChunk = 2048;  // vertices per parallel work item

uint8_t channel(double v) { return uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

}  // namespace

FunctionColourSource::FunctionColourSource(int64_t vertex_count, DirectionalSphere sphere,
                                           bool has_alpha, DirectionalColourFunction colour,
                                           int threads)
    : vertex_count_(vertex_count),
      sphere_(sphere),
      has_alpha_(has_alpha),
      colour_(std::move(colour)),
      threads_(threads) {}

std::array<uint8_t, 4> FunctionColourSource::filtered(uint32_t vertex,
                                                      const CellStencil& stencil) const {
  // Straight alpha: colours weighted by their alpha (as the reader blends, spec/slf.md), so a
  // transparent sample adds no colour.
  double sum[4] = {0, 0, 0, 0};
  double colour_weight = 0;
  for (int k = 0; k < stencil.count; ++k) {
    const std::array<uint8_t, 4> c = colour_(vertex, sphere_.centre(stencil.cells[k]));
    const double w = double(stencil.weights[k]);
    const double wc = has_alpha_ ? w * c[3] / 255.0 : w;
    for (int ch = 0; ch < 3; ++ch) sum[ch] += wc * c[ch];
    sum[3] += w * c[3];
    colour_weight += wc;
  }
  for (int ch = 0; ch < 3; ++ch) sum[ch] = colour_weight > 0 ? sum[ch] / colour_weight : 0.0;
  std::array<uint8_t, 4> out;
  for (int ch = 0; ch < 4; ++ch) out[ch] = channel(sum[ch] / 255.0);
  if (!has_alpha_) out[3] = 255;
  return out;
}

Status FunctionColourSource::check(std::span<const uint32_t> vertices,
                                   std::span<uint8_t> rgba_out) const {
  if (rgba_out.size() != vertices.size() * 4)
    return InvalidArgument("output holds " + std::to_string(rgba_out.size()) + " bytes, need " +
                           std::to_string(vertices.size() * 4));
  for (uint32_t v : vertices)
    if (int64_t(v) >= vertex_count_)
      return OutOfRange("vertex " + std::to_string(v) + " of " + std::to_string(vertex_count_));
  return Status::Ok();
}

Status FunctionColourSource::colours_for_direction(const glm::dvec3& direction,
                                                   std::span<const uint32_t> vertices,
                                                   ColourFilter filter,
                                                   std::span<uint8_t> rgba_out) {
  SLF_RETURN_IF_ERROR(check(vertices, rgba_out));
  auto located = sphere_.locate(direction);
  if (!located.ok()) return located.status();
  const CellStencil stencil = stencil_for(sphere_, direction, filter);  // located once per frame
  const int64_t n = int64_t(vertices.size());
  parallel_for(0, (n + kChunk - 1) / kChunk, [&](int64_t chunk) {
    const int64_t end = std::min(n, (chunk + 1) * kChunk);
    for (int64_t i = chunk * kChunk; i < end; ++i) {
      const auto c = filtered(vertices[i], stencil);
      std::copy(c.begin(), c.end(), rgba_out.begin() + i * 4);
    }
  }, threads_);
  return Status::Ok();
}

Status FunctionColourSource::colours_for_directions(std::span<const glm::dvec3> directions,
                                                    std::span<const uint32_t> vertices,
                                                    ColourFilter filter,
                                                    std::span<uint8_t> rgba_out) {
  SLF_RETURN_IF_ERROR(check(vertices, rgba_out));
  if (directions.size() != vertices.size())
    return InvalidArgument(std::to_string(directions.size()) + " directions for " +
                           std::to_string(vertices.size()) + " vertices");
  for (size_t i = 0; i < directions.size(); ++i) {
    const glm::dvec3& d = directions[i];
    if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z) ||
        (d.x == 0 && d.y == 0 && d.z == 0))
      return InvalidArgument("direction " + std::to_string(i) + " is zero or not finite");
  }
  const int64_t n = int64_t(vertices.size());
  parallel_for(0, (n + kChunk - 1) / kChunk, [&](int64_t chunk) {
    const int64_t end = std::min(n, (chunk + 1) * kChunk);
    for (int64_t i = chunk * kChunk; i < end; ++i) {
      const auto c = filtered(vertices[i], stencil_for(sphere_, directions[i], filter));
      std::copy(c.begin(), c.end(), rgba_out.begin() + i * 4);
    }
  }, threads_);
  return Status::Ok();
}

std::array<uint8_t, 4> test_pattern_colour(const glm::dvec3& unit_vertex,
                                           const glm::dvec3& direction) {
  const glm::dvec3 d = glm::normalize(direction);
  const double shade = 0.6 + 0.4 * (0.5 + 0.5 * unit_vertex.z);
  return {channel(shade * (0.5 + 0.5 * d.x)), channel(shade * (0.5 + 0.5 * d.y)),
          channel(shade * (0.5 + 0.5 * d.z)), 255};
}

std::array<uint8_t, 4> InnerSphere::colour(const glm::dvec3& origin,
                                           const glm::dvec3& direction) const {
  // Ray-sphere intersection, nearest hit in front of the origin.
  const glm::dvec3 d = glm::normalize(direction);
  const glm::dvec3 oc = origin - centre;
  const double b = glm::dot(oc, d);
  const double c = glm::dot(oc, oc) - radius * radius;
  const double disc = b * b - c;
  if (!(disc >= 0.0)) return {0, 0, 0, 0};
  const double root = std::sqrt(disc);
  double t = -b - root;
  if (t < 0.0) t = -b + root;
  if (t < 0.0) return {0, 0, 0, 0};
  const glm::dvec3 n = glm::normalize(oc + t * d);
  // Lambert under a light fixed in the model frame, on three colour bands by latitude.
  const glm::dvec3 light = glm::normalize(glm::dvec3(0.4, 0.3, 0.87));
  const double lambert = 0.25 + 0.75 * std::max(0.0, glm::dot(n, light));
  const double band = n.z > 0.33 ? 0 : (n.z > -0.33 ? 1 : 2);
  const double rgb[3][3] = {{0.9, 0.3, 0.2}, {0.3, 0.8, 0.3}, {0.2, 0.4, 0.9}};
  const auto& base = rgb[int(band)];
  return {channel(base[0] * lambert), channel(base[1] * lambert), channel(base[2] * lambert), 255};
}

}  // namespace slf
