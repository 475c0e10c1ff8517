// The reader against the conformance vectors of spec/vectors/ (README there): every sample of
// every sphere (from the codec, when the vectors were made), lookups in both filters, the mesh,
// the header, in both open modes; and the geometry library against cells.json.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "format/core/crc32c.h"
#include "format/geometry/directional_sphere.h"
#include "slf/advanced.h"
#include "slf/field.h"

namespace slf {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const fs::path kDir = "spec/vectors";

Json load(const fs::path& p) {
  std::ifstream in(p);
  return Json::parse(in);
}

double hex(const Json& s) { return std::strtod(s.get<std::string>().c_str(), nullptr); }
glm::dvec3 vec3(const Json& a) { return {hex(a[0]), hex(a[1]), hex(a[2])}; }

std::string to_hex(const std::vector<uint8_t>& b) {
  static const char* kDigits = "0123456789abcdef";
  std::string s;
  for (uint8_t x : b) {
    s += kDigits[x >> 4];
    s += kDigits[x & 15];
  }
  return s;
}

std::vector<fs::path> field_vectors() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kDir))
    if (e.path().extension() == ".json" && e.path().filename() != "cells.json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(TestVectors, ThereAreFieldVectorsAndCells) {
  EXPECT_GE(field_vectors().size(), 5u);
  EXPECT_TRUE(fs::exists(kDir / "cells.json"));
  EXPECT_TRUE(fs::exists(kDir / "README.md"));
}

TEST(TestVectors, ReaderReadsEveryVectorAsExpectedInBothModes) {
  for (const fs::path& json_path : field_vectors()) {
    SCOPED_TRACE(json_path.string());
    const Json j = load(json_path);
    for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
      OpenOptions o;
      o.mode = mode;
      o.eager = true;
      auto opened = Field::Open((kDir / j["file"].get<std::string>()).string(), o);
      ASSERT_TRUE(opened.ok()) << opened.status().to_string();
      const Field& f = **opened;
      const FileHeader& info = f.file_header();
      EXPECT_EQ(info.version_minor, j["header"]["version_minor"].get<int>());
      EXPECT_EQ(info.required_features, j["header"]["required_features"].get<uint64_t>());
      ASSERT_EQ(info.chunks.size(), j["header"]["chunks"].size());
      for (size_t i = 0; i < info.chunks.size(); ++i) EXPECT_EQ(info.chunks[i].type, j["header"]["chunks"][i]["type"]);
      const Json& d = j["description"];
      const FieldDescription& desc = f.description();
      EXPECT_EQ(int(desc.positional_base), d["positional_base"].get<int>());
      EXPECT_EQ(desc.directional_level, d["directional_level"].get<int>());
      EXPECT_EQ(int(desc.directional_map), d["directional_map"].get<int>());
      EXPECT_EQ(desc.channels, d["channels"].get<int>());
      EXPECT_EQ(int(desc.alpha_mode), d["alpha_mode"].get<int>());
      EXPECT_EQ(desc.vq ? 1 : 0, d["vq"].get<int>());
      EXPECT_EQ(desc.vertex_count, d["vertex_count"].get<uint64_t>());
      EXPECT_EQ(f.unit_count(), d["unit_count"].get<uint64_t>());
      const int w = d["width"], h = d["height"], ch = d["channels"];

      LookupCursor cursor(f);
      for (const Json& s : j["spheres"]) {
        const uint64_t v = s["vertex"];
        auto sphere = f.decode_sphere(v);
        ASSERT_TRUE(sphere.ok()) << sphere.status().to_string();
        char crc[16];
        std::snprintf(crc, sizeof crc, "0x%08x", crc32c(sphere->data(), sphere->size()));
        EXPECT_EQ(crc, s["crc32c"].get<std::string>()) << "vertex " << v;
        const std::string hex_samples = to_hex(*sphere);
        if (s.contains("samples")) {
          EXPECT_EQ(hex_samples, s["samples"].get<std::string>()) << "vertex " << v;
        }
        if (s.contains("samples_0_255")) {
          EXPECT_EQ(hex_samples.substr(0, s["samples_0_255"].get<std::string>().size()), s["samples_0_255"]);
        }
        // Sample by sample as well, through the cursor (the incremental path).
        for (int r = 0; r < h; r += (h > 64 ? 7 : 1))
          for (int c = 0; c < w; c += (w > 64 ? 5 : 1)) {
            auto got = f.sample(v, {r, c}, &cursor);
            ASSERT_TRUE(got.ok());
            for (int k = 0; k < ch; ++k)
              ASSERT_EQ((*got)[size_t(k)], (*sphere)[(size_t(r) * size_t(w) + size_t(c)) * size_t(ch) + size_t(k)]);
          }
      }
      for (const Json& l : j["lookups"]) {
        const glm::dvec3 dir = vec3(l["direction"]);
        auto cell = slf::advanced::directional_sphere(f).locate(dir);
        ASSERT_TRUE(cell.ok());
        EXPECT_EQ(cell->row, l["nearest_cell"][0].get<int>());
        EXPECT_EQ(cell->col, l["nearest_cell"][1].get<int>());
        for (uint64_t v = 0; v < f.vertex_count(); ++v) {
          for (Filter filter : {Filter::kNearest, Filter::kInterpolated}) {
            auto got = f.lookup(v, dir, filter, &cursor);
            ASSERT_TRUE(got.ok()) << got.status().to_string();
            const Json& want = l[filter == Filter::kNearest ? "nearest" : "interpolated"][v];
            for (int k = 0; k < ch; ++k)
              EXPECT_EQ(int((*got)[size_t(k)]), want[size_t(k)].get<int>())
                  << "vertex " << v << (filter == Filter::kNearest ? " nearest" : " interpolated") << " channel " << k;
          }
        }
      }
      auto mesh = f.mesh();
      ASSERT_TRUE(mesh.ok()) << mesh.status().to_string();
      ASSERT_EQ((*mesh)->vertices.size(), j["mesh"]["vertices"].size());
      for (size_t i = 0; i < (*mesh)->vertices.size(); ++i) {
        const glm::dvec3 want = vec3(j["mesh"]["vertices"][i]);
        EXPECT_EQ((*mesh)->vertices[i], want) << "vertex " << i;
      }
      ASSERT_EQ((*mesh)->triangles.size(), j["mesh"]["triangles"].size());
      for (size_t i = 0; i < (*mesh)->triangles.size(); ++i)
        for (int k = 0; k < 3; ++k) EXPECT_EQ((*mesh)->triangles[i][size_t(k)], j["mesh"]["triangles"][i][size_t(k)]);
    }
  }
}

