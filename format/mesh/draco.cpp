// Draco codec for meshes. Two Draco behaviours shape this file:
//  - Draco reorders (and may split) vertices, so an int32 attribute named "slf_vertex_id"
//    (attribute metadata) carries each point's original index and the decoder restores it;
//  - Draco's decoder allocates from counts it reads (connectivity, metadata entry sizes)
//    before checking them against the input, so the header and connectivity counts are
//    parsed and checked against MeshLimits here first.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include "format/core/checked.h"
#include "format/mesh/mesh_internal.h"

namespace slf {
namespace mesh_detail {
namespace {

constexpr const char* kVertexIdName = "slf_vertex_id";
constexpr int kMaxMetadataDepth = 32;

// Reader of the Draco bitstream fields that decide allocations; it never allocates.
class DracoPrecheck {
 public:
  DracoPrecheck(const std::string& name, const uint8_t* data, size_t size, const MeshLimits& limits)
      : name_(name), p_(data), size_(size), limits_(limits) {}

  Status run() {
    if (size_ < 11 || std::memcmp(p_, "DRACO", 5) != 0)
      return FormatError(quoted(name_) + ": not Draco data (no \"DRACO\" magic at offset 0)");
    major_ = p_[5];
    minor_ = p_[6];
    const uint8_t encoder_type = p_[7];
    const uint8_t method = p_[8];
    const uint16_t flags = uint16_t(p_[9] | (p_[10] << 8));
    pos_ = 11;
    if (encoder_type > 1)
      return Unsupported(quoted(name_) + ": Draco encoder type " + std::to_string(encoder_type) +
                         " at offset 7 is neither a point cloud (0) nor a triangle mesh (1)");
    // Draco 1.5 writes meshes as bitstream 2.2 and point clouds as 2.3.
    const int max_minor = encoder_type == 0 ? 3 : 2;
    if (major_ != 2 || minor_ > max_minor)
      return Unsupported(quoted(name_) + ": Draco bitstream version " + std::to_string(major_) + "." +
                         std::to_string(minor_) + " at offset 5 (2.0-2." + std::to_string(max_minor) +
                         " are supported for this geometry)");
    if (flags & 0x8000) SLF_RETURN_IF_ERROR(skip_geometry_metadata());
    if (encoder_type == 0) return check_point_cloud();
    if (method == 0) return check_sequential();
    if (method == 1) return check_edgebreaker();
    return FormatError(quoted(name_) + ": Draco encoding method " + std::to_string(method) + " at offset 8 is unknown");
  }

 private:
  Status truncated(const char* field) const {
    return Truncated(quoted(name_) + ": Draco data ends in " + field + " at offset " + std::to_string(pos_));
  }
  bool u8(uint8_t* v) {
    if (pos_ >= size_) return false;
    *v = p_[pos_++];
    return true;
  }
  bool u32(uint32_t* v) {
    if (size_ - pos_ < 4) return false;
    *v = uint32_t(p_[pos_]) | uint32_t(p_[pos_ + 1]) << 8 | uint32_t(p_[pos_ + 2]) << 16 | uint32_t(p_[pos_ + 3]) << 24;
    pos_ += 4;
    return true;
  }
  bool varint(uint32_t* v) {
    uint64_t r = 0;
    for (int i = 0; i < 5; ++i) {
      uint8_t b;
      if (!u8(&b)) return false;
      r |= uint64_t(b & 0x7f) << (7 * i);
      if (!(b & 0x80)) {
        if (r > 0xffffffffu) return false;
        *v = uint32_t(r);
        return true;
      }
    }
    return false;
  }
  // Before bitstream 2.0 counts were fixed 32-bit fields; from 2.0 on they are varints.
  bool count(uint32_t* v) { return major_ < 2 ? u32(v) : varint(v); }
  bool skip(uint64_t n) {
    if (!range_within(pos_, n, size_)) return false;
    pos_ += size_t(n);
    return true;
  }
  bool skip_name() {
    uint8_t len;
    return u8(&len) && skip(len);
  }

