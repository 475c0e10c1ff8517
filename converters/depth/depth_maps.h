// Per-camera depth maps as a depth proxy (spec/converters.md section 4.3): sources such as the
// HCI 4D light field benchmark ship ground-truth depth per view as PFM files. Each map is
// lifted into a triangulated height field in the slabs' frame, and their union is the proxy
// mesh depth resampling traces, exactly as a mesh given with --proxy.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "converters/inputs.h"
#include "converters/lightpack.h"
#include "format/core/status.h"
#include "format/geometry/positional_sphere.h"

namespace slf {

struct DepthMapLimits {
  uint64_t max_pixels = uint64_t(1) << 26;  // per map (8192 x 8192)
  uint64_t max_header_bytes = 256;
};

// One depth value per pixel, row 0 at the top of the image (PFM files store the bottom row
// first; the reader turns them over).
struct DepthMap {
  int width = 0, height = 0;
  std::vector<float> depth;  // width * height
  float at(int x, int y) const { return depth[size_t(y) * size_t(width) + size_t(x)]; }
};

// A grey-scale PFM ("Pf"; "PF" colour files are refused: a depth map has one channel).
// Header: "Pf", width, height, scale (negative: little-endian samples), each separated by
// white space, then exactly width * height 4-byte floats. Checked before allocation: sizes
// against the limits and the file's length; a NaN or infinite sample is an error that
// names the file and the pixel (x, y with y = 0 the top row). `name` labels messages.
StatusOr<DepthMap> parse_pfm_depth(std::span<const uint8_t> bytes, const std::string& name,
                                   const DepthMapLimits& limits = {});
StatusOr<DepthMap> read_pfm_depth(const std::string& path, const DepthMapLimits& limits = {});

// The depth map of camera (u, v) of slab `slab`. Depth is the distance from the camera along
// the normal of its slab's uv plane (z-depth, as a renderer's Z pass gives), in the units of
// the slab's coordinates; pixel (x, y) is sample (s, t) = (x, nt - 1 - y) of that camera's
// image, so the map must be ns x nt. Depth <= 0 marks a pixel without a surface.
struct CameraDepthMap {
  int slab = 0, u = 0, v = 0;
  std::string name;  // for messages
  DepthMap map;
};

struct DepthMeshOptions {
  int max_side = 128;       // grid points along a map's longer side (the map is subsampled)
  // Neighbouring grid points join into a triangle unless their depths differ by more than
  // this fraction of the nearer one: depth edges (an object against its background) are
  // not bridged by a skin.
  double max_jump = 0.05;
  uint64_t max_triangles = uint64_t(1) << 21;  // in all; max_side shrinks to fit
};

// The union of every map's height field, counter-clockwise seen from its camera. Errors:
// a map whose size is not its camera's image size, a camera that is not in the pack, a
// slab with its uv quad at infinity (no camera position), no triangles at all.
StatusOr<TriangleMesh> depth_maps_mesh(const LightPack& pack, std::span<const CameraDepthMap> maps,
                                       const DepthMeshOptions& options = {});

// The HCI benchmark's ground-truth depth for the cameras of `pack` (as load_hci made it from
// `folder` with `options`): every gt_depth_lowres_CamNNN.pfm present, or else the centre
// view's gt_depth_lowres.pfm (the training scenes ship only that). HCI depth is in metres,
// like focus_distance_m, and is multiplied by options.scale as the geometry is. An empty
// list when the folder has none.
StatusOr<std::vector<CameraDepthMap>> load_hci_depth_maps(const std::string& folder, const HciOptions& options,
                                                          const LightPack& pack, const DepthMapLimits& limits = {});

// The depth proxy a source ships, for `slf convert` (spec/converters.md section 4.3): for an
// HCI folder, its ground-truth depth maps (load_hci_depth_maps) as a depth_maps_mesh, the
// held-out cameras' own maps left out; nullopt for other inputs or a folder without maps.
struct ShippedProxy {
  TriangleMesh mesh;
  std::string summary;  // "N HCI depth maps (gt_depth_lowres...), T triangles"
};
StatusOr<std::optional<ShippedProxy>> shipped_depth_proxy(const std::string& input, const InputOptions& options,
                                                          const LightPack& pack);

}  // namespace slf
