// The built-in scenes next to the phantom: an opaque textured mesh and a CT-style raw voxel
// volume, generated in code (no files at run time) so a benchmark can render ground truth
// anywhere. Both are deterministic: integer hashes, no random engines (spec/scene.md 1.4).
#include <cassert>
#include <cmath>
#include <cstdint>

#include "scene/detail/scene_data.h"
#include "scene/scene.h"

namespace slf {
namespace {

using scene_detail::MeshPart;
using scene_detail::SceneData;

constexpr double kPi = 3.14159265358979323846;

// Rotation by `angle_deg` about the unit `axis` (Rodrigues).
glm::dmat3 rotation(glm::dvec3 axis, double angle_deg) {
  axis = glm::normalize(axis);
  const double a = angle_deg * kPi / 180.0, c = std::cos(a), s = std::sin(a);
  const glm::dmat3 k(glm::dvec3(0, axis.z, -axis.y), glm::dvec3(-axis.z, 0, axis.x), glm::dvec3(axis.y, -axis.x, 0));
  return glm::dmat3(1.0) + s * k + (1.0 - c) * (k * k);
}

// ---------------------------------------------------------------- textured mesh

constexpr int kTextureSize = 256;
constexpr int kCellTexels = 32;  // 8 x 8 cells per texture repeat

// Sharp edges in two orientations and three colours: blur shows as grey cells, ghosting as
// doubled stripes, both easy to see and to measure.
Image checker_stripe_texture() {
  const glm::vec3 cream(0.95f, 0.90f, 0.70f), navy(0.10f, 0.14f, 0.40f), red(0.85f, 0.12f, 0.10f);
  Image im;
  im.width = im.height = kTextureSize;
  im.channels = 3;
  im.data.resize(size_t(kTextureSize) * kTextureSize * 3);
  for (int y = 0; y < kTextureSize; ++y)
    for (int x = 0; x < kTextureSize; ++x) {
      const int cx = x / kCellTexels, cy = y / kCellTexels, in_cell = x % kCellTexels;
      glm::vec3 c = (cx + cy) % 2 == 0 ? cream : navy;
      if (in_cell >= 12 && in_cell < 20) c = red;  // a quarter cell wide, across each cell
      for (int k = 0; k < 3; ++k) im.data[(size_t(y) * kTextureSize + x) * 3 + k] = c[k];
    }
  return im;
}

// A torus about the local z axis, turned by `rot`: u runs around the ring (2 texture
// repeats, 16 cells), v around the tube (0.75 repeats: 6 cells, an even count, so the
// checker closes without a seam). Seam vertices are doubled to carry both texture ends.
MeshPart torus(double major, double minor, int segments, int sides, const glm::dmat3& rot) {
  MeshPart m;
  for (int i = 0; i <= segments; ++i)
    for (int j = 0; j <= sides; ++j) {
      const double phi = 2.0 * kPi * i / segments, theta = 2.0 * kPi * j / sides;
      const glm::dvec3 n(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), std::sin(theta));
      const glm::dvec3 ring(major * std::cos(phi), major * std::sin(phi), 0.0);
      m.positions.push_back(rot * (ring + minor * n));
      m.normals.push_back(rot * n);
      m.texcoords.push_back({2.0 * i / segments, 0.75 * j / sides});
    }
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < sides; ++j) {
      const uint32_t a = uint32_t(i * (sides + 1) + j), b = uint32_t((i + 1) * (sides + 1) + j);
      m.triangles.push_back({a, b, b + 1});
      m.triangles.push_back({a, b + 1, a + 1});
    }
  return m;
}

// A box of half extents `h` turned by `rot`, flat-shaded (no vertex normals). Texture
// coordinates are world lengths over `cell` / 8, so every face shows square cells of size
// `cell`; each face has its own four vertices.
MeshPart box(const glm::dvec3& h, const glm::dmat3& rot, double cell) {
  MeshPart m;
  const double per_unit = 1.0 / (8.0 * cell);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      // The face's two in-plane axes, ordered so that (a, b, normal) is right-handed.
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const uint32_t first = uint32_t(m.positions.size());
      const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        glm::dvec3 p(0.0);
        p[axis] = side * h[axis];
        p[a] = c[0] * h[a];
        p[b] = c[1] * h[b];
        m.positions.push_back(rot * p);
        // Side faces keep the long (z) extent in v, so the stripes run along the post.
        const int along = b == 2 ? a : (a == 2 ? b : a), up = along == a ? b : a;
        m.texcoords.push_back({(p[along] + h[along]) * per_unit, (p[up] + h[up]) * per_unit});
      }
      if (side > 0) {
        m.triangles.push_back({first, first + 1, first + 2});
        m.triangles.push_back({first, first + 2, first + 3});
      } else {
        m.triangles.push_back({first, first + 2, first + 1});
        m.triangles.push_back({first, first + 3, first + 2});
      }
    }
  return m;
}

