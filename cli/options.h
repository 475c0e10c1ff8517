// Option checks that more than one command uses, with messages that say what is allowed.
#pragma once

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "converters/text_tokens.h"
#include "format/container/field_description.h"
#include "format/core/status.h"

namespace slf::cli {

// A positional sphere radius inside the bounds of spec/slf.md (CLI::Range would print them
// as "0.000000 to 1000000000000000.000000").
inline CLI::Validator radius_range() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double r = 0;
        if (!CLI::detail::lexical_cast(text, r)) return "radius '" + text + "' is not a number";
        if (r >= kMinRadius && r <= kMaxCoordinate) return {};
        return "radius " + text + " is outside [1e-15, 1e15] (the bounds of spec/slf.md)";
      },
      "RADIUS in [1e-15, 1e15]");
}

// Camera indices "U,V" (`--hold-out`, `--only`), each a whole number in 0..65535 (no slab
// has more cameras than that); repeats are dropped. The error names the option.
inline Status parse_cameras(const std::string& option, const std::vector<std::string>& texts,
                            std::vector<std::array<int, 2>>* cameras) {
  for (const std::string& text : texts) {
    std::vector<double> v;
    bool good = parse_number_list(text, &v) && v.size() == 2;
    for (size_t i = 0; good && i < 2; ++i) good = v[i] >= 0 && v[i] <= 65535 && v[i] == std::floor(v[i]);
    if (!good) return InvalidArgument(option + ": expected U,V (two camera indices >= 0), got \"" + text + "\"");
    const std::array<int, 2> c = {int(v[0]), int(v[1])};
    if (std::find(cameras->begin(), cameras->end(), c) == cameras->end()) cameras->push_back(c);
  }
  return Status::Ok();
}

}  // namespace slf::cli
