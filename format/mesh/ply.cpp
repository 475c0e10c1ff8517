// PLY: ASCII, binary little-endian and big-endian bodies read through one value cursor, so
// the element logic exists once; every error names the file and the line (ASCII) or byte
// offset (binary). Writing is binary little-endian only.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "format/core/bytes.h"
#include "format/core/checked.h"
#include "format/mesh/mesh_internal.h"

namespace slf::mesh_detail {
namespace {

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool parse_type(const std::string& s, PlyType* t) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [name, type] : kNames)
    if (s == name) {
      *t = type;
      return true;
    }
  return false;
}

size_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8: case PlyType::kUint8: return 1;
    case PlyType::kInt16: case PlyType::kUint16: return 2;
    case PlyType::kInt32: case PlyType::kUint32: case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool is_float(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  size_t line = 0;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::string texture_file;
  size_t body_offset = 0;
  size_t body_line = 0;  // line number of the first body line (ASCII)
};

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

StatusOr<PlyHeader> parse_header(const std::string& path, const std::vector<uint8_t>& b) {
  PlyHeader h;
  size_t pos = 0, line_no = 0;
  bool have_format = false;
  PlyElement* current = nullptr;
  auto error = [&](const std::string& m) { return FormatError(quoted(path) + " line " + std::to_string(line_no) + ": " + m); };
  for (;;) {
    if (pos >= b.size()) return Truncated(quoted(path) + ": PLY header has no end_header line");
    const auto* start = b.data() + pos;
    const auto* nl = static_cast<const uint8_t*>(std::memchr(start, '\n', b.size() - pos));
    if (!nl) return Truncated(quoted(path) + ": PLY header has no end_header line");
    std::string line(reinterpret_cast<const char*>(start), size_t(nl - start));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = size_t(nl - b.data()) + 1;
    ++line_no;
    if (line_no == 1) continue;  // "ply", checked by the caller
    const std::vector<std::string> w = split_words(line);
    if (w.empty()) continue;
    if (w[0] == "end_header") break;
    if (w[0] == "comment") {
      // "comment TextureFile name" (MeshLab, Blender): the rest of the line is the name.
      if (w.size() >= 3 && w[1] == "TextureFile") {
        const size_t at = line.find("TextureFile") + std::strlen("TextureFile");
        h.texture_file = line.substr(line.find_first_not_of(" \t", at));
      }
    } else if (w[0] == "obj_info") {
    } else if (w[0] == "format") {
      if (w.size() != 3) return error("format line needs a format and a version");
      if (w[2] != "1.0") return Unsupported(quoted(path) + " line " + std::to_string(line_no) + ": PLY version " + w[2]);
      if (w[1] == "ascii") h.format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian") h.format = PlyFormat::kBinaryLittle;
      else if (w[1] == "binary_big_endian") h.format = PlyFormat::kBinaryBig;
      else return error("unknown format \"" + w[1] + "\"");
      have_format = true;
    } else if (w[0] == "element") {
      uint64_t count = 0;
      if (w.size() != 3 || std::from_chars(w[2].data(), w[2].data() + w[2].size(), count).ec != std::errc() ||
          std::to_string(count) != w[2])
        return error("element line needs a name and a non-negative count, got \"" + line + "\"");
      h.elements.push_back({w[1], count, {}, line_no});
      current = &h.elements.back();
    } else if (w[0] == "property") {
      if (!current) return error("property before any element");
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.is_list = true;
        if (!parse_type(w[2], &p.count_type) || !parse_type(w[3], &p.type)) return error("unknown list type in \"" + line + "\"");
        if (is_float(p.count_type)) return error("list count type must be an integer type, got " + w[2]);
        p.name = w[4];
      } else if (w.size() == 3) {
        if (!parse_type(w[1], &p.type)) return error("unknown property type \"" + w[1] + "\"");
        p.name = w[2];
      } else {
        return error("malformed property line \"" + line + "\"");
      }
      current->properties.push_back(p);
    } else {
      return error("unknown header keyword \"" + w[0] + "\"");
    }
  }
  if (!have_format) return FormatError(quoted(path) + ": PLY header has no format line");
  h.body_offset = pos;
  h.body_line = line_no + 1;
  return h;
}

// Reads one value at a time from an ASCII or binary body, knowing where it is.
class ValueCursor {
 public:
  ValueCursor(const std::string& path, const std::vector<uint8_t>& b, const PlyHeader& h)
      : path_(path), b_(b), format_(h.format), pos_(h.body_offset), line_(h.body_line) {}

