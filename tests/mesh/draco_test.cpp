#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <glm/geometric.hpp>

#include "format/mesh/mesh.h"
#include "tests/image/test_util.h"

namespace slf {
namespace {

using slf::testing::read_bytes;
using slf::testing::TempDir;
using slf::testing::write_bytes;

// A bumpy n x n grid with every attribute, vertex values chosen so no two coincide and
// float bits are not "round" (quantization would show).
Mesh grid_mesh(int n, bool attributes) {
  Mesh m;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const float fx = float(x) / float(n - 1), fy = float(y) / float(n - 1);
      m.positions.push_back({fx * 1.2345678f, fy * 0.9876543f, std::sin(fx * 7.1f) * std::cos(fy * 3.3f) * 0.1f});
      if (attributes) {
        m.normals.push_back(glm::normalize(glm::vec3(fx - 0.5f, fy - 0.5f, 1.f)));
        m.colours.push_back({uint8_t(x * 37), uint8_t(y * 11), uint8_t((x * y) & 255), uint8_t(255 - x)});
        m.texcoords.push_back({fx * 0.999f, 1.f - fy * 0.777f});
      }
    }
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const uint32_t a = uint32_t(y * n + x), b = a + 1, c = a + uint32_t(n), d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return m;
}

void expect_same_bits(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::vec3)), 0);
}

TEST(Draco, LosslessRoundTripRestoresVertexOrder) {
  const Mesh in = grid_mesh(17, true);
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto out = decode_draco(bytes->data(), bytes->size());
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  expect_same_bits(in.positions, out->positions);
  expect_same_bits(in.normals, out->normals);
  ASSERT_EQ(out->texcoords.size(), in.texcoords.size());
  EXPECT_EQ(std::memcmp(out->texcoords.data(), in.texcoords.data(), in.texcoords.size() * sizeof(glm::vec2)), 0);
  EXPECT_EQ(out->colours, in.colours);
  Mesh canonical = in;
  canonicalize_triangles(&canonical);
  EXPECT_EQ(out->triangles, canonical.triangles);
}

TEST(Draco, EverySpeedIsLossless) {
  const Mesh in = grid_mesh(9, false);
  Mesh canonical = in;
  canonicalize_triangles(&canonical);
  for (int speed = 0; speed <= 10; ++speed) {
    DracoOptions o;
    o.speed = speed;
    auto bytes = encode_draco(in, o);
    ASSERT_TRUE(bytes.ok()) << "speed " << speed << ": " << bytes.status().to_string();
    auto out = decode_draco(bytes->data(), bytes->size());
    ASSERT_TRUE(out.ok()) << "speed " << speed << ": " << out.status().to_string();
    expect_same_bits(in.positions, out->positions);
    EXPECT_EQ(out->triangles, canonical.triangles) << "speed " << speed;
  }
}

TEST(Draco, EncodingIsDeterministic) {
  const Mesh in = grid_mesh(12, true);
  auto a = encode_draco(in), b = encode_draco(in);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
}

TEST(Draco, QuantizedPositionsAreWithinTheGrid) {
  const Mesh in = grid_mesh(17, false);
  DracoOptions o;
  o.position_bits = 14;
  auto bytes = encode_draco(in, o);
  ASSERT_TRUE(bytes.ok());
  auto lossless = encode_draco(in);
  ASSERT_TRUE(lossless.ok());
  EXPECT_LT(bytes->size(), lossless->size());
  auto out = decode_draco(bytes->data(), bytes->size());
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(out->positions.size(), in.positions.size());
  // Draco quantizes over the largest bounding-box side (1.2345678) into 2^14 - 1 steps.
  const float step = 1.2345678f / float((1 << 14) - 1);
  for (size_t i = 0; i < in.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(out->positions[i][k] - in.positions[i][k]), step) << i;
}

TEST(Draco, UnreferencedAndDuplicateVerticesSurvive) {
  Mesh in = grid_mesh(5, true);
  // A vertex no face uses, and one that duplicates vertex 0 exactly.
  in.positions.push_back({9.f, 9.f, 9.f});
  in.positions.push_back(in.positions[0]);
  for (int k = 0; k < 2; ++k) {
    in.normals.push_back(in.normals[0]);
    in.colours.push_back(in.colours[0]);
    in.texcoords.push_back(in.texcoords[0]);
  }
  in.triangles.push_back({uint32_t(in.positions.size() - 1), 1, 5});
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto out = decode_draco(bytes->data(), bytes->size());
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  expect_same_bits(in.positions, out->positions);
  Mesh canonical = in;
  canonicalize_triangles(&canonical);
  EXPECT_EQ(out->triangles, canonical.triangles);
}

TEST(Draco, PointsOnlyMesh) {
  Mesh in;
  in.positions = {{0.1f, 0.2f, 0.3f}, {1.f, 2.f, 3.f}};
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto out = decode_draco(bytes->data(), bytes->size());
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  expect_same_bits(in.positions, out->positions);
  EXPECT_TRUE(out->triangles.empty());
}

