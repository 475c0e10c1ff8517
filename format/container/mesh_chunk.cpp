#include "format/container/mesh_chunk.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "format/container/field_description.h"
#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/mesh/mesh.h"

namespace slf::container {

namespace {
constexpr uint64_t kHead = 24;

// What PMSH and prxy do not share; the layout and every other check are common.
struct Rules {
  const char* chunk = "";  // "'PMSH'": names the chunk in format errors
  const char* what = "";   // "positional mesh": names the caller's mesh in argument errors
  uint64_t min_vertices = 1, min_triangles = 1;
  uint64_t max_vertices = 0, max_triangles = 0;  // the caller's limits
  bool byte1_is_origin = false;  // PMSH: byte 1 is reserved; prxy: the origin
  bool nonzero_vertices = false;
  double max_coordinate = std::numeric_limits<double>::infinity();
  const char* vertex_rule = "";  // what a bad vertex breaks, for messages
};

Rules pmsh_rules(const Limits& l) {
  Rules r;
  r.chunk = "'PMSH'";
  r.what = "positional mesh";
  r.min_triangles = 4;
  r.max_vertices = l.max_vertices;
  r.max_triangles = l.max_triangles;
  r.nonzero_vertices = true;
  r.vertex_rule = "is zero or not finite";
  return r;
}

// spec/slf.md section 11: vertices are model-frame points bounded like FDSC's centre, so that
// differences and squared distances of proxy points stay finite.
Rules prxy_rules(const Limits& l) {
  Rules r;
  r.chunk = "'prxy'";
  r.what = "depth proxy";
  r.min_vertices = 3;
  r.max_vertices = l.max_proxy_vertices;
  r.max_triangles = l.max_proxy_triangles;
  r.byte1_is_origin = true;
  r.max_coordinate = kMaxCoordinate;
  r.vertex_rule = "is not finite or has a component beyond 1e15 in magnitude";
  return r;
}

struct Head {
  MeshEncoding encoding = MeshEncoding::kRaw;
  uint8_t byte1 = 0;
  uint64_t vertices = 0, triangles = 0;
};

bool vertex_ok(double x, double y, double z, const Rules& rules) {
  for (double c : {x, y, z})
    if (!std::isfinite(c) || std::fabs(c) > rules.max_coordinate) return false;
  return !(rules.nonzero_vertices && x == 0 && y == 0 && z == 0);
}

// The index of the first bad triangle and why, or nothing.
std::optional<std::pair<size_t, std::string>> triangle_fault(const std::vector<std::array<uint32_t, 3>>& tris,
                                                             uint64_t vertices) {
  for (size_t i = 0; i < tris.size(); ++i) {
    const auto& t = tris[i];
    if (t[0] >= vertices || t[1] >= vertices || t[2] >= vertices)
      return std::pair{i, "has a vertex index >= " + std::to_string(vertices)};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return std::pair{i, std::string("repeats a vertex")};
  }
  return std::nullopt;
}

StatusOr<Head> parse_head(std::span<const uint8_t> b, const Rules& rules, std::optional<uint64_t> expected_vertices) {
  const std::string chunk = rules.chunk;
  ByteReader r(b.data(), b.size());
  Head h;
  const uint8_t encoding = r.u8();
  h.byte1 = r.u8();
  const uint8_t* reserved = r.bytes(6);
  h.vertices = r.u64();
  h.triangles = r.u64();
  if (!r.ok()) return FormatError(chunk + ": shorter than its 24-byte head");
  if (!rules.byte1_is_origin && h.byte1) return FormatError(chunk + " byte 1: reserved byte is not 0");
  for (int i = 0; i < 6; ++i)
    if (reserved[i]) return FormatError(chunk + " byte " + std::to_string(2 + i) + ": reserved byte is not 0");
  if (encoding > 1) return FormatError(chunk + " byte 0: unknown encoding " + std::to_string(encoding));
  h.encoding = MeshEncoding(encoding);
  if (rules.byte1_is_origin && h.byte1 > kMaxProxyOrigin)
    return FormatError(chunk + " byte 1: unknown origin " + std::to_string(h.byte1));
  if (expected_vertices && h.vertices != *expected_vertices)
    return FormatError(chunk + " byte 8: vertex_count " + std::to_string(h.vertices) + ", FDSC says " +
                       std::to_string(*expected_vertices));
  if (h.vertices < rules.min_vertices)
    return FormatError(chunk + " byte 8: vertex_count " + std::to_string(h.vertices) + " < " +
                       std::to_string(rules.min_vertices));
  if (h.vertices > rules.max_vertices)
    return LimitExceeded(chunk + ": " + std::to_string(h.vertices) + " vertices exceed the limit of " +
                         std::to_string(rules.max_vertices));
  if (h.triangles > rules.max_triangles)
    return LimitExceeded(chunk + ": " + std::to_string(h.triangles) + " triangles exceed the limit of " +
                         std::to_string(rules.max_triangles));
  if (h.triangles < rules.min_triangles)
    return FormatError(chunk + " byte 16: triangle_count " + std::to_string(h.triangles) + " < " +
                       std::to_string(rules.min_triangles));
  return h;
}

// The payload after a head that passed parse_head.
StatusOr<TriangleMesh> decode_payload(std::span<const uint8_t> b, const Head& h, const Rules& rules) {
  const std::string chunk = rules.chunk;
  const uint64_t v = h.vertices, t = h.triangles;
  const bool raw = h.encoding == MeshEncoding::kRaw;
  TriangleMesh out;
  if (raw) {
    // The limits are the caller's: they need not keep 12 (V + T) from overflowing.
    const auto payload = checked_mul(12, checked_add(v, t).value_or(~uint64_t(0)));
    const auto need = payload ? checked_add(kHead, *payload) : std::nullopt;
    if (!need || b.size() != *need)
      return FormatError(chunk + ": raw mesh needs " + (need ? std::to_string(*need) : std::string("more than 2^64")) +
                         " bytes, chunk has " + std::to_string(b.size()));
    ByteReader r(b.data() + kHead, b.size() - kHead);
    out.vertices.resize(v);
    for (uint64_t i = 0; i < v; ++i) out.vertices[i] = {r.f32(), r.f32(), r.f32()};
    out.triangles.resize(t);
    for (auto& tri : out.triangles) tri = {r.u32(), r.u32(), r.u32()};
  } else {
    // Draco's own point count may exceed v (it can split vertices); the caller's limits bound it.
    MeshLimits ml;
    ml.max_vertices = rules.max_vertices;
    ml.max_triangles = rules.max_triangles;
    auto m = decode_draco(b.data() + kHead, b.size() - kHead, ml);
    if (!m.ok()) return m.status().with_context(chunk + " byte 24");
    if (m->positions.size() != v || m->triangles.size() != t)
      return FormatError(chunk + " byte 24: the Draco mesh has " + std::to_string(m->positions.size()) +
                         " vertices and " + std::to_string(m->triangles.size()) + " triangles, the chunk head says " +
                         std::to_string(v) + " and " + std::to_string(t));
    out.vertices.resize(v);
    for (uint64_t i = 0; i < v; ++i) out.vertices[i] = glm::dvec3(m->positions[i]);
    out.triangles = std::move(m->triangles);
  }
  for (uint64_t i = 0; i < v; ++i) {
    const auto& p = out.vertices[i];
    if (!vertex_ok(p.x, p.y, p.z, rules))
      return FormatError(chunk + " byte " + std::to_string(raw ? kHead + 12 * i : kHead) + ": vertex " +
                         std::to_string(i) + " " + rules.vertex_rule);
  }
  if (auto fault = triangle_fault(out.triangles, v))
    return FormatError(chunk + " byte " + std::to_string(raw ? kHead + 12 * v + 12 * fault->first : kHead) +
                       ": triangle " + std::to_string(fault->first) + " " + fault->second);
  canonicalise_triangles(out.triangles);
  return out;
}

// InvalidArgument unless the writer can store `mesh` under `rules` (the values as f32).
Status check_caller_mesh(const TriangleMesh& mesh, const Rules& rules) {
  const std::string what = rules.what;
  if (mesh.vertices.size() < rules.min_vertices)
    return InvalidArgument(what + ": fewer than " + std::to_string(rules.min_vertices) + " vertices");
  if (mesh.triangles.size() < rules.min_triangles)
    return InvalidArgument(what + ": fewer than " + std::to_string(rules.min_triangles) + " triangles");
  if (auto fault = triangle_fault(mesh.triangles, mesh.vertices.size()))
    return InvalidArgument(what + ": triangle " + std::to_string(fault->first) + " " + fault->second);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& p = mesh.vertices[i];
    if (!vertex_ok(float(p.x), float(p.y), float(p.z), rules))
      return InvalidArgument(what + ": vertex " + std::to_string(i) + " " + rules.vertex_rule + " as f32");
  }
  return Status::Ok();
}

StatusOr<std::vector<uint8_t>> encode(const TriangleMesh& mesh, MeshEncoding encoding, uint8_t byte1,
                                      const Rules& rules) {
  SLF_RETURN_IF_ERROR(check_caller_mesh(mesh, rules));
  if (encoding != MeshEncoding::kRaw && encoding != MeshEncoding::kDraco)
    return InvalidArgument(std::string(rules.what) + ": unknown mesh encoding");
  std::vector<std::array<uint32_t, 3>> tris = mesh.triangles;
  canonicalise_triangles(tris);
  ByteWriter w;
  w.u8(uint8_t(encoding));
  w.u8(byte1);
  for (int i = 0; i < 6; ++i) w.u8(0);
  w.u64(mesh.vertices.size());
  w.u64(tris.size());
  if (encoding == MeshEncoding::kRaw) {
    for (const auto& p : mesh.vertices) {
      w.f32(float(p.x));
      w.f32(float(p.y));
      w.f32(float(p.z));
    }
    for (const auto& t : tris) {
      w.u32(t[0]);
      w.u32(t[1]);
      w.u32(t[2]);
    }
    return std::move(w.bytes());
  }
  Mesh m;
  m.positions.reserve(mesh.vertices.size());
  for (const auto& p : mesh.vertices) m.positions.emplace_back(float(p.x), float(p.y), float(p.z));
  m.triangles = std::move(tris);
  DracoOptions opts;
  opts.position_bits = 0;
  opts.carry_vertex_ids = true;
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> draco, encode_draco(m, opts));
  w.append(draco.data(), draco.size());
  return std::move(w.bytes());
}

}  // namespace

