// Formats not implemented yet: they fail honestly until their own files replace this one.
#include "format/mesh/mesh_internal.h"

namespace slf::mesh_detail {

StatusOr<Mesh> read_ply(const std::string& path, const std::vector<uint8_t>&, const MeshLimits&) {
  return Unsupported(quoted(path) + ": PLY reading is not implemented yet");
}
StatusOr<std::vector<uint8_t>> encode_ply(const Mesh&) { return Unsupported("PLY writing is not implemented yet"); }
StatusOr<Mesh> read_obj(const std::string& path, const std::vector<uint8_t>&, const MeshLimits&) {
  return Unsupported(quoted(path) + ": OBJ reading is not implemented yet");
}

}  // namespace slf::mesh_detail
