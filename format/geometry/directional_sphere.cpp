// Directional sphere: octant faces, the per-face triangle quadtree and its array layout.
// The scheme, the layout figure and the tie rules are in spec/geometry.md.
#include "format/geometry/directional_sphere.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

#include "format/geometry/direction.h"
#include "format/geometry/octahedral_map.h"

namespace slf {
namespace geometry_detail {
namespace {

int base_of(const glm::dvec3& d) {
  return (d.x >= 0 ? 1 : 0) | (d.y >= 0 ? 0 : 2) | (d.z >= 0 ? 0 : 4);
}

}  // namespace

Cell cell_of_local(int base, int lr, int lc, int level) {
  const int n = 1 << level;
  return {(base & 2) ? n + lr : n - 1 - lr,
          ((base & 1) ? n + lc : n - 1 - lc) + ((base & 4) ? 2 * n : 0)};
}

int local_of_cell(Cell cell, int level, int* lr, int* lc) {
  const int n = 1 << level;
  const int hemi = cell.col >= 2 * n ? 1 : 0;
  const int col = cell.col - hemi * 2 * n;
  const bool bottom = cell.row >= n, right = col >= n;
  *lr = bottom ? cell.row - n : n - 1 - cell.row;
  *lc = right ? col - n : n - 1 - col;
  return (right ? 1 : 0) | (bottom ? 2 : 0) | (hemi ? 4 : 0);
}

FacePoint face_point(const glm::dvec3& direction, DirectionalMap map) {
  // The rescale keeps the component sum from overflowing and denormal inputs from losing bits.
  const glm::dvec3 d = direction_rescaled(direction);
  FacePoint p;
  // The octant comes from the input: the rescale can flush a tiny negative component to -0,
  // which would move the direction into the positive octant.
  p.base = base_of(is_direction(direction) ? direction : d);
  const double ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
  if (map == DirectionalMap::kOctahedral) {
    const double s = ax + ay + az;
    p.a = az / s;
    p.b = ax / s;
    p.c = ay / s;
    return p;
  }
  // Clarberg's map: r = sqrt(1 - |z|) for a unit vector, written as
  // sqrt((x^2 + y^2) / (|d| (|d| + |z|))) so it keeps its precision near the poles.
  const double h2 = ax * ax + ay * ay;
  const double len = std::sqrt(h2 + az * az);
  const double r = std::min(1.0, std::sqrt(h2 / (len * (len + az))));
  const double t = std::clamp(std::atan2(ay, ax) * (2.0 / std::numbers::pi), 0.0, 1.0);
  p.c = r * t;
  p.b = r - p.c;
  p.a = 1.0 - r;
  return p;
}

glm::dvec3 direction_of(const FacePoint& p, DirectionalMap map) {
  const double sx = sign_x(p.base), sy = sign_y(p.base), sz = sign_z(p.base);
  if (map == DirectionalMap::kOctahedral) {
    const double len = std::sqrt(p.a * p.a + p.b * p.b + p.c * p.c);
    return {sx * p.b / len, sy * p.c / len, sz * p.a / len};
  }
  const double r = p.b + p.c;
  const double t = r > 0 ? p.c / r : 0.0;
  const double z = 1.0 - r * r;
  const double sin_theta = r * std::sqrt(std::max(0.0, 2.0 - r * r));
  const double phi = t * (std::numbers::pi / 2);
  return {sx * sin_theta * std::cos(phi), sy * sin_theta * std::sin(phi), sz * z};
}

LatticeCell lattice_cell(double a, double b, double c, int level) {
  const int n = 1 << level;
  const double scale = n;
  // A point on a subdivision line goes where an infinitesimal step along (+2, -1, -1) in
  // (a, b, c) takes it: to the larger a, the smaller b, the smaller c.
  int i = static_cast<int>(std::floor(a * scale));
  int j = static_cast<int>(std::ceil(b * scale)) - 1;
  const int kc = static_cast<int>(std::ceil(c * scale)) - 1;
  i = std::clamp(i, 0, n - 1);
  j = std::clamp(j, 0, n - 1 - i);  // rounding can push a + b past 1
  LatticeCell lc;
  lc.i = i;
  lc.j = j;
  lc.upright = (i + j == n - 1) || kc >= n - 1 - i - j;
  lc.k = (lc.upright ? n - 1 : n - 2) - i - j;
  return lc;
}

Cell array_cell(int base, const LatticeCell& lc, int level) {
  int half = 1 << level;
  int i = lc.i, j = lc.j, k = lc.k;
  bool upright = lc.upright;
  int lr = 0, lcol = 0;
  for (int d = 0; d < level; ++d) {
    half >>= 1;
    int label;
    if (i >= half) {
      label = 0;
      i -= half;
    } else if (j >= half) {
      label = 1;
      j -= half;
    } else if (k >= half) {
      label = 2;
      k -= half;
    } else {
      label = 3;  // centre child: point-reflected, so the lattice flips
      i = half - 1 - i;
      j = half - 1 - j;
      k = half - 1 - k;
      upright = !upright;
    }
    lr = (lr << 1) | (label >> 1);
    lcol = (lcol << 1) | (label & 1);
  }
  return cell_of_local(base, lr, lcol, level);
}

LatticeCell lattice_of(Cell cell, int level, int* base) {
  int lr = 0, lcol = 0;
  *base = local_of_cell(cell, level, &lr, &lcol);
  // Rebuild from the leaf upwards: a leaf is the whole triangle of a size-1 lattice.
  LatticeCell lc;
  int size = 1;
  for (int d = 0; d < level; ++d) {
    const int label = (((lr >> d) & 1) << 1) | ((lcol >> d) & 1);
    switch (label) {
      case 0: lc.i += size; break;
      case 1: lc.j += size; break;
      case 2: lc.k += size; break;
      default:
        lc.i = size - 1 - lc.i;
        lc.j = size - 1 - lc.j;
        lc.k = size - 1 - lc.k;
        lc.upright = !lc.upright;
        break;
    }
    size <<= 1;
  }
  return lc;
}

}  // namespace geometry_detail

namespace gd = geometry_detail;

namespace {

// Lattice corners (in units of 1/n) of a leaf, in an order that is counter-clockwise in the
// (b, c) plane of the face; the face's orientation on the sphere is fixed up by the caller.
std::array<std::array<int, 3>, 3> lattice_corners(const gd::LatticeCell& lc) {
  const int i = lc.i, j = lc.j, k = lc.k;
  if (lc.upright) return {{{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}}};
  return {{{i, j + 1, k + 1}, {i + 1, j, k + 1}, {i + 1, j + 1, k}}};
}

double triple(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  return a.x * (b.y * c.z - b.z * c.y) + a.y * (b.z * c.x - b.x * c.z) +
         a.z * (b.x * c.y - b.y * c.x);
}

}  // namespace

StatusOr<DirectionalSphere> DirectionalSphere::Create(int level, DirectionalMap map) {
  if (level < 0 || level > kMaxDirectionalLevel)
    return InvalidArgument("directional sphere level " + std::to_string(level) +
                           " is outside [0, " + std::to_string(kMaxDirectionalLevel) + "]");
  if (map != DirectionalMap::kOctahedral && map != DirectionalMap::kEqualArea)
    return InvalidArgument("unknown directional map " + std::to_string(int(map)));
  return DirectionalSphere(level, map);
}

StatusOr<Cell> DirectionalSphere::locate(const glm::dvec3& direction) const {
  if (!is_direction(direction)) return InvalidArgument(describe_bad_direction(direction));
  return locate_unchecked(direction);
}

Cell DirectionalSphere::locate_unchecked(const glm::dvec3& direction) const {
  const gd::FacePoint p = gd::face_point(direction, map_);
  return gd::array_cell(p.base, gd::lattice_cell(p.a, p.b, p.c, level_), level_);
}

bool DirectionalSphere::contains(Cell cell) const {
  return cell.row >= 0 && cell.row < height() && cell.col >= 0 && cell.col < width();
}

Cell DirectionalSphere::clamped(Cell cell) const {
  return {std::clamp(cell.row, 0, height() - 1), std::clamp(cell.col, 0, width() - 1)};
}

glm::dvec3 DirectionalSphere::centre(Cell cell) const {
  int base = 0;
  const gd::LatticeCell lc = gd::lattice_of(clamped(cell), level_, &base);
  const double third = 1.0 / 3.0, n = 1 << level_;
  const double off = lc.upright ? third : 2 * third;
  return gd::direction_of({base, (lc.i + off) / n, (lc.j + off) / n, (lc.k + off) / n}, map_);
}

std::array<glm::dvec3, 3> DirectionalSphere::corners(Cell cell) const {
  int base = 0;
  const gd::LatticeCell lc = gd::lattice_of(clamped(cell), level_, &base);
  const double n = 1 << level_;
  std::array<glm::dvec3, 3> out;
  const auto lat = lattice_corners(lc);
  for (int v = 0; v < 3; ++v)
    out[v] = gd::direction_of({base, lat[v][0] / n, lat[v][1] / n, lat[v][2] / n}, map_);
  // The (b, c) -> (x, y) sign flips of the octant mirror the face an odd number of times
  // when sx * sy * sz < 0; the face orientation also flips with the lattice's.
  const bool flip = (gd::sign_x(base) * gd::sign_y(base) * gd::sign_z(base) < 0);
  if (flip) std::swap(out[1], out[2]);
  return out;
}

double DirectionalSphere::solid_angle(Cell cell) const {
  if (map_ == DirectionalMap::kEqualArea)
    return 4 * std::numbers::pi / static_cast<double>(cell_count());  // the map's area property
  // Leaves of the octahedral map are spherical triangles (the image of a straight segment
  // under normalisation is a great-circle arc): Van Oosterom & Strackee's formula.
  const auto v = corners(cell);
  // v0 . (v1 x v2) through the edge vectors: for a small leaf the cross product of the
  // short edges keeps full relative precision where v1 x v2 would cancel.
  const double num = std::fabs(triple(v[0], v[1] - v[0], v[2] - v[0]));
  const double den = 1.0 + glm::dot(v[0], v[1]) + glm::dot(v[1], v[2]) + glm::dot(v[2], v[0]);
  return 2.0 * std::atan2(num, den);
}

DirectionalSphere::LeafCode DirectionalSphere::code(Cell cell) const {
  int lr = 0, lcol = 0;
  LeafCode out;
  out.base = gd::local_of_cell(clamped(cell), level_, &lr, &lcol);
  for (int d = level_ - 1; d >= 0; --d)
    out.path = (out.path << 2) | (((uint32_t(lr) >> d) & 1) << 1) | ((uint32_t(lcol) >> d) & 1);
  return out;
}

Cell DirectionalSphere::cell(LeafCode code) const {
  uint32_t lr = 0, lcol = 0;
  for (int d = level_ - 1; d >= 0; --d) {
    const uint32_t label = (code.path >> (2 * d)) & 3;
    lr = (lr << 1) | (label >> 1);
    lcol = (lcol << 1) | (label & 1);
  }
  return gd::cell_of_local(code.base & 7, int(lr), int(lcol), level_);
}

namespace {

// The leaf at the lattice point (A, B, C) (units of 1/n) of `base`'s face, which may lie across
// one edge of the face: unfolding across the edge x_e = 0 is the reflection
// (x_e, others) -> (-x_e, others + x_e) into the neighbouring face (the one with that axis's
// sign flipped). Used at sample centres only, never on a boundary.
// Base-index bit that flips with the sign of the axis behind face coordinate a, b, c (z, x, y).
constexpr int kAxisBit[3] = {4, 1, 2};

Cell cell_at(int base, std::array<double, 3> p, int level) {
  for (int e = 0; e < 3; ++e) {
    if (p[e] >= 0) continue;
    base ^= kAxisBit[e];
    for (int o = 0; o < 3; ++o)
      if (o != e) p[o] += p[e];
    p[e] = -p[e];
    break;
  }
  const double n = 1 << level;
  return gd::array_cell(base, gd::lattice_cell(p[0] / n, p[1] / n, p[2] / n, level), level);
}

struct WeightedCell {
  Cell cell;
  double weight;
};

CellStencil finish(std::array<WeightedCell, 4> w, int count) {
  double total = 0;
  for (int m = 0; m < count; ++m) {
    w[m].weight = std::isfinite(w[m].weight) ? std::max(0.0, w[m].weight) : 0.0;
    total += w[m].weight;
  }
  CellStencil out;
  if (!(total > 0)) {  // cannot happen for a point inside its cell; keep the contract anyway
    out.cells[0] = w[0].cell;
    out.weights[0] = 1.0f;
    out.count = 1;
    return out;
  }
  float sum = 0;
  for (int m = 0; m < count; ++m) {
    const float wt = static_cast<float>(w[m].weight / total);
    if (wt <= 0) continue;
    // Merge repeated cells so that a caller may treat the entries as a set.
    int slot = 0;
    while (slot < out.count && !(out.cells[slot] == w[m].cell)) ++slot;
    if (slot == out.count) {
      out.cells[slot] = w[m].cell;
      out.weights[slot] = 0;
      ++out.count;
    }
    out.weights[slot] += wt;
    sum += wt;
  }
  // The float rounding goes to the largest weight (at least 1/4), so no weight becomes 0.
  const int largest = int(std::max_element(out.weights.begin(), out.weights.begin() + out.count) - out.weights.begin());
  out.weights[largest] += 1.0f - sum;
  return out;
}

}  // namespace

CellStencil DirectionalSphere::stencil(const glm::dvec3& direction) const {
  const gd::FacePoint fp = gd::face_point(direction, map_);
  const int n = 1 << level_;
  const std::array<double, 3> p = {fp.a * n, fp.b * n, fp.c * n};
  const gd::LatticeCell lc = gd::lattice_cell(fp.a, fp.b, fp.c, level_);
  const auto corner = lattice_corners(lc);
  std::array<double, 3> lambda;
  if (lc.upright) {
    lambda = {p[0] - lc.i, p[1] - lc.j, p[2] - lc.k};
  } else {
    lambda = {lc.i + 1 - p[0], lc.j + 1 - p[1], lc.k + 1 - p[2]};
  }
  // The samples form a honeycomb whose hexagons are centred on the lattice vertices; the
  // point lies in the hexagon of its cell's nearest corner.
  const int m = int(std::max_element(lambda.begin(), lambda.end()) - lambda.begin());
  const std::array<int, 3> v = corner[m];
  const std::array<double, 3> dv = {p[0] - v[0], p[1] - v[1], p[2] - v[2]};
  const auto at = [&](double da, double db, double dc) {
    return cell_at(fp.base, {v[0] + da, v[1] + db, v[2] + dc}, level_);
  };
  constexpr double t1 = 1.0 / 3.0, t2 = 2.0 / 3.0;

  int axis = -1;
  for (int e = 0; e < 3; ++e)
    if (v[e] == n) axis = e;
  if (axis >= 0) {
    // An octahedron vertex: 4 corner cells meet. The point's cell T, its neighbours across
    // the two base edges through the vertex, and the vertex itself carrying their mean with
    // the opposite face's corner cell.
    const int pa = (axis + 1) % 3, qa = (axis + 2) % 3;
    const double dp = std::max(0.0, dv[pa]), dq = std::max(0.0, dv[qa]);
    std::array<double, 3> g{}, g1{}, g2{};
    g[axis] = -t2; g[pa] = t1; g[qa] = t1;
    g1[axis] = -t1; g1[pa] = t2; g1[qa] = -t1;
    g2[axis] = -t1; g2[pa] = -t1; g2[qa] = t2;
    const Cell ct = at(g[0], g[1], g[2]);
    const Cell c1 = at(g1[0], g1[1], g1[2]);
    const Cell c2 = at(g2[0], g2[1], g2[2]);
    const int opposite = fp.base ^ kAxisBit[pa] ^ kAxisBit[qa];
    std::array<double, 3> go{};
    go[axis] = v[axis] - t2; go[pa] = t1; go[qa] = t1;
    const Cell c3 = cell_at(opposite, go, level_);
    const bool near_p = dp >= dq;
    const double alpha = near_p ? dp + 2 * dq : dq + 2 * dp;
    const double beta = near_p ? dp - dq : dq - dp;
    const double gamma = std::max(0.0, 1.0 - alpha - beta);
    return finish({{{ct, alpha + gamma / 4}, {near_p ? c1 : c2, beta + gamma / 4},
                    {near_p ? c2 : c1, gamma / 4}, {c3, gamma / 4}}},
                  4);
  }

  // Hexagon split into the triangle of three alternate centroids and three ears. On a base
  // edge both faces must pick the same three: the face on the positive side of the edge's
  // plane picks its upright cells, which the other face sees as inverted (s = -1).
  double s = 1;
  static constexpr int kPositiveSideBits = 1;  // x >= 0 sets bit 0; y >= 0, z >= 0 clear theirs
  for (int e = 0; e < 3; ++e)
    if (v[e] == 0 && (fp.base & kAxisBit[e]) != (kPositiveSideBits & kAxisBit[e])) s = -1;
  // u_e = (1/3, 1/3, 1/3) - unit_e; the triangle's vertices are v + s u_e and the point's
  // barycentric coordinates in it are mu_e = 1/3 - s dv_e.
  std::array<double, 3> mu;
  for (int e = 0; e < 3; ++e) mu[e] = t1 - s * dv[e];
  const auto vertex = [&](int e, double sign) {
    std::array<double, 3> u = {t1, t1, t1};
    u[e] -= 1;
    return at(sign * u[0], sign * u[1], sign * u[2]);
  };
  const int low = int(std::min_element(mu.begin(), mu.end()) - mu.begin());
  if (mu[low] >= 0)
    return finish({{{vertex(0, s), mu[0]}, {vertex(1, s), mu[1]}, {vertex(2, s), mu[2]}, {}}},
                  3);
  const int e1 = (low + 1) % 3, e2 = (low + 2) % 3;
  return finish({{{vertex(low, -s), -3 * mu[low]},
                  {vertex(e1, s), mu[e1] + 2 * mu[low]},
                  {vertex(e2, s), mu[e2] + 2 * mu[low]},
                  {}}},
                3);
}

}  // namespace slf
