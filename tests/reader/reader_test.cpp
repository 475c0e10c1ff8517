#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <new>
#include <thread>

#include <zstd.h>

#include <glm/geometric.hpp>

#include "format/codec/unit_codec.h"  // PathCursor, for a cursor's size
#include "format/container/chunks.h"
#include "format/core/bytes.h"
#include "format/core/crc32c.h"
#include "format/container/mesh_chunk.h"
#include "slf.h"
#include "slf/advanced.h"
#include "slf/field.h"
#include "reader/src/stencil_blend.h"
#include "tests/container/field_fixture.h"
#include "tests/container/file_surgery.h"

// Largest single allocation since the last reset: lets a test prove that a hostile declared
// size was rejected before anything was allocated for it. Sanitizer builds keep their own
// operator new (replacing it there mismatches allocators), so they check the errors only.
static std::atomic<size_t> g_largest_allocation{0};
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCountsAllocations = false;
#else
constexpr bool kCountsAllocations = true;
// The replaced pair is malloc/free underneath; GCC cannot see that they match.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(size_t n) {
  size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
  while (n > seen && !g_largest_allocation.compare_exchange_weak(seen, n)) {
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { ::operator delete(p); }
#endif

namespace slf {
namespace {

using namespace container;
using testing::FieldParams;
using testing::LooseFile;
using testing::read_bytes;
using testing::temp_path;
using testing::write_bytes;
using testing::write_field;

std::unique_ptr<Field> open_ok(const std::string& path, OpenOptions o = {}) {
  auto f = Field::Open(path, o);
  EXPECT_TRUE(f.ok()) << f.status().to_string();
  return f.ok() ? std::move(*f) : nullptr;
}

// Every sample of every sphere, read through the file, equals the codec's reconstruction.
void expect_round_trip(const testing::WrittenField& ref, const Field& field) {
  const auto& ds = slf::advanced::directional_sphere(field);
  LookupCursor cursor(field);
  for (uint64_t v = 0; v < ref.desc.vertex_count; ++v) {
    auto sphere = field.decode_sphere(v);
    ASSERT_TRUE(sphere.ok()) << sphere.status().to_string();
    for (int r = 0; r < ds.height(); ++r) {
      for (int c = 0; c < ds.width(); ++c) {
        const auto want = testing::reference_sample(ref, int64_t(v), r, c);
        auto got = field.sample(v, {r, c}, &cursor);
        ASSERT_TRUE(got.ok()) << got.status().to_string();
        for (int k = 0; k < ref.desc.channels; ++k) {
          ASSERT_EQ((*got)[size_t(k)], want[size_t(k)]) << "v " << v << " r " << r << " c " << c;
          ASSERT_EQ((*sphere)[(size_t(r) * size_t(ds.width()) + size_t(c)) * size_t(ref.desc.channels) + size_t(k)],
                    want[size_t(k)]);
        }
      }
    }
  }
}

struct Variant {
  const char* name;
  FieldParams params;
};

std::vector<Variant> variants() {
  std::vector<Variant> v;
  v.push_back({"vq_raw_mesh", {}});
  v.back().params.writer.mesh_encoding = MeshEncoding::kRaw;
  v.push_back({"vq_draco_zstd", {}});
  v.back().params.writer = WriterOptions::all_zstd(3);
  v.push_back({"novq_rgba_level5", {}});
  v.back().params.vq = false;
  v.back().params.channels = 4;
  v.back().params.directional_level = 5;
  v.push_back({"level2_g1", {}});
  v.back().params.directional_level = 2;
  v.back().params.group_size = 1;
  v.push_back({"explicit_mesh_icosahedron", {}});
  v.back().params.explicit_mesh = true;
  v.back().params.base = PositionalBase::kIcosahedron;
  v.push_back({"level6_spans_units", {}});
  v.back().params.directional_level = 6;
  v.back().params.positional_level = 0;
  v.back().params.group_size = 4;
  return v;
}

TEST(Reader, RoundTripEqualsCodecForEverySampleInBothModes) {
  for (const Variant& var : variants()) {
    SCOPED_TRACE(var.name);
    const auto path = temp_path("rt.slf");
    const auto ref = write_field(path.string(), var.params);
    for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
      OpenOptions o;
      o.mode = mode;
      auto f = open_ok(path.string(), o);
      ASSERT_TRUE(f);
      EXPECT_EQ(f->vertex_count(), ref.desc.vertex_count);
      EXPECT_EQ(f->metadata_value("creator").value_or(""), "slf tests");
      EXPECT_FALSE(f->metadata_value("nope").has_value());
      expect_round_trip(ref, *f);
    }
  }
}

// Reads every lookup kind, for comparing files that must read identically.
std::vector<uint8_t> all_reads(const Field& f) {
  std::vector<uint8_t> out;
  const glm::dvec3 dirs[] = {{0, 0, -1}, {0.3, -0.2, 0.9}, {1, 1, 1}, {-1, 0, 0}, {1e-300, 0, -1}};
  LookupCursor cursor(f);
  for (const auto& d : dirs) {
    for (Filter filter : {Filter::kNearest, Filter::kInterpolated}) {
      std::vector<Rgba> batch(f.vertex_count());
      EXPECT_TRUE(f.lookup_vertices(d, 0, batch, filter, &cursor).ok());
      for (const Rgba& c : batch) out.insert(out.end(), c.begin(), c.end());
      auto r = f.ray(glm::dvec3(0.5, -1.0, 2.0) + glm::dvec3(0.2, 0.7, -0.4), d, filter, &cursor);
      EXPECT_TRUE(r.ok()) << r.status().to_string();
      if (r.ok()) out.insert(out.end(), r->begin(), r->end());
    }
  }
  auto mesh = f.mesh();
  EXPECT_TRUE(mesh.ok()) << mesh.status().to_string();
  if (mesh.ok()) {
    for (const auto& v : (*mesh)->vertices) {
      const auto* p = reinterpret_cast<const uint8_t*>(&v);
      out.insert(out.end(), p, p + sizeof v);
    }
    for (const auto& t : (*mesh)->triangles) {
      const auto* p = reinterpret_cast<const uint8_t*>(&t);
      out.insert(out.end(), p, p + sizeof t);
    }
  }
  return out;
}

// all_reads of the file at `path` opened in each mode, appended to `reads`; `check` sees each
// opened field first.
void append_reads_in_both_modes(const std::string& path, std::vector<std::vector<uint8_t>>& reads,
                                const std::function<void(const Field&)>& check = {}) {
  for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
    OpenOptions o;
    o.mode = mode;
    auto f = open_ok(path, o);
    ASSERT_TRUE(f);
    if (check) check(*f);
    reads.push_back(all_reads(*f));
  }
}

TEST(Reader, ZstdAndDracoDoNotChangeWhatIsRead) {
  std::vector<std::vector<uint8_t>> reads;
  for (bool zstd : {false, true}) {
    for (MeshEncoding mesh : {MeshEncoding::kRaw, MeshEncoding::kDraco}) {
      FieldParams p;
      if (zstd) p.writer = WriterOptions::all_zstd(9);
      p.writer.mesh_encoding = mesh;
      const auto path = temp_path("same.slf");
      write_field(path.string(), p);
      append_reads_in_both_modes(path.string(), reads);
    }
  }
  for (size_t i = 1; i < reads.size(); ++i) EXPECT_EQ(reads[i], reads[0]) << "variant " << i;
}

// Format 1.1, required feature bit 1: a generated mesh left out reads exactly as the stored
// one (raw or Draco), for every base, in both modes; the file says 1.1 and has no PMSH.
TEST(Reader, OmittedGeneratedMeshReadsAsTheStoredOne) {
  for (PositionalBase base : {PositionalBase::kOctahedron, PositionalBase::kIcosahedron, PositionalBase::kBipyramid16}) {
    SCOPED_TRACE(int(base));
    std::vector<std::vector<uint8_t>> reads;
    for (int variant = 0; variant < 3; ++variant) {
      FieldParams p;
      p.base = base;
      p.writer.mesh_encoding = variant == 1 ? MeshEncoding::kDraco : MeshEncoding::kRaw;
      p.writer.store_generated_mesh = variant != 2;
      const auto path = temp_path("omit.slf");
      write_field(path.string(), p);
      append_reads_in_both_modes(path.string(), reads, [&](const Field& f) {
        const FileHeader& info = f.file_header();
        const bool has_pmsh = std::any_of(info.chunks.begin(), info.chunks.end(),
                                          [](const auto& c) { return c.type == "PMSH"; });
        EXPECT_EQ(has_pmsh, variant != 2);
        EXPECT_EQ(info.version_minor, variant == 2 ? 1 : 0);
        EXPECT_EQ(info.required_features, variant == 2 ? kFeatureGeneratedMeshOmitted : 0u);
      });
    }
    for (size_t i = 1; i < reads.size(); ++i) {
      ASSERT_EQ(reads[i].size(), reads[0].size()) << "variant " << i;
      const auto diff = std::mismatch(reads[i].begin(), reads[i].end(), reads[0].begin());
      EXPECT_EQ(diff.first, reads[i].end()) << "variant " << i << " differs at byte " << (diff.first - reads[i].begin())
                                            << " of " << reads[i].size();
    }
  }
  FieldParams explicit_mesh;
  explicit_mesh.explicit_mesh = true;
  explicit_mesh.writer.store_generated_mesh = false;
  const auto path = temp_path("omit_explicit.slf");
  const TriangleMesh mesh = *make_positional_sphere(explicit_mesh.base, explicit_mesh.positional_level);
  auto made = FieldWriter::Create(path.string(), testing::make_description(explicit_mesh), explicit_mesh.writer, &mesh);
  ASSERT_FALSE(made.ok());
  EXPECT_EQ(made.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(made.status().message().find("explicit mesh cannot be left out"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(Reader, LookupsAgreeWithSamplesAndEachOther) {
  FieldParams p;
  const auto path = temp_path("lookups.slf");
  write_field(path.string(), p);
  auto f = open_ok(path.string());
  ASSERT_TRUE(f);
  const auto& ds = slf::advanced::directional_sphere(*f);
  LookupCursor cursor(*f);
  const glm::dvec3 dirs[] = {{0, 0, 1}, {1, 0, 0}, {0.2, 0.5, -0.8}, {-1, -1, 0}, {0, 1e-320, -1}};
  for (const auto& d : dirs) {
    const Cell cell = *ds.locate(d);
    std::vector<Rgba> batch(f->vertex_count());
    ASSERT_TRUE(f->lookup_vertices(d, 0, batch, Filter::kNearest, &cursor).ok());
    const CellStencil st = ds.stencil(d);
    std::vector<Rgba> interp(f->vertex_count());
    ASSERT_TRUE(f->lookup_vertices(d, 0, interp, Filter::kInterpolated).ok());
    std::vector<uint64_t> ids;
    std::vector<glm::dvec3> ds_(f->vertex_count(), d);
    for (uint64_t v = 0; v < f->vertex_count(); ++v) ids.push_back(v);
    std::vector<Rgba> pairs(f->vertex_count());
    ASSERT_TRUE(f->lookup_pairs(ids, ds_, pairs, Filter::kNearest, &cursor).ok());
    for (uint64_t v = 0; v < f->vertex_count(); ++v) {
      EXPECT_EQ(batch[v], *f->sample(v, cell));
      EXPECT_EQ(batch[v], *f->lookup(v, d));
      EXPECT_EQ(pairs[v], batch[v]);
      float acc[3] = {0, 0, 0};
      for (int i = 0; i < st.count; ++i) {
        const Rgba s = *f->sample(v, st.cells[size_t(i)]);
        for (int k = 0; k < 3; ++k) acc[k] += st.weights[size_t(i)] * float(s[size_t(k)]);
      }
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(interp[v][size_t(k)], acc[k], 0.51f);
      EXPECT_EQ(interp[v][3], 255);
      // A ray through the vertex itself is that vertex's sample.
      const auto world = *f->model_vertices();
      EXPECT_EQ(*f->ray(world[v], d, Filter::kNearest, &cursor), batch[v]);
    }
  }
  EXPECT_EQ(f->lookup(0, {0, 0, 0}).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(f->lookup(0, {std::nan(""), 0, 1}).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(f->lookup(0, {INFINITY, 0, 1}).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(f->lookup(f->vertex_count(), {0, 0, 1}).status().code(), ErrorCode::kOutOfRange);
  EXPECT_EQ(f->ray(f->description().centre, {0, 0, 1}).status().code(), ErrorCode::kInvalidArgument);
  std::vector<Rgba> too_many(f->vertex_count());
  EXPECT_EQ(f->lookup_vertices({0, 0, 1}, 1, too_many).code(), ErrorCode::kOutOfRange);
}

// The cursor remembers each vertex's last interpolated samples (spec/slf.md, reader): along a
// turntable, with jumps, repeats and a reset, every lookup must equal one made without it.
TEST(Reader, InterpolatedLookupsThroughTheCursorEqualLookupsWithout) {
  FieldParams p;
  const auto path = temp_path("interp_memo.slf");
  write_field(path.string(), p);
  auto f = open_ok(path.string());
  ASSERT_TRUE(f);
  LookupCursor cursor(*f);
  std::vector<glm::dvec3> dirs;
  for (int k = 0; k < 90; ++k) {  // 0.7-degree steps, a jump back, a repeat, the pole, an arc
    const double a = 0.0122 * k, e = 0.35;
    dirs.push_back({std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)});
  }
  dirs.push_back(dirs[3]);
  dirs.push_back(dirs[3]);
  dirs.push_back({0, 1, 0});
  dirs.push_back({1, 0, 1e-300});
  // Signed zeros pick the face: the cursor's remembered direction must not confuse them.
  dirs.push_back({1, 0, 0});
  dirs.push_back({1, -0.0, -0.0});
  dirs.push_back({1, 0, -0.0});
  const uint64_t n = f->vertex_count();
  for (size_t k = 0; k < dirs.size(); ++k) {
    if (k == 60) cursor.reset();
    std::vector<Rgba> with(n), without(n);
    ASSERT_TRUE(f->lookup_vertices(dirs[k], 0, with, Filter::kInterpolated, &cursor).ok());
    ASSERT_TRUE(f->lookup_vertices(dirs[k], 0, without, Filter::kInterpolated).ok());
    for (uint64_t v = 0; v < n; ++v) ASSERT_EQ(with[v], without[v]) << "direction " << k << " vertex " << v;
    // Interleaved nearest lookups move the shared path cursor, not the remembered samples.
    ASSERT_TRUE(f->lookup_vertices(dirs[(k * 7) % dirs.size()], 0, with, Filter::kNearest, &cursor).ok());
  }
  // What the memo saves is measured by bench_cold_start (interp_over_nearest), not here.
}

// Behind the colour memo the cursor keeps the 4 x 4 blocks of recent stencil cells (spec/slf.md
// section 14). The hard cases: stencils on octant planes (cells on two faces, far apart in
// the sphere image), at the octahedron's vertices (the poles: 4 cells), across unit borders
// (directional level 6: a sphere spans two units), spheres smaller than a block (levels 0 and
// 1: a block holds several vertices' cells), RGBA with straight alpha, VQ off; arcs in small
// steps through all of them, jumps, a reset, nearest lookups and lookup_pairs interleaved.
// Every lookup must equal one made without a cursor, and the stencils must have met each case.
TEST(Reader, InterpolatedLookupsThroughTheBlockMemoEqualLookupsWithout) {
  struct Case {
    const char* name;
    FieldParams p;
  };
  std::vector<Case> cases(6);
  cases[0].name = "level 4";
  cases[1].name = "level 6 (two units a sphere)";
  cases[1].p.directional_level = 6;
  cases[1].p.positional_level = 0;
  cases[2].name = "level 0";
  cases[2].p.directional_level = 0;
  cases[3].name = "level 1";
  cases[3].p.directional_level = 1;
  cases[4].name = "level 5, RGBA straight";
  cases[4].p.directional_level = 5;
  cases[4].p.channels = 4;
  cases[5].name = "level 3, VQ off";
  cases[5].p.directional_level = 3;
  cases[5].p.vq = false;
  // Arcs through the octant planes and over the poles, in 0.3-degree steps.
  std::vector<glm::dvec3> dirs;
  const double step = 0.3 * M_PI / 180;
  for (double e : {0.0, 0.26, -0.9})  // the equator is the plane y = 0
    for (int k = 0; k < 400; ++k) {
      const double a = -0.3 + step * k;  // through the planes x = 0 and z = 0
      dirs.push_back({std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a)});
    }
  for (const glm::dvec3& axis : {glm::dvec3(0, 1, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 0, -1)})
    for (int k = -40; k <= 40; ++k) {  // over each pole, and across it
      const double t = step * k;
      const glm::dvec3 side = axis.y != 0 ? glm::dvec3(0.6, 0, 0.8) : glm::dvec3(0, 1, 0);
      dirs.push_back(glm::normalize(std::cos(t) * axis + std::sin(t) * side));
    }
  dirs.push_back(dirs[5]);  // a jump back
  dirs.push_back({0, 1, 0});
  dirs.push_back({0, -1, 0});
  dirs.push_back({1, -0.0, -0.0});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const auto path = temp_path("block_memo.slf");
    write_field(path.string(), c.p);
    auto f = open_ok(path.string());
    ASSERT_TRUE(f);
    const uint64_t n = f->vertex_count();
    const DirectionalSphere* sphere = &slf::advanced::directional_sphere(*f);
    auto layout = UnitLayout::Create(c.p.directional_level, int64_t(n));
    ASSERT_TRUE(layout.ok());
    bool four_cells = false, two_units = false, two_blocks = false, far_apart = false;
    for (const glm::dvec3& d : dirs) {
      const CellStencil st = sphere->stencil(d);
      four_cells |= st.count == 4;
      for (int i = 1; i < st.count; ++i) {
        const auto a = layout->locate(0, st.cells[0].row, st.cells[0].col);
        const auto b = layout->locate(0, st.cells[size_t(i)].row, st.cells[size_t(i)].col);
        two_units |= a.unit != b.unit;
        two_blocks |= (a.row >> 2) != (b.row >> 2) || (a.col >> 2) != (b.col >> 2);
        far_apart |= std::abs(st.cells[0].row - st.cells[size_t(i)].row) +
                         std::abs(st.cells[0].col - st.cells[size_t(i)].col) >= sphere->height() / 2;
      }
    }
    EXPECT_TRUE(four_cells);
    if (c.p.directional_level >= 2) {
      EXPECT_TRUE(two_blocks);
      EXPECT_TRUE(far_apart) << "no stencil took cells half the sphere image apart";
    }
    if (c.p.directional_level == 6) {
      EXPECT_TRUE(two_units) << "no stencil crossed a unit border";
    }

    const uint64_t before = f->memory_in_use();
    LookupCursor cursor(*f);
    ASSERT_TRUE(cursor.status().ok());
    EXPECT_EQ(f->memory_in_use(), before + n * 152) << "nothing more before an interpolated lookup";
    std::vector<Rgba> with(n), without(n);
    for (size_t k = 0; k < dirs.size(); ++k) {
      if (k == dirs.size() / 2) cursor.reset();
      ASSERT_TRUE(f->lookup_vertices(dirs[k], 0, with, Filter::kInterpolated, &cursor).ok());
      if (k == 0) {
        EXPECT_EQ(f->memory_in_use(), before + n * (152 + 276)) << "the block memo, counted";
      }
      ASSERT_TRUE(f->lookup_vertices(dirs[k], 0, without, Filter::kInterpolated).ok());
      for (uint64_t v = 0; v < n; ++v) ASSERT_EQ(with[v], without[v]) << "direction " << k << " vertex " << v;
      if (k % 5 == 0) {  // nearest lookups move the paths the blocks are decoded from
        ASSERT_TRUE(f->lookup_vertices(dirs[(k * 7) % dirs.size()], 0, with, Filter::kNearest, &cursor).ok());
      }
      if (k % 11 == 0) {  // one direction per vertex, some of them repeated
        std::vector<uint64_t> ids;
        std::vector<glm::dvec3> omegas;
        for (uint64_t v = 0; v < n; ++v) {
          ids.push_back(v);
          omegas.push_back(dirs[(k + 3 * v) % dirs.size()]);
        }
        std::vector<Rgba> pairs(n);
        ASSERT_TRUE(f->lookup_pairs(ids, omegas, pairs, Filter::kInterpolated, &cursor).ok());
        for (uint64_t v = 0; v < n; ++v) ASSERT_EQ(pairs[v], *f->lookup(v, omegas[v], Filter::kInterpolated)) << k;
      }
    }
    EXPECT_EQ(f->memory_in_use(), before + n * (152 + 276));
  }
}

// StencilBlend rounds without lroundf; it must round exactly as clamp(lround(v), 0, 255) did.
TEST(Reader, StencilBlendRoundingEqualsLround) {
  auto reference = [](float v) { return uint8_t(std::clamp(std::lround(v), 0l, 255l)); };
  std::vector<float> values = {0.0f, -0.0f, 0.5f, -0.5f, 254.5f, 255.0f, 255.5f, 1e9f, -1e30f,
                               -INFINITY, 1e-45f, -1e-45f, 0.49999997f};
  for (int n = -2; n <= 258; ++n) {
    float x = float(n) + 0.5f, y = x;
    for (int k = 0; k < 4; ++k) {
      x = std::nextafter(x, 1e9f);
      y = std::nextafter(y, -1e9f);
      values.push_back(x);
      values.push_back(y);
    }
    values.push_back(float(n));
  }
  for (uint32_t bits = 0; bits < (1u << 24); bits += 7) {  // a stride through [0, 256)
    const float v = 256.0f * float(bits) / float(1u << 24);
    values.push_back(v);
  }
  for (float v : values) ASSERT_EQ(slf::detail::StencilBlend::round_to_byte(v), reference(v)) << v;
  EXPECT_EQ(slf::detail::StencilBlend::round_to_byte(std::nanf("")), 0);
  // Past long's range lround's result is unspecified (x86 gives LONG_MIN, so 0); a blend of
  // bytes never gets there, and round_to_byte saturates.
  EXPECT_EQ(slf::detail::StencilBlend::round_to_byte(1e30f), 255);
  EXPECT_EQ(slf::detail::StencilBlend::round_to_byte(INFINITY), 255);
}

TEST(Reader, RayBlendsTheTriangleCorners) {
  FieldParams p;
  const auto path = temp_path("ray.slf");
  write_field(path.string(), p);
  auto f = open_ok(path.string());
  ASSERT_TRUE(f);
  const TriangleMesh& mesh = **f->mesh();
  const auto model = *f->model_vertices();
  const glm::dvec3 omega(0.1, -0.3, -1.0);
  for (const auto& t : mesh.triangles) {
    const glm::dvec3 c = f->description().centre;
    const glm::dvec3 p_mid = c + 5.0 * ((model[t[0]] + model[t[1]] + model[t[2]]) / 3.0 - c);  // any distance
    auto got = f->ray(p_mid, omega);
    ASSERT_TRUE(got.ok());
    for (int k = 0; k < 3; ++k) {
      double want = 0;
      for (uint32_t v : t) want += double((*f->lookup(v, omega))[size_t(k)]) / 3.0;
      EXPECT_NEAR((*got)[size_t(k)], want, 1.01);
    }
  }
  // Directions on the octant planes and poles stay finite and inside.
  for (const glm::dvec3 d : {glm::dvec3(0, 0, 1), glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0), glm::dvec3(1, 1, 0),
                             glm::dvec3(1e-310, 1e-310, 1)})
    EXPECT_TRUE(f->ray(f->description().centre + d, omega).ok());
  // Points so far or so near that the squared distance overflows or underflows (a fuzzer found
  // the far case) still name the triangle of their direction from the centre.
  const glm::dvec3 c = f->description().centre;
  const glm::dvec3 along = model[mesh.triangles[0][0]] - c;
  const Rgba at_vertex = *f->ray(c + along, omega, Filter::kNearest);
  for (double scale : {1e200, 1e300, 1e-160}) {
    if (c + along * scale == c) continue;  // too near to be told from the centre
    EXPECT_EQ(*f->ray(c + along * scale, omega, Filter::kNearest), at_vertex) << scale;
  }
}

TEST(Reader, ConcurrentLookupsWithOwnCursors) {
  FieldParams p;
  p.positional_level = 2;
  const auto path = temp_path("threads.slf");
  write_field(path.string(), p);
  auto f = open_ok(path.string());
  ASSERT_TRUE(f);
  auto run = [&](int seed) {
    LookupCursor cursor(*f);
    std::vector<uint8_t> out;
    for (int i = 0; i < 40; ++i) {
      const double a = 0.157 * (i + seed * 0);
      std::vector<Rgba> batch(f->vertex_count());
      EXPECT_TRUE(f->lookup_vertices({std::cos(a), std::sin(a), 0.3}, 0, batch, Filter::kInterpolated, &cursor).ok());
      for (const Rgba& c : batch) out.insert(out.end(), c.begin(), c.end());
    }
    return out;
  };
  const auto single = run(0);
  std::vector<std::vector<uint8_t>> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) threads.emplace_back([&, t] { results[size_t(t)] = run(t); });
  for (auto& t : threads) t.join();
  for (const auto& r : results) EXPECT_EQ(r, single);
}

TEST(Reader, EncodedGroupsRebuildTheSameFile) {
  FieldParams p;
  p.writer = WriterOptions::all_zstd(3);
  const auto path = temp_path("orig.slf"), copy = temp_path("copy.slf");
  write_field(path.string(), p);
  auto f = open_ok(path.string());
  ASSERT_TRUE(f);
  auto w = FieldWriter::Create(copy.string(), f->description(), p.writer);
  ASSERT_TRUE(w.ok());
  for (uint64_t g = 0; g < f->group_count(); ++g) {
    auto group = slf::advanced::encoded_group(*f, g);
    ASSERT_TRUE(group.ok()) << group.status().to_string();
    ASSERT_TRUE((*w)->add_group(*group).ok());
  }
  for (const auto& [k, v] : f->metadata()) ASSERT_TRUE((*w)->set_metadata(k, v).ok());
  ASSERT_TRUE((*w)->finish().ok());
  EXPECT_EQ(read_bytes(path), read_bytes(copy));
}

// ---- Damaged and hostile files.

std::string small_file(const WriterOptions& w = {}) {
  FieldParams p;
  p.writer = w;
  const auto path = temp_path("small.slf");
  write_field(path.string(), p);
  return path.string();
}

Status open_bytes(const std::vector<uint8_t>& bytes, OpenOptions o = {}) {
  const auto path = temp_path("crafted.slf");
  write_bytes(path, bytes);
  auto f = Field::Open(path.string(), o);
  if (!f.ok()) return f.status();
  return (*f)->verify_all();
}

TEST(Reader, TruncatedAtEveryChunkBoundaryFailsAsTruncated) {
  const auto bytes = read_bytes(small_file());
  const LooseFile loose = testing::take_apart(bytes);
  std::vector<uint64_t> cuts = {0, 4, 8, 63, 64, loose.header.table_offset, bytes.size() - 1};
  for (const auto& c : loose.chunks) {
    cuts.push_back(c.entry.offset);
    cuts.push_back(c.entry.offset + c.entry.stored_length);
    cuts.push_back(align_up(c.entry.offset + c.entry.stored_length, 8));
  }
  for (uint64_t cut : cuts) {
    for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
      OpenOptions o;
      o.mode = mode;
      const Status s = open_bytes(std::vector<uint8_t>(bytes.begin(), bytes.begin() + long(cut)), o);
      if (cut < 8) {
        EXPECT_EQ(s.code(), ErrorCode::kFormatError) << cut << ": " << s.to_string();
        EXPECT_NE(s.message().find("signature"), std::string::npos);
      } else {
        EXPECT_EQ(s.code(), ErrorCode::kTruncated) << cut << ": " << s.to_string();
      }
    }
  }
}

TEST(Reader, WrongSignatureNewerMajorAndCrcDamage) {
  const auto bytes = read_bytes(small_file());
  auto sig = bytes;
  sig[1] = 'X';
  Status s = open_bytes(sig);
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("not an .slf file"), std::string::npos) << s.to_string();

  LooseFile newer = testing::take_apart(bytes);
  newer.header.version_major = 2;
  s = open_bytes(testing::assemble(newer));
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported);
  EXPECT_NE(s.message().find("newer major version"), std::string::npos) << s.to_string();

  LooseFile feature = testing::take_apart(bytes);
  feature.header.required_features = 4;  // bits 0 and 1 are 1.1's framed units and omitted mesh
  s = open_bytes(testing::assemble(feature));
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported);
  EXPECT_NE(s.message().find("required feature"), std::string::npos) << s.to_string();
  LooseFile framed = testing::take_apart(bytes);
  framed.header.required_features = 1;  // framed unit data, but no UFRM chunk
  s = open_bytes(testing::assemble(framed));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError) << s.to_string();
  EXPECT_NE(s.message().find("UFRM"), std::string::npos) << s.to_string();

  // A flipped byte inside the unit data: caught by the CRC at first use.
  auto flipped = bytes;
  flipped[64 + 300] ^= 0x40;
  s = open_bytes(flipped);
  EXPECT_EQ(s.code(), ErrorCode::kChecksumMismatch) << s.to_string();
  EXPECT_NE(s.message().find("'UDAT'"), std::string::npos) << s.to_string();
  // With CRCs off, the unit's structure check still stands between the damage and a lookup.
  LooseFile tags = testing::take_apart(bytes);
  tags.chunks[0].stored[5] = 250;  // a tag out of sequence
  s = open_bytes(testing::assemble(tags));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError) << s.to_string();
  EXPECT_NE(s.message().find("unit 0"), std::string::npos) << s.to_string();
}

