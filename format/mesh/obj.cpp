// Wavefront OBJ: v (optionally with r g b), vt, vn and f lines; other statements skipped.
// OBJ indexes positions, texture coordinates and normals separately, the Mesh once per
// vertex: vertex i keeps position i and the first (vt, vn) pair a face gives it; a corner
// that pairs the position with a different (vt, vn) gets a new vertex appended. So file
// positions keep their indices and order.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <string_view>
#include <tuple>

#include "format/core/file_io.h"
#include "format/mesh/mesh_internal.h"

namespace slf::mesh_detail {
namespace {

std::vector<std::string_view> words_of(std::string_view line) {
  std::vector<std::string_view> w;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) w.push_back(line.substr(i, j - i));
    i = j;
  }
  return w;
}

bool parse_float(std::string_view s, float* out) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(*out);
}

// The last map_Kd of the named material (or of any material when none is named).
std::string texture_from_mtl(const std::string& mtl_path, const std::string& material) {
  auto bytes = read_file(mtl_path, uint64_t(16) << 20);
  if (!bytes.ok()) return "";
  std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
  std::string current, found, any;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const auto w = words_of(text.substr(pos, nl - pos));
    pos = nl + 1;
    if (w.size() >= 2 && w[0] == "newmtl") current = std::string(w[1]);
    if (w.size() >= 2 && w[0] == "map_Kd") {
      const std::string name(w.back());  // options such as -s u v w come before the name
      if (current == material) found = name;
      if (any.empty()) any = name;
    }
  }
  const std::string chosen = found.empty() ? any : found;
  if (chosen.empty()) return "";
  const std::filesystem::path tex(chosen);
  return tex.is_absolute() ? chosen : (std::filesystem::path(mtl_path).parent_path() / tex).string();
}

}  // namespace

