#include "converters/depth/depth_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "format/core/parallel.h"
#include "format/geometry/direction.h"

namespace slf {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr float kNoHit = std::numeric_limits<float>::infinity();

constexpr double kHugeKey = 1e300;

// c |c|: increasing in c, and computed from a dot product and a squared length alone.
double signed_square(double c) { return c * std::fabs(c); }

double angle_between(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// SlabGeometry::ray(u, v, s, t) for the many rays of one camera (u, v): the same values,
// with the camera's point on its uv quad computed once.
class CameraRays {
 public:
  CameraRays(const SlabGeometry& g, double u, double v) : g_(g), uv_(g.uv().point(u, v)) {}
  Ray operator()(double s, double t) const {
    Ray r;
    if (g_.st().at_infinity()) {
      r.origin = uv_;
      r.direction = g_.st().point(s, t);
      return r;
    }
    glm::dvec3 sp = g_.st().point(s, t);
    if (g_.uv().at_infinity()) {
      r.direction = g_.conventions().infinite_uv == InfiniteUv::kCameraDirection ? -uv_ : uv_;
      r.origin = sp - r.direction * (1e4 * (1.0 + g_.st().extent()));
      return r;
    }
    glm::dvec3 d = sp - uv_;
    double len = glm::length(d);
    r.origin = uv_;
    r.direction = len > 0 ? d / len : g_.axis();
    return r;
  }

 private:
  const SlabGeometry& g_;
  glm::dvec3 uv_;
};
}  // namespace

DepthSource::DepthSource(std::shared_ptr<const SlabSource> slabs, VoxelGrid proxy, const DepthResampleOptions& o)
    : slabs_(std::move(slabs)), rig_(*slabs_), proxy_(std::move(proxy)), options_(o) {}

StatusOr<std::unique_ptr<DepthSource>> DepthSource::Create(std::shared_ptr<const SlabSource> slabs, VoxelGrid proxy,
                                                           const DepthResampleOptions& o) {
  if (!slabs) return InvalidArgument("depth resampling: no slab source");
  if (proxy.empty() || proxy.occupied_count() == 0) return InvalidArgument("depth resampling: the proxy is empty");
  if (o.cameras < 1 || o.cameras > 16) return InvalidArgument("depth resampling: cameras per ray must be in 1..16");
  if (!(o.max_angle_deg > 0 && o.max_angle_deg <= 90))
    return InvalidArgument("depth resampling: the largest camera angle must be in (0, 90] degrees");
  if (o.refine_steps < 0 || o.refine_steps > 256) return InvalidArgument("depth resampling: refine steps in 0..256");
  if (!(o.refine_depth >= 0) || !std::isfinite(o.refine_depth))
    return InvalidArgument("depth resampling: refine depth must be finite and >= 0");
  std::unique_ptr<DepthSource> src(new DepthSource(std::move(slabs), std::move(proxy), o));
  // The grazing-ray blend needs the bounding sphere prepare() makes; the carved hull and
  // voxelise_mesh() come prepared, a caller's own grid may not.
  glm::dvec3 centre;
  double radius;
  if (!src->proxy_.bounding_sphere(&centre, &radius)) src->proxy_.prepare();
  for (const SourceCamera& c : src->rig_.cameras()) {
    const SlabDescription& d = src->slabs_->pack().slabs[size_t(c.slab)].description();
    src->image_size_.push_back({d.ns, d.nt});
  }
  src->max_angle_ = o.max_angle_deg * kPi / 180.0;
  src->cos_max_angle_ = std::cos(src->max_angle_);
  src->gate_key_ = signed_square(src->cos_max_angle_ - 1e-9) - 1e-12;
  if (src->rig_.cameras().empty()) return InvalidArgument("depth resampling: no cameras (all held out?)");
  if (o.occlusion) {
    const auto& cams = src->rig_.cameras();
    uint64_t per = std::max<uint64_t>(1, o.max_shadow_texels / cams.size());
    int size = std::clamp(int(std::sqrt(double(per))), 8, 128);
    src->shadow_size_ = size;
    src->shadow_.assign(cams.size() * size_t(size) * size_t(size), kNoHit);
    const LightPack& pack = src->slabs_->pack();
    Progress progress("occlusion maps", cams.size(), "cameras", o.progress);
    parallel_for(0, int64_t(cams.size()), [&](int64_t ci) {
      const SourceCamera& c = cams[size_t(ci)];
      const SlabGeometry& g = src->slabs_->geometry()[size_t(c.slab)];
      const SlabDescription& d = pack.slabs[size_t(c.slab)].description();
      const double a = g.uv_position(c.u, d.nu), b = g.uv_position(c.v, d.nv);
      const CameraRays rays(g, a, b);
      float* map = &src->shadow_[size_t(ci) * size_t(size) * size_t(size)];
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
          double s = (i + 0.5) * d.ns / size - 0.5, t = (j + 0.5) * d.nt / size - 0.5;
          Ray r = rays(g.st_coordinate(s, d.ns), g.st_coordinate(t, d.nt));
          double lambda;
          if (!src->proxy_.first_hit(r.origin, r.direction, 0.0, std::numeric_limits<double>::infinity(), &lambda))
            continue;
          ImagePoint p;
          const glm::dvec3 x = r.origin + r.direction * lambda;
          CameraRig::Seen seen = src->rig_.sees(size_t(ci), x, &p, 1e9);
          if (seen == CameraRig::Seen::kYes || (seen == CameraRig::Seen::kUnsure && src->rig_.project(c, x, &p, 1e9)))
            map[size_t(j) * size + i] = float(p.distance);
        }
      progress.advance();
    }, o.threads);
    progress.finish();
  }
  return src;
}

