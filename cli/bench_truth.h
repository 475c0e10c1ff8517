// Ground truth for the benchmarks: a turntable of views ray-cast from the scene, and the
// PSNR of a rendered frame against one of them over the pixels whose ray meets the scene.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "format/core/progress.h"
#include "format/core/status.h"
#include "format/rays/camera.h"
#include "scene/scene.h"
#include "viewer/render_backend.h"

namespace slf::cli {

constexpr double kPsnrCapDb = 100.0;  // identical images (JSON has no infinity)

struct Views {
  std::vector<Camera> cameras;
  std::vector<std::vector<uint8_t>> truth;  // RGB codes per view
  std::vector<std::vector<uint8_t>> mask;   // 1 where the pixel's ray meets the scene's box
  double seconds = 0;
};

bool ray_meets_box(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi);

// `views` cameras: `base` turned about its target by 360 / views degrees of azimuth each.
StatusOr<Views> render_truth_views(const RadianceSource& scene, const Camera& base, int views, int threads,
                                   Progress::Mode progress);

// PSNR (dB) of the frame's RGB codes against the truth over the masked pixels.
double masked_psnr(const RgbaImage& frame, const std::vector<uint8_t>& truth, const std::vector<uint8_t>& mask);

// Writes a report atomically (no half-written report is left behind).
Status write_text(const std::filesystem::path& path, const std::string& text);
// A committed report, for --check; errors name the file.
StatusOr<nlohmann::json> read_json(const std::string& path);

// printf-style formatting of one number, for report tables.
std::string fmt(const char* format, double value);

// A fresh folder under the system's temporary folder, removed with everything in it when
// the object goes.
class ScratchDir {
 public:
  static StatusOr<ScratchDir> Create(const std::string& prefix);
  ScratchDir(ScratchDir&& other) noexcept : path_(std::move(other.path_)) { other.path_.clear(); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ScratchDir& operator=(ScratchDir&&) = delete;
  ~ScratchDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  explicit ScratchDir(std::filesystem::path p) : path_(std::move(p)) {}
  std::filesystem::path path_;
};

}  // namespace slf::cli