StatusOr<TriangleMesh> generated_mesh_as_stored(PositionalBase base, int level) {
  SLF_ASSIGN_OR_RETURN(TriangleMesh mesh, make_positional_sphere(base, level));
  for (glm::dvec3& v : mesh.vertices) {
    // Through memory: GCC 12.2's SLP vectoriser drops the rounding of a double -> float ->
    // double round trip done on x and y together (-O2 and up), leaving the doubles as they were.
    volatile float f[3] = {float(v.x), float(v.y), float(v.z)};
    v = glm::dvec3(f[0], f[1], f[2]);
  }
  canonicalise_triangles(mesh.triangles);
  return mesh;
}

void canonicalise_triangles(std::vector<std::array<uint32_t, 3>>& triangles) {
  for (auto& t : triangles) {
    const int first = int(std::min_element(t.begin(), t.end()) - t.begin());
    std::rotate(t.begin(), t.begin() + first, t.end());
  }
  std::sort(triangles.begin(), triangles.end());
}

StatusOr<std::vector<uint8_t>> encode_mesh_chunk(const TriangleMesh& mesh, MeshEncoding encoding) {
  return encode(mesh, encoding, 0, pmsh_rules({}));
}

StatusOr<TriangleMesh> decode_mesh_chunk(std::span<const uint8_t> b, uint64_t expected_vertices,
                                         const Limits& limits, MeshEncoding* encoding_out) {
  const Rules rules = pmsh_rules(limits);
  SLF_ASSIGN_OR_RETURN(Head h, parse_head(b, rules, expected_vertices));
  if (encoding_out) *encoding_out = h.encoding;
  return decode_payload(b, h, rules);
}

