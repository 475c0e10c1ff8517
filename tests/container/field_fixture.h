// Small synthetic fields for the container and reader tests: smooth per-vertex spheres, coded
// with the real codec, written with FieldWriter. Keeps the coded groups for comparison.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "format/codec/unit_codec.h"
#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"

namespace slf::testing {

struct FieldParams {
  PositionalBase base = PositionalBase::kOctahedron;
  int positional_level = 1;  // 18 vertices
  int directional_level = 4;
  int group_size = 2;
  bool vq = true;
  int channels = 3;
  double alpha = 0.2;
  WriterOptions writer;
  glm::dvec3 centre{0.5, -1.0, 2.0};
  double radius = 3.0;
  bool explicit_mesh = false;  // store the generated sphere as a caller's mesh (kind 1)
  std::optional<TriangleMesh> proxy;  // a depth proxy (model frame) to store
  ProxyOrigin proxy_origin = ProxyOrigin::kUser;
};

struct WrittenField {
  FieldDescription desc;
  std::vector<EncodedGroup> groups;
};

inline std::filesystem::path temp_path(const std::string& name) {
  static std::atomic<int> counter{0};
  auto dir = std::filesystem::temp_directory_path() /
             ("slf-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::create_directories(dir);
  return dir / name;
}

inline std::vector<uint8_t> read_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

inline void write_bytes(const std::filesystem::path& p, const std::vector<uint8_t>& b) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

inline uint8_t synthetic_value(int64_t vertex, int row, int col, int channel) {
  const double v = 127.5 + 90 * std::sin(0.21 * row + 0.37 * double(vertex) + channel) *
                               std::cos(0.13 * col - 0.11 * double(vertex) * channel);
  return uint8_t(std::lround(std::clamp(v + ((row * 7 + col * 3 + channel) % 5), 0.0, 255.0)));
}

inline FieldDescription make_description(const FieldParams& p) {
  FieldDescription d;
  d.positional_base = p.base;
  d.positional_level = p.positional_level;
  d.directional_level = p.directional_level;
  d.group_size = p.group_size;
  d.vq = p.vq;
  d.channels = p.channels;
  d.alpha_mode = p.channels == 4 ? AlphaMode::kStraight : AlphaMode::kNone;
  d.vertex_count = uint64_t(positional_vertex_count(p.base, p.positional_level));
  d.centre = p.centre;
  d.radius = p.radius;
  if (p.explicit_mesh) d.positional_kind = PositionalKind::kExplicitMesh;
  return d;
}

// Codes the synthetic field; writes it to `path` unless path is empty.
inline WrittenField write_field(const std::string& path, const FieldParams& p,
                                const std::vector<std::pair<std::string, std::string>>& meta = {
                                    {"creator", "slf tests"}, {"source", "synthetic"}}) {
  WrittenField out;
  out.desc = make_description(p);
  auto layout = UnitLayout::Create(p.directional_level, int64_t(out.desc.vertex_count));
  EXPECT_TRUE(layout.ok()) << layout.status().to_string();
  const int w = layout->sphere_width(), h = layout->sphere_height();
  std::vector<uint8_t> sphere(size_t(w) * size_t(h) * size_t(p.channels));
  auto fill = [&](int64_t v) -> const uint8_t* {
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c)
        for (int k = 0; k < p.channels; ++k)
          sphere[(size_t(r) * size_t(w) + size_t(c)) * size_t(p.channels) + size_t(k)] = synthetic_value(v, r, c, k);
    return sphere.data();
  };
  EncodeOptions eo;
  eo.channels = p.channels;
  eo.alpha = p.alpha;
  eo.vq = p.vq;
  std::unique_ptr<FieldWriter> writer;
  if (!path.empty()) {
    TriangleMesh mesh;
    if (p.explicit_mesh) mesh = *make_positional_sphere(p.base, p.positional_level);
    auto wr = FieldWriter::Create(path, out.desc, p.writer, p.explicit_mesh ? &mesh : nullptr);
    EXPECT_TRUE(wr.ok()) << wr.status().to_string();
    if (!wr.ok()) return out;
    writer = std::move(*wr);
  }
  const int64_t units = layout->unit_count();
  for (int64_t first = 0; first < units; first += p.group_size) {
    std::vector<UnitImage> images;
    for (int64_t u = first; u < std::min<int64_t>(units, first + p.group_size); ++u) {
      auto img = layout->gather_unit(u, p.channels, fill);
      EXPECT_TRUE(img.ok()) << img.status().to_string();
      images.push_back(std::move(*img));
    }
    auto g = encode_group(images, eo);
    EXPECT_TRUE(g.ok()) << g.status().to_string();
    if (writer) {
      Status s = writer->add_group(*g);
      EXPECT_TRUE(s.ok()) << s.to_string();
    }
    out.groups.push_back(std::move(*g));
  }
  if (writer) {
    for (const auto& [k, v] : meta) EXPECT_TRUE(writer->set_metadata(k, v).ok());
    if (p.proxy) {
      Status s = writer->set_proxy(*p.proxy, p.proxy_origin);
      EXPECT_TRUE(s.ok()) << s.to_string();
    }
    Status s = writer->finish();
    EXPECT_TRUE(s.ok()) << s.to_string();
  }
  return out;
}

// A depth proxy for tests: a grid of quads (nx x ny vertices, two triangles each) bent over
// the field's centre, open at its rim, with vertex 0 used by no triangle: nothing a
// positional mesh would allow, all of it allowed in a proxy.
inline TriangleMesh test_proxy(const glm::dvec3& centre, double radius, int nx = 6, int ny = 5) {
  TriangleMesh m;
  m.vertices.push_back(centre + glm::dvec3(radius * 0.1, 0, 0));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double u = -0.6 + 1.2 * i / (nx - 1), v = -0.6 + 1.2 * j / (ny - 1);
      m.vertices.push_back(centre + radius * glm::dvec3(u, v, 0.7 - 0.4 * (u * u + v * v)) + glm::dvec3(1e-3 * i, 0, 0));
    }
  const auto at = [&](int i, int j) { return uint32_t(1 + j * nx + i); };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i + 1, j + 1), at(i, j + 1), at(i, j)});
    }
  return m;
}

// The codec's own reconstruction of sample (row, col) of `vertex` from the in-memory groups.
inline std::array<uint8_t, 4> reference_sample(const WrittenField& f, int64_t vertex, int row, int col) {
  auto layout = *UnitLayout::Create(f.desc.directional_level, int64_t(f.desc.vertex_count));
  const auto loc = layout.locate(vertex, row, col);
  const EncodedGroup& g = f.groups[size_t(loc.unit / f.desc.group_size)];
  const EncodedUnit& u = g.units[size_t(loc.unit % f.desc.group_size)];
  const std::vector<uint8_t> offsets = serialise_offsets(u);
  const UnitView view = make_view(u, offsets, g.table ? &*g.table : nullptr, f.desc.channels);
  std::array<uint8_t, 4> px{0, 0, 0, 255};
  decode_pixel(view, loc.row, loc.col, px.data());
  return px;
}

}  // namespace slf::testing