// A moved-from cursor is unusable, and says so, instead of dereferencing its moved state.
TEST(ReaderLimits, AMovedFromCursorIsRefusedNotDereferenced) {
  auto f = open_ok(small_file());
  ASSERT_TRUE(f);
  LookupCursor a(*f);
  LookupCursor b(std::move(a));
  a.reset();
  EXPECT_EQ(a.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("moved from"), std::string::npos);
  EXPECT_EQ(f->lookup(0, {0, 0, 1}, Filter::kNearest, &a).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_TRUE(f->lookup(0, {0, 0, 1}, Filter::kInterpolated, &b).ok());
  a = std::move(b);  // assigned again, it works
  EXPECT_TRUE(f->lookup(0, {0, 0, 1}, Filter::kInterpolated, &a).ok());
}

// A chunk that fails its CRC when first loaded gives back the memory reserved for it (pread
// reserves the stored bytes before reading them; before 2026-12-23 they stayed counted), in
// both storages of the unit data.
TEST(ReaderLimits, AChunkThatFailsToLoadGivesBackItsReservation) {
  for (bool zstd : {false, true}) {
    WriterOptions w;
    w.units.zstd = zstd;
    auto damaged = read_bytes(small_file(w));
    damaged[64 + 300] ^= 0x40;  // inside the unit data, as above
    const auto path = temp_path("reservation_bad.slf");
    write_bytes(path, damaged);
    OpenOptions o;
    o.mode = OpenMode::kPread;
    auto f = Field::Open(path.string(), o);
    ASSERT_TRUE(f.ok());
    const uint64_t at_open = (*f)->memory_in_use();
    EXPECT_EQ((*f)->lookup(0, {0, 0, 1}).status().code(), ErrorCode::kChecksumMismatch) << zstd;
    EXPECT_EQ((*f)->memory_in_use(), at_open) << zstd;
    // The failure is remembered, and costs nothing more when asked again.
    EXPECT_EQ((*f)->lookup(1, {0, 0, 1}).status().code(), ErrorCode::kChecksumMismatch) << zstd;
    EXPECT_EQ((*f)->memory_in_use(), at_open) << zstd;
  }
}

testing::LooseChunk loose_chunk(ChunkType type, std::vector<uint8_t> bytes) {
  testing::LooseChunk c;
  c.entry.type = type;
  c.stored = std::move(bytes);
  return c;
}

TEST(Reader, UnknownCriticalChunkFailsUnknownAncillaryIsSkipped) {
  const auto bytes = read_bytes(small_file());
  LooseFile critical = testing::take_apart(bytes);
  critical.chunks.insert(critical.chunks.begin() + 2, loose_chunk({'Z', 'Z', 'Z', 'Z'}, {1, 2, 3}));
  Status s = open_bytes(testing::assemble(critical));
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported);
  EXPECT_NE(s.message().find("unsupported critical chunk 'ZZZZ'"), std::string::npos) << s.to_string();

  LooseFile ancillary = testing::take_apart(bytes);
  ancillary.chunks.insert(ancillary.chunks.begin() + 1, loose_chunk({'z', 'Z', 'Z', 'Z'}, {1, 2, 3, 4, 5}));
  const auto path = temp_path("ancillary.slf");
  write_bytes(path, testing::assemble(ancillary));
  auto with = open_ok(path.string());
  auto without = open_ok(small_file());
  ASSERT_TRUE(with && without);
  EXPECT_EQ(all_reads(*with), all_reads(*without));
  EXPECT_EQ(with->file_header().chunks.size(), without->file_header().chunks.size() + 1);
}