// Continuous texel position of image point (s, t) in a camera's occlusion map.
inline void DepthSource::shadow_position(int64_t camera, double s, double t, double* fi, double* fj) const {
  const int n = shadow_size_;
  const auto& size = image_size_[size_t(camera)];
  *fi = (s + 0.5) * n / size[0] - 0.5;
  *fj = (t + 0.5) * n / size[1] - 0.5;
}

bool DepthSource::visible(int64_t camera, const ImagePoint& p) const {
  if (shadow_.empty()) return true;
  double fi, fj;
  shadow_position(camera, p.s, p.t, &fi, &fj);
  const int n = shadow_size_;
  int i0 = std::clamp(int(std::floor(fi)), 0, n - 1), j0 = std::clamp(int(std::floor(fj)), 0, n - 1);
  int i1 = std::min(i0 + 1, n - 1), j1 = std::min(j0 + 1, n - 1);
  const float* map = &shadow_[size_t(camera) * size_t(n) * size_t(n)];
  // The farthest of the four nearest texels: lenient at the proxy's own silhouette edges,
  // where one texel sees the surface behind and its neighbour the occluder.
  float depth = std::max({map[size_t(j0) * n + i0], map[size_t(j0) * n + i1], map[size_t(j1) * n + i0],
                          map[size_t(j1) * n + i1]});
  return p.distance <= double(depth) + 2.5 * proxy_.voxel();
}

