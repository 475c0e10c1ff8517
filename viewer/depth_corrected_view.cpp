#include "viewer/depth_corrected_view.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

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
  const DepthCorrectedRenderer::Ring& ring;
  double cell_angle = 0;     // of the directional sphere, radians (its mean)
  double angle_penalty = 0;  // see kAnglePenalty
  bool warm_starts = true;   // false: DepthCorrectOptions::reference (nor settled walks)
};

// The vertex nearest the unit direction u, by a greedy walk over the positional mesh from
// `start` (the sphere's triangulation has no local maxima of the dot product but the true
// one). Of vertices exactly as near, the lowest index: the result does not depend on where
// the walk starts (each worker starts where its last walk ended).
uint32_t nearest_vertex(const RaySelection& sel, const glm::dvec3& u, uint32_t start) {
  uint32_t at = start;
  double best = glm::dot(sel.unit_vertices[at], u);
  const auto& ring = sel.ring;
  // Most walks start at or next to the answer (the last walk for the cell, a pixel away).
  // Where u lies well inside a vertex's half-spacing disc, every neighbour is farther by a
  // margin far above rounding, so the loop below would stop there: the same vertex, without
  // the pass over its neighbours (57 % of the walks on the phantom start so).
  if (sel.warm_starts && best > ring.settled_cos[at]) return at;
  for (;;) {
    uint32_t next = at;
    // at's mesh neighbours, their directions beside them: one pass over contiguous memory
    // per step.
    for (uint32_t k = ring.first[at], end = ring.first[at + 1]; k < end; ++k) {
      const double dn = glm::dot(ring.unit[k], u);
      const uint32_t nb = ring.vertex[k];
      if (dn > best || (dn == best && nb < next)) {
        best = dn;
        next = nb;
      }
    }
    if (next == at) return at;
    at = next;
    if (sel.warm_starts && best > ring.settled_cos[at]) return at;  // as above
  }
}

}  // namespace

CandidateCells candidate_cells(const DirectionalSphere& sphere, Cell c0, double cell_angle, double radius_cells) {
  CandidateCells n;
  const glm::dvec3 u0 = sphere.centre(c0);
  const glm::dvec3 helper = std::fabs(u0.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 t1 = glm::normalize(glm::cross(u0, helper)), t2 = glm::cross(u0, t1);
  const double radius = radius_cells * cell_angle, reach = radius + cell_angle;
  const double h = 0.35 * cell_angle;
  const int m = int(std::ceil(reach / h));
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j) {
      if (double(i * i + j * j) * h * h > reach * reach) continue;
      const Cell c = sphere.locate_unchecked(u0 + (i * h) * t1 + (j * h) * t2);
      if (std::find(n.cells.begin(), n.cells.end(), c) == n.cells.end()) n.cells.push_back(c);
    }
  std::sort(n.cells.begin(), n.cells.end(),
            [](const Cell& a, const Cell& b) { return a.row != b.row ? a.row < b.row : a.col < b.col; });
  std::vector<Cell> kept;
  std::vector<glm::dvec3> centres;
  for (const Cell& c : n.cells) {
    const glm::dvec3 u = sphere.centre(c);
    if (glm::dot(u, u0) >= std::cos(radius)) {
      kept.push_back(c);
      centres.push_back(u);
    }
  }
  // In the order of a greedy tour from the cell nearest c0's centre, each next the nearest
  // left (ties by the sorted order): the nearest-vertex walks then take a step or two each.
  std::vector<bool> used(kept.size(), false);
  n.cells.clear();
  glm::dvec3 at = u0;
  for (size_t k = 0; k < kept.size(); ++k) {
    size_t best = kept.size();
    double best_dot = -2;
    for (size_t i = 0; i < kept.size(); ++i)
      if (!used[i] && glm::dot(centres[i], at) > best_dot) {
        best_dot = glm::dot(centres[i], at);
        best = i;
      }
    used[best] = true;
    n.cells.push_back(kept[best]);
    n.centres.push_back(centres[best]);
    at = centres[best];
  }
  return n;
}

double mean_cell_angle(const DirectionalSphere& sphere) { return std::sqrt(4.0 * kPi / double(sphere.cell_count())); }

// Per worker: the candidate cells around the last directional cells met (a pure function
// of the cell, so the cache changes no pixel), the candidates of the pixel at hand and
// where the last nearest-vertex walk ended.
struct DepthCorrectedRenderer::Scratch {
  struct Neighbourhood {
    std::vector<Cell> cells;
    std::vector<glm::dvec3> centres;
    // Per cell, the vertex the last walk for it found: the next pixel with this neighbourhood
    // starts its walk there (its x lies a pixel away, so the walk mostly takes no step).
    // The walk's result does not depend on its start, so neither does the picture.
    std::vector<uint32_t> last;
  };
  std::unordered_map<int64_t, Neighbourhood> around;  // by row * width + col of the pixel's cell
  struct Candidate {
    double penalty;
    uint32_t vertex;
    Cell cell;
  };
  std::vector<Candidate> candidates;
  uint32_t walk = 0;
};

