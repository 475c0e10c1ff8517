// Option checks that more than one command uses, with messages that say what is allowed.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "format/container/field_description.h"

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

}  // namespace slf::cli
