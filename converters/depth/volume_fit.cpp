#include "converters/depth/volume_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "format/core/parallel.h"
#include "format/core/random.h"

namespace slf {

namespace {

// Samples every half voxel: the trilinear field changes at voxel scale.
constexpr double kStepVoxels = 0.5;
// Compositing stops where less light than this still comes through.
constexpr float kOpaque = 1e-4f;
// Optimiser lanes: a step's rays are split into this many fixed parts, each with its own
// gradient, summed in lane order, so the result never depends on the thread count.
constexpr int kLanes = 4;
constexpr int kMaxResolution = 128;
// The default grid's cap. Finer grids are under-determined by the cameras' parallax and fit
// their images with noise a novel view shows (measured at full size, 128 px cubes, level 6/4:
// CT head from 8 x 8 cameras 32 / 40 / 48 / 64 / 91 / 128 voxels 32.07 / 32.06 / 32.06 /
// 31.90 / 31.60 / 31.23 dB; from 4 x 4 24 / 32 / 48 / 94: 31.45 / 31.72 / 31.72 / 31.04 dB;
// phantom from 8 x 8 32 / 48 / 104: 32.48 / 32.51 / 32.17 dB), and cost more.
constexpr int kMaxDefaultResolution = 48;
constexpr int kValues = EmissionVolume::kValues;

struct Grid {
  const float* v;
  const uint8_t* live;  // per cell (its base voxel): some corner active
  int nx, ny, nz;
  size_t sy, sz;
  glm::dvec3 lo;
  double inv_voxel;
};

// Trilinear taps along the chord [t0, t1] at t = (k + 0.5) * step, front to back, until
// the volume is opaque; returns the transmittance after the last.
template <class F>
float march(const Grid& g, const glm::dvec3& o, const glm::dvec3& d, double t0, double t1, double step, F&& visit) {
  const double k0 = std::ceil(t0 / step - 0.5), k1 = std::floor(t1 / step - 0.5);
  float through = 1.0f;
  const float s = float(kStepVoxels);
  const float dx = float(d.x), dy = float(d.y), dz = float(d.z);
  for (double k = k0; k <= k1; k += 1.0) {
    const glm::dvec3 p = (o + ((k + 0.5) * step) * d - g.lo) * g.inv_voxel - 0.5;
    const double px = std::clamp(p.x, 0.0, double(g.nx - 1)), py = std::clamp(p.y, 0.0, double(g.ny - 1)),
                 pz = std::clamp(p.z, 0.0, double(g.nz - 1));
    const int i = std::min(int(px), g.nx - 2), j = std::min(int(py), g.ny - 2), l = std::min(int(pz), g.nz - 2);
    VolumeTap t;
    t.base = size_t(l) * g.sz + size_t(j) * g.sy + size_t(i);
    if (!g.live[t.base]) continue;  // nothing there, and nothing to learn
    t.fx = float(px - i);
    t.fy = float(py - j);
    t.fz = float(pz - l);
    float acc[kValues] = {};
    const size_t corner[8] = {0, 1, g.sy, g.sy + 1, g.sz, g.sz + 1, g.sz + g.sy, g.sz + g.sy + 1};
    const float wx[2] = {1 - t.fx, t.fx}, wy[2] = {1 - t.fy, t.fy}, wz[2] = {1 - t.fz, t.fz};
    for (int c = 0; c < 8; ++c) {
      const float w = wx[c & 1] * wy[(c >> 1) & 1] * wz[c >> 2];
      const float* q = g.v + kValues * (t.base + corner[c]);
      for (int k2 = 0; k2 < kValues; ++k2) acc[k2] += w * q[k2];
    }
    constexpr int kG = EmissionVolume::kGain;
    t.gain = std::max(0.0f, 1.0f + dx * acc[kG] + dy * acc[kG + 1] + dz * acc[kG + 2]);
    for (int k2 = 0; k2 < 3; ++k2) {
      t.base_colour[k2] = acc[k2];
      t.c[k2] = std::min(acc[k2] * t.gain, 1.0f);
    }
    t.tau = acc[EmissionVolume::kTau];
    t.alpha = t.tau > 0.0f ? 1.0f - std::exp(-t.tau * s) : 0.0f;
    t.through = through;
    visit(t);
    through *= 1.0f - t.alpha;
    if (through < kOpaque) break;
  }
  return through;
}

Grid grid_of(const EmissionVolume& v) {
  const auto& n = v.size();
  return Grid{v.values().data(), v.live().data(), n[0], n[1], n[2], size_t(n[0]), size_t(n[0]) * n[1], v.lo(), 1.0 / v.voxel()};
}

// A source ray: camera and pixel; its colour and geometry are recomputed when used.
struct Observation {
  uint32_t camera;
  uint32_t pixel;
};

struct ObservedRay {
  glm::dvec3 origin, direction;
  float rgba[4];
};

ObservedRay observe(const CameraRig& rig, const Observation& ob) {
  const SourceCamera& c = rig.cameras()[ob.camera];
  const LightSlab& slab = rig.source().pack().slabs[size_t(c.slab)];
  const SlabDescription& d = slab.description();
  const SlabGeometry& g = rig.source().geometry()[size_t(c.slab)];
  const int s = int(ob.pixel % uint32_t(d.ns)), t = int(ob.pixel / uint32_t(d.ns));
  ObservedRay r;
  const Ray ray = g.ray(g.uv_position(c.u, d.nu), g.uv_position(c.v, d.nv), g.st_coordinate(s, d.ns),
                        g.st_coordinate(t, d.nt));
  r.origin = ray.origin;
  const double len = glm::length(ray.direction);
  r.direction = len > 0 ? ray.direction / len : glm::dvec3(0, 0, 1);
  rig.fetch(c, s, t, r.rgba);
  return r;
}

}  // namespace

EmissionVolume::EmissionVolume(const glm::dvec3& lo, double voxel, std::array<int, 3> size)
    : lo_(lo), voxel_(voxel), n_(size) {
  const size_t count = size_t(n_[0]) * n_[1] * n_[2];
  values_.assign(kValues * count, 0.0f);
  active_.assign(count, 0);
}

void EmissionVolume::set_active_box() {
  glm::ivec3 a(n_[0], n_[1], n_[2]), b(-1);
  for (int z = 0; z < n_[2]; ++z)
    for (int y = 0; y < n_[1]; ++y)
      for (int x = 0; x < n_[0]; ++x)
        if (active_[offset(x, y, z)]) {
          a = glm::min(a, glm::ivec3(x, y, z));
          b = glm::max(b, glm::ivec3(x, y, z));
        }
  has_box_ = b.x >= 0;
  live_.assign(active_.size(), 0);
  for (int z = 0; z + 1 < n_[2]; ++z)
    for (int y = 0; y + 1 < n_[1]; ++y)
      for (int x = 0; x + 1 < n_[0]; ++x) {
        uint8_t any = 0;
        for (int c = 0; c < 8; ++c) any |= active_[offset(x + (c & 1), y + ((c >> 1) & 1), z + (c >> 2))];
        live_[offset(x, y, z)] = any;
      }
  if (!has_box_) return;
  // A voxel's value reaches one voxel either side of its centre.
  box_lo_ = lo_ + voxel_ * (glm::dvec3(a) - 0.5);
  box_hi_ = lo_ + voxel_ * (glm::dvec3(b) + 1.5);
}

bool EmissionVolume::chord(const glm::dvec3& origin, const glm::dvec3& direction, double* t0, double* t1,
                           bool whole_line) const {
  if (!has_box_) return false;
  // A non-finite origin would march NaN positions into the grid's indices.
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]) || !std::isfinite(direction[a])) return false;
  double inv[3];
  ray_inverse(direction, inv);
  *t0 = whole_line ? -std::numeric_limits<double>::infinity() : 0.0;
  *t1 = std::numeric_limits<double>::infinity();
  return clip_to_box(origin, inv, box_lo_, box_hi_, t0, t1) && std::isfinite(*t0) && std::isfinite(*t1);
}