  Status skip_metadata(int depth) {
    if (depth > kMaxMetadataDepth)
      return LimitExceeded(quoted(name_) + ": Draco metadata nested deeper than " +
                           std::to_string(kMaxMetadataDepth) + " at offset " + std::to_string(pos_));
    uint32_t entries;
    if (!varint(&entries)) return truncated("metadata entry count");
    for (uint32_t i = 0; i < entries; ++i) {
      uint32_t value_size;
      if (!skip_name() || !varint(&value_size)) return truncated("a metadata entry");
      if (!skip(value_size))
        return Truncated(quoted(name_) + ": Draco metadata entry at offset " + std::to_string(pos_) + " declares " +
                         std::to_string(value_size) + " bytes, more than the data holds");
    }
    uint32_t subs;
    if (!varint(&subs)) return truncated("sub-metadata count");
    for (uint32_t i = 0; i < subs; ++i) {
      if (!skip_name()) return truncated("a sub-metadata name");
      SLF_RETURN_IF_ERROR(skip_metadata(depth + 1));
    }
    return Status::Ok();
  }

  Status skip_geometry_metadata() {
    uint32_t attribute_metadata;
    if (!varint(&attribute_metadata)) return truncated("attribute metadata count");
    for (uint32_t i = 0; i < attribute_metadata; ++i) {
      uint32_t unique_id;
      if (!varint(&unique_id)) return truncated("attribute metadata id");
      SLF_RETURN_IF_ERROR(skip_metadata(0));
    }
    return skip_metadata(0);
  }

  Status check_counts(uint64_t vertices, uint64_t faces, size_t offset) const {
    if (vertices > limits_.max_vertices)
      return LimitExceeded(quoted(name_) + ": Draco connectivity at offset " + std::to_string(offset) + " declares " +
                           std::to_string(vertices) + " vertices, over the limit of " +
                           std::to_string(limits_.max_vertices));
    if (faces > limits_.max_triangles)
      return LimitExceeded(quoted(name_) + ": Draco connectivity at offset " + std::to_string(offset) + " declares " +
                           std::to_string(faces) + " faces, over the limit of " +
                           std::to_string(limits_.max_triangles));
    return Status::Ok();
  }

  // Both point-cloud methods (sequential, k-d tree) start with a 32-bit point count.
  Status check_point_cloud() {
    const size_t offset = pos_;
    uint32_t points;
    if (!u32(&points)) return truncated("point cloud point count");
    if (points > uint32_t(std::numeric_limits<int32_t>::max()))
      return FormatError(quoted(name_) + ": Draco point count " + std::to_string(points) + " at offset " +
                         std::to_string(offset) + " is negative");
    return check_counts(points, 0, offset);
  }

  Status check_sequential() {
    const size_t offset = pos_;
    uint32_t faces, points;
    bool ok = (major_ == 2 && minor_ >= 2) ? (varint(&faces) && varint(&points)) : (u32(&faces) && u32(&points));
    if (!ok) return truncated("sequential connectivity counts");
    return check_counts(points, faces, offset);
  }

  Status check_edgebreaker() {
    uint8_t traversal;
    if (!u8(&traversal)) return truncated("edgebreaker traversal type");
    const size_t offset = pos_;
    uint32_t new_vertices = 0, encoded_vertices, faces, symbols, split_symbols;
    uint8_t attribute_data;
    if (minor_ < 2 && !count(&new_vertices)) return truncated("edgebreaker new vertex count");
    if (!count(&encoded_vertices) || !count(&faces) || !u8(&attribute_data) || !count(&symbols) ||
        !count(&split_symbols))
      return truncated("edgebreaker connectivity counts");
    SLF_RETURN_IF_ERROR(check_counts(uint64_t(encoded_vertices) + split_symbols + new_vertices, faces, offset));
    // Each corner may become a point of its own when attributes have seams.
    return Status::Ok();
  }