Status check_proxy_mesh(const TriangleMesh& mesh) { return check_caller_mesh(mesh, prxy_rules({})); }

StatusOr<std::vector<uint8_t>> encode_proxy_chunk(const TriangleMesh& mesh, ProxyOrigin origin,
                                                  MeshEncoding encoding) {
  if (uint8_t(origin) > kMaxProxyOrigin)
    return InvalidArgument("depth proxy: unknown origin " + std::to_string(int(origin)));
  return encode(mesh, encoding, uint8_t(origin), prxy_rules({}));
}

StatusOr<MeshChunkCounts> parse_proxy_head(std::span<const uint8_t> b, const Limits& limits) {
  SLF_ASSIGN_OR_RETURN(Head h, parse_head(b, prxy_rules(limits), std::nullopt));
  return MeshChunkCounts{h.vertices, h.triangles};
}

StatusOr<ProxyMesh> decode_proxy_chunk(std::span<const uint8_t> b, const Limits& limits) {
  const Rules rules = prxy_rules(limits);
  SLF_ASSIGN_OR_RETURN(Head h, parse_head(b, rules, std::nullopt));
  ProxyMesh out;
  out.origin = ProxyOrigin(h.byte1);
  out.encoding = h.encoding;
  SLF_ASSIGN_OR_RETURN(out.mesh, decode_payload(b, h, rules));
  return out;
}

}  // namespace slf::container
