// Makes the conformance vectors of spec/vectors/ (spec/vectors/README.md says what each file
// holds): small .slf files and, for each, a JSON of what a reader must read from it, plus
// cells.json, the leaves of tie directions. Deterministic, so the committed files are checked
// by regenerating them:
//
//   slf_make_test_vectors OUT_DIR            writes every vector into OUT_DIR
//   slf_make_test_vectors --check DIR        regenerates into a temporary folder and compares
//                                            each file with DIR's byte for byte (exit 1 if not)
//
// Expected samples come from the codec (decode_unit of the in-memory coded units, placed by
// UnitLayout), not from the reader, so the reader test that reads the files checks the
// container and the reader against the codec. Lookups, stencils and cells come from the
// reference reader and geometry library: they pin what those compute.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "format/codec/unit_layout.h"
#include "format/container/chunks.h"
#include "format/container/field_writer.h"
#include "format/core/crc32c.h"
#include "format/geometry/directional_sphere.h"
#include "slf/advanced.h"
#include "slf/field.h"

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace slf {
namespace {

enum class Content { kSmooth, kNoise };

struct VectorSpec {
  const char* name;
  PositionalBase base;
  int positional_level;
  int directional_level;
  DirectionalMap map;
  int channels;
  AlphaMode alpha_mode;
  bool vq;
  bool zstd;
  double alpha;
  int group_size;
  Content content;
  MeshEncoding mesh;
  bool store_mesh;
  bool minus128;  // a -128 (0x80) detail byte planted in the stream or a detail table entry
};

// Every base, both maps, RGB and RGBA (straight and premultiplied), VQ on and off, zstd on
// and off, raw, Draco and omitted meshes, an all-256-subblock unit, -128 detail bytes, a
// tiled level (<= 5) and a level whose spheres span units (6). The all-256 unit needs a full
// unit of noise: 130 bipyramid vertices at level 2 fill unit 0 (128 spheres) and start unit 1.
const VectorSpec kVectors[] = {
    {"oct_l2_octahedral_rgb_vq", PositionalBase::kOctahedron, 0, 2, DirectionalMap::kOctahedral, 3, AlphaMode::kNone,
     true, false, 0.3, 8, Content::kSmooth, MeshEncoding::kRaw, true, true},
    {"ico_l3_equalarea_rgba_novq_zstd", PositionalBase::kIcosahedron, 0, 3, DirectionalMap::kEqualArea, 4,
     AlphaMode::kStraight, false, true, 0.2, 8, Content::kSmooth, MeshEncoding::kDraco, true, false},
    {"bip_l2_octahedral_rgb_novq_all256", PositionalBase::kBipyramid16, 2, 2, DirectionalMap::kOctahedral, 3,
     AlphaMode::kNone, false, false, 1.0, 8, Content::kNoise, MeshEncoding::kRaw, true, true},
    {"ico_l4_equalarea_rgba_premultiplied_vq_g1", PositionalBase::kIcosahedron, 0, 4, DirectionalMap::kEqualArea, 4,
     AlphaMode::kPremultiplied, true, false, 0.15, 1, Content::kSmooth, MeshEncoding::kRaw, true, false},
    {"oct_l6_octahedral_rgb_vq_zstd_mesh_omitted", PositionalBase::kOctahedron, 0, 6, DirectionalMap::kOctahedral, 3,
     AlphaMode::kNone, true, true, 0.05, 4, Content::kSmooth, MeshEncoding::kRaw, false, false},
};

std::string hex_double(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%a", v);
  return b;
}

std::string hex_bytes(const uint8_t* p, size_t n) {
  static const char* kDigits = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (size_t i = 0; i < n; ++i) {
    s[2 * i] = kDigits[p[i] >> 4];
    s[2 * i + 1] = kDigits[p[i] & 15];
  }
  return s;
}

std::string hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

uint8_t synthetic(const VectorSpec& spec, int64_t v, int r, int c, int k, uint64_t& noise) {
  if (spec.content == Content::kNoise) {
    noise = noise * 6364136223846793005ull + 1442695040888963407ull;
    return uint8_t(noise >> 56);
  }
  if (k == 3) return uint8_t(std::lround(127.5 + 127.5 * std::cos(0.4 * r + 0.9 * double(v))));  // alpha
  const double x = 127.5 + 100 * std::sin(0.31 * r + 0.7 * double(v) + 1.3 * k) * std::cos(0.23 * c - 0.4 * double(v));
  return uint8_t(std::lround(std::clamp(x + double((r * 7 + c * 3 + k) % 9), 0.0, 255.0)));
}

// Plants -128 in the first detail of the first unit: its stream bytes (no VQ) or the table
// entry it refers to (VQ; then every detail using that entry reads -128 in every channel).
std::string plant_minus128(EncodedGroup& g, int channels, bool vq) {
  EncodedUnit& u = g.units[0];
  const bool all = u.nonnull_subblocks == kSubblockCount;
  for (int sb = 0; sb < kSubblockCount; ++sb) {
    const int R = sb / kSubblocksPerRow, Q = sb % kSubblocksPerRow;
    if (R < 2 && Q < 2) continue;  // subblocks 0, 1, 16, 17 hold the LL3 averages
    if (u.tags[size_t(sb)] == 0 && !all) continue;
    const unsigned slot = (u.tags[size_t(sb)] - 1u) & 0xFFu;
    const uint32_t index = u.offsets[slot];
    if (!vq) {
      for (int c = 0; c < channels; ++c) u.stream[size_t(index) * size_t(channels) + size_t(c)] = 0x80;
      return "unit 0, stream entry " + std::to_string(index) + " (subblock " + std::to_string(sb) +
             "): every channel byte 0x80";
    }
    const uint8_t e = u.stream[index];
    for (int c = 0; c < channels; ++c) g.table->data[size_t(e) * size_t(channels) + size_t(c)] = 0x80;
    return "group 0, colour table entry " + std::to_string(e) + " (used by unit 0's stream entry " +
           std::to_string(index) + ", subblock " + std::to_string(sb) + "): every channel byte 0x80";
  }
  return "";
}

// Compact and diffable: one line per top-level key, and one per element of a top-level array.
std::string layout_json(const Json& j) {
  std::string out = "{\n";
  size_t n = 0;
  for (auto it = j.begin(); it != j.end(); ++it, ++n) {
    out += ' ';  // appended piece by piece: GCC 12's -Wrestrict misreads " " + std::string
    out += Json(it.key()).dump();
    out += ": ";
    if (it->is_array() && !it->empty() && it->front().is_structured()) {
      out += "[\n";
      for (size_t i = 0; i < it->size(); ++i) {
        out += "  ";
        out += (*it)[i].dump();
        out += i + 1 < it->size() ? ",\n" : "\n";
      }
      out += " ]";
    } else {
      out += it->dump();
    }
    out += n + 1 < j.size() ? ",\n" : "\n";
  }
  return out + "}\n";
}

Json vec3_hex(const glm::dvec3& d) { return Json::array({hex_double(d.x), hex_double(d.y), hex_double(d.z)}); }

Json rgba_json(const Rgba& c, int channels) {
  Json a = Json::array();
  for (int k = 0; k < channels; ++k) a.push_back(int(c[size_t(k)]));
  return a;
}

// Lookup directions: the axes with signed zeros, lattice points of several levels, huge,
// tiny and generic directions.
std::vector<glm::dvec3> lookup_directions() {
  return {{0, 0, 1},       {-0.0, 0, -1},   {1, -0.0, 0},     {0, 1, -0.0},       {1, 1, 1},
          {-1, 1, -1},     {1, 2, 1},       {3, -1, 0},       {0.3, -0.2, 0.9},   {-0.6, 0.7, 0.2},
          {std::ldexp(1.0, 600), std::ldexp(1.0, 600), 0},     {std::ldexp(5.0, -1074), 0, std::ldexp(-3.0, -1074)}};
}

Status write_vector(const VectorSpec& spec, const fs::path& dir) {
  FieldDescription d;
  d.positional_base = spec.base;
  d.positional_level = spec.positional_level;
  d.directional_level = spec.directional_level;
  d.directional_map = spec.map;
  d.group_size = spec.group_size;
  d.vq = spec.vq;
  d.channels = spec.channels;
  d.alpha_mode = spec.alpha_mode;
  d.vertex_count = uint64_t(positional_vertex_count(spec.base, spec.positional_level));
  d.centre = {0.25, -0.5, 1.0};
  d.radius = 2.0;
  SLF_ASSIGN_OR_RETURN(UnitLayout layout, UnitLayout::Create(spec.directional_level, int64_t(d.vertex_count)));
  WriterOptions wo = spec.zstd ? WriterOptions::all_zstd(3) : WriterOptions{};
  wo.mesh_encoding = spec.mesh;
  wo.store_generated_mesh = spec.store_mesh;
  const fs::path slf_path = dir / (std::string(spec.name) + ".slf");
  SLF_ASSIGN_OR_RETURN(auto writer, FieldWriter::Create(slf_path.string(), d, wo));

  const int w = layout.sphere_width(), h = layout.sphere_height(), ch = spec.channels;
  std::vector<uint8_t> sphere(size_t(w) * size_t(h) * size_t(ch));
  uint64_t noise = 0x51F0u;
  auto fill = [&](int64_t v) -> const uint8_t* {
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        for (int k = 0; k < ch; ++k)
          sphere[(size_t(r) * size_t(w) + size_t(c)) * size_t(ch) + size_t(k)] = synthetic(spec, v, r, c, k, noise);
    return sphere.data();
  };
  EncodeOptions eo;
  eo.channels = ch;
  eo.vq = spec.vq;
  eo.alpha = spec.alpha;
  eo.threads = 1;
  std::vector<EncodedGroup> groups;
  std::string planted;
  for (int64_t u = 0; u < layout.unit_count(); u += spec.group_size) {
    std::vector<UnitImage> units;
    for (int64_t k = u; k < std::min<int64_t>(layout.unit_count(), u + spec.group_size); ++k) {
      SLF_ASSIGN_OR_RETURN(UnitImage img, layout.gather_unit(k, ch, fill));
      units.push_back(std::move(img));
    }
    SLF_ASSIGN_OR_RETURN(EncodedGroup g, encode_group(units, eo));
    if (spec.minus128 && u == 0) planted = plant_minus128(g, ch, spec.vq);
    SLF_RETURN_IF_ERROR(writer->add_group(g));
    groups.push_back(std::move(g));
  }
  SLF_RETURN_IF_ERROR(writer->set_metadata("creator", "slf_make_test_vectors"));
  SLF_RETURN_IF_ERROR(writer->set_metadata("source", std::string("synthetic: ") + spec.name));
  SLF_RETURN_IF_ERROR(writer->finish());

  // The codec's reconstruction of every unit, from the groups in memory.
  std::vector<std::vector<uint8_t>> unit_pixels;
  int all_nonnull_units = 0;
  for (const EncodedGroup& g : groups) {
    for (const EncodedUnit& u : g.units) {
      const std::vector<uint8_t> offsets = serialise_offsets(u);
      const UnitView view = make_view(u, offsets, g.table ? &*g.table : nullptr, ch);
      SLF_RETURN_IF_ERROR(check_unit(view));
      std::vector<uint8_t> px(size_t(kUnitPixels) * size_t(ch));
      decode_unit(view, px.data());
      unit_pixels.push_back(std::move(px));
      all_nonnull_units += u.nonnull_subblocks == kSubblockCount ? 1 : 0;
    }
  }
  if (spec.content == Content::kNoise && all_nonnull_units == 0)
    return Internal(std::string(spec.name) + ": no unit has all 256 subblocks non-null");
  if (spec.minus128 && planted.empty()) return Internal(std::string(spec.name) + ": no detail to plant -128 in");

  Json j;
  j["file"] = std::string(spec.name) + ".slf";
  SLF_ASSIGN_OR_RETURN(auto field, Field::Open(slf_path.string()));
  const FileHeader& info = field->file_header();
  Json chunks = Json::array();
  for (const auto& c : info.chunks) chunks.push_back({{"type", c.type}, {"coding", c.coding}});
  j["header"] = {{"version_major", info.version_major}, {"version_minor", info.version_minor},
                 {"required_features", info.required_features}, {"file_size", info.file_size},
                 {"chunks", chunks}};
  j["description"] = {{"positional_kind", int(d.positional_kind)},
                      {"positional_base", int(d.positional_base)},
                      {"positional_level", d.positional_level},
                      {"directional_level", d.directional_level},
                      {"directional_map", int(d.directional_map)},
                      {"group_size", d.group_size},
                      {"vq", d.vq ? 1 : 0},
                      {"channels", d.channels},
                      {"colour_space", int(d.colour_space)},
                      {"alpha_mode", int(d.alpha_mode)},
                      {"vertex_count", d.vertex_count},
                      {"unit_count", layout.unit_count()},
                      {"centre", vec3_hex(d.centre)},
                      {"radius", hex_double(d.radius)},
                      {"width", w},
                      {"height", h}};
  j["features"] = {{"all_nonnull_units", all_nonnull_units}, {"minus128", planted}};

  // Every sample of every sphere (hex when a sphere has at most 2048 samples) and its CRC-32C.
  Json spheres = Json::array();
  std::vector<uint8_t> expected(sphere.size());
  for (uint64_t v = 0; v < d.vertex_count; ++v) {
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        const auto loc = layout.locate(int64_t(v), r, c);
        std::memcpy(&expected[(size_t(r) * size_t(w) + size_t(c)) * size_t(ch)],
                    &unit_pixels[size_t(loc.unit)][(size_t(loc.row) * kUnitSize + size_t(loc.col)) * size_t(ch)],
                    size_t(ch));
      }
    Json s = {{"vertex", v}, {"crc32c", hex32(crc32c(expected.data(), expected.size()))}};
    if (size_t(w) * size_t(h) <= 2048) s["samples"] = hex_bytes(expected.data(), expected.size());
    else s["samples_0_255"] = hex_bytes(expected.data(), std::min<size_t>(expected.size(), 256 * size_t(ch)));
    spheres.push_back(s);
  }
  j["spheres"] = spheres;

  // Lookups at every vertex for a few directions, both filters, from the reference reader.
  const DirectionalSphere& ds = slf::advanced::directional_sphere(*field);
  Json lookups = Json::array();
  for (const glm::dvec3& dir : lookup_directions()) {
    Json per_vertex_nearest = Json::array(), per_vertex_interpolated = Json::array();
    for (uint64_t v = 0; v < d.vertex_count; ++v) {
      SLF_ASSIGN_OR_RETURN(Rgba n, field->lookup(v, dir, Filter::kNearest));
      SLF_ASSIGN_OR_RETURN(Rgba i, field->lookup(v, dir, Filter::kInterpolated));
      per_vertex_nearest.push_back(rgba_json(n, ch));
      per_vertex_interpolated.push_back(rgba_json(i, ch));
    }
    SLF_ASSIGN_OR_RETURN(Cell cell, ds.locate(dir));
    lookups.push_back({{"direction", vec3_hex(dir)},
                       {"nearest_cell", {cell.row, cell.col}},
                       {"nearest", per_vertex_nearest},
                       {"interpolated", per_vertex_interpolated}});
  }
  j["lookups"] = lookups;

  // The mesh as a reader presents it: f32 vertices (as hex of the widened double), triangles
  // in canonical order.
  SLF_ASSIGN_OR_RETURN(const TriangleMesh* mesh, field->mesh());
  Json vertices = Json::array(), triangles = Json::array();
  for (const auto& p : mesh->vertices) vertices.push_back(vec3_hex(p));
  for (const auto& t : mesh->triangles) triangles.push_back({t[0], t[1], t[2]});
  j["mesh"] = {{"vertices", vertices}, {"triangles", triangles}};

  std::ofstream out(dir / (std::string(spec.name) + ".json"), std::ios::binary | std::ios::trunc);
  out << layout_json(j);
  if (!out) return IoError("cannot write " + (dir / (std::string(spec.name) + ".json")).string());
  return Status::Ok();
}

// Tie directions: lattice points of every level (components with a power-of-two sum), both
// signs of zero, huge and tiny magnitudes (2^+-600), denormals, the axes and octant corners.
std::vector<glm::dvec3> tie_directions() {
  const double big = std::ldexp(1.0, 600), small = std::ldexp(1.0, -600), den = std::ldexp(1.0, -1074);
  std::vector<glm::dvec3> d = {
      {0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0},
      {-0.0, 0, 1}, {0, -0.0, 1}, {-0.0, -0.0, 1}, {-0.0, -0.0, -1}, {1, -0.0, -0.0}, {-1, -0.0, 0},
      {0, 1, -0.0}, {-0.0, -1, -0.0}, {1, 1, 0}, {1, -0.0, 1}, {-0.0, 1, 1}, {-1, -1, -0.0},
      {1, 1, 1}, {-1, 1, -1}, {1, -1, 1}, {-1, -1, -1}, {1, 2, 1}, {2, 1, 1}, {1, 1, 2}, {3, 1, 0},
      {3, -1, 0}, {-1, 0, 3}, {1, 3, 4}, {5, 2, 1}, {-7, 1, 0}, {2, 3, 3}, {1, 1, 6}, {9, 3, 4},
      {1, 2, 13}, {11, -4, 1}, {5, -5, 6}, {17, 8, 7}, {1, 1, 30}, {100, 20, 8}, {0.5, 0.25, 0.25},
      {big, big, 0}, {big, 2 * big, big}, {-3 * big, big, 0}, {small, small, small}, {small, -2 * small, small},
      {big, small, 0}, {1, small, 0}, {1, -small, small}, {den, 0, 0}, {-den, 0, 0}, {0, 0, den},
      {den, den, 0}, {den, den, 2 * den}, {3 * den, den, -4 * den}, {-den, 0, 2 * den}, {den, -0.0, -den},
      {std::ldexp(1.0, -1022), std::ldexp(1.0, -1023), std::ldexp(1.0, -1023)}, {1, den, 0}, {big, den, -den},
      {0.3, -0.2, 0.9}, {-0.577, 0.577, -0.577}, {0.1, 0.7, -0.05}};
  return d;
}

Status write_cells(const fs::path& dir) {
  Json j;
  j["levels"] = Json::array();
  for (int l = 0; l <= kMaxDirectionalLevel; ++l) j["levels"].push_back(l);
  Json entries = Json::array();
  for (const glm::dvec3& dir : tie_directions()) {
    Json e;
    e["direction"] = vec3_hex(dir);
    for (DirectionalMap map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea}) {
      Json cells = Json::array(), stencils = Json::array();
      for (int l = 0; l <= kMaxDirectionalLevel; ++l) {
        SLF_ASSIGN_OR_RETURN(DirectionalSphere ds, DirectionalSphere::Create(l, map));
        SLF_ASSIGN_OR_RETURN(Cell c, ds.locate(dir));
        cells.push_back({c.row, c.col});
        const CellStencil st = ds.stencil(dir);
        Json s = Json::array();
        for (int k = 0; k < st.count; ++k)
          s.push_back({st.cells[size_t(k)].row, st.cells[size_t(k)].col, hex_double(double(st.weights[size_t(k)]))});
        stencils.push_back(s);
      }
      const char* key = map == DirectionalMap::kOctahedral ? "octahedral" : "equal_area";
      e[key] = {{"cells", cells}, {"stencils", stencils}};
    }
    entries.push_back(e);
  }
  j["directions"] = entries;
  std::ofstream out(dir / "cells.json", std::ios::binary | std::ios::trunc);
  out << layout_json(j);
  if (!out) return IoError("cannot write " + (dir / "cells.json").string());
  return Status::Ok();
}