StatusOr<Mesh> read_obj(const std::string& path, const std::vector<uint8_t>& bytes, const MeshLimits& limits) {
  std::vector<glm::vec3> positions, normals_in;
  std::vector<std::array<uint8_t, 4>> colours_in;
  std::vector<glm::vec2> uvs_in;
  bool any_colour = false;
  struct Corner {
    int64_t v, vt, vn;  // 0-based; -1 when absent
  };
  std::vector<std::vector<Corner>> faces;
  uint64_t triangle_count = 0;
  std::string mtllib, first_material;

  std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    const auto w = words_of(line);
    if (w.empty() || w[0][0] == '#') continue;
    auto error = [&](const std::string& m) {
      return FormatError(quoted(path) + " line " + std::to_string(line_no) + ": " + m + ", got \"" + std::string(line) + "\"");
    };
    if (w[0] == "v") {
      glm::vec3 p;
      if ((w.size() != 4 && w.size() != 5 && w.size() != 7) || !parse_float(w[1], &p.x) || !parse_float(w[2], &p.y) ||
          !parse_float(w[3], &p.z))
        return error("v: expected x y z [w] or x y z r g b");
      if (positions.size() >= limits.max_vertices)
        return LimitExceeded(quoted(path) + " line " + std::to_string(line_no) + ": more than " +
                             std::to_string(limits.max_vertices) + " vertices");
      positions.push_back(p);
      std::array<uint8_t, 4> c{255, 255, 255, 255};
      if (w.size() == 7) {
        float rgb[3];
        for (int k = 0; k < 3; ++k) {
          if (!parse_float(w[size_t(4 + k)], &rgb[k])) return error("v: colour components must be numbers");
          c[size_t(k)] = unit_to_u8(rgb[k]);
        }
        any_colour = true;
      }
      colours_in.push_back(c);
    } else if (w[0] == "vt") {
      glm::vec2 t;
      if (w.size() < 2 || w.size() > 4 || !parse_float(w[1], &t.x) || (w.size() >= 3 && !parse_float(w[2], &t.y)))
        return error("vt: expected u [v [w]]");
      if (w.size() < 3) t.y = 0.f;
      if (uvs_in.size() >= limits.max_vertices) return error("vt: too many texture coordinates");
      uvs_in.push_back(t);
    } else if (w[0] == "vn") {
      glm::vec3 n;
      if (w.size() != 4 || !parse_float(w[1], &n.x) || !parse_float(w[2], &n.y) || !parse_float(w[3], &n.z))
        return error("vn: expected x y z");
      if (normals_in.size() >= limits.max_vertices) return error("vn: too many normals");
      normals_in.push_back(n);
    } else if (w[0] == "f") {
      if (w.size() < 4) return error("f: a face needs 3 or more vertices");
      std::vector<Corner> face;
      for (size_t k = 1; k < w.size(); ++k) {
        // v, v/vt, v//vn or v/vt/vn; negative indices count back from the latest element.
        int64_t idx[3] = {0, 0, 0};
        bool present[3] = {false, false, false};
        std::string_view s = w[k];
        for (int part = 0; part < 3; ++part) {
          const size_t slash = s.find('/');
          const std::string_view piece = s.substr(0, slash);
          if (!piece.empty()) {
            auto r = std::from_chars(piece.data(), piece.data() + piece.size(), idx[part]);
            if (r.ec != std::errc() || r.ptr != piece.data() + piece.size())
              return error("f: vertex " + std::to_string(k) + " (\"" + std::string(w[k]) + "\") is not v[/vt][/vn]");
            present[part] = true;
          } else if (part == 0) {
            return error("f: vertex " + std::to_string(k) + " has no position index");
          }
          if (slash == std::string_view::npos) break;
          s = s.substr(slash + 1);
          if (part == 2) return error("f: vertex " + std::to_string(k) + " has more than three indices");
        }
        const size_t counts[3] = {positions.size(), uvs_in.size(), normals_in.size()};
        static const char* kWhat[3] = {"position", "texture coordinate", "normal"};
        Corner c{-1, -1, -1};
        int64_t* out[3] = {&c.v, &c.vt, &c.vn};
        for (int part = 0; part < 3; ++part) {
          if (!present[part]) continue;
          const int64_t i = idx[part];
          const int64_t resolved = i > 0 ? i - 1 : int64_t(counts[part]) + i;
          if (i == 0 || resolved < 0 || resolved >= int64_t(counts[part]))
            return OutOfRange(quoted(path) + " line " + std::to_string(line_no) + ": f: " + kWhat[part] + " index " +
                              std::to_string(i) + " is " + (i == 0 ? "0 (OBJ counts from 1)" : "out of range") +
                              "; " + std::to_string(counts[part]) + " defined so far");
          *out[part] = resolved;
        }
        face.push_back(c);
      }
      triangle_count += face.size() - 2;
      if (triangle_count > limits.max_triangles)
        return LimitExceeded(quoted(path) + " line " + std::to_string(line_no) + ": more than " +
                             std::to_string(limits.max_triangles) + " triangles");
      faces.push_back(std::move(face));
    } else if (w[0] == "mtllib" && w.size() >= 2) {
      if (mtllib.empty()) mtllib = std::string(line.substr(line.find("mtllib") + 6));
    } else if (w[0] == "usemtl" && w.size() >= 2) {
      if (first_material.empty()) first_material = std::string(w[1]);
    }
    // o, g, s, l, p, vp and other statements do not change the triangle mesh.
  }

  Mesh mesh;
  mesh.positions = positions;
  bool any_uv = false, any_normal = false;
  for (const auto& f : faces)
    for (const Corner& c : f) {
      any_uv = any_uv || c.vt >= 0;
      any_normal = any_normal || c.vn >= 0;
    }
  // Vertex i keeps the first (vt, vn) pair it is used with; other pairs become new vertices.
  std::vector<std::pair<int64_t, int64_t>> pair_of(positions.size(), {-2, -2});
  std::map<std::tuple<int64_t, int64_t, int64_t>, uint32_t> extra;
  std::vector<int64_t> source_position(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) source_position[i] = int64_t(i);
  auto vertex_for = [&](const Corner& c) -> StatusOr<uint32_t> {
    auto& p = pair_of[size_t(c.v)];
    if (p.first == -2) p = {c.vt, c.vn};
    if (p == std::make_pair(c.vt, c.vn)) return uint32_t(c.v);
    auto [it, inserted] = extra.try_emplace({c.v, c.vt, c.vn}, uint32_t(source_position.size()));
    if (inserted) {
      if (source_position.size() >= limits.max_vertices)
        return LimitExceeded(quoted(path) + ": splitting vertices by texture coordinate/normal gives more than " +
                             std::to_string(limits.max_vertices) + " vertices");
      source_position.push_back(c.v);
      pair_of.push_back({c.vt, c.vn});
    }
    return it->second;
  };
  mesh.triangles.reserve(triangle_count);
  for (const auto& f : faces) {
    uint32_t ids[3];
    SLF_ASSIGN_OR_RETURN(ids[0], vertex_for(f[0]));
    for (size_t k = 1; k + 1 < f.size(); ++k) {
      SLF_ASSIGN_OR_RETURN(ids[1], vertex_for(f[k]));
      SLF_ASSIGN_OR_RETURN(ids[2], vertex_for(f[k + 1]));
      mesh.triangles.push_back({ids[0], ids[1], ids[2]});
    }
  }
  const size_t n = source_position.size();
  mesh.positions.resize(n);
  for (size_t i = positions.size(); i < n; ++i) mesh.positions[i] = positions[size_t(source_position[i])];
  if (any_colour) {
    mesh.colours.resize(n);
    for (size_t i = 0; i < n; ++i) mesh.colours[i] = colours_in[size_t(source_position[i])];
  }
  if (any_uv) {
    mesh.texcoords.assign(n, glm::vec2(0.f));
    for (size_t i = 0; i < n; ++i)
      if (pair_of[i].first >= 0) mesh.texcoords[i] = uvs_in[size_t(pair_of[i].first)];
  }
  if (any_normal) {
    mesh.normals.assign(n, glm::vec3(0.f));
    for (size_t i = 0; i < n; ++i)
      if (pair_of[i].second >= 0) mesh.normals[i] = normals_in[size_t(pair_of[i].second)];
  }
  if (!mtllib.empty()) {
    const auto first = mtllib.find_first_not_of(" \t");
    const auto last = mtllib.find_last_not_of(" \t\r");
    if (first != std::string::npos) {
      const std::filesystem::path lib(mtllib.substr(first, last - first + 1));
      const std::string mtl_path = lib.is_absolute() ? lib.string() : (std::filesystem::path(path).parent_path() / lib).string();
      mesh.texture_path = texture_from_mtl(mtl_path, first_material);
    }
  }
  SLF_RETURN_IF_ERROR(check_mesh(path, mesh, limits));
  return mesh;
}

}  // namespace slf::mesh_detail