void EmissionVolume::composite(const glm::dvec3& origin, const glm::dvec3& direction, double t0, double t1,
                               float rgba[4]) const {
  float c[3] = {0, 0, 0};
  const float through = march(grid_of(*this), origin, direction, t0, t1, kStepVoxels * voxel_, [&](const VolumeTap& t) {
    const float w = t.through * t.alpha;
    for (int k = 0; k < 3; ++k) c[k] += w * t.c[k];
  });
  rgba[0] = c[0];
  rgba[1] = c[1];
  rgba[2] = c[2];
  rgba[3] = 1.0f - through;
}

double EmissionVolume::add_gradient(const glm::dvec3& origin, const glm::dvec3& direction, double t0, double t1,
                                   const float target[4], const VolumeBackground& background, float* grad,
                                   std::vector<VolumeTap>* scratch) const {
  const Grid g = grid_of(*this);
  const float bg[3] = {background.alpha ? 0.0f : background.colour[0], background.alpha ? 0.0f : background.colour[1],
                       background.alpha ? 0.0f : background.colour[2]};
  scratch->clear();
  float col[3] = {0, 0, 0};
  const float through = march(g, origin, direction, t0, t1, kStepVoxels * voxel_, [&](const VolumeTap& t) {
    scratch->push_back(t);
    const float w = t.through * t.alpha;
    for (int k = 0; k < 3; ++k) col[k] += w * t.c[k];
  });
  // d loss / d colour and / d opacity of the ray.
  double sq = 0;
  float gc[3], ga = 0;
  for (int k = 0; k < 3; ++k) {
    const float diff = col[k] + through * bg[k] - target[k];
    sq += double(diff) * diff;
    gc[k] = 2.0f * diff;
  }
  if (background.alpha) {
    const float diff = (1.0f - through) - target[3];
    sq += double(diff) * diff;
    ga = 2.0f * diff;
  }
  // Back to front: `rest` is what the samples behind this one (and the background) add. With
  // alpha = 1 - exp(-tau s), d colour / d tau = s (T_next c - rest), d opacity / d tau = s T_end.
  const float s = float(kStepVoxels);
  float rest[3] = {through * bg[0], through * bg[1], through * bg[2]};
  const float d[3] = {float(direction.x), float(direction.y), float(direction.z)};
  const size_t corner[8] = {0, 1, g.sy, g.sy + 1, g.sz, g.sz + 1, g.sz + g.sy, g.sz + g.sy + 1};
  for (size_t ti = scratch->size(); ti-- > 0;) {
    const VolumeTap& t = (*scratch)[ti];
    const float w = t.through * t.alpha;
    const float next = t.through * (1.0f - t.alpha);
    // d loss / d (base colour * gain) per channel, zero where march() clamped it at 1.
    float dc[3], dtau = 0;
    for (int k = 0; k < 3; ++k) dc[k] = t.c[k] < 1.0f ? w * gc[k] : 0.0f;
    if (t.tau > 0.0f) {  // alpha is 0 for tau <= 0: no slope there
      float dot = 0;
      for (int k = 0; k < 3; ++k) dot += gc[k] * (next * t.c[k] - rest[k]);
      dtau = s * (dot + ga * through);
    }
    for (int k = 0; k < 3; ++k) rest[k] += w * t.c[k];
    // d loss / d gain, zero where the gain is clamped at 0.
    const float dgain =
        t.gain > 0.0f ? dc[0] * t.base_colour[0] + dc[1] * t.base_colour[1] + dc[2] * t.base_colour[2] : 0.0f;
    const float wx[2] = {1 - t.fx, t.fx}, wy[2] = {1 - t.fy, t.fy}, wz[2] = {1 - t.fz, t.fz};
    for (int c = 0; c < 8; ++c) {
      const size_t v = t.base + corner[c];
      if (!active_[v]) continue;
      const float wc = wx[c & 1] * wy[(c >> 1) & 1] * wz[c >> 2];
      float* q = grad + kValues * v;
      q[0] += wc * dc[0] * t.gain;
      q[1] += wc * dc[1] * t.gain;
      q[2] += wc * dc[2] * t.gain;
      q[EmissionVolume::kTau] += wc * dtau;
      for (int a = 0; a < 3; ++a) q[EmissionVolume::kGain + a] += wc * dgain * d[a];
    }
  }
  return sq;
}