namespace {

using Scratch = DepthCorrectedRenderer::Scratch;
constexpr uint32_t kNoVertex = std::numeric_limits<uint32_t>::max();

Scratch::Neighbourhood& neighbourhood(const DirectionalSphere& sphere, Cell c0, double cell_angle,
                                      double radius_cells, Scratch& scratch) {
  const int64_t key = (int64_t(c0.row) * sphere.width() + c0.col) * 2 + (radius_cells == kSelectionRadius ? 0 : 1);
  if (auto it = scratch.around.find(key); it != scratch.around.end()) return it->second;
  if (scratch.around.size() >= 4096) scratch.around.clear();  // bounded memory; recomputed alike
  Scratch::Neighbourhood& n = scratch.around[key];
  CandidateCells found = candidate_cells(sphere, c0, cell_angle, radius_cells);
  n.cells = std::move(found.cells);
  n.centres = std::move(found.centres);
  n.last.assign(n.cells.size(), kNoVertex);
  return n;
}

// A candidate ray's penalty: how far from x it meets the surface (the plane through x
// normal to the proxy's triangle there; without a normal, or at grazing incidence, its
// distance from x across the ray, scaled as if at the grazing limit) plus angle_penalty
// times how far it strays from the pixel's ray at the sphere (angle from the pixel's
// direction times the distance from its entry point to x).
constexpr double kGrazingCosine = 0.05;

StatusOr<std::optional<Rgba>> nearest_rays(const Field& field, const RaySelection& sel, const glm::dvec3& omega,
                                           const glm::dvec3& x, const glm::dvec3& normal, LookupCursor* cursor,
                                           const MeshIntersector* occluder, Scratch& scratch, int64_t& dropped) {
  const FieldDescription& d = field.description();
  const DirectionalSphere& sphere = slf::advanced::directional_sphere(field);
  Scratch::Neighbourhood& around = neighbourhood(sphere, sphere.locate_unchecked(omega), sel.cell_angle,
                                                       glm::dot(normal, normal) > 0.5 ? kSelectionRadius : kMissSelectionRadius, scratch);
  auto& candidates = scratch.candidates;
  candidates.clear();
  const glm::dvec3 rel_x = x - d.centre;
  const bool has_normal = glm::dot(normal, normal) > 0.5;
  const double rel_x2 = glm::dot(rel_x, rel_x) - d.radius * d.radius;
  for (size_t i = 0; i < around.cells.size(); ++i) {
    const glm::dvec3& c = around.centres[i];
    const double b = glm::dot(rel_x, c);
    const double disc = b * b - rel_x2;
    if (!(disc > 0)) continue;
    const double s = b + std::sqrt(disc);
    const glm::dvec3 q = rel_x - s * c;  // entry point, centre-relative
    const uint32_t start = sel.warm_starts && around.last[i] != kNoVertex ? around.last[i] : scratch.walk;
    scratch.walk = around.last[i] = nearest_vertex(sel, q / d.radius, start);
    const double angle_cost =
        sel.angle_penalty > 0 ? sel.angle_penalty * std::fabs(s) * std::acos(std::clamp(glm::dot(c, omega), -1.0, 1.0))
                              : 0.0;
    const glm::dvec3 rel = rel_x - d.radius * sel.unit_vertices[scratch.walk];
    const double cn = has_normal ? glm::dot(c, normal) : 0.0;
    double dist;
    if (std::fabs(cn) > kGrazingCosine) {
      dist = glm::length(rel - (glm::dot(rel, normal) / cn) * c);
    } else {
      dist = glm::length(rel - glm::dot(rel, c) * c) / (has_normal ? kGrazingCosine : 1.0);
    }
    candidates.push_back({dist + angle_cost, scratch.walk, around.cells[i]});
  }
  // A total order (no two candidates share a cell), so any sort gives the same order. About
  // 15 candidates: an insertion sort costs a third of the partial heap sort it replaced.
  auto before = [](const Scratch::Candidate& a, const Scratch::Candidate& b) {
    if (a.penalty != b.penalty) return a.penalty < b.penalty;
    if (a.vertex != b.vertex) return a.vertex < b.vertex;
    return a.cell.row != b.cell.row ? a.cell.row < b.cell.row : a.cell.col < b.cell.col;
  };
  const int count = int(candidates.size());
  for (int i = 1; i < count; ++i) {
    const Scratch::Candidate c = candidates[size_t(i)];
    int j = i;
    for (; j > 0 && before(c, candidates[size_t(j - 1)]); --j) candidates[size_t(j)] = candidates[size_t(j - 1)];
    candidates[size_t(j)] = c;
  }
  // The kSelectedRays best unoccluded rays; the next candidate's penalty (occluded or not:
  // it only sets where the weights reach zero) is the ULR threshold.
  const double tolerance = occluder ? kOcclusionTolerance * occluder->scale() : 0.0;
  std::array<const Scratch::Candidate*, kSelectedRays> chosen{};
  int kept = 0, next = 0;
  for (; next < count && kept < kSelectedRays; ++next) {
    const Scratch::Candidate& cand = candidates[size_t(next)];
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
  const double threshold = next < count ? candidates[size_t(next)].penalty : chosen[size_t(kept - 1)]->penalty * 1.5;
  const double eps = 1e-9 * d.radius;
  const bool straight = d.alpha_mode == AlphaMode::kStraight;
  double acc[4] = {0, 0, 0, 0}, total = 0, colour_weight = 0;
  for (int i = 0; i < kept; ++i) {
    const Scratch::Candidate& cand = *chosen[size_t(i)];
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

DepthCorrectedRenderer::Ring DepthCorrectedRenderer::Ring::Build(const TriangleMesh& mesh) {
  Ring ring;
  const std::vector<glm::dvec3>& unit = mesh.vertices;
  std::vector<std::vector<uint32_t>> neighbours(unit.size());
  for (const auto& t : mesh.triangles)
    for (int a = 0; a < 3; ++a) {
      auto& list = neighbours[t[size_t(a)]];
      for (int b = 1; b <= 2; ++b) {
        const uint32_t nb = t[size_t((a + b) % 3)];
        if (std::find(list.begin(), list.end(), nb) == list.end()) list.push_back(nb);
      }
    }
  ring.first.assign(1, 0);
  for (const auto& list : neighbours) {
    for (uint32_t nb : list) {
      ring.vertex.push_back(nb);
      ring.unit.push_back(unit[nb]);
    }
    ring.first.push_back(uint32_t(ring.vertex.size()));
  }
  ring.settled_cos.assign(unit.size(), 2.0);  // 2: never settled (no neighbours)
  for (size_t v = 0; v < unit.size(); ++v) {
    double nearest = kPi;
    for (uint32_t k = ring.first[v]; k < ring.first[v + 1]; ++k)
      nearest = std::min(nearest, std::acos(std::clamp(glm::dot(unit[v], ring.unit[k]), -1.0, 1.0)));
    // Within (1 - 1e-6) / 2 of the nearest neighbour's angle, every neighbour lies at least
    // 1e-6 of that angle farther from u than v does (the triangle inequality): a difference
    // of ~1e-10 in the dot products, which round at ~1e-16.
    if (ring.first[v + 1] > ring.first[v] && nearest > 0)
      ring.settled_cos[v] = std::cos(0.5 * (1.0 - 1e-6) * nearest);
  }
  return ring;
}

StatusOr<ProxyTrust> proxy_trust(const Field& field, const MeshIntersector* proxy) {
  ProxyTrust trust;
  // The file's own proxy is trusted when it is the scene's surface (exact rays) or a hull
  // refined by photo-consistency (slf convert): on the textured mesh the refined hull
  // trusted gains 0.4 dB over it untrusted, where the bare hull trusted loses 0.1 dB. A
  // hull the converter found not photo-consistent is not used at all.
  SLF_ASSIGN_OR_RETURN(const MeshIntersector* own, field.proxy_intersector());
  if (!proxy || own != proxy) return trust;
  SLF_ASSIGN_OR_RETURN(const ProxyMesh* stored, field.proxy());
  trust.exact = stored && ((stored->origin == ProxyOrigin::kSceneSurface &&
                            field.metadata_value(kProxySurfaceKey) == std::string_view(kProxySurfaceExact)) ||
                           stored->origin == ProxyOrigin::kPhotoConsistentHull);
  SLF_ASSIGN_OR_RETURN(trust.rejected, proxy_rejected(field));
  return trust;
}

StatusOr<glm::dmat4> depth_correct_model_from_world(const FieldDescription& d, const Camera& camera,
                                                    const DepthCorrectOptions& options) {
  if (std::string why = camera.check(); !why.empty()) return InvalidArgument(why);
  for (float v : options.background)
    if (!(v >= 0.f && v <= 1.f)) return InvalidArgument("background components must be in [0, 1]");
  glm::dmat4 world_from_model(1.0);
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) world_from_model[col][row] = d.world_transform[size_t(row * 4 + col)];
  const glm::dmat4 model_from_world = glm::inverse(world_from_model);
  const glm::dvec3 eye = glm::dvec3(model_from_world * glm::dvec4(camera.frame().eye, 1.0));
  if (glm::length(eye - d.centre) <= d.radius)
    return InvalidArgument("the camera is inside the field's bounding sphere; a spherical light "
                           "field describes only views from outside it");
  return model_from_world;
}

DepthCorrectedRenderer::DepthCorrectedRenderer(const Field& field, const MeshIntersector* proxy, int threads)
    : field_(field), proxy_(proxy) {
  workers_ = std::max(1, resolve_thread_count(threads));
  for (int w = 0; w < workers_; ++w) {
    cursors_.push_back(std::make_unique<LookupCursor>(field_));
    scratch_.push_back(std::make_unique<Scratch>());
  }
}

DepthCorrectedRenderer::~DepthCorrectedRenderer() = default;

StatusOr<RgbaImage> DepthCorrectedRenderer::render(const Camera& camera, const DepthCorrectOptions& options,
                                                   DepthCorrectStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  const FieldDescription& d = field_.description();
  SLF_ASSIGN_OR_RETURN(const glm::dmat4 model_from_world, depth_correct_model_from_world(d, camera, options));

  const Filter filter = reader_filter(options.filter);
  if (proxy_ && !trust_known_) {
    SLF_ASSIGN_OR_RETURN(const ProxyTrust trust, proxy_trust(field_, proxy_));
    exact_proxy_ = trust.exact;
    rejected_ = trust.rejected;
    trust_known_ = true;
  }
  const MeshIntersector* proxy = rejected_ && !options.use_rejected_proxy ? nullptr : proxy_;
  if (options.mode == DepthCorrectMode::kNearestRays && proxy && unit_vertices_.empty()) {
    SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field_.mesh());
    unit_vertices_ = mesh->vertices;
    ring_ = Ring::Build(*mesh);
  }
  const RaySelection selection{unit_vertices_, ring_,
                               mean_cell_angle(slf::advanced::directional_sphere(field_)),
                               options.angle_penalty.value_or(exact_proxy_ ? 0.0 : kAnglePenalty),
                               !options.reference};
  const bool select = options.mode == DepthCorrectMode::kNearestRays && proxy;
  const bool select_misses = select && options.occlusion && options.select_misses.value_or(exact_proxy_);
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
    Scratch& scratch = *scratch_[size_t(w)];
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
          if (proxy) hit = proxy->first_hit(om, dm, 0.0, std::numeric_limits<double>::infinity());
          Rgba s{};
          std::optional<Rgba> through;
          if (hit && select) {
            SLF_ASSIGN_OR_RETURN(through, nearest_rays(field_, selection, dm, hit->point, hit->normal,
                                                       &cursor, options.occlusion ? proxy : nullptr, scratch,
                                                       n.occluded_vertices));
          } else if (select_misses) {
            // A ray that misses the proxy sees what lies beyond it: the stored rays that
            // pass nearest its exit from the sphere and miss the proxy too (no colour of
            // the object bleeds past its outline, as the vertex blend's does).
            SLF_ASSIGN_OR_RETURN(through, nearest_rays(field_, selection, dm, om + (-b + std::sqrt(disc)) * dm,
                                                       glm::dvec3(0.0), &cursor, proxy, scratch,
                                                       n.occluded_vertices));
          }
          if (through) {
            s = *through;
            ++(hit ? n.corrected : n.missed);
          } else if (hit) {
            RayThroughInfo info;
            SLF_ASSIGN_OR_RETURN(s, field_.ray_through(p, dm, hit->point, filter, &cursor,
                                                      options.occlusion ? proxy : nullptr, &info));
            if (info.fell_back) {
              ++n.occluded;
            } else {
              ++n.corrected;
              n.occluded_vertices += info.occluded;
            }
          } else {
            SLF_ASSIGN_OR_RETURN(s, field_.ray(p, dm, filter, &cursor));
            if (proxy) ++n.missed;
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
    stats->proxy_skipped = proxy_ && !proxy;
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

StatusOr<bool> proxy_rejected(const Field& field) {
  SLF_ASSIGN_OR_RETURN(const ProxyMesh* stored, field.proxy());
  if (!stored || stored->origin != ProxyOrigin::kVisualHull) return false;
  const std::optional<std::string_view> refine = field.metadata_value(kProxyRefineKey);
  return refine && refine->ends_with(kProxyRefineRejected);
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
