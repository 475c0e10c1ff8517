#include "scene/detail/models.h"

#include <numeric>

namespace slf::scene_detail {

// ---------------------------------------------------------------- analytic ellipsoids
EllipsoidModel::EllipsoidModel(const std::vector<Ellipsoid>& ellipsoids, TransferFunction tf)
    : tf_(std::move(tf)) {
  lo_ = glm::dvec3(std::numeric_limits<double>::infinity());
  hi_ = -lo_;
  for (const Ellipsoid& e : ellipsoids) {
    const double a = glm::radians(e.angle_deg), c = std::cos(a), s = std::sin(a);
    // Columns: the ellipsoid's axes in world coordinates.
    const glm::dmat3 rot(glm::dvec3(c, s, 0.0), glm::dvec3(-s, c, 0.0), glm::dvec3(0.0, 0.0, 1.0));
    const glm::dmat3 scale_inv(glm::dvec3(1.0 / e.semi_axes.x, 0, 0), glm::dvec3(0, 1.0 / e.semi_axes.y, 0),
                               glm::dvec3(0, 0, 1.0 / e.semi_axes.z));
    shapes_.push_back({e.centre, scale_inv * glm::transpose(rot), e.value});
    // Exact box of the rotated ellipsoid: half extent k = |row k of rot * diag(axes)|.
    for (int k = 0; k < 3; ++k) {
      double h2 = 0.0;
      for (int j = 0; j < 3; ++j) h2 += std::pow(rot[j][k] * e.semi_axes[j], 2);
      lo_[k] = std::min(lo_[k], e.centre[k] - std::sqrt(h2));
      hi_[k] = std::max(hi_[k], e.centre[k] + std::sqrt(h2));
    }
  }
  if (ellipsoids.empty()) lo_ = hi_ = glm::dvec3(0.0);
}

// ---------------------------------------------------------------- sampled volumes
VoxelGrid raw_grid_frame(const RawVoxelLayout& layout) {
  VoxelGrid g;
  g.nx = layout.dims[0];
  g.ny = layout.dims[1];
  g.nz = layout.dims[2];
  const glm::dvec3 extent = layout.spacing * glm::dvec3(g.nx - 1, g.ny - 1, g.nz - 1);
  const double scale = layout.fit > 0.0 ? layout.fit / (0.5 * std::max({extent.x, extent.y, extent.z})) : 1.0;
  g.spacing = layout.spacing * scale;
  g.origin = -0.5 * extent * scale;
  return g;
}

VoxelGrid decode_raw_voxels(const uint8_t* p, const RawVoxelLayout& layout) {
  VoxelGrid g = raw_grid_frame(layout);
  g.values.resize(size_t(g.nx) * size_t(g.ny) * size_t(g.nz));
  for (size_t i = 0; i < g.values.size(); ++i) {
    if (layout.bits == 8) {
      g.values[i] = layout.is_signed ? float(int8_t(p[i])) : float(p[i]);
    } else {
      const uint16_t u = layout.big_endian ? uint16_t((p[2 * i] << 8) | p[2 * i + 1])
                                           : uint16_t(p[2 * i] | (p[2 * i + 1] << 8));
      g.values[i] = layout.is_signed ? float(int16_t(u)) : float(u);
    }
  }
  return g;
}

VoxelModel::VoxelModel(VoxelGrid grid, TransferFunction tf, double step, bool skipping)
    : g_(std::move(grid)), tf_(std::move(tf)), skipping_(skipping) {
  dt_ = step * std::min({g_.spacing.x, g_.spacing.y, g_.spacing.z});
  lo_ = g_.origin;
  hi_ = g_.origin + g_.spacing * glm::dvec3(g_.nx - 1, g_.ny - 1, g_.nz - 1);
  bx_ = (g_.nx - 2) / kBlock + 1;
  by_ = (g_.ny - 2) / kBlock + 1;
  bz_ = (g_.nz - 2) / kBlock + 1;
  block_empty_.assign(size_t(bx_) * by_ * bz_, 0);
  // Block (i, j, k) holds the cells [8i, 8i + 8) per axis, so the voxels 8i .. 8i + 8:
  // every trilinear sample inside it lies within those voxels' min and max.
  for (int k = 0; k < bz_; ++k)
    for (int j = 0; j < by_; ++j)
      for (int i = 0; i < bx_; ++i) {
        float mn = std::numeric_limits<float>::infinity(), mx = -mn;
        for (int z = k * kBlock; z <= std::min(g_.nz - 1, (k + 1) * kBlock); ++z)
          for (int y = j * kBlock; y <= std::min(g_.ny - 1, (j + 1) * kBlock); ++y)
            for (int x = i * kBlock; x <= std::min(g_.nx - 1, (i + 1) * kBlock); ++x) {
              const float v = g_.values[(size_t(z) * g_.ny + y) * g_.nx + x];
              mn = std::min(mn, v);
              mx = std::max(mx, v);
            }
        block_empty_[(size_t(k) * by_ + j) * bx_ + i] = tf_.max_sigma(mn, mx) == 0.0;
      }
}

size_t VoxelModel::empty_blocks() const {
  return size_t(std::count(block_empty_.begin(), block_empty_.end(), uint8_t(1)));
}

double VoxelModel::sample(const glm::dvec3& v) const {
  const double x = std::clamp(v.x, 0.0, double(g_.nx - 1));
  const double y = std::clamp(v.y, 0.0, double(g_.ny - 1));
  const double z = std::clamp(v.z, 0.0, double(g_.nz - 1));
  const int i = std::min(int(x), g_.nx - 2), j = std::min(int(y), g_.ny - 2), k = std::min(int(z), g_.nz - 2);
  const double fx = x - i, fy = y - j, fz = z - k;
  const size_t sx = 1, sy = size_t(g_.nx), sz = size_t(g_.nx) * g_.ny;
  const float* p = &g_.values[size_t(k) * sz + size_t(j) * sy + size_t(i)];
  const double c00 = p[0] + (p[sx] - p[0]) * fx;
  const double c10 = p[sy] + (p[sy + sx] - p[sy]) * fx;
  const double c01 = p[sz] + (p[sz + sx] - p[sz]) * fx;
  const double c11 = p[sz + sy] + (p[sz + sy + sx] - p[sz + sy]) * fx;
  const double c0 = c00 + (c10 - c00) * fy, c1 = c01 + (c11 - c01) * fy;
  return c0 + (c1 - c0) * fz;
}

glm::dvec3 VoxelModel::gradient(const glm::dvec3& v) const {
  const glm::dvec3 g(sample(v + glm::dvec3(1, 0, 0)) - sample(v - glm::dvec3(1, 0, 0)),
                     sample(v + glm::dvec3(0, 1, 0)) - sample(v - glm::dvec3(0, 1, 0)),
                     sample(v + glm::dvec3(0, 0, 1)) - sample(v - glm::dvec3(0, 0, 1)));
  return 0.5 * g / g_.spacing;
}

bool VoxelModel::in_empty_block(const glm::dvec3& vo, const glm::dvec3& vd, const glm::dvec3& v,
                                double& exit_t) const {
  const int i = std::clamp(int(std::floor(v.x / kBlock)), 0, bx_ - 1);
  const int j = std::clamp(int(std::floor(v.y / kBlock)), 0, by_ - 1);
  const int k = std::clamp(int(std::floor(v.z / kBlock)), 0, bz_ - 1);
  if (!block_empty_[(size_t(k) * by_ + j) * bx_ + i]) return false;
  double t0, t1;
  const glm::dvec3 lo(i * kBlock, j * kBlock, k * kBlock);
  if (!ray_box(vo, safe_inverse(vd), lo, lo + double(kBlock), t0, t1)) return false;
  exit_t = t1;
  return std::isfinite(t1);
}

// ---------------------------------------------------------------- triangle meshes
MeshModel::MeshModel(std::vector<MeshPart> parts) : parts_(std::move(parts)) {
  for (uint32_t p = 0; p < parts_.size(); ++p)
    for (uint32_t t = 0; t < parts_[p].triangles.size(); ++t) tris_.push_back({p, t});
  if (tris_.empty()) return;
  std::vector<glm::dvec3> centroids(tris_.size());
  for (size_t i = 0; i < tris_.size(); ++i) {
    const MeshPart& m = parts_[tris_[i].part];
    const auto& t = m.triangles[tris_[i].index];
    centroids[i] = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
  }
  nodes_.reserve(2 * tris_.size());
  build(0, uint32_t(tris_.size()), centroids);
  lo_ = nodes_[0].lo;
  hi_ = nodes_[0].hi;
  const double extent = glm::length(hi_ - lo_);
  offset_ = std::max(1e-9, extent * 1e-7);
  // Pad the root box a little so rays grazing the bounds still count as covered.
  lo_ -= offset_;
  hi_ += offset_;
}

uint32_t MeshModel::build(uint32_t begin, uint32_t end, std::vector<glm::dvec3>& centroids) {
  const uint32_t id = uint32_t(nodes_.size());
  nodes_.push_back({});
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo), clo = lo, chi = hi;
  for (uint32_t i = begin; i < end; ++i) {
    const MeshPart& m = parts_[tris_[i].part];
    for (uint32_t v : m.triangles[tris_[i].index]) {
      lo = glm::min(lo, m.positions[v]);
      hi = glm::max(hi, m.positions[v]);
    }
    clo = glm::min(clo, centroids[i]);
    chi = glm::max(chi, centroids[i]);
  }
  nodes_[id].lo = lo;
  nodes_[id].hi = hi;
  const glm::dvec3 ext = chi - clo;
  const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  if (end - begin <= 4 || !(ext[axis] > 0.0)) {
    nodes_[id].first = begin;
    nodes_[id].count = end - begin;
    return id;
  }
  // Median split; ties broken by triangle order so the tree is deterministic.
  const uint32_t mid = begin + (end - begin) / 2;
  std::vector<uint32_t> idx(end - begin);
  std::iota(idx.begin(), idx.end(), begin);
  std::nth_element(idx.begin(), idx.begin() + (mid - begin), idx.end(), [&](uint32_t a, uint32_t b) {
    return centroids[a][axis] < centroids[b][axis] ||
           (centroids[a][axis] == centroids[b][axis] && a < b);
  });
  std::vector<Tri> t2(idx.size());
  std::vector<glm::dvec3> c2(idx.size());
  for (size_t i = 0; i < idx.size(); ++i) {
    t2[i] = tris_[idx[i]];
    c2[i] = centroids[idx[i]];
  }
  std::copy(t2.begin(), t2.end(), tris_.begin() + begin);
  std::copy(c2.begin(), c2.end(), centroids.begin() + begin);
  build(begin, mid, centroids);
  const uint32_t right = build(mid, end, centroids);
  nodes_[id].first = right;
  return id;
}

