#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "format/mesh/mesh.h"
#include "tests/image/test_util.h"

namespace slf {
namespace {

using slf::testing::read_bytes;
using slf::testing::TempDir;
using slf::testing::write_bytes;

std::vector<uint8_t> text_bytes(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

Mesh quad_mesh(bool attributes) {
  Mesh m;
  m.positions = {{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {1.f, 1.f, 0.1f}, {0.f, 1.f, -0.25f}, {7.f, 7.f, 7.f}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  if (attributes) {
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0.6f, 0.8f}, {0, 0, -1}, {1, 0, 0}};
    m.colours = {{{255, 0, 0, 255}}, {{0, 255, 0, 128}}, {{0, 0, 255, 0}}, {{1, 2, 3, 4}}, {{9, 9, 9, 9}}};
    m.texcoords = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5f, 0.25f}};
  }
  return m;
}

void expect_equal(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  EXPECT_EQ(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(glm::vec3)), 0);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.colours, b.colours);
  EXPECT_EQ(a.texcoords, b.texcoords);
}

// --- PLY -------------------------------------------------------------------------------

TEST(Ply, BinaryRoundTripIsExact) {
  TempDir dir;
  for (bool attributes : {false, true}) {
    const Mesh in = quad_mesh(attributes);
    ASSERT_TRUE(write_mesh(dir.file("m.ply"), in).ok());
    auto out = read_mesh(dir.file("m.ply"));
    ASSERT_TRUE(out.ok()) << out.status().to_string();
    expect_equal(in, *out);
    // Deterministic bytes.
    ASSERT_TRUE(write_mesh(dir.file("again.ply"), in).ok());
    EXPECT_EQ(read_bytes(dir.file("m.ply")), read_bytes(dir.file("again.ply")));
  }
}

TEST(Ply, TextureFileCommentIsResolvedAgainstTheFolder) {
  TempDir dir;
  Mesh in = quad_mesh(true);
  in.texture_path = "skin.png";
  ASSERT_TRUE(write_mesh(dir.file("t.ply"), in).ok());
  auto out = read_mesh(dir.file("t.ply"));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->texture_path, dir.file("skin.png"));
}

TEST(Ply, AsciiWithPolygonsFloatColoursAndExtraElements) {
  TempDir dir;
  write_bytes(dir.file("a.ply"), text_bytes(
      "ply\r\nformat ascii 1.0\r\ncomment hello\r\n"
      "element vertex 5\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n"
      "property float red\r\nproperty float green\r\nproperty float blue\r\nproperty float s\r\nproperty float t\r\n"
      "property int flags\r\n"
      "element face 1\r\nproperty list int uint vertex_indices\r\nproperty uchar material\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n"
      "0 0 0 1 0 0 0 0 7\r\n1 0 0 0 1 0 1 0 7\r\n1 1 0 0 0 1 1 1 7\r\n0.5 1.5 0 0.5 0.5 0.5 0.5 1 7\r\n0 1 0 0 0 0 0 1 7\r\n"
      "5 0 1 2 3 4 2\r\n0 1\r\n"));
  auto m = read_mesh(dir.file("a.ply"));
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  ASSERT_EQ(m->positions.size(), 5u);
  EXPECT_EQ(m->positions[3], glm::vec3(0.5f, 1.5f, 0.f));
  // A pentagon is fanned from its first vertex.
  const std::vector<std::array<uint32_t, 3>> fan = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
  EXPECT_EQ(m->triangles, fan);
  ASSERT_EQ(m->colours.size(), 5u);
  EXPECT_EQ(m->colours[0], (std::array<uint8_t, 4>{255, 0, 0, 255}));
  EXPECT_EQ(m->colours[3], (std::array<uint8_t, 4>{128, 128, 128, 255}));
  ASSERT_EQ(m->texcoords.size(), 5u);
  EXPECT_EQ(m->texcoords[3], glm::vec2(0.5f, 1.f));
  EXPECT_TRUE(m->normals.empty());
}

// A binary body written by hand in either byte order.
std::vector<uint8_t> binary_ply(bool big_endian, const std::string& face_list_type, uint32_t bad_index = 0) {
  std::string header = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                       " 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                       "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                       "element face 1\nproperty list " + face_list_type + " vertex_indices\nend_header\n";
  std::vector<uint8_t> b(header.begin(), header.end());
  auto put = [&](const void* p, size_t n) {
    const auto* c = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) b.push_back(c[big_endian ? n - 1 - i : i]);
  };
  const float xyz[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (int v = 0; v < 4; ++v) {
    for (float f : xyz[v]) put(&f, 4);
    b.insert(b.end(), {uint8_t(v * 10), uint8_t(v * 20), uint8_t(v * 30)});
  }
  const bool short_count = face_list_type.rfind("ushort", 0) == 0;
  if (short_count) { uint16_t n = 4; put(&n, 2); } else { b.push_back(4); }
  for (uint32_t i : {0u, 1u, 2u, bad_index ? bad_index : 3u}) put(&i, 4);
  return b;
}

