// Positional sphere: base polyhedron, 4-way subdivision with shared edge midpoints, each new
// vertex projected to the unit sphere, then vertices sorted along a 3-D Hilbert curve.
#include "format/geometry/positional_sphere.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

namespace slf {
namespace {

using Tri = std::array<uint32_t, 3>;

int64_t base_faces(PositionalBase base) {
  switch (base) {
    case PositionalBase::kOctahedron: return 8;
    case PositionalBase::kIcosahedron: return 20;
    case PositionalBase::kBipyramid16: return 16;
  }
  return 0;
}

bool valid_base(PositionalBase base) { return base_faces(base) != 0; }

// Orients (a, b, c) counter-clockwise seen from outside (the polyhedra are star-shaped
// around the origin, so "outside" is the side the centroid points to).
Tri outward(const std::vector<glm::dvec3>& v, uint32_t a, uint32_t b, uint32_t c) {
  const glm::dvec3 n = glm::cross(v[b] - v[a], v[c] - v[a]);
  return glm::dot(n, v[a] + v[b] + v[c]) > 0 ? Tri{a, b, c} : Tri{a, c, b};
}

TriangleMesh base_mesh(PositionalBase base) {
  TriangleMesh m;
  auto& v = m.vertices;
  switch (base) {
    case PositionalBase::kOctahedron:
      v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      for (uint32_t x : {0u, 1u})
        for (uint32_t y : {2u, 3u})
          for (uint32_t z : {4u, 5u}) m.triangles.push_back(outward(v, x, y, z));
      break;
    case PositionalBase::kBipyramid16: {
      for (int k = 0; k < 8; ++k) {
        const double phi = k * std::numbers::pi / 4;
        v.push_back({std::cos(phi), std::sin(phi), 0});
      }
      v[2] = {0, 1, 0};  // keep the axis points exact
      v[4] = {-1, 0, 0};
      v[6] = {0, -1, 0};
      v.push_back({0, 0, 1});
      v.push_back({0, 0, -1});
      for (uint32_t k = 0; k < 8; ++k) {
        m.triangles.push_back(outward(v, 8, k, (k + 1) % 8));
        m.triangles.push_back(outward(v, 9, k, (k + 1) % 8));
      }
      break;
    }
    case PositionalBase::kIcosahedron: {
      const double g = std::numbers::phi;
      for (double s1 : {-1.0, 1.0})
        for (double s2 : {-1.0, 1.0}) {
          v.push_back({0, s1, s2 * g});
          v.push_back({s1, s2 * g, 0});
          v.push_back({s2 * g, 0, s1});
        }
      // Faces: the triples of mutually adjacent vertices (edge length 2).
      const auto adjacent = [&](uint32_t a, uint32_t b) {
        return std::fabs(glm::distance(v[a], v[b]) - 2.0) < 1e-9;
      };
      for (uint32_t a = 0; a < 12; ++a)
        for (uint32_t b = a + 1; b < 12; ++b)
          for (uint32_t c = b + 1; c < 12; ++c)
            if (adjacent(a, b) && adjacent(b, c) && adjacent(a, c))
              m.triangles.push_back(outward(v, a, b, c));
      for (auto& p : v) p = glm::normalize(p);
      break;
    }
  }
  return m;
}

// One 4-way subdivision: one midpoint per edge, shared by the two triangles on it. The
// midpoints are made in the order of the edges (min, max) and, for one edge, of its sides
// (triangle * 3 + side): the uses grouped by min (a counting sort), each group sorted by
// (max, side), which is that order without a sort of all 3T uses.
void subdivide(TriangleMesh& m) {
  const size_t nt = m.triangles.size(), nv = m.vertices.size();
  std::vector<size_t> start(nv + 1, 0);
  for (const Tri& t : m.triangles)
    for (int e = 0; e < 3; ++e) ++start[size_t(std::min(t[e], t[(e + 1) % 3])) + 1];
  for (size_t a = 0; a < nv; ++a) start[a + 1] += start[a];
  std::vector<uint64_t> uses(nt * 3);  // (max << 32) | slot, slot = triangle * 3 + side
  {
    std::vector<size_t> next(start.begin(), start.end() - 1);
    for (size_t t = 0; t < nt; ++t)
      for (int e = 0; e < 3; ++e) {
        const uint32_t a = m.triangles[t][e], b = m.triangles[t][(e + 1) % 3];
        uses[next[std::min(a, b)]++] = (uint64_t(std::max(a, b)) << 32) | uint64_t(t * 3 + e);
      }
  }
  std::vector<uint32_t> midpoint(nt * 3);
  m.vertices.reserve(nv + nt * 3 / 2);
  for (size_t a = 0; a < nv; ++a) {
    std::sort(uses.begin() + std::ptrdiff_t(start[a]), uses.begin() + std::ptrdiff_t(start[a + 1]));
    for (size_t u = start[a]; u < start[a + 1]; ++u) {
      const uint32_t b = uint32_t(uses[u] >> 32);
      if (u == start[a] || b != uint32_t(uses[u - 1] >> 32)) m.vertices.push_back(glm::normalize(m.vertices[a] + m.vertices[b]));
      midpoint[uint32_t(uses[u])] = uint32_t(m.vertices.size() - 1);
    }
  }
  std::vector<Tri> out;
  out.reserve(nt * 4);
  for (size_t t = 0; t < nt; ++t) {
    const Tri& v = m.triangles[t];
    const uint32_t m01 = midpoint[t * 3], m12 = midpoint[t * 3 + 1], m20 = midpoint[t * 3 + 2];
    out.push_back({v[0], m01, m20});
    out.push_back({v[1], m12, m01});
    out.push_back({v[2], m20, m12});
    out.push_back({m01, m12, m20});
  }
  m.triangles = std::move(out);
}

// Bits 0..20 of x moved to bits 0, 3, 6, ..., 60.
uint64_t spread3(uint32_t x) {
  uint64_t v = x & 0x1fffffu;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

// Index along a Hilbert curve of order `bits` (<= 21) in the cube [0, 2^bits)^3 (Skilling
// 2004), computed without a data-dependent branch per bit.
uint64_t hilbert_index(std::array<uint32_t, 3> x, int bits) {
  const uint32_t top = 1u << (bits - 1);
  for (uint32_t q = top; q > 1; q >>= 1) {
    const uint32_t p = q - 1;
    // Bit q of x[i] set: x[0] ^= p; clear: the low bits of x[0] and x[i] exchanged.
    for (int i = 0; i < 3; ++i) {
      const uint32_t set = 0u - uint32_t((x[i] & q) != 0);
      const uint32_t t = (x[0] ^ x[i]) & p & ~set;
      x[0] ^= (p & set) | t;
      x[i] ^= t;
    }
  }
  for (int i = 1; i < 3; ++i) x[i] ^= x[i - 1];
  // t ^= q - 1 for each set bit q > 1 of x[2]: bit j of t is the parity of x[2]'s bits above j.
  uint32_t t = (x[2] & (2 * top - 1)) >> 1;
  t ^= t >> 1;
  t ^= t >> 2;
  t ^= t >> 4;
  t ^= t >> 8;
  t ^= t >> 16;
  for (int i = 0; i < 3; ++i) x[i] ^= t;
  // Bit b of x[0], x[1], x[2] to bits 3b + 2, 3b + 1, 3b of the key.
  return spread3(x[0]) << 2 | spread3(x[1]) << 1 | spread3(x[2]);
}

// The triangles renumbered and ordered too unless only the vertices are wanted.
void sort_coherently(TriangleMesh& m, bool triangles) {
  constexpr int kBits = 21;
  const double scale = double((1u << kBits) - 1) / 2.0;
  const size_t nv = m.vertices.size();
  std::vector<std::pair<uint64_t, uint32_t>> order(nv);
  for (size_t i = 0; i < nv; ++i) {
    std::array<uint32_t, 3> q;
    for (int a = 0; a < 3; ++a)
      q[a] = uint32_t(std::lround(std::clamp(m.vertices[i][a], -1.0, 1.0) * scale + scale));
    order[i] = {hilbert_index(q, kBits), uint32_t(i)};
  }
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> new_index(nv);
  std::vector<glm::dvec3> vertices(nv);
  for (size_t r = 0; r < nv; ++r) {
    new_index[order[r].second] = uint32_t(r);
    vertices[r] = m.vertices[order[r].second];
  }
  m.vertices = std::move(vertices);
  if (!triangles) return;
  for (Tri& t : m.triangles) {
    for (uint32_t& v : t) v = new_index[v];
    // Rotate (keeps the orientation) so the smallest index leads; then order the triangles.
    const int lead = int(std::min_element(t.begin(), t.end()) - t.begin());
    std::rotate(t.begin(), t.begin() + lead, t.end());
  }
  std::sort(m.triangles.begin(), m.triangles.end());
}

}  // namespace

int64_t positional_triangle_count(PositionalBase base, int level) {
  if (!valid_base(base) || level < 0 || level > kMaxPositionalLevel) return 0;
  return base_faces(base) << (2 * level);
}

int64_t positional_vertex_count(PositionalBase base, int level) {
  const int64_t f = positional_triangle_count(base, level);
  return f == 0 ? 0 : 2 + f / 2;  // Euler: V - E + F = 2 with E = 3F / 2
}

const char* positional_base_name(PositionalBase base) {
  switch (base) {
    case PositionalBase::kOctahedron: return "octahedron";
    case PositionalBase::kIcosahedron: return "icosahedron";
    case PositionalBase::kBipyramid16: return "bipyramid16";
  }
  return "unknown";
}

namespace {

StatusOr<TriangleMesh> build_positional_sphere(PositionalBase base, int level, bool triangles) {
  if (!valid_base(base))
    return InvalidArgument("unknown positional base " + std::to_string(int(base)));
  if (level < 0 || level > kMaxPositionalLevel)
    return InvalidArgument("positional sphere level " + std::to_string(level) +
                           " is outside [0, " + std::to_string(kMaxPositionalLevel) + "]");
  TriangleMesh m = base_mesh(base);
  for (int l = 0; l < level; ++l) subdivide(m);
  sort_coherently(m, triangles);
  if (int64_t(m.vertices.size()) != positional_vertex_count(base, level) ||
      int64_t(m.triangles.size()) != positional_triangle_count(base, level))
    return Internal("positional sphere counts do not match Euler's formula");
  return m;
}

}  // namespace

StatusOr<TriangleMesh> make_positional_sphere(PositionalBase base, int level) {
  return build_positional_sphere(base, level, true);
}

StatusOr<std::vector<glm::dvec3>> positional_sphere_vertices(PositionalBase base, int level) {
  StatusOr<TriangleMesh> m = build_positional_sphere(base, level, false);
  if (!m.ok()) return m.status();
  return std::move(m->vertices);
}

double mean_consecutive_angle(const std::vector<glm::dvec3>& vertices) {
  if (vertices.size() < 2) return 0;
  double sum = 0;
  for (size_t i = 1; i < vertices.size(); ++i) {
    const glm::dvec3& a = vertices[i - 1];
    const glm::dvec3& b = vertices[i];
    sum += std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
  }
  return sum / double(vertices.size() - 1);
}

double mean_random_order_angle(const std::vector<glm::dvec3>& vertices, uint64_t seed) {
  std::vector<glm::dvec3> shuffled = vertices;
  // Fisher-Yates with a fixed 64-bit LCG: the same permutation on every platform.
  uint64_t state = seed;
  for (size_t i = shuffled.size(); i > 1; --i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    const size_t j = size_t((state >> 33) % i);
    std::swap(shuffled[i - 1], shuffled[j]);
  }
  return mean_consecutive_angle(shuffled);
}

MeshShapeFault find_mesh_shape_fault(const std::vector<glm::dvec3>& vs,
                                     const std::vector<std::array<uint32_t, 3>>& ts) {
  MeshShapeFault fault;
  const uint64_t v = vs.size();
  // The directed edges in the order of their keys from * V + to, the first fault found in that
  // order: grouped by `from` (a counting sort), each group sorted by `to`, the reverse of an
  // edge searched in its own short group. (A sort of all 3T keys and binary searches over them
  // took 40 ms at 131,072 triangles.) An index >= V, outside the domain, is an open edge.
  for (const auto& tri : ts)
    for (int k = 0; k < 3; ++k)
      if (tri[size_t(k)] >= v || tri[size_t((k + 1) % 3)] >= v) {
        fault.kind = MeshShapeFault::kOpenEdge;
        fault.from = tri[size_t(k)];
        fault.to = tri[size_t((k + 1) % 3)];
        return fault;
      }
  std::vector<size_t> start(size_t(v) + 1, 0);
  for (const auto& tri : ts)
    for (uint32_t a : tri) ++start[size_t(a) + 1];
  for (size_t a = 0; a < v; ++a) start[a + 1] += start[a];
  std::vector<uint32_t> to(3 * ts.size());
  {
    std::vector<size_t> next(start.begin(), start.end() - 1);
    for (const auto& tri : ts)
      for (int k = 0; k < 3; ++k) to[next[tri[size_t(k)]]++] = tri[size_t((k + 1) % 3)];
  }
  const auto group = [&](size_t a) {
    return std::pair{to.begin() + std::ptrdiff_t(start[a]), to.begin() + std::ptrdiff_t(start[a + 1])};
  };
  for (size_t a = 0; a < v; ++a) {
    const auto [first, last] = group(a);
    std::sort(first, last);
  }
  for (size_t a = 0; a < v; ++a)
    for (size_t i = start[a]; i < start[a + 1]; ++i) {
      const uint32_t b = to[i];
      const bool repeated = i + 1 < start[a + 1] && to[i + 1] == b;
      const auto [first, last] = group(b);
      if (repeated || !std::binary_search(first, last, uint32_t(a))) {
        fault.kind = repeated ? MeshShapeFault::kRepeatedEdge : MeshShapeFault::kOpenEdge;
        fault.from = uint32_t(a);
        fault.to = b;
        return fault;
      }
    }
  // Van Oosterom and Strackee, in the order of spec/slf.md section 6.
  double total = 0;
  for (uint64_t i = 0; i < ts.size(); ++i) {
    double p[3][3];
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) p[k][j] = vs[ts[i][size_t(k)]][j];
    const double det = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                       p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                       p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    if (!(det > 0)) {
      fault.kind = MeshShapeFault::kInward;
      fault.triangle = i;
      return fault;
    }
    double len[3], dot01 = 0, dot12 = 0, dot20 = 0;
    for (int k = 0; k < 3; ++k) len[k] = std::sqrt(p[k][0] * p[k][0] + p[k][1] * p[k][1] + p[k][2] * p[k][2]);
    for (int j = 0; j < 3; ++j) {
      dot01 += p[0][j] * p[1][j];
      dot12 += p[1][j] * p[2][j];
      dot20 += p[2][j] * p[0][j];
    }
    const double denom = len[0] * len[1] * len[2] + dot01 * len[2] + dot12 * len[0] + dot20 * len[1];
    total += 2 * std::atan2(det, denom);
  }
  const double coverings = total / (4 * M_PI);
  if (!(std::fabs(coverings - 1) < 1e-6)) {
    fault.kind = MeshShapeFault::kNotStarShaped;
    fault.coverings = coverings;
  }
  return fault;
}

}  // namespace slf
