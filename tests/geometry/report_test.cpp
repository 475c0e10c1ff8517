#include <gtest/gtest.h>

#include <sstream>

#include "format/geometry/geometry_report.h"

namespace slf {
namespace {

TEST(GeometryReport, TextHasTheTables) {
  std::ostringstream out;
  write_geometry_report(out, false);
  const std::string s = out.str();
  EXPECT_NE(s.find("64 x 32"), std::string::npos);
  EXPECT_NE(s.find("128 x 64"), std::string::npos);
  EXPECT_NE(s.find("65538"), std::string::npos);
  EXPECT_NE(s.find("40962"), std::string::npos);
  EXPECT_NE(s.find("32770"), std::string::npos);
  EXPECT_EQ(s.find("nan"), std::string::npos);
  EXPECT_EQ(s.find("inf"), std::string::npos);
}

TEST(GeometryReport, JsonIsOneDocument) {
  std::ostringstream out;
  write_geometry_report(out, true);
  const std::string s = out.str();
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s.front(), '{');
  EXPECT_NE(s.find("\"directional\""), std::string::npos);
  EXPECT_NE(s.find("\"vertices\": 65538"), std::string::npos);
  EXPECT_NE(s.find("\"triangles\": 131072"), std::string::npos);
  EXPECT_EQ(s.find("nan"), std::string::npos);
}

}  // namespace
}  // namespace slf
