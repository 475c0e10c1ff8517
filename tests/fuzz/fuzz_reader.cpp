// libFuzzer target: the reader's open plus every kind of lookup on arbitrary bytes.
#include <cstddef>
#include <cstdint>

#include "slf/advanced.h"
#include "slf/field.h"
#include "tests/fuzz/crc_fixup.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = slf::fuzz::scratch_path(".slf");
  // Checksums made to match (odd sizes: as given), so mutations reach the chunk parsers.
  const std::vector<uint8_t> fixed = slf::fuzz::with_fixed_crcs(data, size);
  if (!slf::fuzz::write_scratch(path, (size & 2) ? data : fixed.data(), size)) return 0;
  slf::OpenOptions options;
  options.mode = (size & 1) ? slf::OpenMode::kPread : slf::OpenMode::kMmap;
  options.limits.max_memory_bytes = 128 << 20;
  options.limits.max_chunk_bytes = 64 << 20;
  options.limits.max_vertices = 1 << 16;
  options.limits.max_units = 1 << 16;
  options.limits.max_triangles = 1 << 17;
  options.limits.max_proxy_vertices = 1 << 16;
  options.limits.max_proxy_triangles = 1 << 17;
  auto field = slf::Field::Open(path, options);
  if (!field.ok()) return 0;
  const slf::Field& f = **field;
  // Coarse (LL3) reads first, while units are unchecked: the averages-only check's path.
  for (uint64_t u : {uint64_t(0), f.unit_count() / 2, f.unit_count() ? f.unit_count() - 1 : 0}) {
    uint8_t px[4];
    (void)slf::advanced::block_average(f, u, 0, 0, 3, px);
    (void)slf::advanced::block_average(f, u, 127, 127, 3, px);
    (void)slf::advanced::block_average(f, u, 64, 8, 2, px);
  }
  slf::LookupCursor cursor(f);
  const glm::dvec3 dirs[] = {{0, 0, 1}, {1, -1, 0.5}, {-1, 0, 0}, {0.3, 0.2, -0.9}};
  const uint64_t vertices = f.vertex_count();
  for (uint64_t v : {uint64_t(0), vertices / 2, vertices ? vertices - 1 : 0, vertices}) {
    for (const auto& d : dirs) {
      (void)f.lookup(v, d, slf::Filter::kNearest, &cursor);
      (void)f.lookup(v, d, slf::Filter::kInterpolated, nullptr);
    }
    (void)f.sample(v, slf::Cell{0, 0}, &cursor);
  }
  slf::Rgba out[4];
  (void)f.lookup_vertices(dirs[1], 0, out, slf::Filter::kNearest, &cursor);
  (void)f.ray(glm::dvec3(0.5, 0.25, 0.1), dirs[2], slf::Filter::kInterpolated, &cursor);
  (void)slf::advanced::decode_unit(f, 0);
  (void)slf::advanced::encoded_group(f, 0);
  (void)f.mesh();
  (void)f.proxy();
  (void)f.metadata_value("creator");
  (void)f.verify_all();
  return 0;
}