  const std::string& name_;
  const uint8_t* p_;
  size_t size_;
  const MeshLimits& limits_;
  size_t pos_ = 0;
  uint8_t major_ = 0, minor_ = 0;
};

template <typename T>
int add_attribute(draco::Mesh* mesh, draco::GeometryAttribute::Type type, int components, draco::DataType data_type,
                  bool normalized, const T* values, size_t count) {
  draco::GeometryAttribute ga;
  ga.Init(type, nullptr, int8_t(components), data_type, normalized, int64_t(sizeof(T)), 0);
  const int id = mesh->AddAttribute(ga, true, uint32_t(count));
  draco::PointAttribute* pa = mesh->attribute(id);
  for (size_t i = 0; i < count; ++i) pa->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)), &values[i]);
  return id;
}

// Draco converts a DT_BOOL attribute by loading its bytes as C++ bool, which is undefined for
// any byte but 0 and 1; such an attribute (or one of no type) is refused before conversion.
Status check_numeric(const std::string& name, const draco::PointAttribute& att, const char* what) {
  const draco::DataType t = att.data_type();
  if (t == draco::DT_BOOL || t == draco::DT_INVALID || t >= draco::DT_TYPES_COUNT)
    return FormatError(quoted(name) + ": Draco " + what + " attribute has data type " + std::to_string(int(t)) +
                       " (an integer or float type is required)");
  return Status::Ok();
}

}  // namespace