// ---------------------------------------------------------------- CT volume

// Stored values are Hounsfield units + 1024 in 16 bits, as CT scanners write them.
constexpr double kHuOffset = 1024.0;
constexpr double kAir = -1000.0, kFat = -100.0, kBrain = 30.0, kBone = 800.0, kContrast = 1500.0;

// An ellipsoid's partial-volume occupancy of a voxel: 1 inside, 0 outside, a one-voxel
// linear ramp across the surface (the signed distance estimated as (|q| - 1) / |grad |q||),
// which is what averaging the voxel's cube gives for a flat surface, without supersampling.
struct Blob {
  glm::dvec3 centre;
  glm::dmat3 to_unit;  // world offset -> unit-sphere coordinates

  Blob(glm::dvec3 c, glm::dvec3 semi_axes, double angle_about_z_deg = 0.0) : centre(c) {
    const glm::dmat3 rot = rotation({0, 0, 1}, angle_about_z_deg);
    const glm::dmat3 inv_scale(glm::dvec3(1.0 / semi_axes.x, 0, 0), glm::dvec3(0, 1.0 / semi_axes.y, 0),
                               glm::dvec3(0, 0, 1.0 / semi_axes.z));
    to_unit = inv_scale * glm::transpose(rot);
  }
  double occupancy(const glm::dvec3& p, double voxel) const {
    const glm::dvec3 q = to_unit * (p - centre);
    const double len = glm::length(q);
    if (!(len > 1e-12)) return 1.0;
    const double grad = glm::length(glm::transpose(to_unit) * q) / len;
    return std::clamp(0.5 - (len - 1.0) / (grad * voxel), 0.0, 1.0);
  }
};

// Deterministic noise in [-1, 1) from the voxel index (splitmix64's finaliser).
double hash_noise(uint64_t i) {
  uint64_t z = i + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

constexpr int kCtDims[3] = {72, 88, 88};

// The synthetic head as 16-bit little-endian raw bytes: skin (fat) over a bone shell over
// brain, with contrast-filled ventricles, a brain stem and a round lesion inside.
std::vector<uint8_t> ct_head_bytes(const scene_detail::VoxelGrid& frame) {
  const Blob skin({0, 0, 0}, {0.70, 0.88, 0.88}), skull({0, 0, 0}, {0.65, 0.83, 0.83}),
      brain({0, 0, 0}, {0.57, 0.75, 0.75});
  const Blob inner[] = {
      Blob({-0.17, 0.05, 0.12}, {0.09, 0.30, 0.13}, 18.0),  // ventricles, mirrored pair
      Blob({0.17, 0.05, 0.12}, {0.09, 0.30, 0.13}, -18.0),
      Blob({0.0, 0.12, -0.42}, {0.10, 0.10, 0.30}),  // brain stem
      Blob({0.26, -0.38, 0.30}, {0.10, 0.10, 0.10}),  // lesion
  };
  const double voxel = frame.spacing.x;  // isotropic
  std::vector<uint8_t> bytes(size_t(frame.nx) * frame.ny * frame.nz * 2);
  size_t i = 0;
  for (int z = 0; z < frame.nz; ++z)
    for (int y = 0; y < frame.ny; ++y)
      for (int x = 0; x < frame.nx; ++x, ++i) {
        const glm::dvec3 p = frame.origin + frame.spacing * glm::dvec3(x, y, z);
        double hu = kAir;
        hu += (kFat - hu) * skin.occupancy(p, voxel);
        hu += (kBone - hu) * skull.occupancy(p, voxel);
        hu += (kBrain - hu) * brain.occupancy(p, voxel);
        for (const Blob& b : inner) hu += (kContrast - hu) * b.occupancy(p, voxel);
        hu += 10.0 * hash_noise(i);  // mild: well inside every band of the transfer function
        const uint16_t v = uint16_t(std::clamp(std::lround(hu + kHuOffset), 0L, 4095L));
        bytes[2 * i] = uint8_t(v & 0xFF);
        bytes[2 * i + 1] = uint8_t(v >> 8);
      }
  return bytes;
}

// In stored units (HU + 1024): air and brain clear, fat a faint skin, the bone shell
// semi-transparent ivory, the contrast-filled structures opaque red.
TransferFunction ct_transfer_function() {
  const glm::vec3 skin(0.93f, 0.72f, 0.60f), bone(0.95f, 0.93f, 0.85f), contrast(0.85f, 0.22f, 0.18f);
  auto at = [](double hu) { return hu + kHuOffset; };
  auto tf = TransferFunction::Create(
      {
          {at(-400), skin, 0.0},
          {at(-150), skin, 0.06},
          {at(-50), skin, 0.06},
          {at(0), skin, 0.0},
          {at(300), bone, 0.0},
          {at(550), bone, 0.3},
          {at(1000), bone, 0.3},
          {at(1100), contrast, 0.3},
          {at(1250), contrast, 1.0},
      },
      0.1);
  assert(tf.ok());
  return std::move(tf).value();
}

}  // namespace

