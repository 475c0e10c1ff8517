#include "format/container/mesh_chunk.h"

#include <algorithm>
#include <cmath>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/mesh/mesh.h"

namespace slf::container {

namespace {
constexpr uint64_t kHead = 24;

Status check_triangles(const std::vector<std::array<uint32_t, 3>>& tris, uint64_t vertices) {
  for (size_t i = 0; i < tris.size(); ++i) {
    const auto& t = tris[i];
    if (t[0] >= vertices || t[1] >= vertices || t[2] >= vertices)
      return FormatError("'PMSH': triangle " + std::to_string(i) + " has a vertex index >= " +
                         std::to_string(vertices));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      return FormatError("'PMSH': triangle " + std::to_string(i) + " repeats a vertex");
  }
  return Status::Ok();
}
}  // namespace

void canonicalise_triangles(std::vector<std::array<uint32_t, 3>>& triangles) {
  for (auto& t : triangles) {
    const int first = int(std::min_element(t.begin(), t.end()) - t.begin());
    std::rotate(t.begin(), t.begin() + first, t.end());
  }
  std::sort(triangles.begin(), triangles.end());
}

StatusOr<std::vector<uint8_t>> encode_mesh_chunk(const TriangleMesh& mesh, MeshEncoding encoding) {
  const uint64_t v = mesh.vertices.size();
  std::vector<std::array<uint32_t, 3>> tris = mesh.triangles;
  if (Status s = check_triangles(tris, v); !s.ok()) return InvalidArgument(s.message());
  if (tris.size() < 4) return InvalidArgument("positional mesh: fewer than 4 triangles");
  for (size_t i = 0; i < v; ++i) {
    const auto& p = mesh.vertices[i];
    const float f[3] = {float(p.x), float(p.y), float(p.z)};
    if (!std::isfinite(f[0]) || !std::isfinite(f[1]) || !std::isfinite(f[2]) ||
        (f[0] == 0 && f[1] == 0 && f[2] == 0))
      return InvalidArgument("positional mesh: vertex " + std::to_string(i) + " is zero or not finite as f32");
  }
  canonicalise_triangles(tris);
  ByteWriter w;
  w.u8(uint8_t(encoding));
  for (int i = 0; i < 7; ++i) w.u8(0);
  w.u64(v);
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
  if (encoding != MeshEncoding::kDraco) return InvalidArgument("unknown mesh encoding");
  Mesh m;
  m.positions.reserve(v);
  for (const auto& p : mesh.vertices) m.positions.emplace_back(float(p.x), float(p.y), float(p.z));
  m.triangles = std::move(tris);
  DracoOptions opts;
  opts.position_bits = 0;
  opts.carry_vertex_ids = true;
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> draco, encode_draco(m, opts));
  w.append(draco.data(), draco.size());
  return std::move(w.bytes());
}

StatusOr<TriangleMesh> decode_mesh_chunk(std::span<const uint8_t> b, uint64_t expected_vertices,
                                         const MeshChunkLimits& limits, MeshEncoding* encoding_out) {
  ByteReader r(b.data(), b.size());
  const uint8_t encoding = r.u8();
  const uint8_t* reserved = r.bytes(7);
  const uint64_t v = r.u64(), t = r.u64();
  if (!r.ok()) return FormatError("'PMSH': shorter than its 24-byte head");
  for (int i = 0; i < 7; ++i)
    if (reserved[i]) return FormatError("'PMSH' byte " + std::to_string(1 + i) + ": reserved byte is not 0");
  if (encoding > 1) return FormatError("'PMSH' byte 0: unknown encoding " + std::to_string(encoding));
  if (v != expected_vertices)
    return FormatError("'PMSH' byte 8: vertex_count " + std::to_string(v) + ", FDSC says " +
                       std::to_string(expected_vertices));
  if (v > limits.max_vertices)
    return LimitExceeded("'PMSH': " + std::to_string(v) + " vertices exceed the limit of " +
                         std::to_string(limits.max_vertices));
  if (t > limits.max_triangles)
    return LimitExceeded("'PMSH': " + std::to_string(t) + " triangles exceed the limit of " +
                         std::to_string(limits.max_triangles));
  if (t < 4) return FormatError("'PMSH' byte 16: triangle_count " + std::to_string(t) + " < 4");
  if (encoding_out) *encoding_out = MeshEncoding(encoding);
  TriangleMesh out;
  if (encoding == uint8_t(MeshEncoding::kRaw)) {
    const uint64_t need = kHead + 12 * v + 12 * t;  // v, t bounded by the limits: no overflow
    if (b.size() != need)
      return FormatError("'PMSH': raw mesh needs " + std::to_string(need) + " bytes, chunk has " +
                         std::to_string(b.size()));
    out.vertices.resize(v);
    for (uint64_t i = 0; i < v; ++i) out.vertices[i] = {r.f32(), r.f32(), r.f32()};
    out.triangles.resize(t);
    for (auto& tri : out.triangles) tri = {r.u32(), r.u32(), r.u32()};
  } else {
    // Draco's own point count may exceed v (it can split vertices); the caller's limits bound it.
    MeshLimits ml;
    ml.max_vertices = limits.max_vertices;
    ml.max_triangles = limits.max_triangles;
    SLF_ASSIGN_OR_RETURN(Mesh m, decode_draco(b.data() + kHead, b.size() - kHead, ml));
    if (m.positions.size() != v || m.triangles.size() != t)
      return FormatError("'PMSH': the Draco mesh has " + std::to_string(m.positions.size()) + " vertices and " +
                         std::to_string(m.triangles.size()) + " triangles, the chunk head says " +
                         std::to_string(v) + " and " + std::to_string(t));
    out.vertices.resize(v);
    for (uint64_t i = 0; i < v; ++i) out.vertices[i] = glm::dvec3(m.positions[i]);
    out.triangles = std::move(m.triangles);
  }
  for (uint64_t i = 0; i < v; ++i) {
    const auto& p = out.vertices[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || (p.x == 0 && p.y == 0 && p.z == 0))
      return FormatError("'PMSH': vertex " + std::to_string(i) + " is zero or not finite");
  }
  SLF_RETURN_IF_ERROR(check_triangles(out.triangles, v));
  canonicalise_triangles(out.triangles);
  return out;
}

}  // namespace slf::container