  // Moves to the next value, so that where() names its line.
  void skip_space() {
    while (ascii() && pos_ < b_.size() && std::isspace(b_[pos_])) {
      if (b_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string where() const {
    return quoted(path_) + (format_ == PlyFormat::kAscii ? " line " + std::to_string(line_) : " byte offset " + std::to_string(pos_));
  }
  uint64_t remaining() const { return b_.size() - pos_; }
  bool ascii() const { return format_ == PlyFormat::kAscii; }

  Status number(PlyType t, double* out) {
    if (ascii()) return ascii_number(t, out, nullptr);
    return binary_number(t, out, nullptr);
  }
  Status integer(PlyType t, int64_t* out) {
    if (is_float(t)) {
      double d;
      SLF_RETURN_IF_ERROR(number(t, &d));
      if (!(d == std::floor(d)) || std::abs(d) > 9e15) return FormatError(where() + ": expected an integer, got " + std::to_string(d));
      *out = int64_t(d);
      return Status::Ok();
    }
    if (ascii()) return ascii_number(t, nullptr, out);
    return binary_number(t, nullptr, out);
  }

 private:
  Status binary_number(PlyType t, double* d, int64_t* i) {
    const size_t n = type_size(t);
    if (b_.size() - pos_ < n) return Truncated(where() + ": file ends inside a value");
    uint8_t v[8];
    std::memcpy(v, &b_[pos_], n);
    if (format_ == PlyFormat::kBinaryBig) std::reverse(v, v + n);
    pos_ += n;
    int64_t iv = 0;
    double dv = 0;
    switch (t) {
      case PlyType::kInt8: iv = int8_t(v[0]); break;
      case PlyType::kUint8: iv = v[0]; break;
      case PlyType::kInt16: iv = int16_t(load_u16le(v)); break;
      case PlyType::kUint16: iv = load_u16le(v); break;
      case PlyType::kInt32: iv = int32_t(load_u32le(v)); break;
      case PlyType::kUint32: iv = load_u32le(v); break;
      case PlyType::kFloat32: dv = load_f32le(v); break;
      case PlyType::kFloat64: dv = load_f64le(v); break;
    }
    if (d) *d = is_float(t) ? dv : double(iv);
    if (i) *i = iv;
    return Status::Ok();
  }

  Status ascii_number(PlyType t, double* d, int64_t* i) {
    skip_space();
    if (pos_ >= b_.size()) return Truncated(where() + ": file ends where a value is expected");
    size_t end = pos_;
    while (end < b_.size() && !std::isspace(b_[end])) ++end;
    const char* first = reinterpret_cast<const char*>(&b_[pos_]);
    const char* last = reinterpret_cast<const char*>(b_.data()) + end;
    const std::string token(first, last);
    if (is_float(t)) {
      double v = 0;
      auto r = std::from_chars(first, last, v);
      if (r.ec != std::errc() || r.ptr != last) return FormatError(where() + ": expected a number, got \"" + token + "\"");
      if (d) *d = v;
    } else {
      int64_t v = 0;
      auto r = std::from_chars(first, last, v);
      if (r.ec != std::errc() || r.ptr != last) return FormatError(where() + ": expected an integer, got \"" + token + "\"");
      if (d) *d = double(v);
      if (i) *i = v;
    }
    pos_ = end;
    return Status::Ok();
  }

  const std::string& path_;
  const std::vector<uint8_t>& b_;
  PlyFormat format_;
  size_t pos_;
  size_t line_;
};

enum class Slot { kNone, kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kAlpha, kU, kV };

Slot vertex_slot(const std::string& n) {
  if (n == "x") return Slot::kX;
  if (n == "y") return Slot::kY;
  if (n == "z") return Slot::kZ;
  if (n == "nx") return Slot::kNx;
  if (n == "ny") return Slot::kNy;
  if (n == "nz") return Slot::kNz;
  if (n == "red" || n == "r" || n == "diffuse_red") return Slot::kRed;
  if (n == "green" || n == "g" || n == "diffuse_green") return Slot::kGreen;
  if (n == "blue" || n == "b" || n == "diffuse_blue") return Slot::kBlue;
  if (n == "alpha" || n == "a" || n == "diffuse_alpha") return Slot::kAlpha;
  if (n == "u" || n == "s" || n == "texture_u" || n == "texture_s") return Slot::kU;
  if (n == "v" || n == "t" || n == "texture_v" || n == "texture_t") return Slot::kV;
  return Slot::kNone;
}

// The smallest number of bytes (binary) or characters (ASCII, "0 " per value) one record
// of the element can take: bounds the count a file of this size can honestly hold.
uint64_t min_record_size(const PlyElement& e, bool ascii) {
  uint64_t n = 0;
  for (const auto& p : e.properties) n += ascii ? 2 : (p.is_list ? type_size(p.count_type) : type_size(p.type));
  return std::max<uint64_t>(n, 1);
}

}  // namespace

StatusOr<Mesh> read_ply(const std::string& path, const std::vector<uint8_t>& bytes, const MeshLimits& limits) {
  SLF_ASSIGN_OR_RETURN(PlyHeader h, parse_header(path, bytes));
  Mesh mesh;
  if (!h.texture_file.empty()) {
    const std::filesystem::path tex(h.texture_file);
    mesh.texture_path = tex.is_absolute() ? tex.string() : (std::filesystem::path(path).parent_path() / tex).string();
  }
  ValueCursor cur(path, bytes, h);
  bool seen_vertex = false, seen_face = false;
  for (const PlyElement& e : h.elements) {
    const std::string at_line = quoted(path) + " line " + std::to_string(e.line);
    if (e.name == "tristrips")
      return Unsupported(at_line + ": PLY element \"tristrips\" is not read (use faces)");
    // +1: the last ASCII value needs no separator after it.
    if (e.count > (cur.remaining() + 1) / min_record_size(e, cur.ascii()))
      return Truncated(at_line + ": element " + e.name + " declares " + std::to_string(e.count) +
                       " records, more than the remaining " + std::to_string(cur.remaining()) + " bytes can hold");
    const bool is_vertex = e.name == "vertex" && !seen_vertex;
    const bool is_face = e.name == "face" && !seen_face;
    std::vector<Slot> slots(e.properties.size(), Slot::kNone);
    int face_list = -1;
    bool has[13] = {};
    if (is_vertex) {
      seen_vertex = true;
      if (e.count > limits.max_vertices)
        return LimitExceeded(at_line + ": " + std::to_string(e.count) + " vertices, over the limit of " +
                             std::to_string(limits.max_vertices));
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.is_list) continue;
        slots[k] = vertex_slot(p.name);
        const bool colour = slots[k] >= Slot::kRed && slots[k] <= Slot::kAlpha;
        if (colour && p.type != PlyType::kUint8 && !is_float(p.type))
          return Unsupported(at_line + ": colour property " + p.name + " of an integer type other than uchar");
        has[int(slots[k])] = true;
      }
      if (!has[int(Slot::kX)] || !has[int(Slot::kY)] || !has[int(Slot::kZ)])
        return FormatError(at_line + ": element vertex lacks one of the properties x, y, z");
      mesh.positions.resize(e.count);
      if (has[int(Slot::kNx)] && has[int(Slot::kNy)] && has[int(Slot::kNz)]) mesh.normals.resize(e.count);
      if (has[int(Slot::kRed)] && has[int(Slot::kGreen)] && has[int(Slot::kBlue)])
        mesh.colours.assign(e.count, {0, 0, 0, 255});
      if (has[int(Slot::kU)] && has[int(Slot::kV)]) mesh.texcoords.resize(e.count);
    } else if (is_face) {
      seen_face = true;
      for (size_t k = 0; k < e.properties.size(); ++k)
        if (e.properties[k].is_list && (e.properties[k].name == "vertex_indices" || e.properties[k].name == "vertex_index")) {
          face_list = int(k);
          break;
        }
      if (face_list < 0) return FormatError(at_line + ": element face has no vertex_indices list");
      if (is_float(e.properties[size_t(face_list)].type))
        return FormatError(at_line + ": face vertex indices must be of an integer type");
      if (e.count > limits.max_triangles)
        return LimitExceeded(at_line + ": " + std::to_string(e.count) + " faces, over the limit of " +
                             std::to_string(limits.max_triangles) + " triangles");
      mesh.triangles.reserve(e.count);
    }

    std::vector<int64_t> polygon;
    for (uint64_t r = 0; r < e.count; ++r) {
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.is_list) {
          cur.skip_space();
          const std::string list_at = cur.where();
          int64_t n = 0;
          SLF_RETURN_IF_ERROR(cur.integer(p.count_type, &n));
          if (n < 0 || uint64_t(n) > cur.remaining())
            return FormatError(list_at + ": " + e.name + " " + std::to_string(r) + " list " + p.name + " has length " +
                               std::to_string(n));
          const bool polygon_list = is_face && int(k) == face_list;
          if (polygon_list && n < 3)
            return FormatError(list_at + ": face " + std::to_string(r) + " has " + std::to_string(n) +
                               " vertices, 3 or more expected");
          polygon.clear();
          for (int64_t i = 0; i < n; ++i) {
            int64_t v = 0;
            if (polygon_list) {
              SLF_RETURN_IF_ERROR(cur.integer(p.type, &v));
              if (v < 0 || uint64_t(v) >= mesh.positions.size())
                return OutOfRange(list_at + ": face " + std::to_string(r) + " refers to vertex " + std::to_string(v) +
                                  " of " + std::to_string(mesh.positions.size()));
              polygon.push_back(v);
            } else {
              double ignored;
              SLF_RETURN_IF_ERROR(cur.number(p.type, &ignored));
            }
          }
          if (polygon_list) {
            if (mesh.triangles.size() + polygon.size() - 2 > limits.max_triangles)
              return LimitExceeded(list_at + ": more than " + std::to_string(limits.max_triangles) + " triangles");
            for (size_t i = 1; i + 1 < polygon.size(); ++i)
              mesh.triangles.push_back({uint32_t(polygon[0]), uint32_t(polygon[i]), uint32_t(polygon[i + 1])});
          }
          continue;
        }
        double v = 0;
        SLF_RETURN_IF_ERROR(cur.number(p.type, &v));
        if (!is_vertex) continue;
        const bool scaled = is_float(p.type);
        switch (slots[k]) {
          case Slot::kX: mesh.positions[r].x = float(v); break;
          case Slot::kY: mesh.positions[r].y = float(v); break;
          case Slot::kZ: mesh.positions[r].z = float(v); break;
          case Slot::kNx: if (!mesh.normals.empty()) mesh.normals[r].x = float(v); break;
          case Slot::kNy: if (!mesh.normals.empty()) mesh.normals[r].y = float(v); break;
          case Slot::kNz: if (!mesh.normals.empty()) mesh.normals[r].z = float(v); break;
          case Slot::kRed: case Slot::kGreen: case Slot::kBlue: case Slot::kAlpha:
            if (!mesh.colours.empty())
              mesh.colours[r][int(slots[k]) - int(Slot::kRed)] = scaled ? unit_to_u8(v) : uint8_t(v);
            break;
          case Slot::kU: if (!mesh.texcoords.empty()) mesh.texcoords[r].x = float(v); break;
          case Slot::kV: if (!mesh.texcoords.empty()) mesh.texcoords[r].y = float(v); break;
          case Slot::kNone: break;
        }
      }
      if (is_vertex) {
        auto finite = [](const float* p, int n) {
          for (int i = 0; i < n; ++i)
            if (!std::isfinite(p[i])) return false;
          return true;
        };
        if (!finite(&mesh.positions[r].x, 3) || (!mesh.normals.empty() && !finite(&mesh.normals[r].x, 3)) ||
            (!mesh.texcoords.empty() && !finite(&mesh.texcoords[r].x, 2)))
          return FormatError(cur.where() + ": vertex " + std::to_string(r) + " has a value that is not finite");
      }
    }
  }
  if (!seen_vertex) return FormatError(quoted(path) + ": PLY file has no vertex element");
  SLF_RETURN_IF_ERROR(check_mesh(path, mesh, limits));
  return mesh;
}

