// Per-camera depth maps as a depth proxy (see depth_maps.h).
#include "converters/depth/depth_maps.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <glm/geometric.hpp>

#include "converters/slab_geometry.h"
#include "format/core/file_io.h"

namespace slf {
namespace {

namespace fs = std::filesystem;

bool is_space(uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// The next white-space separated header token at `pos`; after it, `pos` is past the one
// white-space byte that ends it (the last token's terminator, after which data begins).
bool next_token(std::span<const uint8_t> bytes, size_t limit, size_t& pos, std::string& token) {
  while (pos < limit && is_space(bytes[pos])) ++pos;
  token.clear();
  while (pos < limit && !is_space(bytes[pos])) token.push_back(char(bytes[pos++]));
  if (token.empty() || pos >= bytes.size()) return false;
  ++pos;  // the single white-space byte after the token
  return true;
}

bool parse_dimension(const std::string& s, int64_t& out) {
  if (s.empty() || s.size() > 9) return false;
  out = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + (c - '0');
  }
  return out > 0;
}

}  // namespace

StatusOr<DepthMap> parse_pfm_depth(std::span<const uint8_t> bytes, const std::string& name,
                                   const DepthMapLimits& limits) {
  const std::string where = "'" + name + "': ";
  const size_t header_limit = std::min<size_t>(bytes.size(), limits.max_header_bytes);
  size_t pos = 0;
  std::string magic, w_text, h_text, scale_text;
  if (!next_token(bytes, header_limit, pos, magic)) return FormatError(where + "not a PFM file (no header)");
  if (magic == "PF") return Unsupported(where + "a colour PFM (PF); a depth map has one channel (Pf)");
  if (magic != "Pf") return FormatError(where + "not a PFM file (magic '" + magic.substr(0, 8) + "')");
  if (!next_token(bytes, header_limit, pos, w_text) || !next_token(bytes, header_limit, pos, h_text) ||
      !next_token(bytes, header_limit, pos, scale_text))
    return FormatError(where + "PFM header cut short (expected width, height and scale within " +
                       std::to_string(limits.max_header_bytes) + " bytes)");
  int64_t w = 0, h = 0;
  if (!parse_dimension(w_text, w)) return FormatError(where + "PFM width '" + w_text.substr(0, 16) + "' is not a positive integer");
  if (!parse_dimension(h_text, h)) return FormatError(where + "PFM height '" + h_text.substr(0, 16) + "' is not a positive integer");
  char* end = nullptr;
  const double scale = std::strtod(scale_text.c_str(), &end);
  if (end != scale_text.c_str() + scale_text.size() || !std::isfinite(scale) || scale == 0)
    return FormatError(where + "PFM scale '" + scale_text.substr(0, 16) + "' is not a finite non-zero number");
  const uint64_t pixels = uint64_t(w) * uint64_t(h);
  if (pixels > limits.max_pixels || w > (1 << 20) || h > (1 << 20))
    return LimitExceeded(where + std::to_string(w) + " x " + std::to_string(h) + " depth map exceeds the limit of " +
                         std::to_string(limits.max_pixels) + " pixels");
  const uint64_t data = pixels * 4;
  if (bytes.size() - pos != data) {
    const std::string why = where + "PFM data is " + std::to_string(bytes.size() - pos) + " bytes from offset " +
                            std::to_string(pos) + ", expected " + std::to_string(data) + " (" + std::to_string(w) +
                            " x " + std::to_string(h) + " floats)";
    return bytes.size() - pos < data ? Truncated(why) : FormatError(why);
  }
  const bool little = scale < 0;
  DepthMap map;
  map.width = int(w);
  map.height = int(h);
  map.depth.resize(size_t(pixels));
  for (int64_t row = 0; row < h; ++row) {  // stored bottom row first
    const int y = int(h - 1 - row);
    for (int64_t x = 0; x < w; ++x) {
      const uint8_t* p = bytes.data() + pos + size_t((row * w + x) * 4);
      const uint32_t bits = little ? uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24
                                   : uint32_t(p[3]) | uint32_t(p[2]) << 8 | uint32_t(p[1]) << 16 | uint32_t(p[0]) << 24;
      const float v = std::bit_cast<float>(bits);
      if (!std::isfinite(v))
        return FormatError(where + (std::isnan(v) ? "NaN" : "infinite") + " depth at pixel (" + std::to_string(x) +
                           ", " + std::to_string(y) + ") (x, y; y = 0 is the top row)");
      map.depth[size_t(y) * size_t(w) + size_t(x)] = v;
    }
  }
  return map;
}

StatusOr<DepthMap> read_pfm_depth(const std::string& path, const DepthMapLimits& limits) {
  const uint64_t max_bytes = limits.max_header_bytes + limits.max_pixels * 4;
  SLF_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, read_file(path, max_bytes));
  return parse_pfm_depth(bytes, path, limits);
}

