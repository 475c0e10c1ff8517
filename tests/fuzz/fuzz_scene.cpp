// libFuzzer target: the scene-file (JSON, spec/scene.md) parser. Paths inside it resolve in an
// empty folder, so only the description itself is exercised.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string empty_dir = [] {
    auto dir = std::filesystem::temp_directory_path() / "slf_fuzz_scene_empty";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    return dir.string();
  }();
  slf::SceneLimits limits;
  limits.max_json_bytes = 1 << 20;
  limits.max_voxels = 1 << 18;
  limits.max_raw_bytes = 1 << 20;
  auto scene = slf::parse_scene(std::string(reinterpret_cast<const char*>(data), size), empty_dir, "fuzz.json", limits);
  if (scene.ok()) (void)(*scene)->describe();
  return 0;
}