int DepthSource::nearest_cameras(const glm::dvec3& x, const glm::dvec3& d, Candidate* out, int capacity) const {
  const LightPack& pack = slabs_->pack();
  struct Option {
    double key;  // signed_square of the cosine of the camera's angle, within rounding
    int32_t camera;
    int32_t order;
  };
  // Room for every camera of every slab's 4 x 4 window: written whether it passes the gate
  // or not, so that the loop below has no branch on it. On the stack for a few slabs (a
  // thread_local buffer costs a TLS lookup per call in position-independent code).
  const size_t room = 16 * pack.slabs.size() + 1;
  Option stack_options[16 * 8 + 1];
  std::vector<Option> heap_options(room > std::size(stack_options) ? room : 0);
  Option* options = heap_options.empty() ? stack_options : heap_options.data();
  size_t found = 0;
  int order = 0;
  for (size_t k = 0; k < pack.slabs.size(); ++k) {
    const SlabGeometry& g = slabs_->geometry()[k];
    if (!(glm::dot(d, g.axis()) > 0)) continue;
    const SlabDescription& desc = pack.slabs[k].description();
    // The camera whose ray to x runs along d sits where the line back from x meets the uv
    // quad; the grid cameras around that point are the nearest in angle.
    double a, b;
    if (g.uv().at_infinity()) {
      glm::dvec3 corner = g.conventions().infinite_uv == InfiniteUv::kCameraDirection ? -d : d;
      if (!g.uv().coordinates(corner, &a, &b)) continue;
    } else {
      double denom = glm::dot(g.uv().normal(), -d);
      if (!(std::fabs(denom) > 1e-12)) continue;
      double l = glm::dot(g.uv().normal(), g.uv().anchor() - x) / denom;
      if (!(l > 0) || !std::isfinite(l)) continue;
      if (!g.uv().coordinates(x - d * l, &a, &b)) continue;
    }
    double fu = g.uv_index(a, desc.nu), fv = g.uv_index(b, desc.nv);
    if (!std::isfinite(fu) || !std::isfinite(fv)) continue;
    fu = std::clamp(fu, -4.0, desc.nu + 3.0);
    fv = std::clamp(fv, -4.0, desc.nv + 3.0);
    int u0 = std::clamp(int(std::floor(fu)) - 1, 0, desc.nu - 1), u1 = std::clamp(int(std::floor(fu)) + 2, 0, desc.nu - 1);
    int v0 = std::clamp(int(std::floor(fv)) - 1, 0, desc.nv - 1), v1 = std::clamp(int(std::floor(fv)) + 2, 0, desc.nv - 1);
    for (int u = u0; u <= u1; ++u)
      for (int v = v0; v <= v1; ++v) {
        int64_t ci = rig_.index(int(k), u, v);
        if (ci < 0) continue;
        const SourceCamera& cam = rig_.cameras()[size_t(ci)];
        double key;
        if (cam.orthographic) {
          key = signed_square(glm::dot(cam.axis, d));
        } else {
          const glm::dvec3 to = x - cam.position;
          const double length2 = glm::dot(to, to);
          if (!(length2 > 0) || !std::isfinite(length2)) continue;  // where project() fails too
          key = signed_square(glm::dot(to, d)) / length2;
        }
        options[found] = {key, int32_t(ci), int32_t(order++)};
        found += key >= gate_key_;
      }
  }
  // The result is the first `capacity` of the cameras that count, ordered by angle and then by
  // the order met above, whatever order they are tried in. Tried from the largest cosine down,
  // the rest are ruled out by their cosines alone once the list is full (more than rounding,
  // 1e-9, below the last one's), before the projection, atan2 and the occlusion test.
  const int n = shadow_size_;
  int count = 0;
  double cut = -kHugeKey;  // keys below it cannot come before the list's last
  for (size_t next = 0; next < found; ++next) {
    // The largest key left (a full sort would order many that are never tried).
    size_t best = next;
    double best_key = options[next].key;
    for (size_t i = next + 1; i < found; ++i) {
      const bool larger = options[i].key > best_key;
      best = larger ? i : best;
      best_key = larger ? options[i].key : best_key;
    }
    std::swap(options[next], options[best]);
    const Option& o = options[next];
    if (count == capacity && o.key < cut) break;
    const SourceCamera& cam = rig_.cameras()[size_t(o.camera)];
    // The rig's projective shortcut decides whether x is in the image, and the occlusion
    // texels, unless it is within rounding of an edge: there project() does.
    ImagePoint p;
    CameraRig::Seen seen = rig_.sees(size_t(o.camera), x, &p);
    if (seen == CameraRig::Seen::kNo) continue;
    if (seen == CameraRig::Seen::kYes && !shadow_.empty()) {
      double fi, fj;
      shadow_position(o.camera, p.s, p.t, &fi, &fj);
      auto near_whole = [](double f) {
        double frac = f - std::floor(f);
        return frac < CameraRig::kSeenGuard || frac > 1 - CameraRig::kSeenGuard;
      };
      if (near_whole(fi) || near_whole(fj)) seen = CameraRig::Seen::kUnsure;
      else  // the texels are read after the tests below: start loading them now
        __builtin_prefetch(&shadow_[(size_t(o.camera) * size_t(n) + size_t(std::clamp(int(std::floor(fj)), 0, n - 1))) *
                                        size_t(n) + size_t(std::clamp(int(std::floor(fi)), 0, n - 1))]);
    }
    if (seen == CameraRig::Seen::kUnsure && !rig_.project(cam, x, &p)) continue;
    const Candidate c{angle_between(p.direction, d), o.camera, o.order, p.s, p.t, glm::dot(p.direction, d)};
    if (!(c.angle <= max_angle_)) continue;
    auto precedes = [&](const Candidate& e) { return e.angle < c.angle || (e.angle == c.angle && e.order < c.order); };
    if (count == capacity && precedes(out[count - 1])) continue;
    if (!visible(o.camera, p)) continue;
    int pos = count < capacity ? count++ : capacity - 1;
    while (pos > 0 && !precedes(out[pos - 1])) {
      out[pos] = out[pos - 1];
      --pos;
    }
    out[pos] = c;
    if (count == capacity) cut = signed_square(out[count - 1].cosine - 1e-9) - 1e-12;
  }
  return count;
}