// The three ways bit 1 can contradict the rest of the file, each rejected at open.
TEST(Reader, OmittedMeshBitIsCheckedAgainstVersionChunksAndKind) {
  FieldParams p;
  p.writer.mesh_encoding = MeshEncoding::kRaw;
  const auto stored = read_bytes([&] {
    const auto path = temp_path("stored.slf");
    write_field(path.string(), p);
    return path.string();
  }());
  p.writer.store_generated_mesh = false;
  const auto omitted = read_bytes([&] {
    const auto path = temp_path("omitted.slf");
    write_field(path.string(), p);
    return path.string();
  }());
  ASSERT_TRUE(open_bytes(omitted).ok());
  const auto with_header = [](std::vector<uint8_t> b, uint16_t minor, uint64_t required) {
    store_u16le(&b[10], minor);
    store_u64le(&b[16], required);
    store_u32le(&b[60], crc32c(b.data(), 60));
    return b;
  };
  Status s = open_bytes(with_header(omitted, 0, 2));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("belongs to 1.1"), std::string::npos) << s.to_string();
  s = open_bytes(with_header(stored, 1, 2));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("'PMSH' present"), std::string::npos) << s.to_string();
  s = open_bytes(with_header(omitted, 1, 6));
  EXPECT_EQ(s.code(), ErrorCode::kUnsupported) << s.to_string();
  // Bit 0 cleared: a 1.0 file without PMSH.
  s = open_bytes(with_header(omitted, 0, 0));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("required chunk 'PMSH' is missing"), std::string::npos) << s.to_string();
  // An explicit-mesh kind with the bit: FDSC bytes 0..2 = 1, 0, 0 (vertex count stays valid).
  LooseFile loose = testing::take_apart(omitted);
  auto* fdsc = testing::find_chunk(loose, kFieldDesc);
  ASSERT_NE(fdsc, nullptr);
  fdsc->stored[0] = 1;
  fdsc->stored[1] = fdsc->stored[2] = 0;
  s = open_bytes(testing::assemble(loose));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("explicit mesh"), std::string::npos) << s.to_string();
}

