// Ground-truth views and PSNR shared by `slf bench`'s reports (see bench_truth.h).
#include "cli/bench_truth.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "format/core/file_io.h"

namespace slf::cli {

bool ray_meets_box(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& lo, const glm::dvec3& hi) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

StatusOr<Views> render_truth_views(const RadianceSource& scene, const Camera& base, int views, int threads,
                                   Progress::Mode progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Views v;
  glm::dvec3 lo, hi;
  scene.bounds(lo, hi);
  Progress bar("ground truth (" + std::string(base.projection == Projection::kParallel ? "parallel" : "perspective") + ")",
               uint64_t(views), "views", progress);
  for (int k = 0; k < views; ++k) {
    Camera c = base;
    c.azimuth_deg = base.azimuth_deg + 360.0 * double(k) / double(views);
    RenderOptions ro;
    ro.threads = threads;
    ro.progress = Progress::Mode::kQuiet;
    SLF_ASSIGN_OR_RETURN(Image img, render_image(scene, c, ro));
    const size_t n = size_t(c.width) * size_t(c.height);
    std::vector<uint8_t> rgb(n * 3), mask(n);
    for (size_t i = 0; i < n; ++i)
      for (int ch = 0; ch < 3; ++ch) rgb[i * 3 + ch] = to_u8(img.data[i * size_t(img.channels) + size_t(ch)]);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        glm::dvec3 o, d;
        c.ray(x + 0.5, y + 0.5, o, d);
        mask[size_t(y) * c.width + x] = ray_meets_box(o, d, lo, hi) ? 1 : 0;
      }
    v.cameras.push_back(c);
    v.truth.push_back(std::move(rgb));
    v.mask.push_back(std::move(mask));
    bar.advance();
  }
  bar.finish();
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

double masked_psnr(const RgbaImage& frame, const std::vector<uint8_t>& truth, const std::vector<uint8_t>& mask) {
  double se = 0;
  uint64_t n = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (int c = 0; c < 3; ++c) {
      const double e = double(frame.rgba[i * 4 + size_t(c)]) - double(truth[i * 3 + size_t(c)]);
      se += e * e;
    }
    n += 3;
  }
  if (n == 0 || se == 0) return kPsnrCapDb;
  return std::min(kPsnrCapDb, 10.0 * std::log10(255.0 * 255.0 / (se / double(n))));
}

Status write_text(const std::filesystem::path& path, const std::string& text) {
  SLF_ASSIGN_OR_RETURN(std::unique_ptr<AtomicFile> f, AtomicFile::Create(path.string()));
  SLF_RETURN_IF_ERROR(f->write(text.data(), text.size()));
  return f->commit();
}

StatusOr<nlohmann::json> read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return IoError("'" + path + "': cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return FormatError("'" + path + "': " + e.what());
  }
}

std::string fmt(const char* format, double value) {
  char s[64];
  std::snprintf(s, sizeof s, format, value);
  return s;
}

StatusOr<ScratchDir> ScratchDir::Create(const std::string& prefix) {
  std::error_code ec;
  char name[256];
  std::snprintf(name, sizeof name, "%s-%ld", prefix.c_str(), long(::getpid()));
  std::filesystem::path p = std::filesystem::temp_directory_path(ec) / name;
  if (!ec) std::filesystem::create_directories(p, ec);
  if (ec) {
    // (appends: g++ 12 warns falsely, -Wrestrict, on a chain of + here.)
    std::string message = "'";
    message.append(p.string()).append("': ").append(ec.message());
    return IoError(message);
  }
  return ScratchDir(p);
}

ScratchDir::~ScratchDir() {
  if (path_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace slf::cli
