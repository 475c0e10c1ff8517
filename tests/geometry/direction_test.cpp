#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "format/geometry/direction.h"
#include "format/geometry/directional_sphere.h"

namespace slf {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kDenorm = std::numeric_limits<double>::denorm_min();
constexpr double kMax = std::numeric_limits<double>::max();

const glm::dvec3 kNotDirections[] = {{0, 0, 0}, {-0.0, 0, -0.0}, {kNan, 1, 0}, {1, kInf, 0},
                                     {0, 0, -kInf}, {kNan, kNan, kNan}};

TEST(Direction, NotADirection) {
  for (const auto& d : kNotDirections) {
    EXPECT_FALSE(is_direction(d));
    EXPECT_EQ(unit_direction(d), glm::dvec3(0, 0, 1));
    EXPECT_EQ(direction_rescaled(d), glm::dvec3(0, 0, 1));
    EXPECT_NE(describe_bad_direction(d).find("zero, NaN or infinite"), std::string::npos);
  }
}

// glm::normalize gives NaN for these (the squared length overflows or underflows to 0).
TEST(Direction, UnitDirectionOfExtremeMagnitudes) {
  const glm::dvec3 cases[] = {{kMax, kMax, -kMax}, {1e200, 0, 0},       {0, -1e300, 1e300},
                              {kDenorm, 0, 0},     {0, -kDenorm, kDenorm}, {1e-300, 2e-300, 2e-300},
                              {kMax, kDenorm, 0},  {3, 4, 0}};
  const glm::dvec3 expected[] = {glm::normalize(glm::dvec3(1, 1, -1)), {1, 0, 0},
                                 glm::normalize(glm::dvec3(0, -1, 1)), {1, 0, 0},
                                 glm::normalize(glm::dvec3(0, -1, 1)), {1.0 / 3, 2.0 / 3, 2.0 / 3},
                                 {1, 0, 0},                            {0.6, 0.8, 0}};
  for (size_t i = 0; i < std::size(cases); ++i) {
    ASSERT_TRUE(is_direction(cases[i]));
    const glm::dvec3 u = unit_direction(cases[i]);
    EXPECT_NEAR(glm::length(u), 1.0, 1e-15) << i;
    EXPECT_NEAR(glm::distance(u, expected[i]), 0.0, 1e-15) << i;
  }
}

TEST(Direction, RescaleIsExactAndKeepsOrdinaryInputs) {
  const glm::dvec3 ordinary(0.3, -1e-200, 3e150);
  EXPECT_EQ(direction_rescaled(ordinary), ordinary);
  const glm::dvec3 huge(kMax, -kMax / 2, 0x1p900);
  const glm::dvec3 r = direction_rescaled(huge);
  EXPECT_GE(std::fabs(r.x), 1.0);
  EXPECT_LT(std::fabs(r.x), 2.0);
  EXPECT_EQ(r.x * 0x1p1023, huge.x);  // a power of two: nothing rounded
  EXPECT_EQ(r.y * 0x1p1023, huge.y);
  const glm::dvec3 tiny = direction_rescaled({kDenorm, 0, -kDenorm});
  EXPECT_EQ(tiny, glm::dvec3(1, 0, -1));
}

// The hot path (used by the reader after its own checks) must not trap or leave the array on
// input it was promised never to see: it answers with the cell of +z.
TEST(Direction, LocateUncheckedIsTotal) {
  for (auto map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea})
    for (int level : {0, 4, 8}) {
      const auto s = *DirectionalSphere::Create(level, map);
      const Cell up = *s.locate({0, 0, 1});
      for (const auto& d : kNotDirections) {
        EXPECT_EQ(s.locate_unchecked(d), up);
        EXPECT_EQ(s.stencil(d).cells[0], s.stencil({0, 0, 1}).cells[0]);
      }
      for (const glm::dvec3 d : {glm::dvec3(kMax, kMax, kMax), glm::dvec3(-kDenorm, kDenorm, -kDenorm)}) {
        const Cell c = s.locate_unchecked(d);
        EXPECT_TRUE(s.contains(c));
        EXPECT_EQ(c, *s.locate(glm::sign(d)));
      }
    }
}

// A component far below the largest underflows to -0 when the direction is rescaled; its
// sign must still pick the octant (fuzz_geometry found the lower hemisphere turning upper).
TEST(Direction, TinyNegativeComponentKeepsItsOctant) {
  const glm::dvec3 d(0x1.2f8f359ffefffp-515, -0x1.d070ca6ffa56ep+516, -0x1.23ab6830147d9p-642);
  for (auto map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea})
    for (int level : {0, 3, 8}) {
      const auto s = *DirectionalSphere::Create(level, map);
      const Cell c = s.locate_unchecked(d);
      EXPECT_EQ(c, s.locate_unchecked(d * 0x1p-40)) << level;  // same direction, not rescaled
      EXPECT_EQ(c, *s.locate({0, -1, -1e-300})) << level;      // on the equator, lower side
      EXPECT_LT(s.centre(c).z, 0.0);
    }
}

// Float rounding of the weights once drove a tiny last weight to exactly 0, which the
// stencil's contract forbids (fuzz_geometry found it).
TEST(Direction, StencilWeightsStayPositiveAfterRounding) {
  const glm::dvec3 d(-0x1.fffffff52ffp+768, -0x1.fffffffffff7fp+768, -0x1.fffffffffff7fp+768);
  const auto s = *DirectionalSphere::Create(7, DirectionalMap::kEqualArea);
  const CellStencil st = s.stencil(d);
  float sum = 0;
  for (int i = 0; i < st.count; ++i) {
    EXPECT_GT(st.weights[size_t(i)], 0.0f) << i;
    sum += st.weights[size_t(i)];
  }
  EXPECT_NEAR(sum, 1.0f, 1e-6f);
}

}  // namespace
}  // namespace slf
