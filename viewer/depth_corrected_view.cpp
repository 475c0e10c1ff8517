#include "viewer/depth_corrected_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include "format/core/parallel.h"
#include "format/mesh/mesh.h"

namespace slf {
namespace {

Filter reader_filter(ColourFilter f) {
  return f == ColourFilter::kLinear ? Filter::kInterpolated : Filter::kNearest;
}

uint8_t code(double v) { return uint8_t(std::clamp(std::lround(v), 0l, 255l)); }

struct RowStats {
  int64_t sphere = 0, corrected = 0, missed = 0, occluded = 0, occluded_vertices = 0;
};

}  // namespace

DepthCorrectedRenderer::DepthCorrectedRenderer(const Field& field, const MeshIntersector* proxy, int threads)
    : field_(field), proxy_(proxy) {
  workers_ = std::max(1, resolve_thread_count(threads));
  for (int w = 0; w < workers_; ++w) cursors_.push_back(std::make_unique<LookupCursor>(field_));
}

StatusOr<RgbaImage> DepthCorrectedRenderer::render(const Camera& camera, const DepthCorrectOptions& options,
                                                   DepthCorrectStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  if (std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  for (float v : options.background)
    if (!(v >= 0.f && v <= 1.f)) return InvalidArgument("background components must be in [0, 1]");
  const FieldDescription& d = field_.description();
  glm::dmat4 world_from_model(1.0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) world_from_model[col][row] = d.world_transform[size_t(row * 4 + col)];
  const glm::dmat4 model_from_world = glm::inverse(world_from_model);
  const glm::dvec3 eye = glm::dvec3(model_from_world * glm::dvec4(camera.frame().eye, 1.0));
  if (glm::length(eye - d.centre) <= d.radius)
    return InvalidArgument("the camera is inside the field's bounding sphere; a spherical light "
                           "field describes only views from outside it");

  const Filter filter = reader_filter(options.filter);
  const bool opaque = d.channels == 3;
  const bool straight = d.alpha_mode == AlphaMode::kStraight;
  const float bg_a = options.background[3];
  const std::array<double, 4> bg = {255.0 * options.background[0] * bg_a, 255.0 * options.background[1] * bg_a,
                                    255.0 * options.background[2] * bg_a, 255.0 * bg_a};
  const std::array<uint8_t, 4> bg_code = {code(bg[0]), code(bg[1]), code(bg[2]), code(bg[3])};

  RgbaImage image;
  image.width = camera.width;
  image.height = camera.height;
  image.rgba.resize(size_t(camera.width) * size_t(camera.height) * 4);
  std::vector<Status> status(static_cast<size_t>(workers_));
  std::vector<RowStats> counts(static_cast<size_t>(workers_));
  parallel_for(0, workers_, [&](int64_t w) {
    LookupCursor& cursor = *cursors_[size_t(w)];
    RowStats& n = counts[size_t(w)];
    status[size_t(w)] = [&]() -> Status {
      for (int y = int(w); y < camera.height; y += workers_) {
        for (int x = 0; x < camera.width; ++x) {
          uint8_t* out = &image.rgba[(size_t(y) * size_t(camera.width) + size_t(x)) * 4];
          std::copy(bg_code.begin(), bg_code.end(), out);
          glm::dvec3 o, dir;
          camera.ray(x + 0.5, y + 0.5, o, dir);
          const glm::dvec3 om = glm::dvec3(model_from_world * glm::dvec4(o, 1.0));
          const glm::dvec3 dm = glm::normalize(glm::dvec3(model_from_world * glm::dvec4(dir, 0.0)));
          // Entry into the positional sphere; a parallel ray starting inside it (the eye's
          // plane cuts the sphere) has no entry, as GL clips it at that plane.
          const glm::dvec3 rel = om - d.centre;
          const double b = glm::dot(rel, dm), c = glm::dot(rel, rel) - d.radius * d.radius;
          const double disc = b * b - c;
          if (!(disc > 0) || c <= 0) continue;
          const double t_entry = -b - std::sqrt(disc);
          if (!(t_entry > 0)) continue;
          ++n.sphere;
          const glm::dvec3 p = om + t_entry * dm;
          std::optional<SurfaceHit> hit;
          if (proxy_) hit = proxy_->first_hit(om, dm, 0.0, std::numeric_limits<double>::infinity());
          Rgba s{};
          if (hit) {
            SurfaceRayInfo info;
            SLF_ASSIGN_OR_RETURN(s, field_.ray_through(p, dm, hit->point, filter, &cursor,
                                                      options.occlusion ? proxy_ : nullptr, &info));
            if (info.fell_back) {
              ++n.occluded;
            } else {
              ++n.corrected;
              n.occluded_vertices += info.occluded;
            }
          } else {
            SLF_ASSIGN_OR_RETURN(s, field_.ray(p, dm, filter, &cursor));
            if (proxy_) ++n.missed;
          }
          if (opaque) {
            for (int k = 0; k < 3; ++k) out[k] = s[size_t(k)];
            out[3] = 255;
            continue;
          }
          // Premultiplied "over" the background, as the GL path blends.
          const double a = s[3] / 255.0;
          for (int k = 0; k < 3; ++k) {
            const double src = straight ? s[size_t(k)] * a : double(s[size_t(k)]);
            out[k] = code(src + (1.0 - a) * bg[size_t(k)]);
          }
          out[3] = code(s[3] + (1.0 - a) * bg[3]);
        }
      }
      return Status::Ok();
    }();
  }, workers_);
  for (const Status& s : status) SLF_RETURN_IF_ERROR(s);
  if (stats) {
    *stats = {};
    for (const RowStats& n : counts) {
      stats->sphere_pixels += n.sphere;
      stats->corrected_pixels += n.corrected;
      stats->missed_pixels += n.missed;
      stats->occluded_pixels += n.occluded;
      stats->occluded_vertices += n.occluded_vertices;
    }
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return image;
}

StatusOr<RgbaImage> render_depth_corrected(const Field& field, const MeshIntersector* proxy, const Camera& camera,
                                           const DepthCorrectOptions& options, int threads,
                                           DepthCorrectStats* stats) {
  DepthCorrectedRenderer renderer(field, proxy, threads);
  return renderer.render(camera, options, stats);
}

StatusOr<MeshIntersector> load_proxy_mesh(const std::string& path) {
  SLF_ASSIGN_OR_RETURN(Mesh mesh, read_mesh(path));
  TriangleMesh m;
  m.vertices.reserve(mesh.positions.size());
  for (const glm::vec3& p : mesh.positions) m.vertices.emplace_back(p);
  m.triangles = std::move(mesh.triangles);
  auto built = MeshIntersector::Build(m);
  if (!built.ok()) return built.status().with_context("'" + path + "'");
  return built;
}

}  // namespace slf
