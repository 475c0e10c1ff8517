#include "format/mesh/mesh.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>

#include "format/core/file_io.h"
#include "format/core/path.h"
#include "format/mesh/mesh_internal.h"

namespace slf {
namespace mesh_detail {

Status check_mesh(const std::string& name, const Mesh& mesh, const MeshLimits& limits) {
  const uint64_t n = mesh.positions.size();
  if (n > limits.max_vertices)
    return LimitExceeded(quoted(name) + ": " + std::to_string(n) + " vertices, over the limit of " +
                         std::to_string(limits.max_vertices));
  if (mesh.triangles.size() > limits.max_triangles)
    return LimitExceeded(quoted(name) + ": " + std::to_string(mesh.triangles.size()) +
                         " triangles, over the limit of " + std::to_string(limits.max_triangles));
  auto per_vertex = [&](size_t size, const char* what) -> Status {
    if (size != 0 && size != n)
      return InvalidArgument(quoted(name) + ": " + std::to_string(size) + " " + what + " for " + std::to_string(n) +
                             " vertices (none or one per vertex expected)");
    return Status::Ok();
  };
  SLF_RETURN_IF_ERROR(per_vertex(mesh.normals.size(), "normals"));
  SLF_RETURN_IF_ERROR(per_vertex(mesh.colours.size(), "colours"));
  SLF_RETURN_IF_ERROR(per_vertex(mesh.texcoords.size(), "texture coordinates"));
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (uint32_t v : mesh.triangles[f])
      if (v >= n)
        return OutOfRange(quoted(name) + ": triangle " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                          " of " + std::to_string(n));
  return Status::Ok();
}

}  // namespace mesh_detail

using namespace mesh_detail;

void canonicalize_triangles(Mesh* mesh) {
  for (auto& t : mesh->triangles) {
    if (t[1] < t[0] && t[1] <= t[2]) t = {t[1], t[2], t[0]};
    else if (t[2] < t[0] && t[2] < t[1]) t = {t[2], t[0], t[1]};
  }
  std::sort(mesh->triangles.begin(), mesh->triangles.end());
}

namespace {

// Bytes a mesh file may hold per vertex and triangle, generously: an ASCII PLY or OBJ line
// of 4 KiB each. Caps the file size read into memory from the caller's limits.
uint64_t max_file_bytes(const MeshLimits& limits) {
  const uint64_t kLine = 4096;
  const uint64_t elements = std::min<uint64_t>(limits.max_vertices, uint64_t(1) << 40) * 3 +
                            std::min<uint64_t>(limits.max_triangles, uint64_t(1) << 40);
  return std::min<uint64_t>(elements * kLine + (uint64_t(1) << 20), uint64_t(16) << 30);
}

}  // namespace

StatusOr<Mesh> read_mesh(const std::string& path, const MeshLimits& limits) {
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path, max_file_bytes(limits)));
  if (bytes.size() >= 5 && std::memcmp(bytes.data(), "DRACO", 5) == 0)
    return decode_draco_named(path, bytes.data(), bytes.size(), limits);
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), "ply", 3) == 0 && (bytes[3] == '\n' || bytes[3] == '\r'))
    return read_ply(path, bytes, limits);
  if (lower_extension(path) == "obj") return read_obj(path, bytes, limits);
  return Unsupported(quoted(path) + ": not a PLY (\"ply\" magic), Draco (\"DRACO\" magic) or .obj file");
}

Status write_mesh(const std::string& path, const Mesh& mesh) {
  const std::string ext = lower_extension(path);
  StatusOr<std::vector<uint8_t>> bytes = Status(ErrorCode::kInternal, "unset");
  if (ext == "ply") {
    bytes = encode_ply(mesh);
  } else if (ext == "drc") {
    bytes = encode_draco(mesh);
  } else {
    return InvalidArgument(quoted(path) + ": meshes are written as .ply or .drc");
  }
  if (!bytes.ok()) return bytes.status().with_context("writing '" + path + "'");
  return write_file_atomic(path, bytes->data(), bytes->size());
}

}  // namespace slf