TEST(Ply, BinaryBothByteOrdersAndCountTypes) {
  TempDir dir;
  for (bool big : {false, true})
    for (const char* list : {"uchar int", "ushort uint", "uint8 int32"}) {
      write_bytes(dir.file("b.ply"), binary_ply(big, list));
      auto m = read_mesh(dir.file("b.ply"));
      ASSERT_TRUE(m.ok()) << (big ? "BE " : "LE ") << list << ": " << m.status().to_string();
      EXPECT_EQ(m->positions[2], glm::vec3(1, 1, 0));
      EXPECT_EQ(m->colours[3], (std::array<uint8_t, 4>{30, 60, 90, 255}));
      ASSERT_EQ(m->triangles.size(), 2u);
      EXPECT_EQ(m->triangles[1], (std::array<uint32_t, 3>{0, 2, 3}));
    }
}

TEST(Ply, FaceIndexOutOfRangeNamesFaceAndOffset) {
  TempDir dir;
  write_bytes(dir.file("bad.ply"), binary_ply(false, "uchar int", 4));
  auto m = read_mesh(dir.file("bad.ply"));
  ASSERT_EQ(m.status().code(), ErrorCode::kOutOfRange) << m.status().to_string();
  EXPECT_NE(m.status().message().find("bad.ply"), std::string::npos);
  EXPECT_NE(m.status().message().find("byte offset"), std::string::npos);
  EXPECT_NE(m.status().message().find("face 0 refers to vertex 4 of 4"), std::string::npos) << m.status().to_string();
  write_bytes(dir.file("neg.ply"), text_bytes("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                              "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                              "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"));
  m = read_mesh(dir.file("neg.ply"));
  ASSERT_EQ(m.status().code(), ErrorCode::kOutOfRange) << m.status().to_string();
  EXPECT_NE(m.status().message().find("line 13"), std::string::npos) << m.status().to_string();
}

struct BadPly {
  const char* what;
  std::string text;
  ErrorCode code;
  const char* expect;  // part of the message
};

TEST(Ply, MalformedFilesGiveSpecificErrors) {
  const std::string v3 = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::vector<BadPly> cases = {
      {"no end_header", "ply\nformat ascii 1.0\n" + v3, ErrorCode::kTruncated, "end_header"},
      {"no format", "ply\n" + v3 + "end_header\n", ErrorCode::kFormatError, "format"},
      {"unknown format", "ply\nformat binary_middle_endian 1.0\nend_header\n", ErrorCode::kFormatError, "line 2"},
      {"bad type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", ErrorCode::kFormatError,
       "line 4"},
      {"no xyz", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", ErrorCode::kFormatError,
       "x, y, z"},
      {"short body", "ply\nformat ascii 1.0\n" + v3 + "end_header\n0 0 0\n1 1 1\n", ErrorCode::kTruncated, "records"},
      {"not a number", "ply\nformat ascii 1.0\n" + v3 + "end_header\n0 0 0\n1 x 1\n2 2 2\n", ErrorCode::kFormatError,
       "line 9"},
      {"NaN position", "ply\nformat ascii 1.0\n" + v3 + "end_header\n0 0 0\n1 nan 1\n2 2 2\n", ErrorCode::kFormatError,
       "not finite"},
      {"face of two", "ply\nformat ascii 1.0\n" + v3 + "element face 1\nproperty list uchar int vertex_indices\n"
       "end_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", ErrorCode::kFormatError, "3 or more"},
      {"tristrips", "ply\nformat ascii 1.0\n" + v3 + "element tristrips 1\nproperty list int int vertex_indices\n"
       "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", ErrorCode::kUnsupported, "tristrips"},
      {"huge count", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
       "property float y\nproperty float z\nend_header\n", ErrorCode::kTruncated, "4000000000"},
      {"int colour", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
       "property int red\nend_header\n0 0 0 1\n", ErrorCode::kUnsupported, "red"},
  };
  TempDir dir;
  for (const BadPly& c : cases) {
    write_bytes(dir.file("bad.ply"), text_bytes(c.text));
    auto m = read_mesh(dir.file("bad.ply"));
    ASSERT_FALSE(m.ok()) << c.what;
    EXPECT_EQ(m.status().code(), c.code) << c.what << ": " << m.status().to_string();
    EXPECT_NE(m.status().message().find(c.expect), std::string::npos) << c.what << ": " << m.status().to_string();
    EXPECT_NE(m.status().message().find("bad.ply"), std::string::npos) << c.what;
  }
}