bool MeshModel::closest(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max,
                        uint32_t skip, Hit& hit) const {
  if (nodes_.empty()) return false;
  const glm::dvec3 inv = safe_inverse(d);
  uint32_t stack[128];
  int sp = 0;
  stack[sp++] = 0;
  bool found = false;
  double best = t_max;
  while (sp > 0) {
    const Node& n = nodes_[stack[--sp]];
    double b0, b1;
    if (!ray_box(o, inv, n.lo, n.hi, b0, b1) && !(b0 == b1)) continue;
    if (b0 > best || b1 < t_min) continue;
    if (n.count == 0) {
      const uint32_t self = uint32_t(&n - nodes_.data());
      if (sp + 2 > 128) continue;  // cannot happen for a median-split tree of < 2^60 triangles
      stack[sp++] = n.first;
      stack[sp++] = self + 1;
      continue;
    }
    for (uint32_t i = n.first; i < n.first + n.count; ++i) {
      if (i == skip) continue;
      const MeshPart& m = parts_[tris_[i].part];
      const auto& t = m.triangles[tris_[i].index];
      const glm::dvec3 &p0 = m.positions[t[0]], &p1 = m.positions[t[1]], &p2 = m.positions[t[2]];
      // Moller-Trumbore.
      const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0, pv = glm::cross(d, e2);
      const double det = glm::dot(e1, pv);
      if (!(std::abs(det) > 1e-300)) continue;
      const double inv_det = 1.0 / det;
      const glm::dvec3 tv = o - p0;
      const double u = glm::dot(tv, pv) * inv_det;
      if (u < 0.0 || u > 1.0) continue;
      const glm::dvec3 qv = glm::cross(tv, e1);
      const double v = glm::dot(d, qv) * inv_det;
      if (v < 0.0 || u + v > 1.0) continue;
      const double th = glm::dot(e2, qv) * inv_det;
      if (!(th > t_min) || !(th < best)) continue;
      best = th;
      hit = {th, u, v, i};
      found = true;
    }
  }
  return found;
}