// spec/slf.md section 6: the reader checks the mesh's shape when it first loads it (validator
// 6011, 6012) and, with a generated sphere, its vertices (6013); open itself still succeeds.
TEST(Reader, MeshShapeAndGeneratedVerticesAreCheckedWhenTheMeshIsLoaded) {
  FieldParams p;
  p.writer.mesh_encoding = MeshEncoding::kRaw;
  const auto stored = read_bytes([&] {
    const auto path = temp_path("shape.slf");
    write_field(path.string(), p);
    return path.string();
  }());
  const auto with_mesh = [&](const std::function<void(std::vector<uint8_t>&, uint64_t v, uint64_t t)>& edit) {
    LooseFile loose = testing::take_apart(stored);
    auto* pmsh = testing::find_chunk(loose, kPositionalMesh);
    edit(pmsh->stored, load_u64le(&pmsh->stored[8]), load_u64le(&pmsh->stored[16]));
    const auto path = temp_path("shape_bad.slf");
    write_bytes(path, testing::assemble(loose));
    auto f = Field::Open(path.string());
    EXPECT_TRUE(f.ok()) << f.status().to_string();
    return f.ok() ? (*f)->mesh().status() : f.status();
  };
  EXPECT_TRUE(with_mesh([](auto&, uint64_t, uint64_t) {}).ok());
  // Every triangle wound the other way: still closed, but inward.
  Status s = with_mesh([](std::vector<uint8_t>& b, uint64_t v, uint64_t t) {
    for (uint64_t i = 0; i < t; ++i)
      for (int k = 0; k < 4; ++k) std::swap(b[24 + 12 * v + 12 * i + 4 + k], b[24 + 12 * v + 12 * i + 8 + k]);
  });
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("clockwise or flat"), std::string::npos) << s.to_string();
  // One triangle wound the other way: an edge used twice in the same direction.
  s = with_mesh([](std::vector<uint8_t>& b, uint64_t v, uint64_t) {
    for (int k = 0; k < 4; ++k) std::swap(b[24 + 12 * v + 4 + k], b[24 + 12 * v + 8 + k]);
  });
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("same winding"), std::string::npos) << s.to_string();
  // Vertex 0 moved by one f32 ulp: still star-shaped, but not the generated sphere's.
  s = with_mesh([](std::vector<uint8_t>& b, uint64_t, uint64_t) { store_u32le(&b[24], load_u32le(&b[24]) + 1); });
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find("not the generated sphere's vertex"), std::string::npos) << s.to_string();
}

// spec/slf.md section 2: padding between chunks MUST be zero (validator code 2008); no CRC
// covers it, so only this check catches it. Every padding byte of the file, in both modes.
TEST(Reader, NonZeroPaddingBetweenChunksIsRejectedInBothModes) {
  LooseFile loose = testing::take_apart(read_bytes(small_file()));
  loose.chunks.insert(loose.chunks.begin() + 1, loose_chunk({'z', 'Z', 'Z', 'Z'}, {1, 2, 3, 4, 5}));
  const auto good = testing::assemble(loose);
  ASSERT_TRUE(open_bytes(good).ok());
  const LooseFile laid_out = testing::take_apart(good);
  int padding_bytes = 0;
  for (const auto& c : laid_out.chunks) {
    const uint64_t end = c.entry.offset + c.entry.stored_length;
    for (uint64_t b = end; b % 8 != 0; ++b) {
      ++padding_bytes;
      std::vector<uint8_t> bad = good;
      bad[b] = 0x01;
      for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
        OpenOptions o;
        o.mode = mode;
        const Status s = open_bytes(bad, o);
        EXPECT_EQ(s.code(), ErrorCode::kFormatError) << s.to_string();
        EXPECT_NE(s.message().find("padding byte at offset " + std::to_string(b)), std::string::npos) << s.to_string();
      }
    }
  }
  EXPECT_GE(padding_bytes, 3);  // the 5-byte chunk's 3 at least
}

TEST(Reader, DeclaredSizesOfTwoToTheFortyAllocateNothing) {
  const auto bytes = read_bytes(small_file(WriterOptions::all_zstd(3)));
  const uint64_t huge = uint64_t(1) << 40;
  // (FDSC is never compressed: its raw_length is its stored length, bounded by the file.)
  for (const ChunkType& type : {kPositionalMesh, kUnitData, kColourTables, kMetadata, kUnitIndex}) {
    LooseFile f = testing::take_apart(bytes);
    testing::find_chunk(f, type)->entry.raw_length = huge;
    for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
      OpenOptions o;
      o.mode = mode;
      const auto crafted = testing::assemble(f);
      const auto path = temp_path("huge.slf");
      write_bytes(path, crafted);
      g_largest_allocation = 0;
      auto field = Field::Open(path.string(), o);
      Status s = field.ok() ? (*field)->verify_all() : field.status();
      EXPECT_FALSE(s.ok()) << type_name(type);
      EXPECT_TRUE(s.code() == ErrorCode::kLimitExceeded || s.code() == ErrorCode::kFormatError)
          << type_name(type) << ": " << s.to_string();
      if (kCountsAllocations) {
        EXPECT_LT(g_largest_allocation.load(), size_t(1) << 24) << type_name(type);
      }
    }
  }
  // Stored (uncompressed) sizes are bounded by the file itself; the memory limit still binds.
  OpenOptions tight;
  tight.mode = OpenMode::kPread;
  tight.limits.max_memory_bytes = 1000;
  const auto plain = small_file();
  auto f = Field::Open(plain, tight);
  Status s = f.ok() ? (*f)->verify_all() : f.status();
  EXPECT_EQ(s.code(), ErrorCode::kLimitExceeded) << s.to_string();
  OpenOptions few;
  few.limits.max_vertices = 5;
  EXPECT_EQ(Field::Open(plain, few).status().code(), ErrorCode::kLimitExceeded);
}

// A cursor's state (vertex_count x 152 bytes) counts against max_memory_bytes from
// construction to destruction; one that does not fit fails cleanly, in C++ and in C.
TEST(ReaderLimits, CursorsCountAgainstTheMemoryLimit) {
  const std::string path = small_file();
  auto f = open_ok(path);
  ASSERT_TRUE(f);
  const uint64_t cursor_bytes = f->vertex_count() * 152;  // a path and a stencil memo per vertex
  const uint64_t at_open = f->memory_in_use();
  const glm::dvec3 down(0, 0, -1);
  {
    LookupCursor a(*f);
    EXPECT_TRUE(a.status().ok()) << a.status().to_string();
    EXPECT_EQ(f->memory_in_use(), at_open + cursor_bytes);
    LookupCursor b(*f);
    EXPECT_EQ(f->memory_in_use(), at_open + 2 * cursor_bytes);
    LookupCursor moved(std::move(a));
    EXPECT_EQ(f->memory_in_use(), at_open + 2 * cursor_bytes) << "a move neither adds nor frees";
    b = std::move(moved);  // b's own paths go
    EXPECT_EQ(f->memory_in_use(), at_open + cursor_bytes);
    EXPECT_TRUE(f->lookup(0, down, Filter::kNearest, &b).ok());
  }
  EXPECT_EQ(f->memory_in_use(), at_open) << "destroyed cursors give their bytes back";
  // The first lookup's UDAT, CTAB and flags are in use too; then room for one cursor only.
  ASSERT_TRUE(f->lookup(0, down).ok());
  OpenOptions tight;
  tight.limits.max_memory_bytes = f->memory_in_use() + cursor_bytes;
  auto g = open_ok(path, tight);
  ASSERT_TRUE(g);
  ASSERT_TRUE(g->lookup(0, down).ok());
  const Rgba want = *g->lookup(0, down);
  LookupCursor fits(*g);
  ASSERT_TRUE(fits.status().ok()) << fits.status().to_string();
  EXPECT_EQ(*g->lookup(0, down, Filter::kNearest, &fits), want);
  LookupCursor over(*g);
  EXPECT_EQ(over.status().code(), ErrorCode::kLimitExceeded);
  const std::string message = over.status().to_string();
  EXPECT_NE(message.find("LookupCursor"), std::string::npos) << message;
  EXPECT_NE(message.find("max_memory_bytes"), std::string::npos) << message;
  EXPECT_NE(message.find(std::to_string(cursor_bytes) + " more bytes"), std::string::npos) << message;
  EXPECT_NE(message.find(std::to_string(tight.limits.max_memory_bytes)), std::string::npos) << message;
  // Every lookup given the cursor that did not fit says so; without it they still work.
  EXPECT_EQ(g->lookup(0, down, Filter::kNearest, &over).status().code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(g->ray(g->description().centre + glm::dvec3(0, 0, 2 * g->description().radius), down,
                   Filter::kInterpolated, &over).status().code(),
            ErrorCode::kLimitExceeded);
  std::vector<Rgba> row(size_t(g->vertex_count()));
  EXPECT_EQ(g->lookup_vertices(down, 0, row, Filter::kNearest, &over).code(), ErrorCode::kLimitExceeded);
  EXPECT_EQ(g->sample(0, Cell{0, 0}, &over).status().code(), ErrorCode::kLimitExceeded);
  over.reset();  // harmless without paths
  EXPECT_EQ(*g->lookup(0, down), want);
  // A cursor may outlive its field; its bytes go back to a count nothing reads any more.
  LookupCursor last(*f);
  f.reset();

  // C: slf_cursor_create refuses, leaving *out NULL.
  slf_open_options options;
  slf_open_options_init(&options);
  options.max_memory_bytes = at_open + cursor_bytes - 1;
  slf_field* field = nullptr;
  ASSERT_EQ(slf_open(path.c_str(), &options, &field), SLF_OK) << slf_last_error_message();
  slf_cursor* cursor = reinterpret_cast<slf_cursor*>(&options);
  EXPECT_EQ(slf_cursor_create(field, &cursor), SLF_ERROR_LIMIT_EXCEEDED);
  EXPECT_EQ(cursor, nullptr);
  EXPECT_NE(std::string(slf_last_error_message()).find("max_memory_bytes"), std::string::npos)
      << slf_last_error_message();
  slf_close(field);
  options.max_memory_bytes = at_open + cursor_bytes;
  ASSERT_EQ(slf_open(path.c_str(), &options, &field), SLF_OK) << slf_last_error_message();
  ASSERT_EQ(slf_cursor_create(field, &cursor), SLF_OK) << slf_last_error_message();
  slf_cursor_destroy(cursor);
  slf_close(field);
}

// When the block memo does not fit under max_memory_bytes the cursor goes on without it: the
// same colours, no error, nothing more counted.
TEST(ReaderLimits, ACursorWhoseBlockMemoDoesNotFitGoesOnWithout) {
  const std::string path = small_file();
  auto probe = open_ok(path);
  ASSERT_TRUE(probe);
  const glm::dvec3 down(0, 0, -1);
  ASSERT_TRUE(probe->lookup(0, down).ok());  // the bulk chunks' bytes
  const uint64_t n = probe->vertex_count();
  OpenOptions tight;
  tight.limits.max_memory_bytes = probe->memory_in_use() + n * 152 + n * 276 - 1;
  auto f = open_ok(path, tight);
  ASSERT_TRUE(f);
  ASSERT_TRUE(f->lookup(0, down).ok());
  LookupCursor cursor(*f);
  ASSERT_TRUE(cursor.status().ok()) << cursor.status().to_string();
  const uint64_t with_cursor = f->memory_in_use();
  for (int k = 0; k < 60; ++k) {
    const double a = 0.01 * k;
    const glm::dvec3 d(std::sin(a), 0.3, std::cos(a));
    std::vector<Rgba> with(n), without(n);
    ASSERT_TRUE(f->lookup_vertices(d, 0, with, Filter::kInterpolated, &cursor).ok());
    ASSERT_TRUE(f->lookup_vertices(d, 0, without, Filter::kInterpolated).ok());
    for (uint64_t v = 0; v < n; ++v) ASSERT_EQ(with[v], without[v]) << k << " " << v;
  }
  EXPECT_EQ(f->memory_in_use(), with_cursor);
}

TEST(Reader, LyingZstdFrameIsRejected) {
  const auto bytes = read_bytes(small_file(WriterOptions::all_zstd(3)));
  LooseFile f = testing::take_apart(bytes);
  auto* udat = testing::find_chunk(f, kUnitData);
  udat->entry.raw_length += 1;  // frame content (unknown for the streamed UDAT) vs the table
  Status s = open_bytes(testing::assemble(f));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError) << s.to_string();
  LooseFile g = testing::take_apart(bytes);
  auto* pmsh = testing::find_chunk(g, kPositionalMesh);
  pmsh->entry.raw_length -= 1;  // its frame declares its content size
  s = open_bytes(testing::assemble(g));
  EXPECT_EQ(s.code(), ErrorCode::kFormatError) << s.to_string();
  EXPECT_NE(s.message().find("declares"), std::string::npos) << s.to_string();
}