TEST(Ply, VertexLimitIsCheckedBeforeAllocating) {
  TempDir dir;
  ASSERT_TRUE(write_mesh(dir.file("m.ply"), quad_mesh(false)).ok());
  MeshLimits limits;
  limits.max_vertices = 4;
  EXPECT_EQ(read_mesh(dir.file("m.ply"), limits).status().code(), ErrorCode::kLimitExceeded);
  limits = {};
  limits.max_triangles = 1;
  EXPECT_EQ(read_mesh(dir.file("m.ply"), limits).status().code(), ErrorCode::kLimitExceeded);
}

TEST(Ply, TruncatedBinaryBodyNamesTheOffset) {
  TempDir dir;
  std::vector<uint8_t> b = binary_ply(false, "uchar int");
  b.resize(b.size() - 3);
  write_bytes(dir.file("t.ply"), b);
  auto m = read_mesh(dir.file("t.ply"));
  EXPECT_EQ(m.status().code(), ErrorCode::kTruncated) << m.status().to_string();
  EXPECT_NE(m.status().message().find("byte offset"), std::string::npos);
}

// --- OBJ -------------------------------------------------------------------------------

TEST(Obj, PositionsOnlyWithPolygonsAndNegativeIndices) {
  TempDir dir;
  write_bytes(dir.file("m.obj"), text_bytes("# quad and a triangle\no thing\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                            "g group\ns off\nf 1 2 3 4\nv 5 5 5\nf -1 -4 -3\n"));
  auto m = read_mesh(dir.file("m.obj"));
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  ASSERT_EQ(m->positions.size(), 5u);
  const std::vector<std::array<uint32_t, 3>> want = {{0, 1, 2}, {0, 2, 3}, {4, 1, 2}};
  EXPECT_EQ(m->triangles, want);
  EXPECT_TRUE(m->normals.empty());
  EXPECT_TRUE(m->texcoords.empty());
  EXPECT_TRUE(m->colours.empty());
}

TEST(Obj, TexcoordsNormalsSplitVerticesOnlyWhereNeeded) {
  TempDir dir;
  write_bytes(dir.file("m.obj"), text_bytes("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
                                            "vn 0 0 1\nvn 1 0 0\n"
                                            "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\nf 3/5/2 4//2 1/1/1\n"));
  auto m = read_mesh(dir.file("m.obj"));
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  // Positions keep their indices; 3/5/2 and 4//2 become vertices 4 and 5.
  ASSERT_EQ(m->positions.size(), 6u);
  EXPECT_EQ(m->positions[4], glm::vec3(1, 1, 0));
  EXPECT_EQ(m->positions[5], glm::vec3(0, 1, 0));
  const std::vector<std::array<uint32_t, 3>> want = {{0, 1, 2}, {0, 2, 3}, {4, 5, 0}};
  EXPECT_EQ(m->triangles, want);
  EXPECT_EQ(m->texcoords[4], glm::vec2(0.5f, 0.5f));
  EXPECT_EQ(m->texcoords[5], glm::vec2(0.f, 0.f));  // no vt given
  EXPECT_EQ(m->normals[4], glm::vec3(1, 0, 0));
  EXPECT_EQ(m->normals[2], glm::vec3(0, 0, 1));
}

TEST(Obj, VertexColoursAndMaterialTexture) {
  TempDir dir;
  write_bytes(dir.file("look.mtl"), text_bytes("newmtl other\nmap_Kd other.png\nnewmtl skin\nKd 1 1 1\n"
                                               "map_Kd -s 1 1 1 tex/skin.png\n"));
  write_bytes(dir.file("m.obj"), text_bytes("mtllib look.mtl\nusemtl skin\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\n"
                                            "v 0 1 0 0 0 0.5\nf 1 2 3\n"));
  auto m = read_mesh(dir.file("m.obj"));
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  EXPECT_EQ(m->texture_path, dir.file("tex/skin.png"));
  ASSERT_EQ(m->colours.size(), 3u);
  EXPECT_EQ(m->colours[0], (std::array<uint8_t, 4>{255, 0, 0, 255}));
  EXPECT_EQ(m->colours[2], (std::array<uint8_t, 4>{0, 0, 128, 255}));
}

TEST(Obj, BadIndicesGiveLineNumbers) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: f: position index 0"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "line 4: f: position index 4 is out of range"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", "line 4: f: position index -4"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "texture coordinate index 1"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n", "line 5: f: normal index 2"},
  };
  for (const auto& [text, expect] : cases) {
    write_bytes(dir.file("bad.obj"), text_bytes(text));
    auto m = read_mesh(dir.file("bad.obj"));
    ASSERT_EQ(m.status().code(), ErrorCode::kOutOfRange) << text << m.status().to_string();
    EXPECT_NE(m.status().message().find(expect), std::string::npos) << m.status().to_string();
    EXPECT_NE(m.status().message().find("bad.obj"), std::string::npos);
  }
  const std::vector<std::pair<std::string, std::string>> malformed = {
      {"v 0 0\n", "line 1: v"},
      {"v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3: f: a face needs 3"},
      {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "line 4: f: vertex 3"},
      {"v 0 nan 0\n", "line 1"},
      {"vn 0 0\n", "line 1: vn"},
  };
  for (const auto& [text, expect] : malformed) {
    write_bytes(dir.file("bad.obj"), text_bytes(text));
    auto m = read_mesh(dir.file("bad.obj"));
    ASSERT_EQ(m.status().code(), ErrorCode::kFormatError) << text << m.status().to_string();
    EXPECT_NE(m.status().message().find(expect), std::string::npos) << m.status().to_string();
  }
}

