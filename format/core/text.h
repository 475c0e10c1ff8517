// Numbers in messages: every double printed so that it reads back exactly (1e-300 stays
// "1.0000000000000001e-300", not std::to_string's "0.000000").
#pragma once

#include <cstdio>
#include <string>

namespace slf {

inline std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace slf