TEST(Reader, EagerOpenChecksEverything) {
  const auto bytes = read_bytes(small_file());
  auto flipped = bytes;
  flipped[64 + 10] ^= 1;
  const auto path = temp_path("eager.slf");
  write_bytes(path, flipped);
  OpenOptions lazy;
  EXPECT_TRUE(Field::Open(path.string(), lazy).ok());
  OpenOptions eager;
  eager.eager = true;
  EXPECT_EQ(Field::Open(path.string(), eager).status().code(), ErrorCode::kChecksumMismatch);
}

// ---- The depth proxy (spec/slf.md section 11).

FieldParams proxy_params(const WriterOptions& w = {}) {
  FieldParams p;
  p.writer = w;
  p.proxy = testing::test_proxy(p.centre, p.radius);
  p.proxy_origin = ProxyOrigin::kVisualHull;
  return p;
}

std::string proxy_file(const WriterOptions& w = {}) {
  const auto path = temp_path("proxy.slf");
  write_field(path.string(), proxy_params(w));
  return path.string();
}

TEST(ReaderProxy, RoundTripsInEveryModeEncodingAndCoding) {
  const TriangleMesh want = *proxy_params().proxy;
  auto canonical = want.triangles;
  canonicalise_triangles(canonical);
  for (bool zstd : {false, true}) {
    for (MeshEncoding encoding : {MeshEncoding::kRaw, MeshEncoding::kDraco}) {
      WriterOptions w = zstd ? WriterOptions::all_zstd(3) : WriterOptions{};
      w.mesh_encoding = encoding;
      const std::string path = proxy_file(w);
      for (OpenMode mode : {OpenMode::kMmap, OpenMode::kPread}) {
        SCOPED_TRACE(std::to_string(zstd) + " " + std::to_string(int(encoding)) + " " + std::to_string(int(mode)));
        OpenOptions o;
        o.mode = mode;
        auto f = open_ok(path, o);
        ASSERT_TRUE(f);
        const uint64_t before = f->memory_in_use();
        auto p = f->proxy();
        ASSERT_TRUE(p.ok()) << p.status().to_string();
        ASSERT_NE(*p, nullptr);
        EXPECT_EQ((*p)->origin, ProxyOrigin::kVisualHull);
        EXPECT_EQ((*p)->encoding, encoding);
        ASSERT_EQ((*p)->mesh.vertices.size(), want.vertices.size());
        for (size_t i = 0; i < want.vertices.size(); ++i)
          for (int k = 0; k < 3; ++k) EXPECT_EQ((*p)->mesh.vertices[i][k], double(float(want.vertices[i][k])));
        EXPECT_EQ((*p)->mesh.triangles, canonical);
        // The decoded mesh is counted for as long as the field holds it.
        EXPECT_GE(f->memory_in_use(), before + want.vertices.size() * sizeof(glm::dvec3));
        EXPECT_EQ(*f->proxy(), *p);  // loaded once
        EXPECT_TRUE(f->verify_all().ok());
      }
    }
  }
}

TEST(ReaderProxy, AbsentIsNullAndChangesNothingElse) {
  auto without = open_ok(small_file());
  auto with = open_ok(proxy_file());
  ASSERT_TRUE(without && with);
  auto p = without->proxy();
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(*p, nullptr);
  EXPECT_EQ(all_reads(*with), all_reads(*without));
  OpenOptions eager;
  eager.eager = true;
  EXPECT_TRUE(open_ok(small_file(), eager));
  EXPECT_TRUE(open_ok(proxy_file(), eager));
}

TEST(ReaderProxy, ConcurrentFirstCallsLoadOnce) {
  OpenOptions pread;
  pread.mode = OpenMode::kPread;
  auto f = open_ok(proxy_file(WriterOptions::all_zstd(3)), pread);
  ASSERT_TRUE(f);
  std::vector<const ProxyMesh*> seen(4, nullptr);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < seen.size(); ++t)
    threads.emplace_back([&, t] {
      auto p = f->proxy();
      if (p.ok()) seen[t] = *p;
    });
  for (auto& t : threads) t.join();
  ASSERT_NE(seen[0], nullptr);
  for (const ProxyMesh* p : seen) EXPECT_EQ(p, seen[0]);
}

TEST(ReaderProxy, DamageIsReportedWhenTheProxyIsUsedNotAtOpen) {
  WriterOptions raw;
  raw.mesh_encoding = MeshEncoding::kRaw;
  const auto bytes = read_bytes(proxy_file(raw));
  const LooseFile loose = testing::take_apart(bytes);
  const auto crafted = [&](const std::function<void(LooseFile&)>& edit, bool keep_crc = false) {
    LooseFile f = loose;
    edit(f);
    const auto path = temp_path("bad-proxy.slf");
    write_bytes(path, testing::assemble(f, keep_crc));
    return path.string();
  };
  // A flipped stored byte: the CRC is checked before the proxy is interpreted.
  const std::string crc = crafted([](LooseFile& f) { testing::find_chunk(f, kProxy)->stored[30] ^= 1; }, true);
  auto f = open_ok(crc);
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->lookup(0, {0, 0, 1}).ok());  // ancillary: the field reads without it
  EXPECT_EQ(f->proxy().status().code(), ErrorCode::kChecksumMismatch);
  EXPECT_NE(f->proxy().status().message().find("'prxy'"), std::string::npos) << f->proxy().status().to_string();
  EXPECT_EQ(f->verify_all().code(), ErrorCode::kChecksumMismatch);
  OpenOptions eager;
  eager.eager = true;
  EXPECT_EQ(Field::Open(crc, eager).status().code(), ErrorCode::kChecksumMismatch);
  // Bad contents with a matching CRC: a format error naming the file, the chunk and the byte.
  const std::string index = crafted([](LooseFile& f) {
    auto& b = testing::find_chunk(f, kProxy)->stored;
    const uint64_t v = load_u64le(&b[8]);
    store_u32le(&b[24 + 12 * v + 12 * 2 + 8], uint32_t(v));
  });
  f = open_ok(index);
  ASSERT_TRUE(f);
  const Status s = f->proxy().status();
  EXPECT_EQ(s.code(), ErrorCode::kFormatError);
  EXPECT_NE(s.message().find(index), std::string::npos) << s.to_string();
  EXPECT_NE(s.message().find("'prxy' byte "), std::string::npos) << s.to_string();
  EXPECT_NE(s.message().find("triangle 2"), std::string::npos) << s.to_string();
  EXPECT_EQ(f->memory_in_use(), open_ok(index)->memory_in_use()) << "a failed proxy keeps no memory reserved";
  const std::string shorter = crafted([](LooseFile& f) { testing::find_chunk(f, kProxy)->stored.resize(20); });
  EXPECT_EQ(open_ok(shorter)->proxy().status().code(), ErrorCode::kFormatError);
  // A second prxy makes the table invalid.
  const std::string twice = crafted([](LooseFile& f) { f.chunks.push_back(*testing::find_chunk(f, kProxy)); });
  EXPECT_EQ(Field::Open(twice).status().code(), ErrorCode::kFormatError);
}

TEST(ReaderProxy, LimitsBindBeforeAllocation) {
  const std::string path = proxy_file(WriterOptions::all_zstd(3));
  const uint64_t v = proxy_params().proxy->vertices.size();
  OpenOptions few;
  few.limits.max_proxy_vertices = v - 1;
  auto f = open_ok(path, few);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->proxy().status().code(), ErrorCode::kLimitExceeded);
  few = {};
  few.limits.max_proxy_triangles = 3;
  EXPECT_EQ(open_ok(path, few)->proxy().status().code(), ErrorCode::kLimitExceeded);
  // The decoded mesh counts against the memory limit like the chunk bytes do.
  auto probe = open_ok(path);
  ASSERT_TRUE(probe);
  const uint64_t at_open = probe->memory_in_use();
  ASSERT_TRUE(probe->proxy().ok());
  OpenOptions tight;
  tight.limits.max_memory_bytes = probe->memory_in_use() - 1;
  ASSERT_GE(tight.limits.max_memory_bytes, at_open);
  EXPECT_EQ(open_ok(path, tight)->proxy().status().code(), ErrorCode::kLimitExceeded);
  // A declared raw_length of 2^40, and a declared triangle count of 2^40: nothing allocated.
  LooseFile huge = testing::take_apart(read_bytes(path));
  testing::find_chunk(huge, kProxy)->entry.raw_length = uint64_t(1) << 40;
  const auto crafted = temp_path("huge-proxy.slf");
  write_bytes(crafted, testing::assemble(huge));
  g_largest_allocation = 0;
  auto h = open_ok(crafted.string());
  ASSERT_TRUE(h);
  EXPECT_FALSE(h->proxy().ok());
  if (kCountsAllocations) {
    EXPECT_LT(g_largest_allocation.load(), size_t(1) << 24);
  }
  LooseFile counts = testing::take_apart(read_bytes(proxy_file()));
  auto& raw = testing::find_chunk(counts, kProxy)->stored;
  store_u64le(&raw[16], uint64_t(1) << 40);
  write_bytes(crafted, testing::assemble(counts));
  g_largest_allocation = 0;
  OpenOptions lifted;
  lifted.limits.max_proxy_triangles = ~uint64_t(0);
  EXPECT_EQ(open_ok(crafted.string(), lifted)->proxy().status().code(), ErrorCode::kLimitExceeded);
  if (kCountsAllocations) {
    EXPECT_LT(g_largest_allocation.load(), size_t(1) << 24);
  }
}