StatusOr<std::vector<uint8_t>> encode_ply(const Mesh& mesh) {
  MeshLimits unlimited;
  unlimited.max_vertices = uint64_t(std::numeric_limits<int32_t>::max());  // indices are written as int
  unlimited.max_triangles = std::numeric_limits<uint64_t>::max();
  SLF_RETURN_IF_ERROR(check_mesh("PLY writer", mesh, unlimited));
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    if (!std::isfinite(mesh.positions[i].x) || !std::isfinite(mesh.positions[i].y) || !std::isfinite(mesh.positions[i].z))
      return InvalidArgument("PLY writer: vertex " + std::to_string(i) + " has a position that is not finite");
  if (mesh.texture_path.find('\n') != std::string::npos)
    return InvalidArgument("PLY writer: the texture path contains a line break");
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by slf\n";
  if (!mesh.texture_path.empty()) header += "comment TextureFile " + mesh.texture_path + "\n";
  header += "element vertex " + std::to_string(mesh.positions.size()) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (!mesh.normals.empty()) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (!mesh.colours.empty())
    header += "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  if (!mesh.texcoords.empty()) header += "property float u\nproperty float v\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";
  ByteWriter w;
  w.append(header.data(), header.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) w.f32(mesh.positions[i][k]);
    if (!mesh.normals.empty())
      for (int k = 0; k < 3; ++k) w.f32(mesh.normals[i][k]);
    if (!mesh.colours.empty()) w.append(mesh.colours[i].data(), 4);
    if (!mesh.texcoords.empty()) {
      w.f32(mesh.texcoords[i].x);
      w.f32(mesh.texcoords[i].y);
    }
  }
  for (const auto& t : mesh.triangles) {
    w.u8(3);
    for (uint32_t v : t) w.u32(v);
  }
  return std::move(w.bytes());
}

}  // namespace slf::mesh_detail
