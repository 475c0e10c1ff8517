// The viewer's adapter onto the reader library (reader/include/slf): opens a .slf file and
// serves batch colour lookups through it, with one incremental-decoding cursor per vertex.
#pragma once

#include <string>

#include "format/core/status.h"
#include "viewer/loaded_field.h"

namespace slf {

struct OpenFieldOptions {
  int threads = 0;  // lookup threads (0: all cores or SLF_THREADS)
};

StatusOr<LoadedField> open_field(const std::string& path, const OpenFieldOptions& options = {});

}  // namespace slf