Status write_all(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (const VectorSpec& v : kVectors) SLF_RETURN_IF_ERROR(write_vector(v, dir).with_context(v.name));
  return write_cells(dir);
}

std::vector<uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace
}  // namespace slf

int main(int argc, char** argv) {
  const bool check = argc == 3 && std::strcmp(argv[1], "--check") == 0;
  if (argc != 2 && !check) {
    std::fprintf(stderr, "usage: %s OUT_DIR | --check DIR\n", argv[0]);
    return 2;
  }
  if (!check) {
    const slf::Status s = slf::write_all(argv[1]);
    if (!s.ok()) std::fprintf(stderr, "%s\n", s.to_string().c_str());
    return s.ok() ? 0 : 1;
  }
  const fs::path committed = argv[2];
  const fs::path fresh = fs::temp_directory_path() / ("slf-vectors-" + std::to_string(::getpid()));
  const slf::Status s = slf::write_all(fresh);
  int bad = 0;
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.to_string().c_str());
    bad = 1;
  } else {
    for (const auto& e : fs::directory_iterator(fresh)) {
      const fs::path theirs = committed / e.path().filename();
      if (!fs::exists(theirs) || slf::slurp(e.path()) != slf::slurp(theirs)) {
        std::fprintf(stderr, "%s differs from a fresh generation (rerun slf_make_test_vectors %s)\n",
                     theirs.string().c_str(), committed.string().c_str());
        ++bad;
      }
    }
  }
  std::error_code ec;
  fs::remove_all(fresh, ec);
  return bad ? 1 : 0;
}