TEST(ReaderProxy, CApiCountsCopiesAndFrames) {
  const std::string path = proxy_file();
  slf_field* field = nullptr;
  ASSERT_EQ(slf_open(path.c_str(), nullptr, &field), SLF_OK) << slf_last_error_message();
  auto cxx = open_ok(path);
  ASSERT_TRUE(cxx);
  const ProxyMesh& want = **cxx->proxy();
  slf_proxy_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  ASSERT_EQ(slf_field_proxy(field, &info, SLF_FRAME_MODEL, nullptr, 0, nullptr, 0), SLF_OK);
  EXPECT_EQ(info.struct_size, sizeof info);
  EXPECT_EQ(info.present, 1);
  EXPECT_EQ(info.origin, SLF_PROXY_VISUAL_HULL);
  EXPECT_EQ(info.encoding, int(MeshEncoding::kDraco));  // the writer's default
  ASSERT_EQ(info.vertex_count, want.mesh.vertices.size());
  ASSERT_EQ(info.triangle_count, want.mesh.triangles.size());
  std::vector<float> vertices(3 * info.vertex_count);
  std::vector<uint32_t> triangles(3 * info.triangle_count);
  const FieldDescription& d = cxx->description();
  for (int frame : {SLF_FRAME_NORMALISED, SLF_FRAME_MODEL, SLF_FRAME_WORLD}) {
    ASSERT_EQ(slf_field_proxy(field, &info, frame, vertices.data(), info.vertex_count, triangles.data(),
                              info.triangle_count),
              SLF_OK)
        << slf_last_error_message();
    for (size_t i = 0; i < want.mesh.vertices.size(); ++i) {
      const glm::dvec3 x = want.mesh.vertices[i];
      const glm::dvec3 expect = frame == SLF_FRAME_NORMALISED ? (x - d.centre) / d.radius
                                : frame == SLF_FRAME_MODEL    ? x
                                                              : model_to_world(d, x);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(vertices[3 * i + size_t(k)], float(expect[k])) << frame << " " << i;
    }
  }
  for (size_t i = 0; i < want.mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(triangles[3 * i + size_t(k)], want.mesh.triangles[i][size_t(k)]);
  // Counts are filled even when a buffer is too small; errors are values with messages.
  info.vertex_count = 0;
  EXPECT_EQ(slf_field_proxy(field, &info, SLF_FRAME_MODEL, vertices.data(), want.mesh.vertices.size() - 1, nullptr, 0),
            SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(info.vertex_count, want.mesh.vertices.size());
  EXPECT_NE(std::string(slf_last_error_message()).find("slf_field_proxy"), std::string::npos);
  EXPECT_EQ(slf_field_proxy(field, &info, SLF_FRAME_MODEL, nullptr, 0, triangles.data(), 1), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_field_proxy(field, &info, 7, nullptr, 0, nullptr, 0), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_field_proxy(field, nullptr, SLF_FRAME_MODEL, nullptr, 0, nullptr, 0), SLF_ERROR_INVALID_ARGUMENT);
  info.struct_size = 0;
  EXPECT_EQ(slf_field_proxy(field, &info, SLF_FRAME_MODEL, nullptr, 0, nullptr, 0), SLF_ERROR_INVALID_ARGUMENT);
  // An older, shorter struct gets only the fields it has.
  struct {
    size_t struct_size;
    int present;
  } old{offsetof(slf_proxy_info, origin), 0};
  ASSERT_EQ(slf_field_proxy(field, reinterpret_cast<slf_proxy_info*>(&old), SLF_FRAME_MODEL, nullptr, 0, nullptr, 0),
            SLF_OK);
  EXPECT_EQ(old.present, 1);
  EXPECT_EQ(old.struct_size, offsetof(slf_proxy_info, origin));
  slf_close(field);

  // No proxy: present 0, counts 0, nothing copied.
  ASSERT_EQ(slf_open(small_file().c_str(), nullptr, &field), SLF_OK);
  info.struct_size = sizeof info;
  info.present = 7;
  info.vertex_count = 9;
  vertices.assign(vertices.size(), -1.0f);
  ASSERT_EQ(slf_field_proxy(field, &info, SLF_FRAME_WORLD, vertices.data(), vertices.size() / 3, nullptr, 0), SLF_OK);
  EXPECT_EQ(info.present, 0);
  EXPECT_EQ(info.vertex_count, 0u);
  EXPECT_EQ(vertices[0], -1.0f);
  slf_close(field);

  // The proxy limits pass through slf_open_options.
  slf_open_options options;
  slf_open_options_init(&options);
  EXPECT_EQ(options.max_proxy_vertices, Limits{}.max_proxy_vertices);
  EXPECT_EQ(options.max_proxy_triangles, Limits{}.max_proxy_triangles);
  options.max_proxy_vertices = 3;
  ASSERT_EQ(slf_open(path.c_str(), &options, &field), SLF_OK);
  info.struct_size = sizeof info;
  EXPECT_EQ(slf_field_proxy(field, &info, SLF_FRAME_MODEL, nullptr, 0, nullptr, 0), SLF_ERROR_LIMIT_EXCEEDED);
  slf_close(field);
}

// ---- Depth-corrected lookups (spec/viewer.md, "Depth-corrected rendering").

// Brute force over every triangle: what the hierarchy must find.
std::optional<double> brute_first_hit(const TriangleMesh& m, const glm::dvec3& o, const glm::dvec3& d) {
  std::optional<double> best;
  for (const auto& t : m.triangles) {
    const glm::dvec3 a = m.vertices[t[0]], e1 = m.vertices[t[1]] - a, e2 = m.vertices[t[2]] - a;
    const glm::dvec3 pv = glm::cross(d, e2);
    const double det = glm::dot(e1, pv);
    if (std::abs(det) < 1e-300) continue;
    const glm::dvec3 tv = o - a;
    const double u = glm::dot(tv, pv) / det, v = glm::dot(d, glm::cross(tv, e1)) / det;
    if (u < 0 || v < 0 || u + v > 1) continue;
    const double th = glm::dot(e2, glm::cross(tv, e1)) / det;
    if (th > 0 && (!best || th < *best)) best = th;
  }
  return best;
}

TriangleMesh one_triangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  TriangleMesh m;
  m.vertices = {a, b, c};
  m.triangles = {{0, 1, 2}};
  return m;
}

TEST(MeshIntersector, AgreesWithBruteForceAndIsDeterministic) {
  // A closed sphere plus the fixture's open cap: nested surfaces, shared edges, many rays.
  TriangleMesh m = *make_positional_sphere(PositionalBase::kIcosahedron, 3);
  for (auto& v : m.vertices) v = glm::dvec3(0.5, -1, 2) + 2.0 * v;
  const TriangleMesh cap = testing::test_proxy({0.5, -1, 2}, 3.0);
  const uint32_t base = uint32_t(m.vertices.size());
  m.vertices.insert(m.vertices.end(), cap.vertices.begin(), cap.vertices.end());
  for (auto t : cap.triangles) m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  auto bvh = MeshIntersector::Build(m);
  ASSERT_TRUE(bvh.ok()) << bvh.status().to_string();
  EXPECT_EQ(bvh->triangle_count(), m.triangles.size());
  uint64_t state = 12345;
  const auto rnd = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return double(state >> 11) / double(uint64_t(1) << 53) * 2.0 - 1.0;
  };
  int hits = 0;
  for (int i = 0; i < 400; ++i) {
    const glm::dvec3 o = glm::dvec3(0.5, -1, 2) + 6.0 * glm::dvec3(rnd(), rnd(), rnd());
    // Aimed near the centre, so that most rays hit.
    const glm::dvec3 d = glm::dvec3(0.5, -1, 2) + 2.5 * glm::dvec3(rnd(), rnd(), rnd()) - o;
    const auto want = brute_first_hit(m, o, d);
    const auto got = bvh->first_hit(o, d, 0.0, 1e30);
    ASSERT_EQ(bool(want), bool(got)) << i;
    EXPECT_EQ(bvh->occluded(o, d, 0.0, 1e30), bool(want));
    if (!want) continue;
    ++hits;
    EXPECT_NEAR(got->t, *want, 1e-9 * (1 + *want));
    EXPECT_NEAR(glm::length(got->point - (o + got->t * d)), 0.0, 1e-9);
    // The hit's normal is normal(triangle), bit for bit (the renderer takes either).
    EXPECT_EQ(got->normal, bvh->normal(got->triangle));
    // The interval is open at both ends and bounds the search.
    EXPECT_FALSE(bvh->occluded(o, d, 0.0, got->t * (1 - 1e-9)));
    EXPECT_EQ(bvh->first_hit(o, d, 0.0, got->t * 1.000001)->triangle, got->triangle);
  }
  EXPECT_GT(hits, 100);
  // The same mesh builds the same tree: equal answers, triangle for triangle.
  auto again = MeshIntersector::Build(m);
  ASSERT_TRUE(again.ok());
  const glm::dvec3 o(0.5, -1, 12), d(0.01, 0.02, -1);
  EXPECT_EQ(again->first_hit(o, d, 0, 1e30)->triangle, bvh->first_hit(o, d, 0, 1e30)->triangle);
  // Zero, non-finite or empty-interval rays hit nothing.
  EXPECT_FALSE(bvh->first_hit(o, glm::dvec3(0.0), 0, 1e30));
  EXPECT_FALSE(bvh->first_hit(o, glm::dvec3(std::nan(""), 0, -1), 0, 1e30));
  EXPECT_FALSE(bvh->occluded(o, d, 5.0, 5.0));
}

TEST(MeshIntersector, RejectsBadMeshes) {
  TriangleMesh empty;
  empty.vertices = {glm::dvec3(0.0), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0)};
  EXPECT_EQ(MeshIntersector::Build(empty).status().code(), ErrorCode::kInvalidArgument);
  TriangleMesh bad = one_triangle(glm::dvec3(0.0), glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0));
  bad.triangles[0][2] = 3;
  EXPECT_EQ(MeshIntersector::Build(bad).status().code(), ErrorCode::kInvalidArgument);
  TriangleMesh inf = one_triangle(glm::dvec3(0.0), glm::dvec3(1, 0, 0), glm::dvec3(0, HUGE_VAL, 0));
  EXPECT_EQ(MeshIntersector::Build(inf).status().code(), ErrorCode::kInvalidArgument);
  // A zero-area triangle is kept but never hit.
  auto flat = MeshIntersector::Build(one_triangle(glm::dvec3(0.0), glm::dvec3(1, 0, 0), glm::dvec3(2, 0, 0)));
  ASSERT_TRUE(flat.ok());
  EXPECT_FALSE(flat->first_hit({0.5, 0, 1}, {0, 0, -1}, 0, 10));
}

