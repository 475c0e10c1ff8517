#include "converters/slab_source.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace slf {

namespace {
template <typename T>
inline float texel(T v) {
  if constexpr (std::is_same_v<T, uint8_t>) return v * (1.0f / 255.0f);
  else if constexpr (std::is_same_v<T, uint16_t>) return v * (1.0f / 65535.0f);
  else return v;
}
}  // namespace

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
  for (const auto& slab : pack->slabs) {
    const SlabDescription& d = slab.description();
    Layout l;
    l.n[0] = d.nu;
    l.n[1] = d.nv;
    l.n[2] = d.ns;
    l.n[3] = d.nt;
    l.channels = d.channels();
    // LightSlab's index order: u, v, t, s, channel.
    const size_t c = size_t(l.channels);
    l.stride[0] = size_t(d.nv) * size_t(d.nt) * size_t(d.ns) * c;
    l.stride[1] = size_t(d.nt) * size_t(d.ns) * c;
    l.stride[2] = c;
    l.stride[3] = size_t(d.ns) * c;
    l.uv_edges = pack->conventions.uv == UvSampling::kEdges;
    l.st_edges = pack->conventions.st == StSampling::kEdges;
    src->layout_.push_back(l);
  }
  src->texels4_.resize(pack->slabs.size());
  // Only the quadrilinear fetch reads them.
  size_t float_bytes_left = options.filter == SlabFilter::kLinear ? options.float_texel_bytes : 0;
  for (size_t i = 0; i < pack->slabs.size(); ++i) {
    const LightSlab& slab = pack->slabs[i];
    Layout& l = src->layout_[i];
    const size_t texels = l.stride[0] / size_t(l.channels) * size_t(l.n[0]);
    if (slab.storage() != SampleStorage::kU8 || texels >= (size_t(1) << 29)) continue;
    if (texels > float_bytes_left / sizeof(Texel4)) continue;
    float_bytes_left -= texels * sizeof(Texel4);
    for (int k = 0; k < 4; ++k) l.stride4[k] = uint32_t(l.stride[k] / size_t(l.channels));
    std::vector<Texel4>& copy = src->texels4_[i];
    copy.resize(texels);
    const uint8_t* from = slab.u8_data();
    for (size_t t = 0; t < texels; ++t)
      for (int c = 0; c < l.channels; ++c) copy[t].v[c] = texel(from[t * size_t(l.channels) + size_t(c)]);
    l.texels4 = copy.data();
  }
  src->pack_ = std::move(pack);
  src->options_ = options;
  return src;
}

namespace {
RaySample covered_sample(const float acc[4], int channels, size_t slab) {
  RaySample out;
  out.r = acc[0];
  out.g = acc[1];
  out.b = acc[2];
  out.a = channels == 4 ? acc[3] : 1.0f;
  out.covered = true;
  out.source = int(slab);
  return out;
}

// Continuous index -> (lower index, weight of the upper one), clamped to the edge samples.
inline void split(double x, int n, int* i0, double* f) {
  x = std::clamp(x, 0.0, double(n - 1));
  int i = std::min(int(x), n - 2 < 0 ? 0 : n - 2);
  *i0 = i;
  *f = n > 1 ? x - i : 0.0;
}
}  // namespace

RaySample SlabSource::fetch_reference(size_t index, const SlabHit& hit) const {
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
  return covered_sample(acc, channels, index);
}

