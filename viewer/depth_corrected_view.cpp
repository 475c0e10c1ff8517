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
#include "slf/advanced.h"

namespace slf {
namespace {

constexpr double kPi = 3.14159265358979323846;

Filter reader_filter(ColourFilter f) {
  return f == ColourFilter::kInterpolated ? Filter::kInterpolated : Filter::kNearest;
}

uint8_t code(double v) { return uint8_t(std::clamp(std::lround(v), 0l, 255l)); }

// kNearestRays (Buehler et al. 2001's ray selection over the field's stored rays).
struct RaySelection {
  const std::vector<glm::dvec3>& unit_vertices;
  const std::vector<std::vector<uint32_t>>& neighbours;
  double cell_angle = 0;  // of the directional sphere, radians (its mean)
};

// The vertex nearest the unit direction u, by a greedy walk over the positional mesh from
// `start` (the sphere's triangulation has no local maxima of the dot product but the true one).
uint32_t nearest_vertex(const RaySelection& sel, const glm::dvec3& u, uint32_t start) {
  uint32_t at = start;
  double best = glm::dot(sel.unit_vertices[at], u);
  for (;;) {
    uint32_t next = at;
    for (uint32_t nb : sel.neighbours[at]) {
      const double dn = glm::dot(sel.unit_vertices[nb], u);
      if (dn > best) {
        best = dn;
        next = nb;
      }
    }
    if (next == at) return at;
    at = next;
  }
}

// A ray's penalty: its miss distance at x plus kAnglePenalty times how far it strays from the
// pixel's ray at the sphere (angle from the pixel's direction times the distance from its
// entry point to x). Small, as an opaque Lambertian surface looks the same from near
// directions; not zero, so that a wrong proxy (x far from the surface) cannot pull in rays
// that see other parts of the object, and for view dependence.
// 0.3: of 0.1, 0.3 and 1.0 the best on the inner sphere's wrong-proxy tests at no cost on
// the textured mesh (tests/viewer/depth_correct_test.cpp).
constexpr double kAnglePenalty = 0.3;

StatusOr<std::optional<Rgba>> nearest_rays(const Field& field, const RaySelection& sel, const glm::dvec3& omega,
                                           const glm::dvec3& x, LookupCursor* cursor,
                                           const MeshIntersector* occluder, uint32_t& walk, int64_t& dropped) {
  const FieldDescription& d = field.description();
  const DirectionalSphere& sphere = slf::advanced::directional_sphere(field);
  // Candidate cells: the stencils of omega and of six directions one cell angle around it.
  std::array<Cell, 28> cells;
  int cell_count = 0;
  const glm::dvec3 helper = std::fabs(omega.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 t1 = glm::normalize(glm::cross(omega, helper)), t2 = glm::cross(omega, t1);
  for (int k = 0; k <= 6; ++k) {
    glm::dvec3 dir = omega;
    if (k > 0) {
      const double phi = (k - 1) * (kPi / 3.0);
      dir = glm::normalize(omega + sel.cell_angle * (std::cos(phi) * t1 + std::sin(phi) * t2));
    }
    const CellStencil st = sphere.stencil(dir);
    for (int i = 0; i < st.count; ++i) {
      const Cell c = st.cells[size_t(i)];
      bool seen = false;
      for (int j = 0; j < cell_count && !seen; ++j) seen = cells[size_t(j)].row == c.row && cells[size_t(j)].col == c.col;
      if (!seen) cells[size_t(cell_count++)] = c;
    }
  }
  struct Candidate {
    double penalty;
    uint32_t vertex;
    Cell cell;
  };
  std::array<Candidate, 28 * 16> candidates;
  int count = 0;
  const glm::dvec3 rel_x = x - d.centre;
  for (int i = 0; i < cell_count; ++i) {
    const glm::dvec3 c = sphere.centre(cells[size_t(i)]);
    const double b = glm::dot(rel_x, c);
    const double disc = b * b - (glm::dot(rel_x, rel_x) - d.radius * d.radius);
    if (!(disc > 0)) continue;
    const double s = b + std::sqrt(disc);
    const glm::dvec3 q = rel_x - s * c;  // entry point, centre-relative
    walk = nearest_vertex(sel, q / d.radius, walk);
    const double angle_cost = kAnglePenalty * std::fabs(s) * std::acos(std::clamp(glm::dot(c, omega), -1.0, 1.0));
    auto consider = [&](uint32_t v) {
      if (count >= int(candidates.size())) return;
      const glm::dvec3 rel = rel_x - d.radius * sel.unit_vertices[v];
      const glm::dvec3 miss = rel - glm::dot(rel, c) * c;
      candidates[size_t(count++)] = {glm::length(miss) + angle_cost, v, cells[size_t(i)]};
    };
    consider(walk);
    for (uint32_t nb : sel.neighbours[walk]) consider(nb);
  }
  // A total order, so the result does not depend on the sort. Only the best few are needed
  // unless many are occluded: order the first kSortedFirst, and the rest only if the walk
  // below gets there.
  auto before = [](const Candidate& a, const Candidate& b) {
    if (a.penalty != b.penalty) return a.penalty < b.penalty;
    if (a.vertex != b.vertex) return a.vertex < b.vertex;
    return a.cell.row != b.cell.row ? a.cell.row < b.cell.row : a.cell.col < b.cell.col;
  };
  constexpr int kSortedFirst = 2 * (kSelectedRays + 1);
  const int sorted = std::min(count, kSortedFirst);
  std::partial_sort(candidates.begin(), candidates.begin() + sorted, candidates.begin() + count, before);
  // The kSelectedRays best unoccluded rays, and the next one's penalty as the ULR threshold.
  const double tolerance = occluder ? kOcclusionTolerance * occluder->scale() : 0.0;
  std::array<const Candidate*, kSelectedRays + 1> chosen{};
  int kept = 0;
  for (int i = 0; i < count && kept <= kSelectedRays; ++i) {
    if (i == sorted) std::sort(candidates.begin() + sorted, candidates.begin() + count, before);
    const Candidate& cand = candidates[size_t(i)];
    if (occluder) {
      const glm::dvec3 p = d.centre + d.radius * sel.unit_vertices[cand.vertex];
      const glm::dvec3 seg = x - p;
      const double len = glm::length(seg);
      if (len > 2 * tolerance && occluder->occluded(p, seg, tolerance / len, 1.0 - tolerance / len)) {
        ++dropped;
        continue;
      }
    }
    chosen[size_t(kept++)] = &cand;
  }
  if (kept == 0) return std::optional<Rgba>();
  const int used = std::min(kept, kSelectedRays);
  const double threshold = kept > kSelectedRays ? chosen[kSelectedRays]->penalty : chosen[used - 1]->penalty * 1.5;
  const double eps = 1e-9 * d.radius;
  const bool straight = d.alpha_mode == AlphaMode::kStraight;
  double acc[4] = {0, 0, 0, 0}, total = 0, colour_weight = 0;
  for (int i = 0; i < used; ++i) {
    const Candidate& cand = *chosen[size_t(i)];
    double w = (1.0 - cand.penalty / std::max(threshold, eps)) / std::max(cand.penalty, eps);
    if (!(w > 0)) w = (i == 0) ? 1.0 : 0.0;  // equal penalties: the first alone
    if (w == 0) continue;
    SLF_ASSIGN_OR_RETURN(Rgba s, field.sample(cand.vertex, cand.cell, cursor));
    const double wc = straight ? w * s[3] / 255.0 : w;
    for (int k = 0; k < 3; ++k) acc[k] += wc * s[size_t(k)];
    acc[3] += w * s[3];
    total += w;
    colour_weight += wc;
  }
  if (!(total > 0)) return std::optional<Rgba>();
  Rgba out{};
  for (int k = 0; k < 3; ++k)
    out[size_t(k)] = code(straight ? (colour_weight > 0 ? acc[k] / colour_weight : 0.0) : acc[k] / total);
  out[3] = code(acc[3] / total);
  return std::optional<Rgba>(out);
}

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
  if (options.mode == DepthCorrectMode::kNearestRays && proxy_ && unit_vertices_.empty()) {
    SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field_.mesh());
    unit_vertices_ = mesh->vertices;
    neighbours_.assign(unit_vertices_.size(), {});
    for (const auto& t : mesh->triangles)
      for (int a = 0; a < 3; ++a) {
        auto& list = neighbours_[t[size_t(a)]];
        for (int b = 1; b <= 2; ++b) {
          const uint32_t nb = t[size_t((a + b) % 3)];
          if (std::find(list.begin(), list.end(), nb) == list.end()) list.push_back(nb);
        }
      }
    walk_start_.assign(size_t(workers_), 0);
  }
  const RaySelection selection{unit_vertices_, neighbours_,
                               std::sqrt(4.0 * kPi / double(slf::advanced::directional_sphere(field_).cell_count()))};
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
          std::optional<Rgba> through;
          if (hit && options.mode == DepthCorrectMode::kNearestRays) {
            SLF_ASSIGN_OR_RETURN(through, nearest_rays(field_, selection, dm, hit->point, &cursor,
                                                       options.occlusion ? proxy_ : nullptr, walk_start_[size_t(w)],
                                                       n.occluded_vertices));
          }
          if (through) {
            s = *through;
            ++n.corrected;
          } else if (hit) {
            RayThroughInfo info;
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
