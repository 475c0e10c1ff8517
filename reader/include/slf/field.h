// Reading .slf files (spec/slf.md): open by memory map or pread, lazy chunk decoding under
// caller-set limits, and lock-free concurrent lookups whose incremental-decoding state lives
// in a caller-owned cursor (one per thread). The installed C++ API: it includes only other
// installed headers (slf/*.h). Unit- and group-level calls for tools inside this project
// (the file's coded units, its directional sphere's geometry) are in slf/advanced.h.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "slf/export.h"
#include "slf/limits.h"
#include "slf/mesh_intersector.h"
#include "slf/status.h"
#include "slf/types.h"

namespace slf {

enum class OpenMode : uint8_t { kMmap = 0, kPread = 1 };

struct OpenOptions {
  OpenMode mode = OpenMode::kMmap;
  Limits limits;
  // Off: chunk CRCs are not checked (unit structure still is). For trusted files only.
  bool verify_checksums = true;
  // On: every chunk is loaded and checked and every unit's structure verified during Open,
  // so that later calls never fail on the file's content.
  bool eager = false;
};

enum class Filter : uint8_t {
  kNearest = 0,       // the sample of the cell containing the direction
  kInterpolated = 1,  // DirectionalSphere::stencil weights over neighbouring samples
};

using Rgba = std::array<uint8_t, 4>;  // alpha is 255 for RGB8 fields

// One entry of the chunk table (spec/slf.md section 4), as the reader shows it: the
// container's ChunkEntry with its type and coding as text.
struct ChunkEntry {
  std::string type;
  bool critical = false;
  bool known = false;
  std::string coding;  // "none" or "zstd"
  uint32_t crc = 0;
  uint64_t offset = 0;
  uint64_t stored_length = 0;
  uint64_t raw_length = 0;
};

// The file's header (spec/slf.md section 3) and its chunk table.
struct FileHeader {
  std::string path;
  uint16_t version_major = 0;
  uint16_t version_minor = 0;
  uint64_t required_features = 0;
  uint64_t compatible_features = 0;
  uint64_t file_size = 0;
  uint64_t table_offset = 0;
  std::vector<ChunkEntry> chunks;
};

// The names before 1.1 (FileHeader and ChunkEntry were FileInfo and ChunkInfo), kept for one
// release.
using FileInfo [[deprecated("use slf::FileHeader")]] = FileHeader;
using ChunkInfo [[deprecated("use slf::ChunkEntry")]] = ChunkEntry;

class Field;
namespace detail {
struct FieldAccess;  // slf/advanced.h's way in
}

// What Field::ray_through did with the positional triangle's vertices.
// (C: slf_ray_through_info.)
struct RayThroughInfo {
  int vertices = 0;   // vertices with non-zero barycentric weight (1..3)
  int occluded = 0;   // of those, dropped because the occluder blocks their segment to x
  bool fell_back = false;  // every one occluded: the plain ray(p, omega) was returned
};
using SurfaceRayInfo [[deprecated("use slf::RayThroughInfo")]] = RayThroughInfo;  // its name before 1.1

// Occlusion tests of Field::ray_through ignore hits this close to either end of a segment,
// as a fraction of the occluder's MeshIntersector::scale(): x itself lies on the proxy,
// and a voxel-surface proxy's staircase would otherwise block every segment that arrives
// at a shallow angle.
inline constexpr double kOcclusionTolerance = 1e-3;

// Incremental-decoding state for every directional sphere of one field (one path cache per
// sphere, as the paper keeps one stack per sphere, the samples of its last interpolated
// lookup, and the 4 x 4 blocks its recent stencils used). Not shared between threads; movable.
// Its bytes (vertex_count() x 152) count against the field's Limits::max_memory_bytes from
// construction until it is destroyed, and so show in memory_in_use(). A cursor that does not
// fit is kLimitExceeded in status(), and every lookup given it returns that error. The block
// memo, vertex_count() x 276 bytes more, is allocated and counted by the first interpolated
// lookup given the cursor; when it does not fit, the cursor goes on without it (same colours).
class SLF_API LookupCursor {
 public:
  explicit LookupCursor(const Field& field);
  ~LookupCursor();
  LookupCursor(LookupCursor&&) noexcept;
  LookupCursor& operator=(LookupCursor&&) noexcept;
  // Ok, or why the cursor holds no paths (over max_memory_bytes, or moved from: kInvalidArgument).
  const Status& status() const;
  void reset();
  DecodeStats stats;

 private:
  friend class Field;
  friend struct detail::FieldAccess;
  struct Paths;
  const void* owner_ = nullptr;
  std::unique_ptr<Paths> paths_;
};

class SLF_API Field {
 public:
  static StatusOr<std::unique_ptr<Field>> Open(const std::string& path, const OpenOptions& options = {});
  ~Field();
  Field(const Field&) = delete;
  Field& operator=(const Field&) = delete;