StatusOr<TriangleMesh> depth_maps_mesh(const LightPack& pack, std::span<const CameraDepthMap> maps,
                                       const DepthMeshOptions& options) {
  if (maps.empty()) return InvalidArgument("depth maps: none given");
  if (!(options.max_side >= 2) || !(options.max_jump > 0))
    return InvalidArgument("depth maps: max_side must be >= 2 and max_jump > 0");
  // Fit the triangle budget: each map gives at most 2 (side - 1)^2 triangles.
  int side = options.max_side;
  while (side > 2 && uint64_t(maps.size()) * 2 * uint64_t(side - 1) * uint64_t(side - 1) > options.max_triangles) --side;
  TriangleMesh mesh;
  for (const CameraDepthMap& cam : maps) {
    const std::string where = "depth map '" + cam.name + "'";
    if (cam.slab < 0 || size_t(cam.slab) >= pack.slabs.size())
      return InvalidArgument(where + ": slab " + std::to_string(cam.slab) + " is not in the source");
    const SlabDescription& d = pack.slabs[size_t(cam.slab)].description();
    if (cam.u < 0 || cam.u >= d.nu || cam.v < 0 || cam.v >= d.nv)
      return InvalidArgument(where + ": camera (" + std::to_string(cam.u) + ", " + std::to_string(cam.v) +
                             ") outside slab " + std::to_string(cam.slab) + "'s " + std::to_string(d.nu) + " x " +
                             std::to_string(d.nv));
    if (cam.map.width != d.ns || cam.map.height != d.nt || cam.map.depth.size() != size_t(d.ns) * size_t(d.nt))
      return InvalidArgument(where + ": " + std::to_string(cam.map.width) + " x " + std::to_string(cam.map.height) +
                             ", but the camera's image is " + std::to_string(d.ns) + " x " + std::to_string(d.nt));
    SLF_ASSIGN_OR_RETURN(SlabGeometry geometry, SlabGeometry::Create(d, pack.conventions));
    if (geometry.uv().at_infinity())
      return InvalidArgument(where + ": slab " + std::to_string(cam.slab) +
                             "'s uv quad is at infinity (orthographic cameras have no depth origin)");
    // The uv plane's normal, pointing at the st quad: depth is measured along it.
    glm::dvec3 normal = geometry.uv().normal();
    if (glm::dot(normal, geometry.axis()) < 0) normal = -normal;
    const int step = std::max(1, int(std::ceil(double(std::max(d.ns, d.nt)) / double(side))));
    const int gw = (d.ns - 1) / step + 1, gh = (d.nt - 1) / step + 1;
    const uint32_t base = uint32_t(mesh.vertices.size());
    std::vector<int64_t> index(size_t(gw) * size_t(gh), -1);
    std::vector<float> depth(size_t(gw) * size_t(gh), 0.f);
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx) {
        const int x = gx * step, y = gy * step;
        const float z = cam.map.at(x, y);
        if (!(z > 0)) continue;
        const Ray ray = geometry.sample_ray(cam.u, cam.v, x, d.nt - 1 - y, d.nu, d.nv, d.ns, d.nt);
        const double along = glm::dot(ray.direction, normal);
        if (!(along > 1e-9)) continue;  // parallel to the uv plane: no depth to speak of
        index[size_t(gy) * gw + gx] = int64_t(mesh.vertices.size()) - base;
        depth[size_t(gy) * gw + gx] = z;
        mesh.vertices.push_back(ray.origin + ray.direction * (double(z) / along));
      }
    auto joined = [&](std::initializer_list<size_t> cells) {
      float lo = INFINITY, hi = 0;
      for (size_t c : cells) {
        if (index[c] < 0) return false;
        lo = std::min(lo, depth[c]);
        hi = std::max(hi, depth[c]);
      }
      return hi - lo <= options.max_jump * lo;
    };
    for (int gy = 0; gy + 1 < gh; ++gy)
      for (int gx = 0; gx + 1 < gw; ++gx) {
        const size_t a = size_t(gy) * gw + gx, b = a + 1, c = a + gw, e = c + 1;  // a b / c e, y down
        // Seen from the camera, x right and y down is clockwise on screen: (a, c, b) turns
        // counter-clockwise.
        if (joined({a, c, b}))
          mesh.triangles.push_back({base + uint32_t(index[a]), base + uint32_t(index[c]), base + uint32_t(index[b])});
        if (joined({b, c, e}))
          mesh.triangles.push_back({base + uint32_t(index[b]), base + uint32_t(index[c]), base + uint32_t(index[e])});
      }
  }
  if (mesh.triangles.empty())
    return InvalidArgument("depth maps: no surface (every pixel's depth <= 0, or every neighbour pair a depth edge)");
  return mesh;
}