StatusOr<EmissionVolume> fit_emission_volume(const CameraRig& rig, const VoxelGrid& hull,
                                             const VolumeBackground& background, const VolumeFitOptions& o,
                                             VolumeFitStats* stats) {
  if (hull.empty() || hull.occupied_count() == 0) return InvalidArgument("volume fit: the hull is empty");
  const auto& hn = hull.size();
  const double side = hull.voxel() * std::max({hn[0], hn[1], hn[2]});
  int res = o.resolution;
  if (res <= 0) {
    double pixel = std::numeric_limits<double>::infinity();
    for (size_t s = 0; s < rig.source().pack().slabs.size(); ++s) pixel = std::min(pixel, rig.pixel_size(int(s)));
    res = std::isfinite(pixel) && pixel > 0 ? std::min(int(std::lround(1.25 * side / pixel)), kMaxDefaultResolution)
                                             : kMaxDefaultResolution;
  }
  res = std::clamp(res, 8, kMaxResolution);
  const double voxel = side / res;
  std::array<int, 3> n;
  for (int k = 0; k < 3; ++k) n[size_t(k)] = std::max(2, int(std::ceil(hull.voxel() * hn[size_t(k)] / voxel)));
  EmissionVolume vol(hull.lo(), voxel, n);

  // Active: within four voxels of the hull (a translucent edge falls below the silhouette
  // threshold, so the hull is too tight there; measured on the CT head from 8 x 8 cameras,
  // 1 to 8 voxels: 30.56, 30.67, 30.72, 30.83, -, 30.75, -, 30.72 dB).
  constexpr int kDilate = 4;
  auto& active = vol.active();
  for (int z = 0; z < hn[2]; ++z)
    for (int y = 0; y < hn[1]; ++y)
      for (int x = 0; x < hn[0]; ++x) {
        if (!hull.at(x, y, z)) continue;
        const glm::dvec3 p = (hull.centre(x, y, z) - vol.lo()) / voxel - 0.5;
        const glm::ivec3 c(int(std::floor(p.x)), int(std::floor(p.y)), int(std::floor(p.z)));
        for (int dz = -kDilate; dz <= kDilate + 1; ++dz)
          for (int dy = -kDilate; dy <= kDilate + 1; ++dy)
            for (int dx = -kDilate; dx <= kDilate + 1; ++dx) {
              const int X = c.x + dx, Y = c.y + dy, Z = c.z + dz;
              if (X < 0 || Y < 0 || Z < 0 || X >= n[0] || Y >= n[1] || Z >= n[2]) continue;
              active[vol.offset(X, Y, Z)] = 1;
            }
      }
  vol.set_active_box();
  std::vector<uint32_t> active_list;
  for (size_t i = 0; i < active.size(); ++i)
    if (active[i]) active_list.push_back(uint32_t(i));
  for (uint32_t i : active_list) {
    float* v = &vol.values()[kValues * size_t(i)];
    v[0] = v[1] = v[2] = 0.5f;
    v[EmissionVolume::kTau] = 0.05f;  // and no slopes
  }

  // Every source ray that crosses the volume.
  std::vector<Observation> obs;
  const auto& cams = rig.cameras();
  for (size_t ci = 0; ci < cams.size(); ++ci) {
    const SourceCamera& c = cams[ci];
    const SlabDescription& d = rig.source().pack().slabs[size_t(c.slab)].description();
    const uint32_t pixels = uint32_t(d.ns) * uint32_t(d.nt);
    for (uint32_t p = 0; p < pixels; ++p) {
      const ObservedRay r = observe(rig, {uint32_t(ci), p});
      double t0, t1;
      if (vol.chord(r.origin, r.direction, &t0, &t1)) obs.push_back({uint32_t(ci), p});
    }
  }
  if (obs.empty()) return InvalidArgument("volume fit: no source ray crosses the hull");
  {
    uint64_t seed = 0x5EEDu;
    for (size_t i = obs.size() - 1; i > 0; --i) std::swap(obs[i], obs[size_t(splitmix64(seed) % (i + 1))]);
  }

  const int epochs = o.epochs;
  // Each epoch takes the next `per_epoch` rays of the shuffled list, so a dense source costs
  // what a sparse one does.
  const size_t per_epoch = std::min(obs.size(), size_t(o.max_rays_per_epoch));
  // At least min_steps optimiser steps however few rays there are (smaller batches).
  const size_t batch = std::clamp<size_t>(uint64_t(epochs) * per_epoch / size_t(std::max(1, o.min_steps)), 256,
                                          size_t(std::max(1, o.batch_rays)));
  // Gradients per voxel of the grid (add_gradient's writes stay near its reads), Adam's moments
  // per active voxel.
  const size_t cells = active.size();
  std::vector<float> grad(size_t(kLanes) * kValues * cells, 0.0f);
  std::vector<float> m1(kValues * active_list.size(), 0.0f), m2(kValues * active_list.size(), 0.0f);
  const int threads = resolve_thread_count(o.threads);
  Progress progress("fitting the volume", uint64_t(epochs) * per_epoch, "rays", o.progress);
  double rms_first = 0, rms_last = 0;
  uint64_t adam_t = 0;
  for (int e = 0; e < epochs; ++e) {
    double sq_epoch = 0;
    const size_t first = size_t(e) * per_epoch;
    for (size_t b0 = 0; b0 < per_epoch; b0 += batch) {
      const size_t b1 = std::min(per_epoch, b0 + batch);
      double lane_sq[kLanes] = {0, 0, 0, 0};
      parallel_for(
          0, kLanes,
          [&](int64_t lane) {
            float* gl = &grad[size_t(lane) * kValues * cells];
            const size_t n_rays = b1 - b0;
            const size_t r0 = b0 + n_rays * size_t(lane) / kLanes, r1 = b0 + n_rays * size_t(lane + 1) / kLanes;
            std::vector<VolumeTap> taps;
            double sq = 0;
            for (size_t ri = r0; ri < r1; ++ri) {
              const ObservedRay r = observe(rig, obs[(first + ri) % obs.size()]);
              double t0, t1;
              if (!vol.chord(r.origin, r.direction, &t0, &t1)) continue;
              sq += vol.add_gradient(r.origin, r.direction, t0, t1, r.rgba, background, gl, &taps);
            }
            lane_sq[lane] = sq;
          },
          threads);
      for (double v : lane_sq) sq_epoch += v;
      // Adam, over the active voxels; lanes summed in order.
      ++adam_t;
      // Step sizes fall tenfold over the fit (exponentially), as Plenoxels' do.
      const double progress_share = double(first + b0) / double(uint64_t(epochs) * per_epoch);
      const double decay = std::pow(0.1, progress_share);
      const double b1c = 1.0 - std::pow(0.9, double(adam_t)), b2c = 1.0 - std::pow(0.99, double(adam_t));
      const int64_t chunks = 64;
      parallel_for(
          0, chunks,
          [&](int64_t ch) {
            const size_t a0 = active_list.size() * size_t(ch) / chunks, a1 = active_list.size() * size_t(ch + 1) / chunks;
            for (size_t ai = a0; ai < a1; ++ai) {
              const size_t v = active_list[ai];
              float* val = &vol.values()[kValues * v];
              for (int k = 0; k < kValues; ++k) {
                if (k == EmissionVolume::kPadding) continue;
                float gsum = 0;
                for (int l = 0; l < kLanes; ++l) {
                  float& q = grad[(size_t(l) * cells + v) * kValues + size_t(k)];
                  gsum += q;
                  q = 0.0f;
                }
                float& a = m1[kValues * ai + size_t(k)];
                float& bb = m2[kValues * ai + size_t(k)];
                a = 0.9f * a + 0.1f * gsum;
                bb = 0.99f * bb + 0.01f * gsum * gsum;
                constexpr int kTau = EmissionVolume::kTau;
                const double rate = (k == kTau ? o.density_rate : k < kTau ? o.colour_rate : o.gain_rate) * decay;
                const double upd = rate * (a / b1c) / (std::sqrt(bb / b2c) + 1e-8);
                val[k] = float(val[k] - upd);
                val[k] = k < kTau    ? std::clamp(val[k], 0.0f, 1.0f)
                         : k == kTau ? std::max(val[k], 0.0f)
                                     : std::clamp(val[k], -1.0f, 1.0f);
              }
            }
          },
          threads);
      progress.advance(b1 - b0);
    }
    const double rms = std::sqrt(sq_epoch / double(per_epoch) / (background.alpha ? 4 : 3));
    if (e == 0) rms_first = rms;
    rms_last = rms;
  }
  progress.finish();
  if (stats) {
    stats->resolution = res;
    stats->active_voxels = active_list.size();
    stats->rays = obs.size();
    stats->epochs = epochs;
    stats->rms_first = rms_first;
    stats->rms_last = rms_last;
  }
  return vol;
}