  const FieldDescription& description() const;
  const FileHeader& file_header() const;
  [[deprecated("use file_header()")]] const FileHeader& file_info() const { return file_header(); }
  uint64_t vertex_count() const;
  uint64_t unit_count() const;
  uint64_t group_count() const;
  int channels() const;
  // A directional sphere's array: sphere_height() rows of sphere_width() cells (spec/geometry.md).
  int sphere_width() const;
  int sphere_height() const;

  // --- Lookups. Directions are in the model frame's global axes (spec/slf.md 5.2), finite
  // and non-zero; omega points along the viewing ray. A null cursor decodes from scratch.
  StatusOr<Rgba> lookup(uint64_t vertex, const glm::dvec3& omega, Filter filter = Filter::kNearest,
                        LookupCursor* cursor = nullptr) const;
  StatusOr<Rgba> sample(uint64_t vertex, Cell cell, LookupCursor* cursor = nullptr) const;
  // Vertices first_vertex .. first_vertex + out.size() - 1 at one direction (the parallel
  // projection case: the direction is located once).
  Status lookup_vertices(const glm::dvec3& omega, uint64_t first_vertex, std::span<Rgba> out,
                         Filter filter = Filter::kNearest, LookupCursor* cursor = nullptr) const;
  // (vertices[i], omegas[i]) pairs, e.g. a perspective view.
  Status lookup_pairs(std::span<const uint64_t> vertices, std::span<const glm::dvec3> omegas,
                      std::span<Rgba> out, Filter filter = Filter::kNearest,
                      LookupCursor* cursor = nullptr) const;
  // The ray through the model-frame point p (any point but the centre; its direction from the
  // centre picks the positional triangle) travelling along omega: the three vertex samples
  // blended with p's barycentric weights in that triangle.
  StatusOr<Rgba> ray(const glm::dvec3& p, const glm::dvec3& omega, Filter filter = Filter::kNearest,
                     LookupCursor* cursor = nullptr) const;
  // Depth-corrected ray (spec/viewer.md, "Depth-corrected rendering"): the same viewing ray
  // when it is known to see the model-frame surface point x (e.g. from intersect_proxy).
  // Each vertex p_i of p's triangle looks up the direction of the line through p_i and x,
  // oriented along omega, instead of omega itself, so all three samples see x. With an
  // occluder, vertices whose segment p_i -> x it blocks drop out and the weights renormalise;
  // if all drop out, this is ray(p, omega). x may lie anywhere (inside or outside the sphere)
  // but must be finite; a vertex that coincides with x uses omega.
  StatusOr<Rgba> ray_through(const glm::dvec3& p, const glm::dvec3& omega, const glm::dvec3& x,
                             Filter filter = Filter::kNearest, LookupCursor* cursor = nullptr,
                             const MeshIntersector* occluder = nullptr, RayThroughInfo* info = nullptr) const;
  // The file's depth proxy in a MeshIntersector, built on the first call (its memory does
  // not count against the limits: it is a few times the proxy's, which does); nullptr when
  // the file has none.
  StatusOr<const MeshIntersector*> proxy_intersector() const;
  // The first point (t > 0) where the model-frame ray origin + t * direction meets the
  // file's proxy; nullopt if it misses or the file has no proxy.
  StatusOr<std::optional<SurfaceHit>> intersect_proxy(const glm::dvec3& origin, const glm::dvec3& direction) const;

  // --- Whole images.
  // The vertex's directional sphere: sphere_height() rows of sphere_width() samples,
  // `channels` bytes each.
  StatusOr<std::vector<uint8_t>> decode_sphere(uint64_t vertex) const;

  // --- Geometry. The mesh on the normalised sphere (triangles in canonical order).
  StatusOr<const TriangleMesh*> mesh() const;
  // Model-frame vertices c + r * v, and world-frame ones (then the world transform).
  StatusOr<std::vector<glm::dvec3>> model_vertices() const;
  StatusOr<std::vector<glm::dvec3>> world_vertices() const;
  // The depth proxy (spec/slf.md section 11): model-frame vertices (world = world_transform
  // applied to them), triangles in canonical order. nullptr when the file has none. Loaded
  // and checked on the first call; its bytes count against the limits.
  StatusOr<const ProxyMesh*> proxy() const;

  // --- Metadata, sorted by key.
  const std::vector<std::pair<std::string, std::string>>& metadata() const;
  std::optional<std::string_view> metadata_value(std::string_view key) const;

  // Loads and checks everything not checked yet (CRCs, every unit, tables, mesh, proxy).
  Status verify_all() const;
  // Bytes the reader currently holds against Limits::max_memory_bytes: decoded or read
  // chunks, the decoded proxy, per-unit and per-frame flags, and the live cursors.
  uint64_t memory_in_use() const;

 private:
  struct Impl;
  explicit Field(std::unique_ptr<Impl> impl);
  friend class LookupCursor;
  friend struct detail::FieldAccess;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slf
