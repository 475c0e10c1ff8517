// What a hostile file may make the reader spend (slf::OpenOptions::limits; the C API's
// slf_open_options carries the same fields). The one set of limits on reading a .slf file:
// the validator (validator::Limits extends it) and the container's chunk parsers take it too,
// through format/core/limits.h, which also says which other limits are different inputs.
// Installed, so it lives here rather than under format/ (nothing there is installed).
#pragma once

#include <cstdint>

namespace slf {

// Every declared size is compared with these before anything is allocated for it.
struct Limits {
  // All the reader holds for a field: chunk bytes it reads or decodes, the decoded proxy,
  // per-unit and per-frame flags, and each LookupCursor (vertex_count x 152 bytes; x 428 once
  // it has served an interpolated lookup and its block memo fitted).
  uint64_t max_memory_bytes = uint64_t(4) << 30;
  uint64_t max_chunk_bytes = uint64_t(2) << 30;   // raw_length of any one chunk it loads
  uint32_t max_chunks = 1024;
  uint64_t max_vertices = uint64_t(1) << 26;
  uint64_t max_units = uint64_t(1) << 26;
  uint64_t max_triangles = uint64_t(1) << 27;
  uint64_t max_metadata_entries = 4096;
  uint64_t max_proxy_vertices = uint64_t(1) << 24;  // of the depth proxy (prxy)
  uint64_t max_proxy_triangles = uint64_t(1) << 25;
};

}  // namespace slf
