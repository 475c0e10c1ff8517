// The value types of the public C++ API that format/ shares (installed, like slf/status.h):
// what a field description says (spec/slf.md section 5), a directional sphere's cell, the
// triangle meshes a file carries (sections 6 and 11) and a cursor's decoding figures. Plain
// data; the code that makes and checks them is in format/ (geometry, container, codec), whose
// headers include this one.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

namespace slf {

// --- The positional sphere (spec/geometry.md section 2).
enum class PositionalBase : uint8_t {
  kOctahedron = 0,    // 8 faces
  kIcosahedron = 1,   // 20 faces
  kBipyramid16 = 2,   // 16 faces: octagonal bipyramid
};

struct TriangleMesh {
  // Unit sphere, in storage order: along a 3-D Hilbert curve (spec/geometry.md section 2),
  // so that consecutive vertices are neighbours.
  std::vector<glm::dvec3> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside
};

// --- The directional sphere (spec/geometry.md section 1).
// How a direction is carried onto the octahedron. Stored in the .slf field description.
enum class DirectionalMap : uint8_t {
  kOctahedral = 0,  // (x,y,z)/(|x|+|y|+|z|): subdivision lines are planes x,y,z = i/2^L
  kEqualArea = 1,   // Clarberg's equal-area sphere-octahedron map: every leaf has equal solid angle
};

// One leaf of the directional sphere, as a position in the sphere's array
// (width 2^(L+2) columns, height 2^(L+1) rows; row 0 is the top row).
struct Cell {
  int row = 0;
  int col = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

// --- The field description (spec/slf.md section 5).
enum class PositionalKind : uint8_t { kGenerated = 0, kExplicitMesh = 1 };
enum class ColourSpace : uint8_t { kSrgb = 0, kLinear = 1 };
enum class AlphaMode : uint8_t { kNone = 0, kStraight = 1, kPremultiplied = 2 };

inline constexpr std::array<double, 16> kIdentityTransform = {1, 0, 0, 0, 0, 1, 0, 0,
                                                              0, 0, 1, 0, 0, 0, 0, 1};

// Bounds of spec/slf.md (field description): with them every model- and world-frame
// coordinate, distance and squared distance is finite and normal in binary64.
constexpr double kMaxCoordinate = 1e15;  // |centre_i|, radius and |world_transform_ij| at most
constexpr double kMinRadius = 1e-15;

struct FieldDescription {
  PositionalKind positional_kind = PositionalKind::kGenerated;
  PositionalBase positional_base = PositionalBase::kOctahedron;  // kGenerated only
  int positional_level = 0;                                       // kGenerated only
  int directional_level = 4;
  DirectionalMap directional_map = DirectionalMap::kOctahedral;
  int unit_placement = 0;  // 0: spec/slf.md section 5.3 (the only one in 1.0)
  int group_size = 8;      // G: units per colour table, 1..8
  bool vq = true;
  int channels = 3;  // 3 = RGB8, 4 = RGBA8
  ColourSpace colour_space = ColourSpace::kSrgb;
  AlphaMode alpha_mode = AlphaMode::kNone;  // kNone iff channels == 3
  uint64_t vertex_count = 0;
  glm::dvec3 centre{0.0, 0.0, 0.0};  // model frame, the source's world units; |c_i| <= kMaxCoordinate
  double radius = 1.0;               // kMinRadius..kMaxCoordinate
  std::array<double, 16> world_transform = kIdentityTransform;  // row-major, affine

  // Figures computed by the writer from the coded units (inputs to FieldWriter are ignored).
  uint64_t unit_count = 0;
  uint64_t coefficient_total = 0;
  uint64_t nonnull_total = 0;
  double stated_alpha = 0.0;
  double stated_beta = 0.0;
  double stated_ratio = 0.0;
};

// --- The depth proxy (spec/slf.md section 11).
// Where a depth proxy came from: the `prxy` chunk's origin byte. Stored as one byte; values
// past kSceneSurface are invalid in a file.
enum class ProxyOrigin : uint8_t {
  kUnspecified = 0,
  kVisualHull = 1,           // carved from silhouettes
  kPhotoConsistentHull = 2,  // a visual hull refined by photo-consistency
  kUser = 3,                 // given by the user
  kSceneSurface = 4,         // the scene's own surface (a ray-cast source)
};
inline constexpr uint8_t kMaxProxyOrigin = uint8_t(ProxyOrigin::kSceneSurface);

// Metadata key that says how far a scene-surface proxy can be trusted (spec/slf.md section
// 11): kProxySurfaceExact for an opaque mesh scene's own triangles (render-scene --slf);
// anything else, e.g. a volume's first-hit iso-surface, whose colour also comes from what
// lies around it, is a proxy like any other for depth-corrected rendering.
inline constexpr const char* kProxySurfaceKey = "proxy_surface";
inline constexpr const char* kProxySurfaceExact = "exact";
// Metadata key where slf convert records its photo-consistency test of the hull
// (spec/converters.md section 4.1); a value ending in kProxyRefineRejected says the test
// failed and the stored proxy is the bare hull, which depth-corrected rendering then skips.
inline constexpr const char* kProxyRefineKey = "proxy_refine";
inline constexpr const char* kProxyRefineRejected = " (too few: the bare hull is stored)";

inline const char* proxy_origin_name(ProxyOrigin origin) {
  switch (origin) {
    case ProxyOrigin::kUnspecified: return "unspecified";
    case ProxyOrigin::kVisualHull: return "visual hull";
    case ProxyOrigin::kPhotoConsistentHull: return "photo-consistent hull";
    case ProxyOrigin::kUser: return "user";
    case ProxyOrigin::kSceneSurface: return "scene surface";
  }
  return "?";
}

// How a mesh chunk (PMSH, prxy) stores its payload.
enum class MeshEncoding : uint8_t { kRaw = 0, kDraco = 1 };

// A depth proxy as read from a file.
struct ProxyMesh {
  TriangleMesh mesh;  // model-frame vertices (the f32 values widened), triangles in canonical order
  ProxyOrigin origin = ProxyOrigin::kUnspecified;
  MeshEncoding encoding = MeshEncoding::kRaw;  // how the file stores it
};

// --- Incremental decoding (spec/codec.md): what a LookupCursor counts.
struct DecodeStats {
  uint64_t lookups = 0;
  uint64_t level_hits = 0;    // levels reused from the cursor
  uint64_t level_misses = 0;  // levels recomputed
  // Fraction of path levels reused (0 when nothing was looked up).
  double hit_rate() const {
    const uint64_t all = level_hits + level_misses;
    return all ? double(level_hits) / double(all) : 0.0;
  }
};

}  // namespace slf