namespace {

// fetch_reference's quadrilinear sum with its index arithmetic hoisted: the same weights
// (the product in the same order, u first), corners in the same order, zero weights skipped;
// the channel count fixed so the sums stay in registers.
template <typename T, int CH>
void linear_sum(const T* data, const size_t stride[4], const int i0[4], const int n[4], const double f[4],
                float acc[4]) {
  double wk[4][2];
  size_t off[4][2];
  for (int k = 0; k < 4; ++k) {
    wk[k][0] = 1.0 - f[k];
    wk[k][1] = f[k];
    off[k][0] = size_t(i0[k]) * stride[k];
    off[k][1] = size_t(std::min(i0[k] + 1, n[k] - 1)) * stride[k];
  }
  // The corner weights ((w_u * w_v) * w_s) * w_t, their partial products shared.
  double w01[2][2], w012[2][2][2];
  for (int b1 = 0; b1 < 2; ++b1)
    for (int b0 = 0; b0 < 2; ++b0) w01[b1][b0] = wk[0][b0] * wk[1][b1];
  for (int b2 = 0; b2 < 2; ++b2)
    for (int b1 = 0; b1 < 2; ++b1)
      for (int b0 = 0; b0 < 2; ++b0) w012[b2][b1][b0] = w01[b1][b0] * wk[2][b2];
  float a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  for (int b3 = 0; b3 < 2; ++b3) {
    for (int b2 = 0; b2 < 2; ++b2) {
      for (int b1 = 0; b1 < 2; ++b1) {
        for (int b0 = 0; b0 < 2; ++b0) {
          const double w = w012[b2][b1][b0] * wk[3][b3];
          if (w == 0) continue;
          const T* p = data + (off[0][b0] + off[1][b1] + off[2][b2] + off[3][b3]);
          const float fw = float(w);
          a0 += fw * texel(p[0]);
          if constexpr (CH > 1) a1 += fw * texel(p[1]);
          if constexpr (CH > 2) a2 += fw * texel(p[2]);
          if constexpr (CH > 3) a3 += fw * texel(p[3]);
        }
      }
    }
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
}

// linear_sum<uint8_t, 3 or 4> on texels converted once to 4 floats (SlabSource::Texel4), the
// channels in the lanes of SSE2 registers: each lane does that lane's scalar operations in the
// same order (the weights' products in double, rounded to float, times the texel, summed
// corner by corner in linear_sum's order), so the sums are its bits. The zero weights
// linear_sum skips are added here: every term is >= +0 (weights and texels in [0, 1]) and the
// sums start at +0, so adding +0 changes nothing.
// One axis of the quadrilinear sum: split() of x, the two samples' offsets (the upper one
// clamped as linear_sum clamps it) and the upper one's weight.
struct AxisTaps {
  uint32_t off0, off1;
  double f;
};
inline AxisTaps axis_taps(double x, int n, uint32_t stride) {
  int i;
  AxisTaps a;
  split(x, n, &i, &a.f);
  a.off0 = uint32_t(i) * stride;
  a.off1 = uint32_t(std::min(i + 1, n - 1)) * stride;
  return a;
}

template <typename Texel>
void linear_sum_texels4(const Texel* data, const uint32_t stride[4], const double x[4], const int n[4],
                        float acc[4]) {
  // Scalars, not arrays: the four axes packed into vector registers through the stack cost a
  // store-forwarding stall per fetch. Offsets in texels; Create keeps these slabs below 2^29.
  const AxisTaps a_u = axis_taps(x[0], n[0], stride[0]), a_v = axis_taps(x[1], n[1], stride[1]),
                 a_s = axis_taps(x[2], n[2], stride[2]), a_t = axis_taps(x[3], n[3], stride[3]);
  const double f[4] = {a_u.f, a_v.f, a_s.f, a_t.f};
  const uint32_t off[4][2] = {{a_u.off0, a_u.off1}, {a_v.off0, a_v.off1}, {a_s.off0, a_s.off1}, {a_t.off0, a_t.off1}};
#if defined(__SSE2__)
  const __m128d w_u = _mm_set_pd(f[0], 1.0 - f[0]);  // lanes: b0 = 0, 1
  const double w_v[2] = {1.0 - f[1], f[1]}, w_s[2] = {1.0 - f[2], f[2]}, w_t[2] = {1.0 - f[3], f[3]};
  __m128d w01[2], w012[2][2];
  for (int b1 = 0; b1 < 2; ++b1) w01[b1] = _mm_mul_pd(w_u, _mm_set1_pd(w_v[b1]));
  for (int b2 = 0; b2 < 2; ++b2)
    for (int b1 = 0; b1 < 2; ++b1) w012[b2][b1] = _mm_mul_pd(w01[b1], _mm_set1_pd(w_s[b2]));
  __m128 sum = _mm_setzero_ps();
  for (int b3 = 0; b3 < 2; ++b3) {
    for (int b2 = 0; b2 < 2; ++b2) {
      for (int b1 = 0; b1 < 2; ++b1) {
        const __m128 fw = _mm_cvtpd_ps(_mm_mul_pd(w012[b2][b1], _mm_set1_pd(w_t[b3])));
        const Texel* p = data + (off[1][b1] + off[2][b2] + off[3][b3]);
        sum = _mm_add_ps(sum, _mm_mul_ps(_mm_shuffle_ps(fw, fw, 0x00), _mm_load_ps(p[off[0][0]].v)));
        sum = _mm_add_ps(sum, _mm_mul_ps(_mm_shuffle_ps(fw, fw, 0x55), _mm_load_ps(p[off[0][1]].v)));
      }
    }
  }
  _mm_storeu_ps(acc, sum);
#else
  const size_t wide[4] = {size_t(stride[0]) * 4, size_t(stride[1]) * 4, size_t(stride[2]) * 4, size_t(stride[3]) * 4};
  int i0[4];
  double fs[4];
  for (int k = 0; k < 4; ++k) split(x[k], n[k], &i0[k], &fs[k]);
  linear_sum<float, 4>(data->v, wide, i0, n, fs, acc);
#endif
}

template <typename T>
void nearest_sample(const T* data, const size_t stride[4], const double x[4], const int n[4], int channels,
                    float acc[4]) {
  size_t at = 0;
  for (int k = 0; k < 4; ++k) at += size_t(std::lround(std::clamp(x[k], 0.0, double(n[k] - 1)))) * stride[k];
  for (int c = 0; c < channels; ++c) acc[c] = texel(data[at + size_t(c)]);
}

template <typename T>
void fetch_texels(const T* data, SlabFilter filter, const double x[4], const int n[4], const size_t stride[4],
                  int channels, float acc[4]) {
  if (filter == SlabFilter::kNearest) {
    nearest_sample(data, stride, x, n, channels, acc);
    return;
  }
  int i0[4];
  double f[4];
  for (int k = 0; k < 4; ++k) split(x[k], n[k], &i0[k], &f[k]);
  switch (channels) {
    case 1: linear_sum<T, 1>(data, stride, i0, n, f, acc); break;
    case 2: linear_sum<T, 2>(data, stride, i0, n, f, acc); break;
    case 3: linear_sum<T, 3>(data, stride, i0, n, f, acc); break;
    default: linear_sum<T, 4>(data, stride, i0, n, f, acc); break;
  }
}

// SlabGeometry::uv_index / st_index, inline here (the same expressions).
inline double sample_index(bool edges, double a, int n) {
  if (edges) return n <= 1 ? 0.0 : a * (n - 1);
  return a * n - 0.5;
}

// The slab choice and blending of sample_reference and sample_from: hit(i, &h) intersects
// slab i, fetch(i, h) reads it.
template <typename Hit, typename Fetch>
RaySample blend_slabs(size_t slabs, SlabBlend blend, Hit&& hit_of, Fetch&& fetch) {
  int best = -1;
  double best_alignment = -std::numeric_limits<double>::infinity();
  SlabHit best_hit;
  double wsum = 0;
  float acc[4] = {0, 0, 0, 0};
  for (size_t i = 0; i < slabs; ++i) {
    SlabHit hit;
    if (!hit_of(i, &hit)) continue;
    if (hit.alignment > best_alignment) {
      best_alignment = hit.alignment;
      best = int(i);
      best_hit = hit;
    }
    if (blend == SlabBlend::kWeighted) {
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
  if (blend == SlabBlend::kWeighted && wsum > 0) {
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

bool finite_point(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

RaySample SlabSource::fetch(size_t index, const SlabHit& hit) const {
  const Layout& l = layout_[index];
  const double x[4] = {sample_index(l.uv_edges, hit.u, l.n[0]), sample_index(l.uv_edges, hit.v, l.n[1]),
                       sample_index(l.st_edges, hit.s, l.n[2]), sample_index(l.st_edges, hit.t, l.n[3])};
  float acc[4] = {0, 0, 0, 0};
  if (l.texels4 && options_.filter == SlabFilter::kLinear) {
    linear_sum_texels4(l.texels4, l.stride4, x, l.n, acc);
    return covered_sample(acc, l.channels, index);
  }
  const LightSlab& slab = pack_->slabs[index];
  switch (slab.storage()) {
    case SampleStorage::kU8: fetch_texels(slab.u8_data(), options_.filter, x, l.n, l.stride, l.channels, acc); break;
    case SampleStorage::kU16: fetch_texels(slab.u16_data(), options_.filter, x, l.n, l.stride, l.channels, acc); break;
    default: fetch_texels(slab.f32_data(), options_.filter, x, l.n, l.stride, l.channels, acc); break;
  }
  return covered_sample(acc, l.channels, index);
}

RaySample SlabSource::sample_reference(const Ray& ray) const {
  return blend_slabs(
      geometry_.size(), options_.blend,
      [&](size_t i, SlabHit* hit) { return geometry_[i].intersect(ray, hit, options_.tolerance); },
      [&](size_t i, const SlabHit& hit) { return fetch_reference(i, hit); });
}

RaySample SlabSource::sample_from(const glm::dvec3& origin, const SlabGeometry::OriginTerms* terms,
                                  const glm::dvec3& d) const {
  return blend_slabs(
      geometry_.size(), options_.blend,
      [&](size_t i, SlabHit* hit) {
        const SlabGeometry& g = geometry_[i];
        return g.intersect_from(origin, terms ? terms[i] : g.origin_terms(origin), d, hit, options_.tolerance);
      },
      [&](size_t i, const SlabHit& hit) { return fetch(i, hit); });
}

RaySample SlabSource::sample_one(const Ray& ray) const {
  glm::dvec3 d;
  if (!finite_point(ray.origin) || !SlabGeometry::unit_ray_direction(ray.direction, &d)) return RaySample{};
  return sample_from(ray.origin, nullptr, d);
}

void SlabSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  const size_t n = std::min(rays.size(), out.size());
  std::vector<SlabGeometry::OriginTerms> terms(geometry_.size());
  glm::dvec3 origin(0.0);
  bool have_terms = false;
  for (size_t i = 0; i < n; ++i) {
    const Ray& r = rays[i];
    glm::dvec3 d;
    if (!finite_point(r.origin) || !SlabGeometry::unit_ray_direction(r.direction, &d)) {
      out[i] = RaySample{};
      continue;
    }
    // Bitwise: an origin of -0.0 must not reuse the terms of +0.0.
    if (!have_terms || std::memcmp(&origin, &r.origin, sizeof origin) != 0) {
      origin = r.origin;
      for (size_t s = 0; s < geometry_.size(); ++s) terms[s] = geometry_[s].origin_terms(origin);
      have_terms = true;
    }
    out[i] = sample_from(origin, terms.data(), d);
  }
}

namespace {
class SlabDirections final : public DirectionSet {
 public:
  using DirectionSet::DirectionSet;
  const SlabSource* owner = nullptr;
  std::vector<uint8_t> ok;                           // unit_ray_direction succeeded
  std::vector<glm::dvec3> unit;                      // per direction
  std::vector<SlabGeometry::DirectionTerms> terms;   // per direction x slab
  std::vector<uint32_t> order;                       // per direction: slabs, most aligned first
  // Per direction, for intersect_from's first test (a finite st plane behind the origin,
  // told by the signs of numerator and denominator): bit s set where slab s has a finite st
  // quad and |denominator| > 1e-12, in den_negative where the denominator is < 0, else in
  // den_positive. Empty beyond 64 slabs.
  std::vector<uint64_t> den_negative, den_positive;
};

// Beyond this many (direction, slab) pairs the set keeps only the directions (memory).
constexpr size_t kMaxDirectionTerms = size_t(1) << 21;
}  // namespace

std::unique_ptr<const DirectionSet> SlabSource::prepare_directions(std::span<const glm::dvec3> directions) const {
  const size_t slabs = geometry_.size();
  std::vector<glm::dvec3> copy(directions.begin(), directions.end());
  if (directions.size() > kMaxDirectionTerms / slabs) return std::make_unique<DirectionSet>(std::move(copy));
  auto set = std::make_unique<SlabDirections>(std::move(copy));
  set->owner = this;
  const size_t n = directions.size();
  set->ok.assign(n, 0);
  set->unit.assign(n, glm::dvec3(0.0));
  set->terms.resize(n * slabs);
  set->order.resize(n * slabs);
  for (size_t i = 0; i < n; ++i) {
    set->ok[i] = SlabGeometry::unit_ray_direction(directions[i], &set->unit[i]);
    if (!set->ok[i]) continue;
    SlabGeometry::DirectionTerms* t = &set->terms[i * slabs];
    uint32_t* order = &set->order[i * slabs];
    for (size_t s = 0; s < slabs; ++s) {
      t[s] = geometry_[s].direction_terms(set->unit[i]);
      order[s] = uint32_t(s);
    }
    // blend_slabs keeps the first slab of the largest alignment: stable, descending.
    std::stable_sort(order, order + slabs, [t](uint32_t a, uint32_t b) { return t[a].alignment > t[b].alignment; });
  }
  if (slabs <= 64) {
    set->den_negative.assign(n, 0);
    set->den_positive.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
      if (!set->ok[i]) continue;
      for (size_t s = 0; s < slabs; ++s) {
        const double denom = set->terms[i * slabs + s].st;
        if (geometry_[s].st().at_infinity() || !(std::fabs(denom) > 1e-12)) continue;
        (denom < 0 ? set->den_negative[i] : set->den_positive[i]) |= uint64_t(1) << s;
      }
    }
  }
  return set;
}

void SlabSource::sample_directions(const glm::dvec3& origin, const DirectionSet& base, std::span<RaySample> out) const {
  const auto* set = dynamic_cast<const SlabDirections*>(&base);
  if (!set || set->owner != this) return RadianceSource::sample_directions(origin, base, out);
  const size_t n = std::min(set->directions().size(), out.size()), slabs = geometry_.size();
  if (!finite_point(origin)) {
    std::fill(out.begin(), out.begin() + ptrdiff_t(n), RaySample{});
    return;
  }
  std::vector<SlabGeometry::OriginTerms> terms(slabs);
  for (size_t s = 0; s < slabs; ++s) terms[s] = geometry_[s].origin_terms(origin);
  // The slabs whose finite st plane lies behind the origin for a direction, as intersect_from
  // rejects them first: numerator and denominator of opposite signs, |numerator| > 1e-290,
  // |denominator| > 1e-12. Those slabs go untested (a test that only rejects).
  uint64_t num_negative = 0, num_positive = 0;
  const bool masks = !set->den_negative.empty();
  for (size_t s = 0; masks && s < slabs; ++s) {
    const double num = terms[s].st;
    if (geometry_[s].st().at_infinity() || num == 0 || !(std::fabs(num) > 1e-290)) continue;
    (num < 0 ? num_negative : num_positive) |= uint64_t(1) << s;
  }
  for (size_t i = 0; i < n; ++i) {
    if (!set->ok[i]) {
      out[i] = RaySample{};
      continue;
    }
    const glm::dvec3& d = set->unit[i];
    const SlabGeometry::DirectionTerms* t = &set->terms[i * slabs];
    const uint64_t behind =
        masks ? (num_negative & set->den_positive[i]) | (num_positive & set->den_negative[i]) : 0;
    if (options_.blend == SlabBlend::kMostAligned) {
      out[i] = RaySample{};
      const uint32_t* order = &set->order[i * slabs];
      for (size_t k = 0; k < slabs; ++k) {
        const size_t s = order[k];
        if (behind >> s & 1) continue;
        SlabHit hit;
        if (geometry_[s].intersect_from(origin, terms[s], d, t[s], &hit, options_.tolerance)) {
          out[i] = fetch(s, hit);
          break;
        }
      }
      continue;
    }
    out[i] = blend_slabs(
        slabs, options_.blend,
        [&](size_t s, SlabHit* hit) {
          return !(behind >> s & 1) && geometry_[s].intersect_from(origin, terms[s], d, t[s], hit, options_.tolerance);
        },
        [&](size_t s, const SlabHit& hit) { return fetch(s, hit); });
  }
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
