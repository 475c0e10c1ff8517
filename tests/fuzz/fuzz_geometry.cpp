// libFuzzer target: the directional sphere on arbitrary doubles (denormal, huge, signed
// zeros, NaN, infinities). Invariants, for every level and both maps:
//  - locate refuses exactly the non-directions; locate_unchecked is total and inside the array;
//  - the leaf's closed region contains the direction (octahedral map; equal-area: is near it);
//  - the stencil has 1..4 cells inside the array with weights > 0 summing to 1;
//  - a power-of-two scaling that loses no bits does not change the leaf;
//  - unit_direction is a unit vector.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <glm/geometric.hpp>

#include "tests/fuzz/fuzz_util.h"
#include "format/geometry/direction.h"
#include "format/geometry/directional_sphere.h"

namespace {

using namespace slf;

double triple(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return glm::dot(a, glm::cross(b, c));
}

void check(const DirectionalSphere& s, const glm::dvec3& d) {
  const bool valid = is_direction(d);
  const auto located = s.locate(d);
  SLF_FUZZ_CHECK(located.ok() == valid);
  const Cell cell = s.locate_unchecked(d);
  SLF_FUZZ_CHECK(s.contains(cell));
  if (valid) SLF_FUZZ_CHECK(*located == cell);

  const glm::dvec3 u = unit_direction(d);
  SLF_FUZZ_CHECK(std::fabs(glm::length(u) - 1.0) < 1e-12);
  if (valid) {
    const auto k = s.corners(cell);
    if (s.map() == DirectionalMap::kOctahedral) {
      // Leaf edges are great circles, corners counter-clockwise from outside: u is on the
      // inner side of every edge.
      for (int e = 0; e < 3; ++e) SLF_FUZZ_CHECK(triple(k[e], k[(e + 1) % 3], u) >= -1e-9);
    } else {
      // Equal-area leaves are bounded by curves, not great circles: u is at least near the
      // leaf (within 1.5 times its centre-to-corner radius).
      const glm::dvec3 c = s.centre(cell);
      double radius = 0;
      for (const auto& corner : k) radius = std::max(radius, std::acos(std::clamp(glm::dot(c, corner), -1.0, 1.0)));
      SLF_FUZZ_CHECK(std::acos(std::clamp(glm::dot(c, u), -1.0, 1.0)) <= 1.5 * radius + 1e-9);
    }
    const glm::dvec3 scaled = d * 0x1p-40;
    if (scaled * 0x1p40 == d && is_direction(scaled)) SLF_FUZZ_CHECK(s.locate_unchecked(scaled) == cell);
  }

  const CellStencil st = s.stencil(d);
  SLF_FUZZ_CHECK(st.count >= 1 && st.count <= 4);
  float sum = 0;
  for (int i = 0; i < st.count; ++i) {
    SLF_FUZZ_CHECK(s.contains(st.cells[size_t(i)]));
    SLF_FUZZ_CHECK(st.weights[size_t(i)] > 0);
    sum += st.weights[size_t(i)];
  }
  SLF_FUZZ_CHECK(std::fabs(sum - 1.0f) < 1e-4f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const auto spheres = [] {
    std::vector<DirectionalSphere> out;
    for (auto map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea})
      for (int level = 0; level <= kMaxDirectionalLevel; ++level) out.push_back(*DirectionalSphere::Create(level, map));
    return out;
  }();
  for (size_t at = 0; at + 3 * sizeof(double) <= size; at += 3 * sizeof(double)) {
    double xyz[3];
    std::memcpy(xyz, data + at, sizeof xyz);
    const glm::dvec3 d(xyz[0], xyz[1], xyz[2]);
    for (const auto& s : spheres) check(s, d);
  }
  return 0;
}