VolumeSource::VolumeSource(EmissionVolume volume, VolumeBackground background,
                           std::shared_ptr<const RadianceSource> fallback, const glm::dvec3& sphere_centre)
    : volume_(std::move(volume)), background_(background), fallback_(std::move(fallback)),
      sphere_centre_(sphere_centre), part_(int(fallback_->part_names().size())) {}

std::vector<std::string> VolumeSource::part_names() const {
  std::vector<std::string> names = fallback_->part_names();
  names.push_back("volume fit");
  return names;
}

void VolumeSource::sample(std::span<const Ray> rays, std::span<RaySample> out) const {
  std::vector<Ray> missed;
  std::vector<size_t> where;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Ray& r = rays[i];
    const double len = glm::length(r.direction);
    double t0, t1;
    const bool looks_in = glm::dot(r.direction, r.origin - sphere_centre_) < 0;
    if (!(len > 0) || !std::isfinite(len) || !volume_.chord(r.origin, r.direction / len, &t0, &t1, looks_in)) {
      missed.push_back(r);
      where.push_back(i);
      continue;
    }
    float rgba[4];
    volume_.composite(r.origin, r.direction / len, t0, t1, rgba);
    RaySample& s = out[i];
    if (background_.alpha) {
      s.r = rgba[0];
      s.g = rgba[1];
      s.b = rgba[2];
      s.a = rgba[3];
    } else {
      const float through = 1.0f - rgba[3];
      s.r = std::clamp(rgba[0] + through * background_.colour[0], 0.0f, 1.0f);
      s.g = std::clamp(rgba[1] + through * background_.colour[1], 0.0f, 1.0f);
      s.b = std::clamp(rgba[2] + through * background_.colour[2], 0.0f, 1.0f);
      s.a = 1.0f;
    }
    s.covered = true;
    s.source = part_;
  }
  if (missed.empty()) return;
  std::vector<RaySample> got(missed.size());
  fallback_->sample(missed, got);
  for (size_t k = 0; k < missed.size(); ++k) out[where[k]] = got[k];
}

}  // namespace slf