struct CornerCase {
  std::unique_ptr<Field> field;
  std::array<uint32_t, 3> tri{};
  std::array<glm::dvec3, 3> corner{};  // model frame
  glm::dvec3 p{0.0};                   // the triangle's centroid direction: weights 1/3 each
};

CornerCase corner_case(const std::string& path, int triangle) {
  CornerCase c;
  c.field = open_ok(path);
  const TriangleMesh& mesh = **c.field->mesh();
  const auto model = *c.field->model_vertices();
  c.tri = mesh.triangles[size_t(triangle)];
  for (int k = 0; k < 3; ++k) c.corner[size_t(k)] = model[c.tri[size_t(k)]];
  c.p = (c.corner[0] + c.corner[1] + c.corner[2]) / 3.0;
  return c;
}

// The blend of lookup(v_k, dir_k) over the corners not in `dropped`, equally weighted.
std::array<double, 3> expected_blend(const CornerCase& c, const std::array<glm::dvec3, 3>& dirs,
                                     std::array<bool, 3> dropped = {false, false, false}) {
  std::array<double, 3> want{};
  int n = 0;
  for (int k = 0; k < 3; ++k) n += dropped[size_t(k)] ? 0 : 1;
  for (int k = 0; k < 3; ++k) {
    if (dropped[size_t(k)]) continue;
    const Rgba s = *c.field->lookup(c.tri[size_t(k)], dirs[size_t(k)]);
    for (int i = 0; i < 3; ++i) want[size_t(i)] += double(s[size_t(i)]) / n;
  }
  return want;
}

void expect_near_rgb(const Rgba& got, const std::array<double, 3>& want, const std::string& what) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[size_t(i)], want[size_t(i)], 1.01) << what << " channel " << i;
}

TEST(ReaderDepthCorrection, EachCornerLooksTowardsTheSurfacePoint) {
  const auto path = temp_path("through.slf");
  write_field(path.string(), FieldParams{});
  for (int t : {0, 3, 7}) {
    CornerCase c = corner_case(path.string(), t);
    const glm::dvec3 centre = c.field->description().centre;
    // Off every octant plane, so that no corner's direction sits on a cell boundary.
    const glm::dvec3 omega = glm::normalize(centre - c.p + glm::dvec3(0.2137, -0.1171, 0.3093));
    // x inside the sphere, along the ray: each corner's direction is its own line to x.
    const glm::dvec3 x = c.p + 2.5 * omega;
    std::array<glm::dvec3, 3> dirs;
    for (int k = 0; k < 3; ++k) dirs[size_t(k)] = glm::normalize(x - c.corner[size_t(k)]);
    RayThroughInfo info;
    auto got = c.field->ray_through(c.p, omega, x, Filter::kNearest, nullptr, nullptr, &info);
    ASSERT_TRUE(got.ok()) << got.status().to_string();
    expect_near_rgb(*got, expected_blend(c, dirs), "inside, triangle " + std::to_string(t));
    EXPECT_EQ(info.vertices, 3);
    EXPECT_EQ(info.occluded, 0);
    EXPECT_FALSE(info.fell_back);
    // A surface point at (almost) infinity: every corner sees omega, the plain ray.
    EXPECT_EQ(*c.field->ray_through(c.p, omega, c.p + 1e9 * omega), *c.field->ray(c.p, omega));
    // A proxy outside the sphere, in front of p: the lines are oriented along the viewing ray
    // (from x towards each corner), not back towards the eye.
    const glm::dvec3 front = c.p - 1.5 * omega;
    for (int k = 0; k < 3; ++k) dirs[size_t(k)] = glm::normalize(c.corner[size_t(k)] - front);
    expect_near_rgb(*c.field->ray_through(c.p, omega, front), expected_blend(c, dirs), "in front");
    // Behind the sphere's far side: still the lines through x.
    const glm::dvec3 behind = c.p + 3.0 * c.field->description().radius * omega;
    for (int k = 0; k < 3; ++k) dirs[size_t(k)] = glm::normalize(behind - c.corner[size_t(k)]);
    expect_near_rgb(*c.field->ray_through(c.p, omega, behind, Filter::kInterpolated), [&] {
      std::array<double, 3> want{};
      for (int k = 0; k < 3; ++k) {
        const Rgba s = *c.field->lookup(c.tri[size_t(k)], dirs[size_t(k)], Filter::kInterpolated);
        for (int i = 0; i < 3; ++i) want[size_t(i)] += s[size_t(i)] / 3.0;
      }
      return want;
    }(), "behind, interpolated");
    // x at a corner: that corner has no line to x and uses omega.
    dirs = {omega, glm::normalize(c.corner[0] - c.corner[1]), glm::normalize(c.corner[0] - c.corner[2])};
    for (int k = 1; k < 3; ++k)
      if (glm::dot(dirs[size_t(k)], omega) < 0) dirs[size_t(k)] = -dirs[size_t(k)];
    expect_near_rgb(*c.field->ray_through(c.p, omega, c.corner[0]), expected_blend(c, dirs), "x at a corner");
  }
}

