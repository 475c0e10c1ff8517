#include "converters/slab_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace slf {

StatusOr<std::unique_ptr<SlabSource>> SlabSource::Create(std::shared_ptr<const LightPack> pack,
                                                         const SlabSourceOptions& options) {
  if (!pack || pack->slabs.empty()) return InvalidArgument("slab source: no slabs");
  if (!(options.tolerance >= 0 && options.tolerance < 0.5)) return InvalidArgument("slab source: tolerance must be in [0, 0.5)");
  std::unique_ptr<SlabSource> src(new SlabSource());
  for (const auto& slab : pack->slabs) {
    auto g = SlabGeometry::Create(slab.description(), pack->conventions);
    if (!g.ok()) return g.status().with_context("slab " + std::to_string(slab.description().id));
    src->geometry_.push_back(std::move(*g));
  }
  src->pack_ = std::move(pack);
  src->options_ = options;
  return src;
}

namespace {
// Continuous index -> (lower index, weight of the upper one), clamped to the edge samples.
inline void split(double x, int n, int* i0, double* f) {
  x = std::clamp(x, 0.0, double(n - 1));
  int i = std::min(int(x), n - 2 < 0 ? 0 : n - 2);
  *i0 = i;
  *f = n > 1 ? x - i : 0.0;
}
}  // namespace

RaySample SlabSource::fetch(size_t index, const SlabHit& hit) const {
  const LightSlab& slab = pack_->slabs[index];
  const SlabGeometry& g = geometry_[index];
  const SlabDescription& d = slab.description();
  double x[4] = {g.uv_index(hit.u, d.nu), g.uv_index(hit.v, d.nv), g.st_index(hit.s, d.ns), g.st_index(hit.t, d.nt)};
  const int n[4] = {d.nu, d.nv, d.ns, d.nt};
  const int channels = d.channels();
  float acc[4] = {0, 0, 0, 0};
  if (options_.filter == SlabFilter::kNearest) {
    int i[4];
    for (int k = 0; k < 4; ++k) i[k] = int(std::lround(std::clamp(x[k], 0.0, double(n[k] - 1))));
    for (int c = 0; c < channels; ++c) acc[c] = slab.sample(i[0], i[1], i[2], i[3], c);
  } else {
    int i0[4];
    double f[4];
    for (int k = 0; k < 4; ++k) split(x[k], n[k], &i0[k], &f[k]);
    for (int corner = 0; corner < 16; ++corner) {
      double w = 1;
      int i[4];
      for (int k = 0; k < 4; ++k) {
        int bit = (corner >> k) & 1;
        w *= bit ? f[k] : 1.0 - f[k];
        i[k] = std::min(i0[k] + bit, n[k] - 1);
      }
      if (w == 0) continue;
      for (int c = 0; c < channels; ++c) acc[c] += float(w) * slab.sample(i[0], i[1], i[2], i[3], c);
    }
  }
  RaySample out;
  out.r = acc[0];
  out.g = acc[1];
  out.b = acc[2];
  out.a = channels == 4 ? acc[3] : 1.0f;
  out.covered = true;
  out.source = int(index);
  return out;
}

RaySample SlabSource::sample_one(const Ray& ray) const {
  int best = -1;
  double best_alignment = -std::numeric_limits<double>::infinity();
  SlabHit best_hit;
  double wsum = 0;
  float acc[4] = {0, 0, 0, 0};
  for (size_t i = 0; i < geometry_.size(); ++i) {
    SlabHit hit;
    if (!geometry_[i].intersect(ray, &hit, options_.tolerance)) continue;
    if (hit.alignment > best_alignment) {
      best_alignment = hit.alignment;
      best = int(i);
      best_hit = hit;
    }
    if (options_.blend == SlabBlend::kWeighted) {
      double c = std::max(hit.alignment, 0.0);
      double w = c * c * c * c;
      if (w > 0) {
        RaySample s = fetch(i, hit);
        acc[0] += float(w) * s.r;
        acc[1] += float(w) * s.g;
        acc[2] += float(w) * s.b;
        acc[3] += float(w) * s.a;
        wsum += w;
      }
    }
  }
  if (best < 0) return RaySample{};
  if (options_.blend == SlabBlend::kWeighted && wsum > 0) {
    RaySample out;
    float inv = float(1.0 / wsum);
    out.r = acc[0] * inv;
    out.g = acc[1] * inv;
    out.b = acc[2] * inv;
    out.a = acc[3] * inv;
    out.covered = true;
    out.source = best;
    return out;
  }
  return fetch(size_t(best), best_hit);
}

void SlabSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  size_t n = std::min(rays.size(), out.size());
  for (size_t i = 0; i < n; ++i) out[i] = sample_one(rays[i]);
}

std::vector<std::string> SlabSource::part_names() const {
  std::vector<std::string> names;
  for (const auto& s : pack_->slabs)
    names.push_back("slab " + std::to_string(s.description().id) + " (" + s.description().basename + ")");
  return names;
}

bool SlabSource::bounds(glm::dvec3& lo, glm::dvec3& hi) const {
  for (bool use_st : {true, false}) {
    bool any = false;
    glm::dvec3 l(std::numeric_limits<double>::infinity()), h(-std::numeric_limits<double>::infinity());
    for (const auto& g : geometry_) {
      const SlabPlaneMap& p = use_st ? g.st() : g.uv();
      if (p.at_infinity()) continue;
      for (const auto& c : p.corners()) {
        l = glm::min(l, c);
        h = glm::max(h, c);
        any = true;
      }
    }
    if (any) {
      lo = l;
      hi = h;
      return true;
    }
  }
  return false;
}

}  // namespace slf