RaySample DepthSource::sample_one(const Ray& ray) const {
  glm::dvec3 d;
  if (!is_direction(ray.direction)) return slabs_->sample_one(ray);
  d = unit_direction(ray.direction);
  double lambda;
  const bool hit = proxy_.first_hit(ray.origin, d, 0.0, std::numeric_limits<double>::infinity(), &lambda);
  // A ray that misses the proxy but passes through the sphere about its voxels grazes the
  // object (a translucent rim the silhouettes cut away, a hull carved too tight): it is
  // blended too, at its closest approach to the sphere's centre and then at the depth along
  // the sphere's chord that its cameras agree on. Quadrilinear resampling, which focuses on
  // the st plane, doubled such rims; it stays for the rays that pass the object by.
  double miss_half_chord = 0;
  if (!hit) {
    glm::dvec3 centre;
    double radius;
    if (!proxy_.bounding_sphere(&centre, &radius)) return slabs_->sample_one(ray);
    lambda = glm::dot(centre - ray.origin, d);
    const glm::dvec3 off = ray.origin + d * lambda - centre;
    const double off2 = glm::dot(off, off);
    if (!(lambda > 0) || !(off2 <= radius * radius)) return slabs_->sample_one(ray);
    miss_half_chord = std::sqrt(radius * radius - off2);
  }
  glm::dvec3 x = ray.origin + d * lambda;
  Candidate cand[17];
  const int k = options_.cameras;
  int n = nearest_cameras(x, d, cand, k + 1);
  if (n == 0) return slabs_->sample_one(ray);

  if (options_.refine_steps > 0 && std::min(n, k) >= 2) {
    // Photo-consistency along the ray, with the cameras chosen at x. One
    // camera at a time (its image stays in cache along the ray), each depth's sums still
    // taken in camera order; the first depth of every camera before the rest, so that their
    // images' first reads miss the cache together rather than one after another.
    double range = options_.refine_depth > 0 ? options_.refine_depth : 4 * proxy_.voxel();
    if (!hit) {
      const double last = lambda + miss_half_chord;
      lambda = std::max(0.0, lambda - miss_half_chord);
      range = last - lambda;
    } else if (options_.search_chord) {
      // The last exit is the first hit of the ray walked back from beyond the grid.
      const auto& size = proxy_.size();
      const double beyond = lambda + proxy_.voxel() * (double(size[0]) + size[1] + size[2] + 2);
      double back;
      if (proxy_.first_hit(ray.origin + d * beyond, -d, 0.0, beyond - lambda, &back))
        range = std::max(range, beyond - back - lambda);
    }
    const int m = std::min(n, k), steps = options_.refine_steps;
    // A small pull towards the proxy's surface decides flat (textureless) stretches: 1e-5
    // per half voxel of depth (per step of the 8 over 4 voxels that were once the only search).
    const double pull = 1e-5 * (8.0 / steps) * (range / (4 * proxy_.voxel()));
    double sum[257][3], sq[257], depth[257];
    int seen[257];
    for (int step = 0; step <= steps; ++step) {
      sum[step][0] = sum[step][1] = sum[step][2] = sq[step] = 0;
      seen[step] = 0;
      depth[step] = lambda + range * step / steps;
    }
    // The colours camera i sees at depths first..last, into c[] (false where it does not).
    auto colours = [&](int i, int first, int last, bool* ok, float (*c)[4]) {
      double s_at[257], t_at[257];
      CameraRig::Seen seen_at[257];
      const SourceCamera& cam = rig_.cameras()[size_t(cand[i].camera)];
      rig_.sees_along(size_t(cand[i].camera), ray.origin, d, depth + first, last - first + 1, 0.0, seen_at, s_at, t_at);
      for (int j = 0; j <= last - first; ++j) {
        ok[j] = seen_at[j] == CameraRig::Seen::kYes;
        if (seen_at[j] == CameraRig::Seen::kUnsure) {
          ImagePoint p;
          ok[j] = rig_.project(cam, ray.origin + d * depth[first + j], &p);
          s_at[j] = p.s;
          t_at[j] = p.t;
        }
        if (ok[j]) rig_.fetch(cam, s_at[j], t_at[j], c[j]);
      }
    };
    auto add = [&](int step, const float* c) {
      for (int ch = 0; ch < 3; ++ch) {
        sum[step][ch] += c[ch];
        sq[step] += double(c[ch]) * c[ch];
      }
      ++seen[step];
    };
    bool ok0[16];
    float c0[16][4];
    for (int i = 0; i < m; ++i) colours(i, 0, 0, &ok0[i], &c0[i]);
    for (int i = 0; i < m; ++i)
      if (ok0[i]) add(0, c0[i]);
    for (int i = 0; i < m && steps > 0; ++i) {
      bool ok[256];
      float c[256][4];
      colours(i, 1, steps, ok, c);
      for (int step = 1; step <= steps; ++step)
        if (ok[step - 1]) add(step, c[step - 1]);
    }
    double best_cost = std::numeric_limits<double>::infinity(), best_lambda = lambda;
    for (int step = 0; step <= steps; ++step) {
      if (seen[step] < 2) continue;
      double var = sq[step] / seen[step];
      for (double s : sum[step]) var -= (s / seen[step]) * (s / seen[step]);
      double cost = var + pull * step;
      if (cost < best_cost) {
        best_cost = cost;
        best_lambda = depth[step];
      }
    }
    if (best_lambda != lambda || !hit) {  // a miss chose its cameras at the closest approach
      x = ray.origin + d * best_lambda;
      for (int i = 0; i < n; ++i) {
        CameraRig::Seen seen_x;
        double s_x, t_x;
        rig_.sees_along(size_t(cand[i].camera), ray.origin, d, &best_lambda, 1, 1.0, &seen_x, &s_x, &t_x);
        ImagePoint p;
        if (seen_x == CameraRig::Seen::kUnsure && rig_.project(rig_.cameras()[size_t(cand[i].camera)], x, &p, 1.0)) {
          seen_x = CameraRig::Seen::kYes;
          s_x = p.s;
          t_x = p.t;
        }
        if (seen_x == CameraRig::Seen::kYes) {
          cand[i].s = s_x;
          cand[i].t = t_x;
        }
      }
    }
  }

  // Unstructured Lumigraph weights: each of the k nearest falls to zero at the (k+1)-th
  // camera's angle, so a weight never jumps as the ray moves.
  const double threshold = n > k ? cand[k].angle : max_angle_;
  const int m = std::min(n, k);
  double w[16], wsum = 0;
  for (int i = 0; i < m; ++i) {
    w[i] = std::max(0.0, 1.0 - cand[i].angle / threshold) / std::max(cand[i].angle, 1e-6);
    wsum += w[i];
  }
  if (!(wsum > 0) || !std::isfinite(wsum)) {
    for (int i = 0; i < m; ++i) w[i] = i == 0 ? 1.0 : 0.0;
    wsum = 1;
  }
  double acc[4] = {0, 0, 0, 0};
  for (int i = 0; i < m; ++i) {
    if (w[i] == 0) continue;
    float c[4];
    rig_.fetch(rig_.cameras()[size_t(cand[i].camera)], cand[i].s, cand[i].t, c);
    for (int ch = 0; ch < 4; ++ch) acc[ch] += w[i] * c[ch];
  }
  RaySample out;
  out.r = float(acc[0] / wsum);
  out.g = float(acc[1] / wsum);
  out.b = float(acc[2] / wsum);
  out.a = float(acc[3] / wsum);
  out.covered = true;
  out.source = rig_.cameras()[size_t(cand[0].camera)].slab;
  return out;
}

void DepthSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  size_t n = std::min(rays.size(), out.size());
  for (size_t i = 0; i < n; ++i) out[i] = sample_one(rays[i]);
}

StatusOr<VoxelGrid> voxelise_mesh(const TriangleMesh& mesh, int resolution) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) return InvalidArgument("proxy mesh: no triangles");
  if (resolution < 4 || resolution > 1024) return InvalidArgument("proxy mesh: resolution must be in 4..1024");
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const auto& v : mesh.vertices) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      return InvalidArgument("proxy mesh: a vertex is not finite");
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (i >= mesh.vertices.size()) return InvalidArgument("proxy mesh: a triangle index is out of range");
  double side = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  if (!(side > 0) || !std::isfinite(side)) return InvalidArgument("proxy mesh: its box is empty or not finite");
  double voxel = side / (resolution - 2);  // one free voxel around the mesh
  glm::dvec3 origin = lo - glm::dvec3(voxel);
  std::array<int, 3> n;
  for (int a = 0; a < 3; ++a) n[size_t(a)] = std::clamp(int(std::ceil((hi[a] - lo[a]) / voxel)) + 2, 1, resolution);
  VoxelGrid grid(origin, voxel, n);
  for (const auto& t : mesh.triangles) {
    const glm::dvec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    double longest = std::max({glm::length(b - a), glm::length(c - a), glm::length(c - b)});
    int steps = std::clamp(int(std::ceil(2 * longest / voxel)), 1, 4096);
    for (int i = 0; i <= steps; ++i)
      for (int j = 0; i + j <= steps; ++j) {
        glm::dvec3 p = a + (b - a) * (double(i) / steps) + (c - a) * (double(j) / steps);
        int q[3];
        for (int k = 0; k < 3; ++k) q[k] = std::clamp(int(std::floor((p[k] - origin[k]) / voxel)), 0, n[size_t(k)] - 1);
        grid.set(q[0], q[1], q[2], true);
      }
  }
  grid.prepare();
  return grid;
}

}  // namespace slf