TEST(Draco, EncoderRefusesInvalidMeshesAndOptions) {
  Mesh m = grid_mesh(3, false);
  m.triangles.push_back({0, 1, 99});
  EXPECT_EQ(encode_draco(m).status().code(), ErrorCode::kOutOfRange);
  m = grid_mesh(3, false);
  m.normals.resize(2);
  EXPECT_EQ(encode_draco(m).status().code(), ErrorCode::kInvalidArgument);
  m = grid_mesh(3, false);
  DracoOptions o;
  o.position_bits = 31;
  EXPECT_EQ(encode_draco(m, o).status().code(), ErrorCode::kInvalidArgument);
  o.position_bits = 0;
  o.speed = 11;
  EXPECT_EQ(encode_draco(m, o).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(encode_draco(Mesh{}).status().code(), ErrorCode::kInvalidArgument);
}

TEST(Draco, GarbageBytesAreAFormatError) {
  const std::vector<uint8_t> garbage = {'n', 'o', 't', ' ', 'd', 'r', 'a', 'c', 'o', 0, 1, 2, 3};
  auto r = decode_draco(garbage.data(), garbage.size());
  EXPECT_EQ(r.status().code(), ErrorCode::kFormatError);
  EXPECT_EQ(decode_draco(garbage.data(), 0).status().code(), ErrorCode::kFormatError);
}

TEST(Draco, CorruptedBodyIsAnErrorNotACrash) {
  const Mesh in = grid_mesh(9, true);
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok());
  // Every truncation and many single-byte flips: each must fail cleanly or decode to a
  // mesh that passes the mesh invariants (indices in range), never crash.
  for (size_t keep = 0; keep < bytes->size(); keep += 7) {
    auto r = decode_draco(bytes->data(), keep);
    EXPECT_FALSE(r.ok()) << "kept " << keep;
  }
  for (size_t i = 11; i < bytes->size(); i += 5) {
    std::vector<uint8_t> b = *bytes;
    b[i] ^= 0x5a;
    auto r = decode_draco(b.data(), b.size());
    if (r.ok()) {
      for (const auto& t : r->triangles)
        for (uint32_t v : t) ASSERT_LT(v, r->positions.size());
    }
  }
}

// A Draco file is free to give POSITION the type bool; converting it would load arbitrary
// bytes as C++ bool (undefined), so the decoder must refuse it first (a fuzzer found this).
TEST(Draco, BoolPositionAttributeIsAFormatError) {
  draco::Mesh dm;
  dm.set_num_points(3);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_BOOL, false, 3, 0);
  const int id = dm.AddAttribute(ga, true, 3);
  const uint8_t values[3][3] = {{117, 23, 0}, {1, 0, 200}, {0, 9, 1}};
  for (uint32_t i = 0; i < 3; ++i)
    dm.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(i), values[i]);
  dm.AddFace({draco::PointIndex(0), draco::PointIndex(1), draco::PointIndex(2)});
  draco::Encoder encoder;
  encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer buffer;
  ASSERT_TRUE(encoder.EncodeMeshToBuffer(dm, &buffer).ok());
  auto out = decode_draco(reinterpret_cast<const uint8_t*>(buffer.data()), buffer.size());
  ASSERT_FALSE(out.ok());
  EXPECT_EQ(out.status().code(), ErrorCode::kFormatError) << out.status().to_string();
  EXPECT_NE(out.status().message().find("POSITION"), std::string::npos) << out.status().to_string();
}

TEST(Draco, DeclaredCountsOverLimitsAreRefusedBeforeDecoding) {
  const Mesh in = grid_mesh(9, false);
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok());
  MeshLimits limits;
  limits.max_vertices = 80;  // the grid has 81
  auto r = decode_draco(bytes->data(), bytes->size(), limits);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
  EXPECT_NE(r.status().message().find("offset"), std::string::npos);
  limits = {};
  limits.max_triangles = 127;  // the grid has 128
  r = decode_draco(bytes->data(), bytes->size(), limits);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
}

TEST(Draco, HugeMetadataEntryIsRefused) {
  // DRACO 2.2, mesh, sequential, metadata flag; one attribute metadata whose one entry
  // declares 4 GB of value: Draco itself would allocate it before reading.
  std::vector<uint8_t> b = {'D', 'R', 'A', 'C', 'O', 2, 2, 1, 0, 0x00, 0x80};
  b.insert(b.end(), {1, 0, 1, 1, 'n', 0xff, 0xff, 0xff, 0xff, 0x0f});
  auto r = decode_draco(b.data(), b.size());
  EXPECT_EQ(r.status().code(), ErrorCode::kTruncated) << r.status().to_string();
}

TEST(Draco, FileRoundTripThroughReadMesh) {
  TempDir dir;
  const Mesh in = grid_mesh(6, true);
  ASSERT_TRUE(write_mesh(dir.file("m.drc"), in).ok());
  auto out = read_mesh(dir.file("m.drc"));
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  expect_same_bits(in.positions, out->positions);
  write_bytes(dir.file("bad.drc"), {'D', 'R', 'A', 'C', 'O', 2, 2, 1, 1, 0, 0, 0});
  auto bad = read_mesh(dir.file("bad.drc"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("bad.drc"), std::string::npos) << bad.status().to_string();
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

TEST(Draco, DegenerateAndRepeatedTriangles) {
  Mesh in = grid_mesh(4, false);
  in.triangles.push_back(in.triangles[0]);  // the same face twice
  in.triangles.push_back({0, 0, 5});        // a degenerate face
  auto bytes = encode_draco(in);
  ASSERT_TRUE(bytes.ok()) << bytes.status().to_string();
  auto out = decode_draco(bytes->data(), bytes->size());
  ASSERT_TRUE(out.ok()) << out.status().to_string();
  Mesh canonical = in;
  canonicalize_triangles(&canonical);
  EXPECT_EQ(out->triangles, canonical.triangles);
  expect_same_bits(in.positions, out->positions);
  // This mesh takes the sequential path: its declared counts are checked too.
  MeshLimits limits;
  limits.max_triangles = in.triangles.size() - 1;
  auto r = decode_draco(bytes->data(), bytes->size(), limits);
  EXPECT_EQ(r.status().code(), ErrorCode::kLimitExceeded) << r.status().to_string();
  EXPECT_NE(r.status().message().find("connectivity at offset"), std::string::npos) << r.status().to_string();
}

}  // namespace
}  // namespace slf