StatusOr<Mesh> decode_draco_named(const std::string& name, const uint8_t* data, size_t size,
                                  const MeshLimits& limits) {
  SLF_RETURN_IF_ERROR(DracoPrecheck(name, data, size, limits).run());

  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(data), size);
  draco::Decoder decoder;
  std::unique_ptr<draco::PointCloud> cloud;
  const draco::Mesh* dm = nullptr;  // null for a point cloud
  auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
  if (!type.ok()) return FormatError(quoted(name) + ": Draco header: " + type.status().error_msg_string());
  if (type.value() == draco::TRIANGULAR_MESH) {
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) return FormatError(quoted(name) + ": Draco decoder: " + decoded.status().error_msg_string());
    std::unique_ptr<draco::Mesh> mesh_ptr = std::move(decoded).value();
    dm = mesh_ptr.get();
    cloud = std::move(mesh_ptr);
  } else {
    auto decoded = decoder.DecodePointCloudFromBuffer(&buffer);
    if (!decoded.ok()) return FormatError(quoted(name) + ": Draco decoder: " + decoded.status().error_msg_string());
    cloud = std::move(decoded).value();
  }

  const uint64_t points = cloud->num_points();
  const uint64_t faces = dm ? dm->num_faces() : 0;
  if (points > limits.max_vertices || faces > limits.max_triangles)
    return LimitExceeded(quoted(name) + ": decoded Draco mesh has " + std::to_string(points) + " points and " +
                         std::to_string(faces) + " faces, over the limits");
  const draco::PointAttribute* pos = cloud->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!pos || pos->num_components() != 3)
    return FormatError(quoted(name) + ": Draco mesh has no 3-component POSITION attribute");
  SLF_RETURN_IF_ERROR(check_numeric(name, *pos, "POSITION"));

  // Point -> original vertex index; identity when the data carries no vertex ids.
  std::vector<uint32_t> vertex_of(points);
  uint64_t vertices = points;
  const int id_att = cloud->GetAttributeIdByMetadataEntry("name", kVertexIdName);
  if (id_att >= 0) {
    const draco::PointAttribute* ids = cloud->attribute(id_att);
    if (ids->num_components() != 1)
      return FormatError(quoted(name) + ": Draco attribute '" + kVertexIdName + "' has " +
                         std::to_string(int(ids->num_components())) + " components, 1 expected");
    int64_t max_id = -1;
    for (uint64_t p = 0; p < points; ++p) {
      int32_t id = -1;
      ids->ConvertValue<int32_t>(ids->mapped_index(draco::PointIndex(uint32_t(p))), 1, &id);
      if (id < 0 || uint64_t(id) >= points)
        return FormatError(quoted(name) + ": Draco point " + std::to_string(p) + " has vertex id " +
                           std::to_string(id) + ", outside [0, " + std::to_string(points) + ")");
      vertex_of[p] = uint32_t(id);
      max_id = std::max<int64_t>(max_id, id);
    }
    vertices = uint64_t(max_id + 1);
  }
  // The first point of each vertex supplies its attributes (split points agree).
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> point_of(vertices, kNone);
  for (uint64_t p = 0; p < points; ++p)
    if (point_of[vertex_of[p]] == kNone) point_of[vertex_of[p]] = uint32_t(p);
  for (uint64_t v = 0; v < vertices; ++v)
    if (point_of[v] == kNone)
      return FormatError(quoted(name) + ": Draco vertex ids skip vertex " + std::to_string(v) + " of " +
                         std::to_string(vertices));

  Mesh mesh;
  mesh.positions.resize(vertices);
  for (uint64_t v = 0; v < vertices; ++v) {
    const auto avi = pos->mapped_index(draco::PointIndex(point_of[v]));
    if (!pos->ConvertValue<float>(avi, 3, &mesh.positions[v].x))
      return FormatError(quoted(name) + ": Draco POSITION value " + std::to_string(v) + " cannot be read as float");
  }
  mesh.triangles.resize(faces);
  for (uint64_t f = 0; f < faces; ++f) {
    const draco::Mesh::Face& face = dm->face(draco::FaceIndex(uint32_t(f)));
    for (int k = 0; k < 3; ++k) {
      const uint32_t p = face[k].value();
      if (p >= points)
        return FormatError(quoted(name) + ": Draco face " + std::to_string(f) + " refers to point " +
                           std::to_string(p) + " of " + std::to_string(points));
      mesh.triangles[f][k] = vertex_of[p];
    }
  }
  if (const auto* att = cloud->GetNamedAttribute(draco::GeometryAttribute::NORMAL)) {
    if (att->num_components() == 3) {
      SLF_RETURN_IF_ERROR(check_numeric(name, *att, "NORMAL"));
      mesh.normals.resize(vertices);
      for (uint64_t v = 0; v < vertices; ++v)
        att->ConvertValue<float>(att->mapped_index(draco::PointIndex(point_of[v])), 3, &mesh.normals[v].x);
    }
  }
  if (const auto* att = cloud->GetNamedAttribute(draco::GeometryAttribute::TEX_COORD)) {
    if (att->num_components() == 2) {
      SLF_RETURN_IF_ERROR(check_numeric(name, *att, "TEX_COORD"));
      mesh.texcoords.resize(vertices);
      for (uint64_t v = 0; v < vertices; ++v)
        att->ConvertValue<float>(att->mapped_index(draco::PointIndex(point_of[v])), 2, &mesh.texcoords[v].x);
    }
  }
  if (const auto* att = cloud->GetNamedAttribute(draco::GeometryAttribute::COLOR)) {
    const int n = att->num_components();
    if (n == 3 || n == 4) {
      mesh.colours.resize(vertices);
      const bool as_float = att->data_type() == draco::DT_FLOAT32 || att->data_type() == draco::DT_FLOAT64;
      for (uint64_t v = 0; v < vertices; ++v) {
        const auto avi = att->mapped_index(draco::PointIndex(point_of[v]));
        std::array<uint8_t, 4> c{0, 0, 0, 255};
        if (att->data_type() == draco::DT_UINT8) {
          att->GetValue(avi, c.data());
          if (n == 3) c[3] = 255;
        } else if (as_float) {
          float f[4] = {0, 0, 0, 1};
          att->ConvertValue<float>(avi, int8_t(n), f);
          for (int k = 0; k < 4; ++k) c[k] = unit_to_u8(f[k]);
        } else if (att->data_type() == draco::DT_UINT16) {
          uint16_t s[4] = {0, 0, 0, 65535};
          att->GetValue(avi, s);  // reads exactly n components
          for (int k = 0; k < 4; ++k) c[k] = uint8_t(s[k] >> 8);
        } else {
          return Unsupported(quoted(name) + ": Draco COLOR attribute of data type " +
                             std::to_string(int(att->data_type())) + " (uint8, uint16 or float are read)");
        }
        mesh.colours[v] = c;
      }
    }
  }
  canonicalize_triangles(&mesh);
  SLF_RETURN_IF_ERROR(check_mesh(name, mesh, limits));
  return mesh;
}

}  // namespace mesh_detail