StatusOr<std::vector<CameraDepthMap>> load_hci_depth_maps(const std::string& folder, const HciOptions& options,
                                                          const LightPack& pack, const DepthMapLimits& limits) {
  std::vector<CameraDepthMap> out;
  if (pack.slabs.size() != 1) return InvalidArgument("HCI depth maps: expected the single slab load_hci makes");
  const SlabDescription& d = pack.slabs[0].description();
  auto camera_of = [&](int index, CameraDepthMap& cam) {  // load_hci's file order
    const int row = index / d.nu, col = index % d.nu;
    cam.u = options.cols_rightward ? col : d.nu - 1 - col;
    cam.v = options.rows_downward ? d.nv - 1 - row : row;
  };
  auto load = [&](const fs::path& path, int index) -> Status {
    CameraDepthMap cam;
    cam.name = path.string();
    camera_of(index, cam);
    SLF_ASSIGN_OR_RETURN(cam.map, read_pfm_depth(path.string(), limits));
    for (float& z : cam.map.depth) z = float(double(z) * options.scale);
    out.push_back(std::move(cam));
    return Status::Ok();
  };
  std::error_code ec;
  for (int i = 0; i < d.nu * d.nv; ++i) {
    char name[48];
    std::snprintf(name, sizeof name, "gt_depth_lowres_Cam%03d.pfm", i);
    const fs::path p = fs::path(folder) / name;
    if (fs::is_regular_file(p, ec)) SLF_RETURN_IF_ERROR(load(p, i));
  }
  if (out.empty()) {
    const fs::path centre = fs::path(folder) / "gt_depth_lowres.pfm";
    // The centre view: camera (nu / 2, nv / 2) of odd grids (HCI's 9 x 9: Cam040).
    if (fs::is_regular_file(centre, ec)) SLF_RETURN_IF_ERROR(load(centre, (d.nv / 2) * d.nu + d.nu / 2));
  }
  return out;
}

StatusOr<std::optional<ShippedProxy>> shipped_depth_proxy(const std::string& input, const InputOptions& options,
                                                          const LightPack& pack) {
  InputKind kind = options.kind;
  if (kind == InputKind::kAuto) {
    auto detected = detect_input(input);
    if (!detected.ok()) return std::optional<ShippedProxy>();
    kind = *detected;
  }
  if (kind != InputKind::kHci) return std::optional<ShippedProxy>();
  SLF_ASSIGN_OR_RETURN(std::vector<CameraDepthMap> maps, load_hci_depth_maps(input, options.hci, pack));
  std::erase_if(maps, [&](const CameraDepthMap& m) { return pack.is_held_out(m.u, m.v); });
  if (maps.empty()) return std::optional<ShippedProxy>();
  SLF_ASSIGN_OR_RETURN(TriangleMesh mesh, depth_maps_mesh(pack, maps));
  ShippedProxy out;
  out.summary = std::to_string(maps.size()) + " HCI depth map" + (maps.size() == 1 ? "" : "s") + " (" +
                fs::path(maps.front().name).filename().string() + (maps.size() > 1 ? ", ..." : "") + "), " +
                std::to_string(mesh.triangles.size()) + " triangles";
  out.mesh = std::move(mesh);
  return std::optional<ShippedProxy>(std::move(out));
}

}  // namespace slf