std::unique_ptr<Scene> make_textured_mesh_scene() {
  // The ring is tilted 45 degrees so the post passes through its hole without touching it
  // (the post's corners stay 0.07 from the tube): each hides part of the other from most
  // views, and the hole and the ring's inner side are concave.
  const glm::dmat3 tilt = rotation({std::cos(kPi / 6), std::sin(kPi / 6), 0.0}, 45.0);
  std::vector<MeshPart> parts;
  parts.push_back(torus(0.58, 0.20, 96, 32, tilt));
  parts.push_back(box({0.12, 0.12, 0.90}, rotation({0, 0, 1}, 25.0), 0.12));
  const Image texture = checker_stripe_texture();
  for (MeshPart& p : parts) p.texture = texture;
  scene_detail::MeshModel model(std::move(parts));
  const std::string kind = "surface (" + std::to_string(model.triangle_count()) +
                           " triangles: tilted torus and a post through its hole, checker-and-stripe texture; opaque)";
  EffectSet effects;  // Lambert; no shadows, no transparency, no background
  return std::make_unique<Scene>(std::make_shared<SceneData>(SceneData{
      .name = "textured-mesh",
      .kind = kind,
      .effects = effects,
      .ambient = 0.3f,  // the side away from the one light keeps its contrast
      .lights = {scene_detail::default_lights().front()},
      .volume_material = {},
      .model = std::move(model)}));
}

std::unique_ptr<Scene> make_ct_volume_scene() {
  scene_detail::RawVoxelLayout layout;
  for (int k = 0; k < 3; ++k) layout.dims[k] = kCtDims[k];
  layout.bits = 16;
  layout.fit = 0.95;
  const std::vector<uint8_t> bytes = ct_head_bytes(scene_detail::raw_grid_frame(layout));
  scene_detail::VoxelGrid grid = scene_detail::decode_raw_voxels(bytes.data(), layout);
  const std::string kind = "volume (raw " + std::to_string(grid.nx) + "x" + std::to_string(grid.ny) + "x" +
                           std::to_string(grid.nz) + ", trilinear; synthetic CT head, 16-bit HU + 1024)";
  EffectSet effects;
  effects.transparency = true;
  return std::make_unique<Scene>(std::make_shared<SceneData>(SceneData{
      .name = "ct-volume",
      .kind = kind,
      .effects = effects,
      .ambient = 0.15f,
      .lights = scene_detail::default_lights(),
      .volume_material = {},
      .model = scene_detail::VoxelModel(std::move(grid), ct_transfer_function(), 0.5, true)}));
}

std::vector<std::string> builtin_scene_names() { return {"phantom", "textured-mesh", "ct-volume"}; }

StatusOr<std::unique_ptr<Scene>> make_builtin_scene(const std::string& name) {
  if (name == "phantom") return make_phantom_scene();
  if (name == "textured-mesh") return make_textured_mesh_scene();
  if (name == "ct-volume") return make_ct_volume_scene();
  std::string known;
  for (const std::string& n : builtin_scene_names()) known += (known.empty() ? "" : ", ") + n;
  return InvalidArgument("unknown built-in scene \"" + name + "\" (expected " + known + ")");
}

}  // namespace slf
