// Writes the small field the C API tests read: slf_make_sample_field OUT.slf
#include <cmath>
#include <cstdio>

#include "format/codec/unit_layout.h"
#include "format/container/field_writer.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT.slf\n", argv[0]);
    return 2;
  }
  slf::FieldDescription d;
  d.positional_level = 1;
  d.directional_level = 4;
  d.group_size = 2;
  d.vertex_count = uint64_t(slf::positional_vertex_count(d.positional_base, d.positional_level));
  d.radius = 2.0;
  auto layout = slf::UnitLayout::Create(d.directional_level, int64_t(d.vertex_count));
  auto writer = slf::FieldWriter::Create(argv[1], d, slf::WriterOptions::all_zstd(3));
  if (!layout.ok() || !writer.ok()) {
    std::fprintf(stderr, "%s\n", writer.status().to_string().c_str());
    return 1;
  }
  std::vector<uint8_t> sphere(size_t(layout->sphere_width() * layout->sphere_height() * 3));
  auto fill = [&](int64_t v) -> const uint8_t* {
    for (size_t i = 0; i < sphere.size(); ++i) sphere[i] = uint8_t((i * 5 + size_t(v) * 17) % 251);
    return sphere.data();
  };
  slf::EncodeOptions eo;
  for (int64_t u = 0; u < layout->unit_count(); u += d.group_size) {
    std::vector<slf::UnitImage> units;
    for (int64_t k = u; k < std::min<int64_t>(layout->unit_count(), u + d.group_size); ++k)
      units.push_back(*layout->gather_unit(k, 3, fill));
    auto g = slf::encode_group(units, eo);
    slf::Status s = g.ok() ? (*writer)->add_group(*g) : g.status();
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.to_string().c_str());
      return 1;
    }
  }
  slf::Status s = (*writer)->set_metadata("creator", "slf_make_sample_field");
  // A tetrahedron inside the positional sphere as the depth proxy, so the C API reads one.
  slf::TriangleMesh proxy;
  proxy.vertices = {{1, 0, 0}, {-0.5, 0.8, 0}, {-0.5, -0.8, 0}, {0, 0, 1.2}};
  proxy.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  if (s.ok()) s = (*writer)->set_proxy(std::move(proxy), slf::ProxyOrigin::kUser);
  if (s.ok()) s = (*writer)->finish();
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.to_string().c_str());
    return 1;
  }
  return 0;
}