using namespace mesh_detail;

StatusOr<std::vector<uint8_t>> encode_draco(const Mesh& mesh, const DracoOptions& options) {
  const std::string name = "Draco encoder";
  MeshLimits unlimited;
  unlimited.max_vertices = uint64_t(std::numeric_limits<int32_t>::max());
  unlimited.max_triangles = uint64_t(std::numeric_limits<int32_t>::max()) / 3;
  SLF_RETURN_IF_ERROR(check_mesh(name, mesh, unlimited));
  if (options.position_bits != 0 && (options.position_bits < 8 || options.position_bits > 30))
    return InvalidArgument("Draco position_bits " + std::to_string(options.position_bits) +
                           ": 0 (lossless) or 8..30 expected");
  if (options.speed < 0 || options.speed > 10)
    return InvalidArgument("Draco speed " + std::to_string(options.speed) + ": 0..10 expected");
  if (mesh.positions.empty()) return InvalidArgument("Draco cannot encode a mesh without vertices");

  const size_t n = mesh.positions.size();
  draco::Mesh dm;
  dm.set_num_points(uint32_t(n));
  dm.SetNumFaces(mesh.triangles.size());
  std::vector<bool> referenced(n, false);
  bool any_degenerate = false;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    dm.SetFace(draco::FaceIndex(uint32_t(f)),
               {draco::PointIndex(t[0]), draco::PointIndex(t[1]), draco::PointIndex(t[2])});
    for (uint32_t v : t) referenced[v] = true;
    any_degenerate = any_degenerate || t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
  }
  add_attribute(&dm, draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32, false, mesh.positions.data(), n);
  if (!mesh.normals.empty())
    add_attribute(&dm, draco::GeometryAttribute::NORMAL, 3, draco::DT_FLOAT32, false, mesh.normals.data(), n);
  if (!mesh.colours.empty())
    add_attribute(&dm, draco::GeometryAttribute::COLOR, 4, draco::DT_UINT8, true, mesh.colours.data(), n);
  if (!mesh.texcoords.empty())
    add_attribute(&dm, draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32, false, mesh.texcoords.data(), n);
  if (options.carry_vertex_ids) {
    std::vector<int32_t> ids(n);
    for (size_t i = 0; i < n; ++i) ids[i] = int32_t(i);
    const int id = add_attribute(&dm, draco::GeometryAttribute::GENERIC, 1, draco::DT_INT32, false, ids.data(), n);
    auto metadata = std::make_unique<draco::AttributeMetadata>();
    metadata->AddEntryString("name", kVertexIdName);
    dm.AddAttributeMetadata(id, std::move(metadata));
  }

  draco::Encoder encoder;
  encoder.SetSpeedOptions(options.speed, options.speed);
  if (options.position_bits > 0)
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, options.position_bits);
  // Edgebreaker drops vertices no face uses and faces with a repeated index; sequential
  // encoding keeps every point and face, so it is used when either occurs.
  bool all_referenced = !mesh.triangles.empty();
  for (size_t i = 0; i < n && all_referenced; ++i) all_referenced = referenced[i];
  const bool edgebreaker = all_referenced && !any_degenerate;
  encoder.SetEncodingMethod(edgebreaker ? draco::MESH_EDGEBREAKER_ENCODING : draco::MESH_SEQUENTIAL_ENCODING);

  draco::EncoderBuffer out;
  // Draco cannot decode a mesh without faces, but decodes a point cloud into one.
  const draco::Status status =
      mesh.triangles.empty() ? encoder.EncodePointCloudToBuffer(dm, &out) : encoder.EncodeMeshToBuffer(dm, &out);
  if (!status.ok()) return Internal("Draco encoder: " + status.error_msg_string());
  return std::vector<uint8_t>(reinterpret_cast<const uint8_t*>(out.data()),
                              reinterpret_cast<const uint8_t*>(out.data()) + out.size());
}

StatusOr<Mesh> decode_draco(const uint8_t* data, size_t size, const MeshLimits& limits) {
  return decode_draco_named("Draco data", data, size, limits);
}

}  // namespace slf
