// Shared by the fuzz targets: parsers that take a path get the input through a per-process
// temporary file.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

// A fuzz target's invariant: on failure, says which one (file:line and the condition) and
// aborts, which libFuzzer and the replay runner both report as a failing input.
#define SLF_FUZZ_CHECK(condition)                                                            \
  do {                                                                                       \
    if (!(condition)) {                                                                      \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

namespace slf::fuzz {

inline const std::string& scratch_path(const char* suffix) {
  static const std::string path = (std::filesystem::temp_directory_path() /
                                   ("slf_fuzz_" + std::to_string(getpid()) + suffix)).string();
  return path;
}

inline bool write_scratch(const std::string& path, const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(data, 1, size, f) == size;
  return std::fclose(f) == 0 && ok;
}

}  // namespace slf::fuzz