void MeshModel::surface(const Hit& h, const Ray& r, Segment& s, float& opacity) const {
  const MeshPart& m = parts_[tris_[h.tri].part];
  const auto& t = m.triangles[tris_[h.tri].index];
  const double w0 = 1.0 - h.u - h.v, w1 = h.u, w2 = h.v;
  s.position = r.origin + r.direction * h.t;
  const glm::dvec3 face = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
  const glm::dvec3 face_n = facing(face, r.direction);
  s.normal = m.normals.empty()
                 ? face_n
                 : facing(m.normals[t[0]] * w0 + m.normals[t[1]] * w1 + m.normals[t[2]] * w2, r.direction);
  s.shadow_origin = s.position + face_n * offset_;
  s.material = &m.material;
  glm::vec4 c(m.material.colour, m.material.opacity);
  if (m.texture.width > 0 && !m.texcoords.empty()) {
    const glm::dvec2 uv = m.texcoords[t[0]] * w0 + m.texcoords[t[1]] * w1 + m.texcoords[t[2]] * w2;
    // Repeat wrap, v = 0 at the image's bottom (OBJ/PLY convention), bilinear.
    const Image& im = m.texture;
    const double fx = (uv.x - std::floor(uv.x)) * im.width - 0.5;
    const double fy = (1.0 - (uv.y - std::floor(uv.y))) * im.height - 0.5;
    const int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
    const float ax = float(fx - x0), ay = float(fy - y0);
    auto texel = [&](int x, int y) {
      x = ((x % im.width) + im.width) % im.width;
      y = std::clamp(y, 0, im.height - 1);
      glm::vec4 v(1.0f);
      if (im.channels >= 3) {
        v = {im.at(x, y, 0), im.at(x, y, 1), im.at(x, y, 2), im.channels == 4 ? im.at(x, y, 3) : 1.0f};
      } else {
        v = {im.at(x, y, 0), im.at(x, y, 0), im.at(x, y, 0), im.channels == 2 ? im.at(x, y, 1) : 1.0f};
      }
      return v;
    };
    const glm::vec4 tex = glm::mix(glm::mix(texel(x0, y0), texel(x0 + 1, y0), ax),
                                   glm::mix(texel(x0, y0 + 1), texel(x0 + 1, y0 + 1), ax), ay);
    c = glm::vec4(glm::vec3(tex), tex.a * m.material.opacity);
  } else if (!m.colours.empty()) {
    const glm::vec4 vc = m.colours[t[0]] * float(w0) + m.colours[t[1]] * float(w1) + m.colours[t[2]] * float(w2);
    c = glm::vec4(glm::vec3(vc), vc.a * m.material.opacity);
  }
  s.colour = glm::clamp(glm::vec3(c), 0.0f, 1.0f);
  opacity = std::clamp(c.a, 0.0f, 1.0f);
}

}  // namespace slf::scene_detail