TEST(TestVectors, TieDirectionsFallInTheirCellsWithTheirStencils) {
  const Json j = load(kDir / "cells.json");
  int checked = 0;
  for (const Json& e : j["directions"]) {
    const glm::dvec3 dir = vec3(e["direction"]);
    for (DirectionalMap map : {DirectionalMap::kOctahedral, DirectionalMap::kEqualArea}) {
      const Json& m = e[map == DirectionalMap::kOctahedral ? "octahedral" : "equal_area"];
      for (int l = 0; l <= kMaxDirectionalLevel; ++l) {
        SCOPED_TRACE(e["direction"].dump() + " level " + std::to_string(l) + " map " + std::to_string(int(map)));
        const DirectionalSphere ds = *DirectionalSphere::Create(l, map);
        auto c = ds.locate(dir);
        ASSERT_TRUE(c.ok());
        EXPECT_EQ(c->row, m["cells"][size_t(l)][0].get<int>());
        EXPECT_EQ(c->col, m["cells"][size_t(l)][1].get<int>());
        const CellStencil st = ds.stencil(dir);
        const Json& want = m["stencils"][size_t(l)];
        ASSERT_EQ(size_t(st.count), want.size());
        for (int k = 0; k < st.count; ++k) {
          EXPECT_EQ(st.cells[size_t(k)].row, want[size_t(k)][0].get<int>());
          EXPECT_EQ(st.cells[size_t(k)].col, want[size_t(k)][1].get<int>());
          EXPECT_EQ(double(st.weights[size_t(k)]), hex(want[size_t(k)][2]));
        }
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 50 * 2 * 9);
}

}  // namespace
}  // namespace slf