TEST(Obj, LimitsAreEnforcedWhileReading) {
  TempDir dir;
  write_bytes(dir.file("m.obj"), text_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n"));
  MeshLimits limits;
  limits.max_vertices = 3;
  EXPECT_EQ(read_mesh(dir.file("m.obj"), limits).status().code(), ErrorCode::kLimitExceeded);
  limits = {};
  limits.max_triangles = 1;
  EXPECT_EQ(read_mesh(dir.file("m.obj"), limits).status().code(), ErrorCode::kLimitExceeded);
}

TEST(Mesh, UnknownFilesAndExtensions) {
  TempDir dir;
  write_bytes(dir.file("x.stl"), text_bytes("solid x\n"));
  EXPECT_EQ(read_mesh(dir.file("x.stl")).status().code(), ErrorCode::kUnsupported);
  EXPECT_EQ(read_mesh(dir.file("missing.ply")).status().code(), ErrorCode::kIoError);
  EXPECT_EQ(write_mesh(dir.file("x.obj"), quad_mesh(false)).code(), ErrorCode::kInvalidArgument);
  Mesh bad = quad_mesh(false);
  bad.triangles.push_back({0, 1, 5});
  EXPECT_EQ(write_mesh(dir.file("x.ply"), bad).code(), ErrorCode::kOutOfRange);
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.ply")));
}

TEST(Mesh, CanonicalTrianglesKeepOrientation) {
  Mesh m;
  m.positions.resize(4);
  m.triangles = {{2, 0, 1}, {3, 1, 0}, {0, 1, 2}};
  canonicalize_triangles(&m);
  const std::vector<std::array<uint32_t, 3>> want = {{0, 1, 2}, {0, 1, 2}, {0, 3, 1}};
  EXPECT_EQ(m.triangles, want);
}

}  // namespace
}  // namespace slf

namespace slf {
namespace {

// Corrupted PLY (binary and ASCII), OBJ and Draco files: each read fails cleanly or gives
// a mesh whose indices are in range; none may crash (most useful under the sanitizers).
TEST(Mesh, CorruptedFilesFailCleanly) {
  TempDir dir;
  const Mesh in = quad_mesh(true);
  ASSERT_TRUE(write_mesh(dir.file("m.ply"), in).ok());
  ASSERT_TRUE(write_mesh(dir.file("m.drc"), in).ok());
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> files = {
      {"ply", read_bytes(dir.file("m.ply"))},
      {"drc", read_bytes(dir.file("m.drc"))},
      {"ply", text_bytes("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                         "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0 1 2 3\n1 0 0 4 5 6\n0 1 0 7 8 9\n3 0 1 2\n")},
      {"obj", text_bytes("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -1 -2 -3\n")},
  };
  uint32_t state = 777;
  for (const auto& [ext, good] : files) {
    const std::string path = dir.file("c." + ext);
    for (int trial = 0; trial < 120; ++trial) {
      std::vector<uint8_t> b = good;
      state = state * 1664525u + 1013904223u;
      const size_t at = (state >> 8) % b.size();
      if (trial % 3 == 0) b.resize(at);
      else b[at] = trial % 3 == 1 ? uint8_t(b[at] ^ (1u << (state % 8))) : uint8_t("9-/ \n"[state % 5]);
      write_bytes(path, b);
      auto m = read_mesh(path);
      if (!m.ok()) continue;
      for (const auto& t : m->triangles)
        for (uint32_t v : t) ASSERT_LT(v, m->positions.size()) << ext << " trial " << trial;
    }
  }
}

}  // namespace
}  // namespace slf