TEST(ReaderDepthCorrection, OccludedCornersDropOutAndAllOccludedFallsBack) {
  const auto path = temp_path("occluded.slf");
  write_field(path.string(), FieldParams{});
  CornerCase c = corner_case(path.string(), 5);
  const glm::dvec3 centre = c.field->description().centre;
  const glm::dvec3 omega = glm::normalize(centre - c.p);
  const glm::dvec3 x = c.p + 2.0 * omega;
  std::array<glm::dvec3, 3> dirs;
  for (int k = 0; k < 3; ++k) dirs[size_t(k)] = glm::normalize(x - c.corner[size_t(k)]);
  // A small triangle across the middle of corner 0's segment only.
  const glm::dvec3 mid = 0.5 * (c.corner[0] + x), a = glm::normalize(glm::cross(dirs[0], glm::dvec3(0.3, 1, 0.1)));
  const glm::dvec3 b = glm::cross(dirs[0], a);
  const double s = 0.05;
  auto one = MeshIntersector::Build(one_triangle(mid + s * a, mid - s * (a + b), mid - s * (a - b)));
  ASSERT_TRUE(one.ok());
  RayThroughInfo info;
  auto got = c.field->ray_through(c.p, omega, x, Filter::kNearest, nullptr, &*one, &info);
  ASSERT_TRUE(got.ok()) << got.status().to_string();
  EXPECT_EQ(info.occluded, 1);
  EXPECT_FALSE(info.fell_back);
  expect_near_rgb(*got, expected_blend(c, dirs, {true, false, false}), "corner 0 occluded");
  // A wall across all three segments: the plain ray.
  const glm::dvec3 w = c.p + 1.0 * omega, u = glm::normalize(glm::cross(omega, glm::dvec3(0.3, 1, 0.1)));
  const glm::dvec3 v = glm::cross(omega, u);
  auto wall = MeshIntersector::Build(one_triangle(w + 50.0 * u, w - 50.0 * (u + v), w - 50.0 * (u - v)));
  ASSERT_TRUE(wall.ok());
  got = c.field->ray_through(c.p, omega, x, Filter::kNearest, nullptr, &*wall, &info);
  ASSERT_TRUE(got.ok());
  EXPECT_TRUE(info.fell_back);
  EXPECT_EQ(info.occluded, 3);
  EXPECT_EQ(*got, *c.field->ray(c.p, omega));
  // The surface x lies on does not occlude it (the tolerance at the segment's end).
  const glm::dvec3 on = x, n = omega;
  const glm::dvec3 e1 = glm::normalize(glm::cross(n, glm::dvec3(0.3, 1, 0.1))), e2 = glm::cross(n, e1);
  auto surface = MeshIntersector::Build(one_triangle(on + 50.0 * e1, on - 50.0 * (e1 + e2), on - 50.0 * (e1 - e2)));
  ASSERT_TRUE(surface.ok());
  got = c.field->ray_through(c.p, omega, x, Filter::kNearest, nullptr, &*surface, &info);
  EXPECT_EQ(info.occluded, 0);
  expect_near_rgb(*got, expected_blend(c, dirs), "x on the occluder");
  // Bad arguments are values.
  EXPECT_EQ(c.field->ray_through(centre, omega, x).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(c.field->ray_through(c.p, glm::dvec3(0.0), x).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(c.field->ray_through(c.p, omega, glm::dvec3(1, HUGE_VAL, 0)).status().code(), ErrorCode::kInvalidArgument);
}

TEST(ReaderDepthCorrection, TheFilesProxyIsIntersectedAndUsedThroughTheCApi) {
  const std::string path = proxy_file();
  auto f = open_ok(path);
  ASSERT_TRUE(f);
  auto mesh = f->proxy_intersector();
  ASSERT_TRUE(mesh.ok() && *mesh) << mesh.status().to_string();
  EXPECT_EQ(*f->proxy_intersector(), *mesh);  // built once
  const TriangleMesh& proxy = (*f->proxy())->mesh;
  const glm::dvec3 c = f->description().centre;
  const glm::dvec3 eye = c + glm::dvec3(0.3, 0.2, 10.0), down(0.01, -0.02, -1.0);
  auto hit = f->intersect_proxy(eye, down);
  ASSERT_TRUE(hit.ok() && *hit);
  EXPECT_NEAR((*hit)->t, *brute_first_hit(proxy, eye, down), 1e-9);
  EXPECT_FALSE(f->intersect_proxy(eye, -down)->has_value());  // away from it
  EXPECT_EQ(f->intersect_proxy(eye, glm::dvec3(0.0)).status().code(), ErrorCode::kInvalidArgument);
  // A file without a proxy: no intersector, no hits.
  auto plain = open_ok(small_file());
  EXPECT_EQ(*plain->proxy_intersector(), nullptr);
  EXPECT_FALSE(plain->intersect_proxy(eye, down)->has_value());

  slf_field* field = nullptr;
  ASSERT_EQ(slf_open(path.c_str(), nullptr, &field), SLF_OK) << slf_last_error_message();
  const double o[3] = {eye.x, eye.y, eye.z}, d[3] = {down.x, down.y, down.z};
  slf_proxy_hit h;
  std::memset(&h, 0, sizeof h);
  h.struct_size = sizeof h;
  ASSERT_EQ(slf_proxy_intersect(field, o, d, &h), SLF_OK) << slf_last_error_message();
  EXPECT_EQ(h.hit, 1);
  EXPECT_EQ(h.t, (*hit)->t);
  EXPECT_EQ(h.triangle, (*hit)->triangle);
  EXPECT_EQ(h.point[2], (*hit)->point.z);
  // The ray enters the sphere at p and sees x: the C call equals the C++ one.
  const double r = f->description().radius;
  const glm::dvec3 rel = eye - c;
  const double b = glm::dot(rel, glm::normalize(down)), disc = b * b - (glm::dot(rel, rel) - r * r);
  const glm::dvec3 p = eye + (-b - std::sqrt(disc)) * glm::normalize(down);
  const double pp[3] = {p.x, p.y, p.z}, xx[3] = {h.point[0], h.point[1], h.point[2]};
  uint8_t rgba[4];
  slf_ray_through_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  ASSERT_EQ(slf_ray_through(field, nullptr, pp, d, xx, SLF_FILTER_NEAREST, 1, rgba, &info), SLF_OK)
      << slf_last_error_message();
  RayThroughInfo want_info;
  const Rgba want = *f->ray_through(p, down, (*hit)->point, Filter::kNearest, nullptr, *mesh, &want_info);
  EXPECT_EQ(std::memcmp(rgba, want.data(), 4), 0);
  EXPECT_EQ(info.vertices, want_info.vertices);
  EXPECT_EQ(info.occluded, want_info.occluded);
  EXPECT_EQ(info.fell_back, 0);
  ASSERT_EQ(slf_ray_through(field, nullptr, pp, d, xx, SLF_FILTER_INTERPOLATED, 0, rgba, nullptr), SLF_OK);
  // Errors: NULLs, a bad filter, a wrong struct size.
  EXPECT_EQ(slf_ray_through(field, nullptr, pp, d, nullptr, 0, 1, rgba, nullptr), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_ray_through(field, nullptr, pp, d, xx, 9, 1, rgba, nullptr), SLF_ERROR_INVALID_ARGUMENT);
  info.struct_size = 0;
  EXPECT_EQ(slf_ray_through(field, nullptr, pp, d, xx, 0, 1, rgba, &info), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_proxy_intersect(field, o, d, nullptr), SLF_ERROR_INVALID_ARGUMENT);
  // An older, shorter struct gets only the fields it has.
  struct {
    size_t struct_size;
    int hit;
  } old{offsetof(slf_proxy_hit, t), 0};
  ASSERT_EQ(slf_proxy_intersect(field, o, d, reinterpret_cast<slf_proxy_hit*>(&old)), SLF_OK);
  EXPECT_EQ(old.hit, 1);
  EXPECT_EQ(old.struct_size, offsetof(slf_proxy_hit, t));
  const double zero[3] = {0, 0, 0};
  EXPECT_EQ(slf_proxy_intersect(field, o, zero, &h), SLF_ERROR_INVALID_ARGUMENT);
  slf_close(field);
}

// The batched C calls give what the single calls give, item by item, and name the item at fault.
// Each limit reaches the reader through slf_open_options (c_api.cpp converts them in one
// place): the C defaults are slf::Limits', and a limit of 0 refuses the file in C with the
// message the C++ call gives.
TEST(ReaderCApi, EveryLimitPassesThroughTheOpenOptions) {
  const std::string path = proxy_file();
  auto probe = open_ok(path);
  ASSERT_TRUE(probe);
  ASSERT_FALSE(probe->metadata().empty());
  ASSERT_TRUE(probe->proxy().ok() && *probe->proxy());
  struct Limit {
    const char* name;
    void (*zero)(slf_open_options&, Limits&);
  };
#define SLF_LIMIT(f)                                                      \
  Limit{#f, [](slf_open_options& c, Limits& l) {                          \
          EXPECT_EQ(uint64_t(c.f), uint64_t(l.f)) << "default of " << #f; \
          c.f = 0;                                                        \
          l.f = 0;                                                        \
        }}
  const Limit limits[] = {SLF_LIMIT(max_memory_bytes), SLF_LIMIT(max_chunk_bytes),   SLF_LIMIT(max_vertices),
                          SLF_LIMIT(max_units),        SLF_LIMIT(max_triangles),     SLF_LIMIT(max_chunks),
                          SLF_LIMIT(max_metadata_entries), SLF_LIMIT(max_proxy_vertices),
                          SLF_LIMIT(max_proxy_triangles)};
#undef SLF_LIMIT
  EXPECT_EQ(std::size(limits) * sizeof(uint64_t), sizeof(Limits)) << "a limit is missing here";
  for (const Limit& limit : limits) {
    slf_open_options c;
    slf_open_options_init(&c);
    c.eager = 1;
    OpenOptions cpp;
    cpp.eager = true;
    limit.zero(c, cpp.limits);
    const Status want = Field::Open(path, cpp).status();
    EXPECT_EQ(want.code(), ErrorCode::kLimitExceeded) << limit.name << ": " << want.to_string();
    slf_field* field = nullptr;
    EXPECT_EQ(slf_open(path.c_str(), &c, &field), SLF_ERROR_LIMIT_EXCEEDED) << limit.name;
    EXPECT_EQ(slf_last_error_message(), want.to_string()) << limit.name;
    slf_close(field);
  }
}

TEST(ReaderCApi, BatchedCallsEqualTheSingleCalls) {
  const std::string path = proxy_file();
  auto f = open_ok(path);
  ASSERT_TRUE(f);
  slf_field* field = nullptr;
  ASSERT_EQ(slf_open(path.c_str(), nullptr, &field), SLF_OK) << slf_last_error_message();
  slf_cursor* cursor = nullptr;
  ASSERT_EQ(slf_cursor_create(field, &cursor), SLF_OK);
  const glm::dvec3 c = f->description().centre;
  const double r = f->description().radius;
  // More items than one internal block (4096), so block boundaries are crossed; directions
  // include the octant planes, the poles and a denormal component.
  const uint64_t n = 5000;
  std::vector<uint64_t> vertices(n);
  std::vector<double> omegas(3 * n), points(3 * n), xs(3 * n);
  for (uint64_t i = 0; i < n; ++i) {
    vertices[i] = (i * 7919) % f->vertex_count();
    glm::dvec3 w(std::sin(0.37 * double(i)), std::cos(0.91 * double(i)), std::sin(0.13 * double(i) + 1.0) - 0.2);
    if (i % 11 == 0) w = {0.0, 0.0, i % 22 ? 1.0 : -1.0};
    if (i % 13 == 0) w.x = 0.0;
    if (i % 17 == 0) w.y = 4.9e-324;
    const glm::dvec3 p = c - r * glm::normalize(w) + 0.01 * glm::dvec3(std::cos(double(i)), 0.0, std::sin(double(i)));
    for (int k = 0; k < 3; ++k) {
      omegas[3 * i + uint64_t(k)] = w[k];
      points[3 * i + uint64_t(k)] = p[k];
      xs[3 * i + uint64_t(k)] = c[k] + 0.1 * w[k];
    }
  }
  for (int filter : {SLF_FILTER_NEAREST, SLF_FILTER_INTERPOLATED}) {
    std::vector<uint8_t> got(4 * n), fell(n);
    ASSERT_EQ(slf_lookup_pairs(field, cursor, n, vertices.data(), omegas.data(), filter, got.data()), SLF_OK)
        << slf_last_error_message();
    for (uint64_t i = 0; i < n; ++i) {
      uint8_t one[4];
      ASSERT_EQ(slf_lookup(field, nullptr, vertices[i], &omegas[3 * i], filter, one), SLF_OK);
      ASSERT_EQ(std::memcmp(one, &got[4 * i], 4), 0) << "lookup " << i;
    }
    ASSERT_EQ(slf_ray_batch(field, cursor, n, points.data(), omegas.data(), filter, got.data()), SLF_OK)
        << slf_last_error_message();
    for (uint64_t i = 0; i < n; ++i) {
      uint8_t one[4];
      ASSERT_EQ(slf_ray(field, nullptr, &points[3 * i], &omegas[3 * i], filter, one), SLF_OK);
      ASSERT_EQ(std::memcmp(one, &got[4 * i], 4), 0) << "ray " << i;
    }
    ASSERT_EQ(slf_ray_through_batch(field, cursor, n, points.data(), omegas.data(), xs.data(), filter, 1, got.data(),
                                    fell.data()),
              SLF_OK)
        << slf_last_error_message();
    for (uint64_t i = 0; i < n; ++i) {
      uint8_t one[4];
      slf_ray_through_info info;
      std::memset(&info, 0, sizeof info);
      info.struct_size = sizeof info;
      ASSERT_EQ(slf_ray_through(field, nullptr, &points[3 * i], &omegas[3 * i], &xs[3 * i], filter, 1, one, &info),
                SLF_OK);
      ASSERT_EQ(std::memcmp(one, &got[4 * i], 4), 0) << "ray_through " << i;
      ASSERT_EQ(fell[i], info.fell_back) << "ray_through " << i;
    }
  }
  // Proxy hits from outside the sphere towards its centre; half of them point away (misses).
  std::vector<double> origins(3 * n), dirs(3 * n), t(n), hit_points(3 * n);
  std::vector<uint8_t> hits(n);
  std::vector<uint64_t> tris(n);
  for (uint64_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      origins[3 * i + uint64_t(k)] = c[k] - 3 * r * omegas[3 * i + uint64_t(k)];
      dirs[3 * i + uint64_t(k)] = (i % 2 ? -1.0 : 1.0) * omegas[3 * i + uint64_t(k)];
    }
  ASSERT_EQ(slf_proxy_intersect_batch(field, n, origins.data(), dirs.data(), hits.data(), t.data(), hit_points.data(),
                                      tris.data()),
            SLF_OK)
      << slf_last_error_message();
  uint64_t hit_count = 0;
  for (uint64_t i = 0; i < n; ++i) {
    slf_proxy_hit h;
    std::memset(&h, 0, sizeof h);
    h.struct_size = sizeof h;
    ASSERT_EQ(slf_proxy_intersect(field, &origins[3 * i], &dirs[3 * i], &h), SLF_OK);
    ASSERT_EQ(hits[i], h.hit) << i;
    hit_count += hits[i];
    if (h.hit) {
      EXPECT_EQ(t[i], h.t);
      EXPECT_EQ(tris[i], h.triangle);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(hit_points[3 * i + uint64_t(k)], h.point[k]);
    } else {
      EXPECT_TRUE(std::isinf(t[i]) && std::isnan(hit_points[3 * i]) && tris[i] == UINT64_MAX);
    }
  }
  EXPECT_GT(hit_count, n / 10);
  EXPECT_EQ(slf_proxy_intersect_batch(field, n, origins.data(), dirs.data(), nullptr, nullptr, nullptr, nullptr), SLF_OK);
  // Errors: the message names the item; NULL arrays; zero items need no arrays.
  std::vector<uint8_t> out(4 * n);
  vertices[4321] = f->vertex_count();
  EXPECT_EQ(slf_lookup_pairs(field, cursor, n, vertices.data(), omegas.data(), 0, out.data()), SLF_ERROR_OUT_OF_RANGE);
  EXPECT_NE(std::string(slf_last_error_message()).find("item 4321"), std::string::npos) << slf_last_error_message();
  omegas[3 * 77] = omegas[3 * 77 + 1] = omegas[3 * 77 + 2] = 0.0;
  EXPECT_EQ(slf_ray_batch(field, cursor, n, points.data(), omegas.data(), 0, out.data()), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(slf_last_error_message()).find("item 77"), std::string::npos) << slf_last_error_message();
  EXPECT_EQ(slf_ray_batch(field, cursor, n, nullptr, omegas.data(), 0, out.data()), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_ray_batch(field, cursor, n, points.data(), omegas.data(), 5, out.data()), SLF_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(slf_ray_through_batch(field, cursor, 0, nullptr, nullptr, nullptr, 0, 1, nullptr, nullptr), SLF_OK);
  EXPECT_EQ(slf_lookup_pairs(nullptr, nullptr, 0, nullptr, nullptr, 0, nullptr), SLF_ERROR_INVALID_ARGUMENT);
  slf_cursor_destroy(cursor);
  slf_close(field);
}

}  // namespace
}  // namespace slf
